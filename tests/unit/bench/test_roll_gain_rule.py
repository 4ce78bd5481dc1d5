"""The roll gain is judged only where the commanded roll moves enough to define it (issue 24: short
3-DOF laps FAILed on a gain of NaN or 0.119 over a roll error of a thousandth of a degree)."""
from __future__ import annotations

import pytest

from hil.acceptance.lap_run import ROLL_GAIN_MIN, ROLL_RMS_MAX_DEG, run_lap
from hil.rig.virtual_rig import DEFAULT_RIG


def _lap(duration_s: float):
    return run_lap("synthetic", "3dof", "3dof", DEFAULT_RIG, duration_s=duration_s, progress=False,
                   control="platform")[1]


def test_a_short_lap_with_hardly_any_roll_reports_the_gain_but_does_not_judge_it():
    result = _lap(10.0)                          # the synthetic lap's first 10 s hardly roll
    cmd = result["roll.cmd_rms_deg"]
    assert cmd.outcome == "INFO" and 0 <= cmd.value < 0.1 * ROLL_RMS_MAX_DEG
    gain = result["roll.gain"]
    assert gain.outcome == "INFO" and gain.low is None and "not judged" in gain.description
    assert result["roll.error_rms_deg"].outcome == "PASS"
    assert result.outcome == "PASS", [m.name for m in result.measurements if m.outcome == "FAIL"]


def test_once_the_commanded_roll_reaches_the_error_limit_the_gain_is_judged():
    result = _lap(20.0)                          # 20 s: about 1.1 deg RMS of commanded roll
    assert result["roll.cmd_rms_deg"].value >= ROLL_RMS_MAX_DEG
    gain = result["roll.gain"]
    assert gain.low == ROLL_GAIN_MIN and gain.outcome == "PASS" and gain.value == pytest.approx(1.0, abs=0.05)
