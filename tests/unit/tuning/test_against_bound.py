"""`against: bound` in a tune file (issue 22 item 2: the limit as a column in `hil tune`): each lap's
physical-limit lower bound is solved once, kept in DIR/bounds.json, and every score reads against it,
(W^2 - W_bound^2) / (W_rest^2 - W_bound^2); a resumed study solves nothing again."""
from __future__ import annotations

import json

import numpy as np
import pytest

from hil.cli import main
from hil.cueing.physical_limit import lower_bound
from hil.telemetry.laps import load_lap
from hil.tuning.lap_bounds import BOUNDS_FILE

pytestmark = pytest.mark.slow

FILE = """\
cueing: 2dof
platform: 2dof
training: [manoeuvre:braking]
validation: [manoeuvre:bumps]
parameters: {scale_fx: null, prefilter_hz: null}
trials: TRIALS
batch: 2
seed: 2
startup_trials: 2
against: bound
"""


def test_the_scores_read_against_each_laps_lower_bound_solved_once(tmp_path, capsys):
    f, out = tmp_path / "t.yaml", tmp_path / "out"
    f.write_text(FILE.replace("TRIALS", "2"))
    assert main(["tune", str(f), "--out", str(out), "--workers", "1"]) in (0, 1)
    said = capsys.readouterr().err
    assert said.count("lower bound of") == 2                         # the training and the validation lap
    stored = (out / BOUNDS_FILE).read_text()
    s = json.loads((out / "summary.json").read_text())
    want = lower_bound(load_lap("manoeuvre:braking"), "2dof", solver="clarabel")[0]
    assert s["score"]["against"] == "bound"
    assert s["score"]["w_bound"]["training"]["manoeuvre:braking"] == pytest.approx(want)
    lap = s["start"]["training"]["laps"]["manoeuvre:braking"]
    assert lap["w_bound"] == pytest.approx(want) and 0.0 < want < min(lap["w"], lap["w_rest"])
    assert lap["score"] == pytest.approx((lap["w"] ** 2 - want ** 2) / (lap["w_rest"] ** 2 - want ** 2), rel=1e-12)
    assert "against the physical limit's lower bound" in (out / "report.md").read_text()
    f.write_text(FILE.replace("TRIALS", "4"))                        # resumed: two more trials, no solve
    assert main(["tune", str(f), "--out", str(out), "--workers", "1"]) in (0, 1)
    assert "lower bound of" not in capsys.readouterr().err and (out / BOUNDS_FILE).read_text() == stored


def test_against_is_rest_or_bound(tmp_path, capsys):
    f = tmp_path / "t.yaml"
    f.write_text(FILE.replace("TRIALS", "2").replace("against: bound", "against: optimum"))
    assert main(["tune", str(f), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "against" in err and "rest" in err and "Traceback" not in err


def test_a_training_and_a_validation_lap_of_one_label_keep_their_own_bounds(tmp_path):
    """Labels are unique within a list only: two files named alike, one per list, are two bounds."""
    from hil.telemetry.manoeuvres import manoeuvre
    from hil.tuning.lap_bounds import lap_bounds
    from hil.tuning.spec import load_tune
    for sub, name in (("a", "braking"), ("b", "bumps")):
        (tmp_path / sub).mkdir()
        s = manoeuvre(name)
        np.savetxt(tmp_path / sub / "run.csv", np.column_stack([s.t_s, s.f_mps2, s.angles_rad]), delimiter=",",
                   header="t_s,fx_mps2,fy_mps2,fz_mps2,roll_rad,pitch_rad,yaw_rad", comments="")
    f = tmp_path / "t.yaml"
    f.write_text(FILE.replace("TRIALS", "2").replace("[manoeuvre:braking]", "[a/run.csv]")
                 .replace("[manoeuvre:bumps]", "[b/run.csv]"))
    spec = load_tune(f)
    assert spec.training[0].label == spec.validation[0].label == "run"
    b = lap_bounds(spec, tmp_path)
    assert b["training"]["run"] != b["validation"]["run"]
