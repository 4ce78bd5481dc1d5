"""`hil tune` end to end (issue 10 item 2): from a deliberately poor configuration with a small
budget it finds one with a better training score that still meets every hard constraint, and the
tuned.yaml it writes, run through `hil lap`, reports that very score (cueing.fidelity_score) on
each training lap and stays inside Table 5-1 and the 10..130 mm window."""
from __future__ import annotations

import json

import pytest

import hil_fixtures
from hil.acceptance import TestResult
from hil.cli import main
from hil.cueing.modes import CueingMode
from hil.acceptance.cueing_case import evaluate
from hil.tuning.objective import lap_data
from hil.tuning.spec import load_tune

pytestmark = pytest.mark.hil

POOR = hil_fixtures.path("tuning", "poor-2dof.yaml")


def _tune(tmp_path, training: str, validation: str, trials: int) -> tuple:
    f = tmp_path / "tune.yaml"
    f.write_text(f"cueing: {POOR}\nplatform: 2dof\ntraining: {training}\nvalidation: {validation}\n"
                 f"parameters: {{scale_fx: null, scale_fz: null, limit_fx: null, limit_fz: null, scale_wy: null, "
                 f"tilt_omega_n: null, trans_omega_n: null, trans_zeta: null, prefilter_hz: null}}\n"
                 f"trials: {trials}\nbatch: 4\nseed: 3\nstartup_trials: 6\n")
    out = tmp_path / "out"
    assert main(["tune", str(f), "--out", str(out), "--workers", "2"]) == 0
    return load_tune(f), out, json.loads((out / "summary.json").read_text())


def _check(tmp_path, spec, out, s, margin: float) -> None:
    start, chosen = s["start"]["training"], s["chosen"]
    assert chosen["training"]["score"] < start["score"] - margin, (chosen["training"]["score"], start["score"])
    assert chosen["training"]["violation_samples"] == 0
    tuned = out / "tuned.yaml"
    # every hard constraint, checked again here on the written file, lap by lap
    for lap in spec.training:
        stream, veh = lap_data(lap.lap, lap.duration_s)
        case = evaluate(stream, CueingMode(str(tuned)), "2dof", "tuned", veh)
        assert sum(case.violations.values()) == 0, (lap.label, case.violations)
    assert s["chosen"]["yaml_training"]["score"] == pytest.approx(chosen["training"]["score"], rel=1e-9)
    # hil lap of the written YAML measures the training score the tuner found, lap by lap
    for i, lap in enumerate(spec.training):
        rep = tmp_path / f"lap{i}"
        code = main(["lap", *lap.argv(), "--platform", "2dof", "--cueing", str(tuned), "--report", str(rep)])
        result = TestResult.from_dict(json.loads((rep / "report.json").read_text()))
        got = result["cueing.fidelity_score"].value
        assert got == pytest.approx(chosen["training"]["laps"][lap.label]["score"], rel=1e-9, abs=1e-12), lap.label
        for key in ("position_peak_m", "velocity_peak_m_s", "acceleration_peak_m_s2"):
            outcome = result[f"a1.cmd.{key}"].outcome
            assert getattr(outcome, "name", outcome) == "PASS", (lap.label, key)
        assert result["a1.actual_min_mm"].value >= 10.0 and result["a1.actual_max_mm"].value <= 130.0
        assert code in (0, 1)      # the verdict of the lap itself (tracking) is not the tuner's


def test_tuning_from_a_poor_start_improves_and_hil_lap_reproduces_the_score(tmp_path):
    spec, out, s = _tune(tmp_path, "[{lap: synthetic, duration: 30}, manoeuvre:braking]", "[manoeuvre:bumps]", 12)
    assert s["trials"]["complete"] == 12 and (out / "pareto.png").stat().st_size > 0
    assert s["chosen"]["validation"]["violation_samples"] >= 0 and s["pareto"]
    # W^2 / W_rest^2 spans little here (the shipped 2dof-tuned scores 0.99989 on these laps, the poor
    # start 0.999997): 12 trials must still find a better score than the start by a thousandth
    _check(tmp_path, spec, out, s, margin=1e-3)


def test_tuning_on_the_recorded_lap(tmp_path, dr2_npz):
    spec, out, s = _tune(tmp_path, "[{lap: dr2, duration: 40}]", "[{lap: synthetic, duration: 30}]", 16)
    _check(tmp_path, spec, out, s, margin=0.0)     # DR2 is hard to cue on 2 DOF: better, by little


def test_a_killed_tuner_started_again_keeps_its_trials_and_completes_the_budget(tmp_path):
    # a real SIGKILL of the driver while trials run; the second start reruns nothing that finished
    import os
    import signal
    import subprocess
    import sys
    import time

    import optuna
    from hil.tuning.driver import storage_url
    f = tmp_path / "tune.yaml"
    f.write_text(f"cueing: {POOR}\nplatform: 2dof\ntraining: [{{lap: synthetic, duration: 20}}]\n"
                 f"validation: [manoeuvre:bumps]\nparameters: {{scale_fx: null, scale_fz: null, tilt_omega_n: null}}\n"
                 f"trials: 24\nbatch: 2\nseed: 5\nstartup_trials: 4\n")
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "hil.cli", "tune", str(f), "--out", str(out), "--workers", "1"]
    env = {**os.environ, "CI": "1"}
    optuna.logging.set_verbosity(optuna.logging.WARNING)

    def finished():
        try:
            study = optuna.load_study(study_name=None, storage=storage_url(out))
        except Exception:     # not created yet, or being written
            return []
        return [t for t in study.get_trials(deepcopy=False) if t.state.is_finished()]
    first = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    t0 = time.monotonic()
    while len(finished()) < 6 and first.poll() is None and time.monotonic() - t0 < 240:
        time.sleep(0.2)
    assert first.poll() is None, "the tuner finished before it could be killed"
    first.send_signal(signal.SIGKILL)
    first.wait(30)
    before = {t.number: (t.params, t.values, t.datetime_complete) for t in finished()
              if t.state == optuna.trial.TrialState.COMPLETE}
    assert 6 <= len(before) < 24
    second = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600)
    assert second.returncode == 0, second.stderr[-2000:]
    study = optuna.load_study(study_name=None, storage=storage_url(out))
    trials = study.get_trials(deepcopy=False)
    counted = [t for t in trials if t.state == optuna.trial.TrialState.COMPLETE
               or (t.state == optuna.trial.TrialState.FAIL and not t.user_attrs.get("interrupted"))]
    assert len(counted) == 24                                        # the budget, no more
    assert not [t for t in trials if t.state == optuna.trial.TrialState.RUNNING]
    for n, (params, values, done_at) in before.items():             # finished trials were not redone
        t = trials[n]
        assert (t.params, t.values, t.datetime_complete) == (params, values, done_at)
    assert json.loads((out / "summary.json").read_text())["chosen"] is not None
