"""write_report: report.json schema, PNGs that exist, an offline index.html."""
from __future__ import annotations

import json
import re

import numpy as np
import pytest

from hil.acceptance import Measurement, TestResult
from hil.bench.recorder import Recorder
from hil.report.channels import actuators_in
from hil.report.writer import write_report
from hil.report.chart_page import vendored
from hil.report.plots import decimate_minmax

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
SRC = "seed Table 3-1"


def _step_recording(n_act: int = 3, dt: float = 1e-3, t_end: float = 3.0) -> Recorder:
    """10 -> 70 mm trapezoidal nominal (0.2 m/s, 2 m/s^2, Table 3-1) and a 50 ms first-order lag."""
    t = np.arange(0.0, t_end, dt)
    v, a, dist = 200.0, 2000.0, 60.0  # mm/s, mm/s^2, mm
    ta = v / a
    tc = dist / v - ta
    tt = np.clip(t - 0.5, 0, None)
    nominal = np.where(tt < ta, 0.5 * a * tt**2,
                       np.where(tt < ta + tc, 0.5 * a * ta**2 + v * (tt - ta),
                                dist - 0.5 * a * np.clip(2 * ta + tc - tt, 0, None) ** 2))
    nominal = 10.0 + np.clip(nominal, 0, dist)
    actual = np.empty_like(nominal)
    actual[0] = nominal[0]
    alpha = dt / 0.05
    for i in range(1, t.size):
        actual[i] = actual[i - 1] + alpha * (nominal[i] - actual[i - 1])
    ch = {"t_s": "s"}
    for k in range(1, n_act + 1):
        ch |= {f"a{k}.nominal_mm": "mm", f"a{k}.actual_mm": "mm", f"a{k}.p1_bar": "bar"}
    rec = Recorder(ch)
    block = np.column_stack([t] + [c for _ in range(n_act) for c in (nominal, actual, 2.0 + 0 * t)])
    rec.extend(block)
    return rec


def _result() -> TestResult:
    r = TestResult("step-test", metadata={"axis": 1, "from_mm": 10, "to_mm": 70})
    r.add(Measurement("a1.final_error_mm", -0.78, "mm", -1.0, 1.0, SRC))
    r.add(Measurement("a1.vel_peak_m_s", 0.25, "m/s", None, 0.2, "seed Table 5-1"))
    return r


def test_step_report_files_schema_and_html(tmp_path):
    rec = _step_recording()
    files = write_report(_result(), rec, tmp_path / "rep", kind="step", plots="png",
                         extra_plots=[("pressures", ["a1.p1_bar", "a2.p1_bar"])], save_recording=True)
    doc = json.loads(files.json.read_text())
    assert doc["schema"] == "hil-report/1" and doc["kind"] == "step" and doc["outcome"] == "FAIL"
    assert isinstance(doc["metadata"], dict)
    for m in doc["measurements"]:
        assert set(m) >= {"name", "value", "units", "low", "high", "outcome", "source"}
        assert m["outcome"] in ("PASS", "FAIL", "INFO")
    expected = {f"a{k}_{what}.png" for k in (1, 2, 3) for what in ("step", "tracking", "motion")}
    assert set(doc["plots"]) == expected | {"extra_0.png"}
    for name in doc["plots"]:
        assert (files.out_dir / name).read_bytes()[:8] == PNG_MAGIC
    page = files.html.read_text()
    srcs = re.findall(r'<img src="([^"]+)"', page)
    assert set(srcs) == set(doc["plots"])
    assert all((files.out_dir / s).is_file() for s in srcs)
    # offline: no address, no external script or style (the scripts are inline; the vendored uPlot names
    # its home page and the SVG namespace in its text, which fetch nothing)
    own = page.replace(vendored("uPlot.iife.min.js"), "").replace(vendored("uPlot.min.css"), "")
    assert "http://" not in own and "https://" not in own and not re.search(r"<script[^>]*\bsrc=", page)
    assert not re.search(r"<link[^>]*stylesheet", page)
    assert "a1.vel_peak_m_s" in page and "seed Table 5-1" in page and ">FAIL<" in page
    assert page.index("a1.vel_peak_m_s") < page.index("a1.final_error_mm")      # the FAIL first
    assert doc["recording"] == "recording.npz"
    assert np.array_equal(Recorder.load(files.recording)["a2.actual_mm"], rec["a2.actual_mm"])


def test_lap_report_without_nominal_and_without_recording(tmp_path):
    rec = Recorder({"t_s": "s", "a1.actual_mm": "mm"})
    rec.extend(np.column_stack([np.arange(100) * 0.01, 70 + np.sin(np.arange(100) * 0.1)]))
    files = write_report(_result(), rec, tmp_path / "lap", kind="lap", plots="png")
    assert json.loads(files.json.read_text())["plots"] == ["a1_motion.png"]
    bare = write_report(_result(), None, tmp_path / "bare", kind="lap")
    assert json.loads(bare.json.read_text())["plots"] == []
    assert "<img" not in bare.html.read_text()


def test_report_accepts_a_plain_mapping(tmp_path):
    rec = _step_recording(n_act=1, t_end=1.0)
    files = write_report(_result(), rec.as_dict(), tmp_path / "m", kind="lap", plots="png")
    assert sorted(p.name for p in files.plots) == ["a1_motion.png", "a1_tracking.png"]
    assert actuators_in(rec) == [1]


def test_bad_kind_and_unknown_extra_channel(tmp_path):
    with pytest.raises(ValueError, match="kind"):
        write_report(_result(), None, tmp_path, kind="nope")
    with pytest.raises(ValueError, match="'a9.p1_bar'"):
        write_report(_result(), _step_recording(1, t_end=0.5), tmp_path, extra_plots=[("x", ["a9.p1_bar"])])
    with pytest.raises(ValueError, match="plots 'jpg'"):
        write_report(_result(), None, tmp_path, plots="jpg")


def test_decimate_minmax_keeps_extremes_and_bounds_points():
    t = np.arange(200_000) * 1e-3
    y = np.sin(t)
    y[123_457] = 5.0
    y[3] = -7.0
    td, yd = decimate_minmax(t, y, 4000)
    assert td.size <= 4000
    assert yd.max() == 5.0 and yd.min() == -7.0
    assert td[np.argmax(yd)] == t[123_457]
    assert np.all(np.diff(td) >= 0)  # still in time order


def test_a_plot_that_cannot_be_written_loses_neither_the_record_nor_the_other_plots(tmp_path):
    out = tmp_path / "rep"
    (out / "a2_motion.png").mkdir(parents=True)         # a directory where the PNG should go
    files = write_report(_result(), _step_recording(), out, kind="step", save_recording=True, plots="png")
    doc = json.loads(files.json.read_text())
    assert doc["outcome"] == "FAIL" and len(doc["measurements"]) == 2
    assert len(files.errors) == 1 and files.errors[0].startswith("a2_motion.png: ")
    assert doc["writer_errors"] == files.errors
    assert "a2_motion.png" not in doc["plots"] and "a3_motion.png" in doc["plots"]
    assert files.html.exists() and (out / "recording.npz").exists()
