"""The report page's 3-D view and time charts in a real headless browser: Debian's chromium driven by Playwright.

A short synthetic lap (3-DOF, encoder fault on axis 3: FAULT and frozen intervals, commanded and
actual poses apart) and a 2-DOF one (rear legs held) are written as reports, and index.html is
opened from file:// with every non-file request aborted. ``make browser-test`` installs chromium
(apt-get) and Playwright (the [browser] extra); without them these tests skip and say why.
"""
from __future__ import annotations

import base64
import io
import json
import os
import re
import shutil

import numpy as np
import pytest

from hil.acceptance.lap_run import run_lap
from hil.bench.lockstep import RunFaults
from hil.report.writer import write_report
from hil.rig.virtual_rig import DEFAULT_RIG

pytestmark = pytest.mark.browser

BG = np.array([251, 251, 251])          # the canvas background, #fbfbfb (hil.report.view3d)
FAULT_AT_S = 1.5                         # lap clock


def _chromium() -> str:
    for exe in (os.environ.get("HIL_CHROMIUM"), "/usr/bin/chromium", shutil.which("chromium"),
                shutil.which("chromium-browser")):
        if exe and os.path.isfile(exe) and os.access(exe, os.X_OK):
            return exe
    pytest.skip("no Chromium found (HIL_CHROMIUM, /usr/bin/chromium, chromium on PATH): `make browser-test` "
                "installs Debian's chromium with apt-get where it runs as root; elsewhere install it by hand")


@pytest.fixture(scope="module")
def browser():
    sync_api = pytest.importorskip(
        "playwright.sync_api", reason="Playwright is not installed: `make browser-test` installs it "
        "(pip install -e '.[browser]'); it drives the system chromium and downloads no browser")
    exe = _chromium()
    with sync_api.sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=exe, headless=True, args=[
            "--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-background-networking",
            "--disable-component-update", "--disable-sync", "--disable-quic"])
        yield b
        b.close()


def _report(tmp_path_factory, name: str, platform: str, faults: RunFaults, duration_s: float):
    run, result = run_lap("synthetic", None, platform, DEFAULT_RIG, faults=faults, load="empty",
                          duration_s=duration_s, progress=False)
    files = write_report(result, run.recording, tmp_path_factory.mktemp(name), kind="lap")
    assert not files.errors, files.errors
    return files


@pytest.fixture(scope="module")
def report_3dof(tmp_path_factory):
    return _report(tmp_path_factory, "v3d-3dof", "3dof", RunFaults(encoder_fault_at_s=FAULT_AT_S, encoder_axis=3),
                   4.0)


@pytest.fixture(scope="module")
def report_2dof(tmp_path_factory):
    return _report(tmp_path_factory, "v3d-2dof", "2dof", RunFaults(), 2.5)


def _data(files) -> dict:
    page = files.html.read_text()
    m = re.search(r'<script type="application/json" id="v3d-data">(.*?)</script>', page, re.S)
    assert m, "no embedded view data"
    return json.loads(m.group(1))


class Opened:
    """index.html of a report in a fresh browser context, with what the page logged and requested."""

    def __init__(self, browser, files):
        self.errors: list[str] = []
        self.requests: list[str] = []
        self.failed: list[str] = []
        self.blocked: list[str] = []
        self.context = browser.new_context(viewport={"width": 1400, "height": 1000}, device_scale_factor=1)
        self.context.route("**/*", self._route)
        page = self.page = self.context.new_page()
        page.on("console", lambda m: self.errors.append(f"console {m.type}: {m.text}") if m.type == "error" else None)
        page.on("pageerror", lambda e: self.errors.append(f"page error: {e}"))
        page.on("request", lambda r: self.requests.append(r.url))
        page.on("requestfailed", lambda r: self.failed.append(f"{r.url}: {r.failure}"))
        page.goto(files.html.as_uri(), wait_until="load")
        page.wait_for_function("window.hilView3d !== undefined")

    def _route(self, route):
        url = route.request.url
        if url.startswith("file://"):
            route.continue_()
        else:                      # the page must work offline: anything else is a finding
            self.blocked.append(url)
            route.abort()

    def check_clean(self):
        assert not self.errors, self.errors
        assert not self.failed, self.failed
        assert not self.blocked, f"network requests: {self.blocked}"
        assert all(u.startswith("file://") for u in self.requests), self.requests

    def pixels(self) -> np.ndarray:
        """The 3-D canvas as drawn (RGB, via canvas.toDataURL)."""
        from matplotlib.image import imread
        url = self.page.evaluate("document.getElementById('v3d-canvas').toDataURL('image/png')")
        png = base64.b64decode(url.split(",", 1)[1])
        img = imread(io.BytesIO(png), format="png")
        return np.round(img[..., :3] * 255).astype(int)

    def set_frame(self, i: int):
        self.page.locator("#v3d-slider").fill(str(i))
        assert self.page.evaluate("window.hilView3d.frame()") == i

    def chart_range(self) -> list[float]:
        return self.page.evaluate("window.hilCharts.range()")

    def chart_pixels(self, chart: str) -> np.ndarray:
        """One chart's canvas as drawn (RGB)."""
        from matplotlib.image import imread
        url = self.page.evaluate(f"document.querySelector('#chart-{chart} canvas').toDataURL('image/png')")
        img = imread(io.BytesIO(base64.b64decode(url.split(",", 1)[1])), format="png")
        return np.round(img[..., :3] * 255).astype(int)

    def close(self):
        self.context.close()


def _changed(a: np.ndarray, b: np.ndarray) -> int:
    return int(np.count_nonzero(np.abs(a - b).max(axis=-1) > 24))


def test_3dof_view_draws_follows_the_slider_and_switches_pose(browser, report_3dof):
    data = _data(report_3dof)
    o = Opened(browser, report_3dof)
    try:
        page = o.page
        n = data["t"].__len__()
        assert page.evaluate("window.hilView3d.frames") == n >= 50
        # the canvas is drawn: base, legs and platform on the background
        first = o.pixels()
        drawn = np.count_nonzero(np.abs(first - BG).max(axis=-1) > 24)
        assert drawn > 0.02 * first.shape[0] * first.shape[1], drawn
        # FAULT and frozen intervals are marked on the slider track
        assert page.locator(".v3d-mark.fault").count() >= 1
        assert page.locator(".v3d-mark.frozen").count() >= 1
        # another time: another pose drawn
        lap = data["lap_start_s"]
        o.set_frame(next(i for i, t in enumerate(data["t"]) if t > lap + 0.2))
        mid = o.pixels()
        assert _changed(first, mid) > 300
        page.locator("#v3d-slider").focus()
        page.keyboard.press("End")
        assert page.evaluate("window.hilView3d.frame()") == n - 1
        assert _changed(mid, o.pixels()) > 300
        # where commanded and actual differ most (the frozen platform), the switch changes the drawing
        act = np.array(data["poses"]["actual"]["strokes_mm"], dtype=float)
        cmd = np.array(data["poses"]["commanded"]["strokes_mm"], dtype=float)
        i = int(np.nanargmax(np.nanmax(np.abs(act - cmd), axis=0)))
        assert np.nanmax(np.abs(act[:, i] - cmd[:, i])) > 10.0
        o.set_frame(i)
        t_i = data["t"][i]
        assert any(s[1] <= t_i <= s[2] for s in data["frozen_spans"])
        assert "frozen axes" in page.locator("#v3d-readout").inner_text()
        actual = o.pixels()
        page.locator("#v3d-mode-commanded").check()
        assert page.evaluate("window.hilView3d.mode()") == "commanded"
        commanded = o.pixels()
        assert _changed(actual, commanded) > 500
        page.locator("#v3d-mode-both").check()
        assert _changed(commanded, o.pixels()) > 200
        assert "FAULT axis 3" in page.locator("#v3d-readout").inner_text()
        # play runs the time forward, pause stops it
        o.set_frame(0)
        page.locator("#v3d-play").click()
        page.wait_for_function("window.hilView3d.frame() > 3", timeout=5000)
        page.locator("#v3d-play").click()
        stopped = page.evaluate("window.hilView3d.frame()")
        page.wait_for_timeout(300)
        assert page.evaluate("window.hilView3d.frame()") == stopped
        # dragging turns the view, the wheel zooms, a double click puts the camera back
        home = o.pixels()
        box = page.locator("#v3d-canvas").bounding_box()
        cx, cy = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
        page.mouse.move(cx, cy)
        page.mouse.down()
        page.mouse.move(cx + 120, cy + 30, steps=5)
        page.mouse.up()
        assert _changed(home, o.pixels()) > 300
        page.mouse.wheel(0, 400)
        page.locator("#v3d-canvas").dblclick()
        assert _changed(home, o.pixels()) == 0
        o.check_clean()
    finally:
        o.close()


def test_2dof_view_shows_the_rear_legs_held(browser, report_2dof):
    data = _data(report_2dof)
    assert data["held"] == [False, True, True]
    o = Opened(browser, report_2dof)
    try:
        page = o.page
        o.set_frame(len(data["t"]) // 2)
        text = page.locator("#v3d-readout").inner_text()
        assert "held 2, 3" in text, text
        first = o.pixels()
        page.locator("#v3d-mode-commanded").check()
        assert np.count_nonzero(np.abs(o.pixels() - BG).max(axis=-1) > 24) > 0.02 * first.size / 3
        o.check_clean()
    finally:
        o.close()


def test_the_charts_zoom_pan_share_the_cursor_and_follow_a_failure_link(browser, report_3dof):
    doc = json.loads(report_3dof.json.read_text())
    charts = doc["charts"]
    assert {"a1-stroke", "a3-error", "antiphase", "roll"} <= set(charts)
    o = Opened(browser, report_3dof)
    try:
        page = o.page
        # every time chart is drawn and synced; the spool spectrum (frequency axis) is drawn on its own
        assert page.evaluate("window.hilCharts.ids()") == [c for c in charts if c != "spool-spectrum"]
        assert "spool-spectrum" in charts and page.locator("#chart-spool-spectrum canvas").count() == 1
        t0, t1 = page.evaluate("window.hilCharts.full()")
        assert o.chart_range() == pytest.approx([t0, t1], abs=0.02)
        # a drag across a chart zooms every chart to the dragged time range
        over = page.locator("#chart-a1-stroke .u-over")
        over.scroll_into_view_if_needed()
        box = over.bounding_box()
        y = box["y"] + box["height"] / 2
        page.mouse.move(box["x"] + 0.25 * box["width"], y)
        page.mouse.down()
        page.mouse.move(box["x"] + 0.5 * box["width"], y, steps=6)
        page.mouse.up()
        lo, hi = o.chart_range()
        span = t1 - t0
        assert lo == pytest.approx(t0 + 0.25 * span, abs=0.05 * span) and hi == pytest.approx(t0 + 0.5 * span,
                                                                                             abs=0.05 * span)
        # the wheel zooms out about the pointer, shift + wheel pans, a double click shows the whole run
        page.mouse.move(box["x"] + 0.5 * box["width"], y)
        page.mouse.wheel(0, 300)
        lo2, hi2 = o.chart_range()
        assert hi2 - lo2 > 1.5 * (hi - lo)
        page.keyboard.down("Shift")
        page.mouse.wheel(0, -200)
        page.keyboard.up("Shift")
        lo3, hi3 = o.chart_range()
        assert lo3 < lo2 and hi3 - lo3 == pytest.approx(hi2 - lo2, rel=1e-6)
        over.dblclick()
        assert o.chart_range() == pytest.approx([t0, t1], abs=0.02)
        # the charts' cursor moves the 3-D view, and the view's slider moves the charts' cursor
        page.mouse.move(box["x"] + 0.8 * box["width"], y)
        t_view = page.evaluate("window.hilView3d.time()")
        assert t_view == pytest.approx(t0 + 0.8 * (t1 - t0), abs=0.1 * (t1 - t0) / 10 + 0.06)
        assert page.evaluate("window.hilCharts.cursorTime('a2-error')") == pytest.approx(t_view, abs=0.06)
        frames = page.evaluate("window.hilView3d.frames")
        page.locator("#v3d-slider").hover()          # the pointer off the charts, as a user's hand on the slider
        page.locator("#v3d-slider").fill(str(frames // 4))
        t_slider = page.evaluate("window.hilView3d.time()")
        assert abs(t_slider - t_view) > 0.5
        for chart in ("a1-stroke", "a2-error", "roll"):
            assert page.evaluate(f"window.hilCharts.cursorTime('{chart}')") == pytest.approx(t_slider, abs=0.02)
        # a failure link scrolls to its chart and zooms every chart to where it happens
        link = page.locator("a.hil-fail-link").first
        target, lt0, lt1 = (link.get_attribute(a) for a in ("data-chart", "data-t0", "data-t1"))
        page.evaluate("window.scrollTo(0, 0)")
        link.click()
        assert o.chart_range() == pytest.approx([float(lt0), float(lt1)], abs=0.02)
        fig = page.locator(f"#chart-{target}").bounding_box()
        assert 0 <= fig["y"] and fig["y"] + 0.5 * fig["height"] <= 1000
        assert "hil-target" in page.locator(f"#chart-{target}").get_attribute("class")
        # the exaggeration changes the drawn pose (and says so), not the readout
        o.set_frame(page.evaluate("window.hilView3d.frames") // 2)
        readout = page.locator("#v3d-readout").inner_text()
        plain = o.pixels()
        page.locator("#v3d-exag").select_option("10")
        assert page.evaluate("window.hilView3d.exaggeration()") == 10
        assert _changed(plain, o.pixels()) > 300
        assert page.locator("#v3d-readout").inner_text() == readout
        o.check_clean()
    finally:
        o.close()
