"""The tuning loop with a stand-in evaluation (fast): the budget is kept across restarts, finished
trials are not run again, a trial left running by a killed driver is marked interrupted and
replaced, infeasible trials are never chosen, and the study does not depend on the worker count.
The real evaluation through `hil lap` is tests/acceptance/test_tune.py."""
from __future__ import annotations

import io

import optuna
import pytest
from optuna.trial import TrialState

from hil.tuning.driver import TuneRunError, counted, open_study, run_tune
from hil.tuning.front import chosen_trial, pareto_front
from hil.tuning.spec import load_tune

pytestmark = pytest.mark.slow


def _stand_in():
    # a closure: Dask cannot pickle it by reference (this module is not importable in the workers),
    # so it goes by value (cloudpickle)
    def fake_evaluate(task):
        """Score = distance to scale_fx 0.3; workspace = scale_fx; infeasible above scale_fx 0.25 (a hard
        constraint) and below prefilter_hz 1.0 (over the false-cue budget)."""
        x, f = task["params"]["scale_fx"], task["params"]["prefilter_hz"]
        bad = x > 0.25
        return {"number": task["number"], "score": abs(x - 0.3) + 0.1 * f,
                "workspace": x, "violation_samples": 7 if bad else 0, "excess": 0.5 if bad else 0.0,
                "false_cues_over": 0.01 if f < 1.0 else -0.01,
                "laps": {"l": {"score": 0.0, "w": 1.0, "false_cue_share": 0.0, "workspace": x, "violation_samples": 0,
                               "violations": {}}}, "wall_s": 0.0}
    return fake_evaluate


fake_evaluate = _stand_in()


def _spec(tmp_path, trials: int, batch: int = 3):
    p = tmp_path / "t.yaml"
    p.write_text(f"name: fake\ncueing: 2dof\ntraining: [synthetic]\nvalidation: [manoeuvre:braking]\n"
                 f"parameters: {{scale_fx: [0.0, 0.4], prefilter_hz: [0.5, 5.0]}}\ntrials: {trials}\n"
                 f"batch: {batch}\nstartup_trials: 4\n")
    return load_tune(p)


def _trials(spec, out):
    return [(t.number, t.state, dict(t.params)) for t in open_study(spec, out).get_trials(deepcopy=False)]


def test_resume_keeps_the_budget_and_reruns_nothing(tmp_path):
    out = tmp_path / "out"
    first = run_tune(_spec(tmp_path, 5), out, workers=1, stream=io.StringIO(), evaluate=fake_evaluate)
    assert (first.trials, first.ran) == (0, 5)
    before = _trials(_spec(tmp_path, 5), out)
    assert before[0][2] == {"scale_fx": 0.15, "prefilter_hz": 2.0}     # trial 0 is the start configuration
    again = run_tune(_spec(tmp_path, 5), out, workers=1, stream=io.StringIO(), evaluate=fake_evaluate)
    assert (again.trials, again.ran, again.workers) == (5, 0, 0)       # nothing to do: no cluster started
    more = run_tune(_spec(tmp_path, 8), out, workers=1, stream=io.StringIO(), evaluate=fake_evaluate)
    assert (more.trials, more.ran) == (5, 3)
    after = _trials(_spec(tmp_path, 8), out)
    assert after[:5] == before and len(after) == 8
    assert all(state == TrialState.COMPLETE for _, state, _ in after)


def test_a_trial_left_running_is_marked_interrupted_and_replaced(tmp_path):
    out = tmp_path / "out"
    spec = _spec(tmp_path, 3)
    out.mkdir()
    study = open_study(spec, out)
    ghost = study.ask({"scale_fx": optuna.distributions.FloatDistribution(0.0, 0.4)})  # a killed driver's trial
    err = io.StringIO()
    res = run_tune(spec, out, workers=1, stream=err, evaluate=fake_evaluate)
    assert res.interrupted == 1 and "1 left running by a killed driver marked interrupted" in err.getvalue()
    trials = open_study(spec, out).get_trials(deepcopy=False)
    g = trials[ghost.number]
    assert g.state == TrialState.FAIL and g.user_attrs["interrupted"] is True
    assert counted(open_study(spec, out)) == 3 and len(trials) == 4


def test_infeasible_trials_are_never_chosen_nor_on_the_front(tmp_path):
    out = tmp_path / "out"
    spec = _spec(tmp_path, 12)
    run_tune(spec, out, workers=1, stream=io.StringIO(), evaluate=fake_evaluate)
    study = open_study(spec, out)
    done = [t for t in study.get_trials(deepcopy=False) if t.state == TrialState.COMPLETE]
    assert any(t.params["scale_fx"] > 0.25 for t in done), "the search never tried an infeasible point"
    assert any(t.params["prefilter_hz"] < 1.0 for t in done), "the search never tried a point over the budget"
    best = chosen_trial(study)

    def ok(t):
        return t.params["scale_fx"] <= 0.25 and t.params["prefilter_hz"] >= 1.0
    assert ok(best)
    assert min(t.values[0] for t in done if ok(t)) == best.values[0]
    assert all(ok(t) for t in pareto_front(study))


def test_the_study_is_the_same_on_one_worker_and_on_two(tmp_path):
    a = run_tune(_spec(tmp_path, 7), tmp_path / "w1", workers=1, stream=io.StringIO(), evaluate=fake_evaluate)
    b = run_tune(_spec(tmp_path, 7), tmp_path / "w2", workers=2, stream=io.StringIO(), evaluate=fake_evaluate)
    assert a.ran == b.ran == 7
    assert _trials(_spec(tmp_path, 7), tmp_path / "w1") == _trials(_spec(tmp_path, 7), tmp_path / "w2")


def test_a_dir_of_another_search_is_refused(tmp_path):
    out = tmp_path / "out"
    run_tune(_spec(tmp_path, 2), out, workers=1, stream=io.StringIO(), evaluate=fake_evaluate)
    p = tmp_path / "t.yaml"
    p.write_text(p.read_text().replace("[0.0, 0.4]", "[0.0, 0.3]"))
    with pytest.raises(TuneRunError, match="another start configuration, parameter box or laps"):
        run_tune(load_tune(p), out, workers=1, stream=io.StringIO(), evaluate=fake_evaluate)



def test_an_existing_cluster_is_used_as_it_is_and_gives_the_same_study(tmp_path):
    import logging

    from distributed import Client, LocalCluster
    spec = _spec(tmp_path, 7)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                      silence_logs=logging.ERROR) as cluster:
        with pytest.raises(TuneRunError, match="--workers sizes the embedded cluster"):
            run_tune(spec, tmp_path / "x", scheduler=cluster.scheduler_address, workers=2, stream=io.StringIO())
        before = set(cluster.scheduler_info["workers"])
        res = run_tune(spec, tmp_path / "ext", scheduler=cluster.scheduler_address, stream=io.StringIO(),
                       evaluate=fake_evaluate)
        assert res.ran == 7 and res.workers == 2
        assert set(cluster.scheduler_info["workers"]) == before          # not scaled, not restarted
        with Client(cluster) as client:                                   # and still serving
            assert client.submit(sum, [1, 2]).result() == 3
    local = run_tune(spec, tmp_path / "emb", workers=1, stream=io.StringIO(), evaluate=fake_evaluate)
    assert local.ran == 7
    assert _trials(spec, tmp_path / "ext") == _trials(spec, tmp_path / "emb")
