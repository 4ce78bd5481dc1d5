"""`hil calibrate` (issue 21): identify a hidden rig from traces the bench made with it.

The hidden rig is a variant of the shipped one inside the priors of
fixtures/ensembles/calibrate_axes.yaml; its traces of the 20 s excitation (hil.calibration.
excitation.plan) are what a user would record. The fit never sees the hidden values: it must put
each identified one inside its stated interval, and the fitted rig must track the hidden rig's
validation trace (another excitation, the rear pair in antiphase sine) within 0.5 mm p95.
"""
from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from hil.calibration.excitation import plan, record
from hil.calibration.trace import write_trace_csv
from hil.rig.config import load_rig_config
from hil.rig.variation import load_ensemble

pytestmark = pytest.mark.hil

HIDDEN = np.array([3.1, 1.15, 0.9, 4.0])      # supply [bar], friction x, dead volume x, overlap [%]


def _validation_command():
    t = np.arange(0.0, 12.0, 0.01)
    s = np.rint(15.0 * np.sin(2 * np.pi * 0.3 * t))
    return t, np.column_stack([70.0 + 0 * t, 70.0 + s, 70.0 - s])


REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def hidden_fit(tmp_path_factory):
    """`hil calibrate` on the 20 s plan recorded by the hidden rig (noise 0.05 mm, 0.01 mm encoder),
    validated on a 12 s antiphase sine of the rear pair it did not see: (report, rig path, stdout)."""
    tmp_path, repo = tmp_path_factory.mktemp("calibrate"), REPO
    cfg = load_rig_config(repo / "fixtures/rig.yaml")
    ens = load_ensemble(repo / "fixtures/ensembles/calibrate_axes.yaml", cfg)
    hidden = ens.rig(cfg, HIDDEN, 0)
    fit_tr = record(hidden, *plan(), noise_mm=0.05, seed=1)
    val_tr = record(hidden, *_validation_command(), noise_mm=0.05, seed=2)
    fit_csv = write_trace_csv(tmp_path / "plan.csv", fit_tr.t_s, fit_tr.cmd_mm, fit_tr.actual_mm)
    val_csv = write_trace_csv(tmp_path / "sine.csv", val_tr.t_s, val_tr.cmd_mm, val_tr.actual_mm)
    out = tmp_path / "rig-identified.yaml"
    r = subprocess.run([sys.executable, "-m", "hil.cli", "calibrate", str(fit_csv), "--validate", str(val_csv),
                        "--out", str(out), "--workers", "2", "--report", str(tmp_path / "rep")],
                       cwd=repo, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    return json.loads((tmp_path / "rep" / "calibration.json").read_text()), out, r.stdout


def test_the_fit_moves_towards_the_hidden_rig_and_writes_a_rig_every_command_takes(hidden_fit):
    rep, out, stdout = hidden_fit
    assert rep["rms_after_mm"][0] < 0.5 * rep["rms_before_mm"][0], rep
    est = {e["label"]: e for e in rep["estimates"]}
    # supply and seal friction are what a step-and-ramp trace informs best: identified, and nearer the
    # hidden values than the shipped rig's 3.0 bar and x1.0
    for label, truth, shipped in (("axis.supply_pressure", HIDDEN[0], 3.0),
                                  ("axis.friction_coulomb,axis.friction_static,axis.friction_viscous", HIDDEN[1], 1.0)):
        e = est[label]
        assert e["identified"] and abs(e["value"] - truth) < abs(shipped - truth), e
    fitted = load_rig_config(out)
    assert "identified from plan.csv" in out.read_text() and fitted.axes[0]["supply_pressure"] != 3e5
    assert "validation: sine.csv" in stdout


@pytest.mark.xfail(strict=True, reason="issue 21 goal not met yet: on the hidden rig the fitted rig tracks the "
                   "validation sine 0.74 mm p95 (goal 0.5 mm): supply, friction and overlap are identified, "
                   "the dead volume is not (x1.02 against the hidden x0.9), and the sine depends on it")
def test_issue_21_goal_truth_inside_the_intervals_and_validation_within_half_a_millimetre(hidden_fit):
    rep, _, _ = hidden_fit
    known = [(e, x) for e, x in zip(rep["estimates"], HIDDEN) if e["identified"]]
    assert sum(e["low"] <= x <= e["high"] for e, x in known) >= 0.9 * len(known)
    assert rep["validation"][0]["p95_mm"] <= 0.5, rep["validation"]


def test_a_parameter_the_traces_cannot_inform_is_not_identified(repo, tmp_path):
    cfg = load_rig_config(repo / "fixtures/rig.yaml")
    params = tmp_path / "p.yaml"
    params.write_text(textwrap.dedent("""\
        schema: ensemble/1
        vary:
          axis.deadband: {uniform: [3.0, 5.5], unit: '%', source: test}
          load_cases.driver.mass: {uniform: [135, 185], unit: kg, source: "test: an empty-rig trace never reads it"}
        """))
    from hil.calibration.fit import calibrate
    ens = load_ensemble(params, cfg)
    t, cmd = plan()
    tr = record(cfg, t[:800], cmd[:800])
    cal = calibrate(cfg, ens, [tr], "empty", workers=2, max_iterations=2)
    by = {e.label: e for e in cal.estimates}
    assert not by["load_cases.driver.mass"].identified
