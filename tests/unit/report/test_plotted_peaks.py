"""A motion chart (and PNG) shows the peaks the verdict judged: same signal, window and smoothing."""
from __future__ import annotations

import json

import pytest

from hil.acceptance.lap_run import run_lap
from hil.report.writer import write_report
from hil.rig.virtual_rig import DEFAULT_RIG


def test_the_lap_motion_plot_peaks_are_the_measured_peaks(tmp_path):
    run, result = run_lap("synthetic", None, "2dof", DEFAULT_RIG, duration_s=8.0, progress=False)
    files = write_report(result, run.recording, tmp_path, kind="lap", plots="png")
    doc = json.loads(files.json.read_text())
    plotted = doc["plotted_peaks"]["a1"]
    for key in ("position_peak_m", "velocity_peak_m_s", "acceleration_peak_m_s2"):
        measured = result[f"a1.actual.{key}"].value
        assert plotted[key.replace("_peak", "")] == pytest.approx(measured, rel=1e-9, abs=1e-12), key
    # the pre-roll before the lap (from 11 mm at start-up) is not judged and not in the plotted peak
    assert doc["metadata"]["motion"]["from_s"] == run.lap_start_s
    t, x = run.recording.t, run.recording["a1.actual_mm"]
    assert x[t < run.lap_start_s].min() < x[t >= run.lap_start_s].min() - 10.0   # the pre-roll rises from 11 mm
    assert (tmp_path / "a1_motion.png").exists()
