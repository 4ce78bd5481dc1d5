"""Tracking plots: commanded / nominal / actual, FAULT and frozen intervals shaded, held axes drawn flat."""
from __future__ import annotations

import json

import numpy as np

from hil.acceptance import TestResult
from hil.bench.recorder import Recorder
from hil.report.channels import frozen_spans, is_held
from hil.report.writer import write_report
from hil.report.channels import mask_spans
from hil.report.plots import tracking_figure

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
FAULT = 1 << 3   # SCON bit 3 (FHPP)
DT = 0.002


def _lap(t_end: float = 20.0) -> Recorder:
    """Axis 1 tracks a sine until a FAULT on 8..9 s and a freeze from 10 s; axes 2 and 3 stand at 70 mm."""
    t = np.arange(DT, t_end, DT)
    cmd = np.round(70 + 30 * np.sin(0.5 * t))
    frozen = t >= 10.0
    nominal = np.where(frozen, cmd[np.searchsorted(t, 10.0) - 1], cmd)
    actual = nominal + 0.2 * np.sin(7 * t)
    scon = np.where((t >= 8.0) & (t < 9.0), 0x13 | FAULT, 0x13)
    ch = {"t_s": "s"}
    cols = [t]
    for k in (1, 2, 3):
        ch |= {f"a{k}.stroke_cmd_mm": "mm", f"a{k}.nominal_mm": "mm", f"a{k}.actual_mm": "mm", f"a{k}.scon": "1"}
        cols += [cmd, nominal, actual, scon] if k == 1 else [70 + 0 * t] * 3 + [0x13 + 0 * t]
    rec = Recorder(ch)
    rec.extend(np.column_stack(cols))
    return rec


def _result(**meta) -> TestResult:
    r = TestResult("lap", metadata=meta)
    r.measure("a1.tracking_p95_mm", 0.3, "mm", None, 2.0, "issue 4")
    return r


def test_mask_spans():
    t = np.arange(12) * 0.1
    m = np.array([0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 1], bool)
    assert mask_spans(t, m) == [(t[1], t[3]), (t[5], t[6]), (t[9], t[11])]   # a run to the end stops at the last sample
    assert mask_spans(t, np.zeros(12, bool)) == []
    assert mask_spans(t, m, min_gap_s=0.25) == [(t[1], t[6]), (t[9], t[11])]   # the 0.2 s gap merged, 0.3 s not


def test_tracking_figure_shades_fault_and_frozen_spans_with_a_legend():
    rec = _lap()
    fig = tracking_figure(rec.t, rec["a1.nominal_mm"], rec["a1.actual_mm"], 1, commanded_mm=rec["a1.stroke_cmd_mm"],
                          fault_spans=[(8.0, 9.0)], frozen_spans=[(10.0, 20.0)])
    top, err = fig.axes[:2]
    for ax in (top, err):
        assert [p.get_gid() for p in ax.patches if p.get_gid()] == ["fault", "frozen"]
    labels = [txt.get_text() for txt in top.get_legend().get_texts()]
    assert any("FAULT" in s for s in labels) and any("frozen" in s for s in labels)
    assert "commanded (frame stroke)" in labels and "CMAX nominal" in labels and "actual" in labels
    assert {ln.get_label() for ln in err.get_lines()} >= {"actual - commanded", "actual - nominal"}
    # min/max decimation: 10 000 samples drawn as at most ~4000 points per line
    assert all(len(ln.get_xdata()) <= 4000 for ln in top.get_lines())


def test_write_report_shades_from_the_recording_and_metadata_and_draws_held_axes(tmp_path):
    rec = _lap()
    frozen = [{"axis": 1, "t_start_s": 10.0, "t_end_s": float(rec.t[-1]), "lap_t_start_s": 6.0}]
    files = write_report(_result(driven_axes=[1], frozen=frozen), rec, tmp_path / "rep", kind="lap", plots="png")
    doc = json.loads(files.json.read_text())
    assert {"a1_tracking.png", "a2_tracking.png", "a3_tracking.png"} <= set(doc["plots"])
    for name in ("a1_tracking.png", "a2_tracking.png"):
        assert (files.out_dir / name).read_bytes()[:8] == PNG_MAGIC
    page = files.html.read_text()
    assert "1 FAULT interval(s) shaded" in page and "1 frozen interval(s)" in page
    assert "Actuator 2: held, not driven" in page
    assert frozen_spans({"frozen": frozen}, 1) == [(10.0, float(rec.t[-1]))] and frozen_spans({}, 1) == []
    assert frozen_spans({"frozen": [{"axis": 2, "t_start": 1.0, "t_end": 2.0}]}, 2) == [(1.0, 2.0)]


def test_held_without_driven_axes_means_standing_still():
    rec = _lap(2.0)
    assert not is_held(rec, 1, {}) and is_held(rec, 2, {}) and is_held(rec, 3, {})
    assert is_held(rec, 1, {"driven_axes": [2, 3]}) and not is_held(rec, 2, {"driven_axes": [2, 3]})
