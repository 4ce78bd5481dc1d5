"""The 3-D view's data: frames, poses, held legs, FAULT and frozen marks, exaggerations, the page fragment."""
from __future__ import annotations

import json
import re

import numpy as np
import pytest

from hil.acceptance import Measurement, TestResult
from hil.bench.recorder import Recorder
from hil.report.writer import write_report
from hil.report.html import render_html
from hil.report.view3d import (
    MAX_FRAMES,
    SEED_GEOMETRY,
    STROKE_REF_MM,
    frame_indices,
    pose_from_strokes,
    render_view3d,
    view3d_fragment,
    view_data,
)

FAULT = 1 << 3          # SCON bit 3
ENABLED = 1


def _recording(t_end: float = 4.0, dt: float = 2e-3, body: bool = True, fault_at=(2.0, 2.01)) -> Recorder:
    """Three legs: leg 1 sine about 70 mm, legs 2, 3 held at 70 mm; leg 2 FAULT for ``fault_at`` (s)."""
    t = np.arange(1.0, t_end, dt)
    ch = {"t_s": "s"}
    for k in (1, 2, 3):
        ch |= {f"a{k}.actual_mm": "mm", f"a{k}.stroke_cmd_mm": "mm", f"a{k}.nominal_mm": "mm", f"a{k}.scon": "1"}
    if body:
        ch |= {"body.heave_mm": "mm", "body.roll_rad": "rad", "body.pitch_rad": "rad"}
    rec = Recorder(ch)
    cmd1 = 70 + 30 * np.sin(t)
    act1 = 70 + 30 * np.sin(t - 0.1)
    held = np.full_like(t, 70.0)
    cmd_rear = 70 + 20 * np.cos(t)            # the frame commands the rear pair; the rig holds it
    scon2 = np.where((t >= fault_at[0]) & (t < fault_at[1]), ENABLED | FAULT, ENABLED).astype(float)
    cols = [t]
    for act, cmd, scon in ((act1, cmd1, np.full_like(t, ENABLED)), (held, cmd_rear, scon2),
                           (held, cmd_rear, np.full_like(t, ENABLED))):
        cols += [act, cmd, act, scon]
    if body:
        strokes = np.column_stack([act1, held, held])
        p = pose_from_strokes(strokes, SEED_GEOMETRY["platform_joints_m"])
        cols += [p[:, 0] + STROKE_REF_MM, p[:, 1], p[:, 2]]
    rec.extend(np.column_stack(cols))
    return rec


META = {"driven_axes": [1], "lap_start_s": 1.5,
        "frozen": [{"axis": 1, "t_start_s": 2.5, "t_end_s": 3.0}, {"axis": 3, "t_start": 1.2, "t_end": 1.4}]}


def test_frame_indices_are_uniform_at_20_hz_and_bounded():
    t = np.arange(0.0, 10.0, 1e-3)
    idx = frame_indices(t)
    assert idx[0] == 0 and idx.size == 200
    assert np.allclose(np.diff(t[idx]), 0.05)
    long = np.arange(0.0, 300.0, 1e-3)                # 300 s at 1 kHz: 2000 frames, 0.15 s apart
    idx = frame_indices(long)
    assert idx.size == MAX_FRAMES and np.allclose(np.diff(long[idx]), 0.15, atol=1e-3)
    assert frame_indices(np.array([5.0])).tolist() == [0]
    assert frame_indices(np.zeros(0)).size == 0


def test_pose_from_strokes_signs_and_round_trip():
    b = np.asarray(SEED_GEOMETRY["platform_joints_m"])
    pose = np.array([[12.0, 0.05, -0.03]])                 # heave mm, roll, pitch rad
    strokes = STROKE_REF_MM + pose[:, :1] + 1e3 * (b[:, 1] * pose[:, 1:2] - b[:, 0] * pose[:, 2:3])
    assert pose_from_strokes(strokes, b) == pytest.approx(pose)
    assert pose_from_strokes(np.full((1, 3), STROKE_REF_MM), b) == pytest.approx(np.zeros((1, 3)))
    _, roll, pitch = pose_from_strokes(np.array([[70.0, 80.0, 70.0]]), b)[0]   # leg 2 (y > 0) up: roll > 0
    assert roll > 0
    _, roll, pitch = pose_from_strokes(np.array([[80.0, 70.0, 70.0]]), b)[0]   # the front (x > 0) up: pitch < 0
    assert pitch < 0 and roll == pytest.approx(0.0, abs=1e-12)
    assert np.isnan(pose_from_strokes(np.array([[np.nan, 70.0, 70.0]]), b)).all()


def test_view_data_frames_held_legs_fault_and_frozen():
    rec = _recording()
    d = view_data(rec, META)
    json.dumps(d, allow_nan=False)                         # strict JSON
    n = len(d["t"])
    assert d["format"] == "hil-view3d/1" and 55 <= n <= 61 and d["lap_start_s"] == 1.5
    assert d["held"] == [False, True, True] and d["recorded"] == [True, True, True]
    assert d["hold_mm"] == [None, 70.0, 70.0]
    act, cmd = d["poses"]["actual"], d["poses"]["commanded"]
    assert "body" in act["source"] and "stroke_cmd_mm" in cmd["source"]
    for pose in (act, cmd):
        assert all(len(pose[key]) == n for key in ("heave_mm", "roll_rad", "pitch_rad"))
        assert [len(s) for s in pose["strokes_mm"]] == [n, n, n]
    # a held leg is commanded nothing: it stays at its held stroke, whatever the frame asked of it
    assert set(cmd["strokes_mm"][1]) == {70.0} and set(cmd["strokes_mm"][2]) == {70.0}
    assert cmd["strokes_mm"][0][10] == pytest.approx(70 + 30 * np.sin(d["t"][10]), abs=0.01)
    assert act["strokes_mm"][0][10] == pytest.approx(70 + 30 * np.sin(d["t"][10] - 0.1), abs=0.01)
    # the actual pose (body) and the commanded pose differ: the actual lags 0.1 s
    assert max(abs(a - c) for a, c in zip(act["pitch_rad"], cmd["pitch_rad"])) > 0.002
    assert act["roll_rad"][0] == pytest.approx(0.0, abs=1e-5)     # legs 2, 3 level: no roll
    # a 10 ms FAULT between two frames (50 ms apart) still flags its frame, and is marked
    flagged = [i for i, f in enumerate(d["fault"]) if f]
    assert len(flagged) == 1 and d["fault"][flagged[0]] == 1 << 1
    assert d["t"][flagged[0]] <= 2.0 < d["t"][flagged[0] + 1]
    assert d["fault_spans"] == [[2, 2.0, 2.01]]
    assert sorted(d["frozen_spans"]) == [[1, 2.5, 3.0], [3, 1.2, 1.4]]


def test_actual_pose_from_strokes_without_body_and_no_commanded_channels():
    rec = _recording(body=False)
    d = view_data(rec, {"driven_axes": [1, 2, 3]})
    assert d["held"] == [False, False, False]
    assert "a{k}.actual_mm" in d["poses"]["actual"]["source"]
    withbody = view_data(_recording(), {"driven_axes": [1, 2, 3]})
    assert d["poses"]["actual"]["pitch_rad"] == pytest.approx(withbody["poses"]["actual"]["pitch_rad"], abs=2e-5)
    # only actual positions recorded: no commanded pose (the page disables the switch)
    bare = Recorder({"t_s": "s", "a1.actual_mm": "mm"})
    bare.extend(np.column_stack([np.arange(100) * 0.01, 70 + np.arange(100) * 0.1]))
    d = view_data(bare, {})
    assert d["poses"]["commanded"] is None and d["recorded"] == [True, False, False]
    assert d["held"] == [False, True, True]
    assert 'value="commanded" disabled' in render_view3d(d)
    # nothing to show
    assert view_data(None) is None and view3d_fragment(None) == ""
    assert view_data(Recorder({"t_s": "s", "x": "1"})) is None


def test_nan_samples_become_null():
    rec = _recording(body=False)
    x = rec.as_dict()
    x["a1.actual_mm"] = x["a1.actual_mm"].copy()
    x["a1.actual_mm"][:100] = np.nan
    d = view_data(x, {"driven_axes": [1]})
    assert d["poses"]["actual"]["strokes_mm"][0][0] is None and d["poses"]["actual"]["heave_mm"][0] is None
    json.dumps(d, allow_nan=False)


def test_fragment_is_inline_and_cannot_be_closed_by_the_data():
    d = view_data(_recording(), META)
    d["poses"]["actual"]["source"] = "</script><script>alert(1)</script> & <!--"
    page = render_view3d(d)
    assert page.count("</script>") == 2 and "<!--" not in page
    data = re.search(r'<script type="application/json" id="v3d-data">(.*?)</script>', page, re.S).group(1)
    assert json.loads(data)["poses"]["actual"]["source"].startswith("</script>")
    assert "http://" not in page and "https://" not in page and " src=" not in page
    assert 'id="v3d-canvas"' in page and 'id="v3d-slider"' in page and f'max="{len(d["t"]) - 1}"' in page


def test_render_html_puts_the_view_beside_the_charts_and_the_pngs_below():
    doc = {"name": "x", "kind": "lap", "outcome": "PASS", "measurements": []}
    plain = render_html(doc, [("cap", "a1_tracking.png")])
    assert "<h2>Plots (PNG)</h2>" in plain and "<script" not in plain and '<div class="hil-timeline">' not in plain
    page = render_html(doc, [("cap", "a1_tracking.png")], view="<aside id=\"v3d\">VIEW</aside>",
                       charts="<section>CHARTS</section>")
    assert page.index("CHARTS") < page.index("VIEW") < page.index("<h2 id=\"measurements\">") \
        < page.index('<img src="a1_tracking.png"') < page.index("</body>")
    assert '<div class="hil-timeline">' in page and "window.hilTime=" in page


def _result() -> TestResult:
    r = TestResult("lap-test", metadata=dict(META))
    r.add(Measurement("a1.final_error_mm", -0.5, "mm", -1.0, 1.0, "seed Table 3-1"))
    return r


def test_write_report_embeds_the_view_beside_the_charts(tmp_path):
    files = write_report(_result(), _recording(), tmp_path / "rep", kind="lap")
    assert not files.errors and not files.plots           # html: charts in the page, no PNG
    page = files.html.read_text()
    d = json.loads(re.search(r'id="v3d-data">(.*?)</script>', page, re.S).group(1))
    assert d["exaggeration"] == [1, 5, 10] and 'id="v3d-exag"' in page and 'id="v3d-follow"' in page
    charts = json.loads(re.search(r'id="hil-charts-data">(.*?)</script>', page, re.S).group(1))
    assert [c["id"] for c in charts["charts"]] == json.loads(files.json.read_text())["charts"] == files.charts
    assert page.index('id="hil-charts"') < page.index('id="v3d"')
    # without a recording: no view, no charts, no script
    bare = write_report(_result(), None, tmp_path / "bare", kind="lap")
    assert "<script" not in bare.html.read_text()


def test_a_failing_view_does_not_lose_the_page(tmp_path, monkeypatch):
    import hil.report.writer as report

    def boom(*a, **k):
        raise RuntimeError("no view")
    monkeypatch.setattr(report, "view3d_fragment", boom)
    files = write_report(_result(), _recording(), tmp_path / "rep", kind="lap")
    assert files.errors == ["3-D view: RuntimeError: no view"]
    page = files.html.read_text()
    assert 'id="v3d-data"' not in page and 'id="hil-charts-data"' in page   # the charts stay
    assert json.loads(files.json.read_text())["writer_errors"] == files.errors
