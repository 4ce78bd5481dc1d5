"""The tuning loop: an Optuna study in DIR/tune.sqlite, its trials evaluated on Dask distributed.

The study minimises two objectives, the training fidelity score and the workspace used, under the
hard constraints (Optuna's ``Trial.set_constraint``: the samples breaking a constraint and the summed
excess) and the false-cue budget (the largest share over the laps above it; hil.perception.fidelity);
a trial that breaks one is never on the Pareto front nor chosen. Trials are asked in
batches of ``batch`` (the file's key): the driver asks a
batch, submits each trial's evaluation (hil.tuning.objective.evaluate_task) to the cluster of
`hil campaign` (hil.campaign.driver: an embedded LocalCluster or ``--scheduler``), tells the study
each result as it completes, and asks the next batch when the batch is told. The sampler therefore
sees the same history whatever the number of workers and the order results arrive in: a study is
repeatable for a given file (seed, batch) whether it ran on one worker or many.

Resuming: started again with the same file and DIR, the study continues up to ``trials``
(finished or failed trials count; none is run again). A trial left running by a driver that was
killed is marked FAIL with ``interrupted`` (it does not count, and is replaced); a Ctrl-C does the
same for the batch under way.
"""
from __future__ import annotations

import hashlib
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from hil.campaign.driver import (RESULT_DATABASES, CampaignRunError, _line, check_cluster_options, check_out_dir,
                                 dask_client, dir_lock)
from hil.tuning.washout_params import params_of
from hil.progress import ProgressBar
from hil.tuning.front import chosen_trial
from hil.tuning.lap_bounds import lap_bounds
from hil.tuning.objective import evaluate_task

DB_NAME = RESULT_DATABASES["hil tune"]
LOCK_FILE = ".tune.lock"
#: the study's user attribute holding TuneSpec.search_key(): a DIR tuned with another box or laps is refused
SEARCH_KEY = "search_key"


class TuneRunError(CampaignRunError):
    """The tuning cannot run here (DIR in use or of another study, no scheduler at the address)."""


@dataclass
class TuneSession:
    """What one start of the driver did."""

    trials: int = 0            # of the budget, counted before this session
    ran: int = 0               # trials this session told (complete or failed)
    failed: int = 0            # of those: failed (an error in the evaluation)
    interrupted: int = 0       # trials marked interrupted (left running before, or by Ctrl-C now)
    wall_s: float = 0.0
    eval_wall_s: float = 0.0   # the evaluations' own wall times, summed
    workers: int = 0
    cluster_start_s: float = 0.0
    end_state: str = "finished"


def storage_url(out: Path) -> str:
    """The study's SQLite database as an Optuna RDB storage URL."""
    return f"sqlite:///{(out / DB_NAME).resolve()}"


def open_study(spec, out: Path, n_told: int | None = None):
    """The study of ``spec`` in DIR (created, or loaded to continue), with a TPE sampler whose seed
    is the file's seed plus the trials already there (a resumed study does not replay its draws)."""
    import optuna
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    storage = optuna.storages.RDBStorage(storage_url(out), engine_kwargs={"connect_args": {"timeout": 30}})
    names = optuna.get_all_study_names(storage)
    if names and spec.name not in names:
        raise TuneRunError(f"--out {out}: {DB_NAME} holds study {names[0]!r}, not {spec.name!r}: use another DIR")
    existing = len(optuna.load_study(study_name=spec.name, storage=storage).trials) if names else 0
    # constrained TPE: the constraints each trial sets (Trial.set_constraint) steer the sampler
    sampler = optuna.samplers.TPESampler(seed=(spec.seed + existing) % 2**32, n_startup_trials=spec.startup_trials,
                                         multivariate=True)
    study = optuna.create_study(storage=storage, sampler=sampler, study_name=spec.name,
                                directions=["minimize", "minimize"], load_if_exists=True)
    key = study.user_attrs.get(SEARCH_KEY)
    if key is None:
        study.set_user_attr(SEARCH_KEY, spec.search_key())
        study.set_user_attr("objectives", ["training fidelity score", "workspace used"])
    elif key != spec.search_key():
        raise TuneRunError(f"--out {out}: the study there was started with another start configuration, parameter "
                           "box or laps: use another DIR (only trials, batch and seed may change to continue)")
    return study


def distributions(spec) -> dict:
    """The search box as Optuna distributions."""
    from optuna.distributions import FloatDistribution
    return {n: FloatDistribution(lo, hi) for n, lo, hi in spec.parameters}


def start_params(spec) -> dict:
    """The start configuration's values of the tuned parameters, clipped into the box (trial 0)."""
    p = params_of(spec.start_config, [n for n, _, _ in spec.parameters])
    return {n: min(max(p[n], lo), hi) for n, lo, hi in spec.parameters}


def counted(study) -> int:
    """Trials of the budget: complete, or failed by their evaluation (not interrupted ones)."""
    from optuna.trial import TrialState
    return sum(1 for t in study.get_trials(deepcopy=False) if t.state == TrialState.COMPLETE
               or (t.state == TrialState.FAIL and not t.user_attrs.get("interrupted")))


def mark_interrupted(study, numbers=None) -> int:
    """Mark running trials (all, or those numbered) FAIL with ``interrupted``; returns how many."""
    import optuna
    from optuna.trial import TrialState
    n = 0
    for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        if numbers is None or t.number in numbers:
            optuna.trial.Trial(study, t._trial_id).set_user_attr("interrupted", True)
            study.tell(t.number, state=TrialState.FAIL)
            n += 1
    return n


def task_of(spec, params: dict, laps, number=None, bounds: dict | None = None) -> dict:
    """What a worker gets: plain data (``bounds``: hil.tuning.lap_bounds' W_bound per lap, or None)."""
    return {"number": number, "cueing": spec.cueing, "platform": spec.platform, "params": dict(params),
            "laps": [x.to_dict() for x in laps], "false_cue_budget": spec.false_cue_budget, "bounds": bounds}


def run_tune(spec, out_dir, scheduler: str | None = None, workers: int | None = None, *, stream=None,
             evaluate=evaluate_task, poll_s: float = 0.05) -> TuneSession:
    """Run ``spec``'s study in ``out_dir`` up to its budget; returns what this session did."""
    check_cluster_options(scheduler, workers, TuneRunError)
    stream = sys.stderr if stream is None else stream
    out = Path(out_dir)
    check_out_dir(out, "hil tune")
    t0 = time.monotonic()
    res = TuneSession()
    with dir_lock(out, LOCK_FILE, "hil tune"):
        try:             # before the study: a bound that cannot be had leaves DIR free for against: rest
            bounds = lap_bounds(spec, out, say=lambda line: (stream.write(f"tune {spec.name}: {line}\n"),
                                                              stream.flush()))
        except ValueError as exc:
            raise TuneRunError(f"{spec.path}: against: bound: {exc}") from None
        study = open_study(spec, out)
        res.interrupted = mark_interrupted(study)
        if not study.trials:
            study.enqueue_trial(start_params(spec), user_attrs={"role": "start"})
        res.trials = counted(study)
        stream.write(f"tune {spec.name}: {res.trials} of {spec.trials} trials in {out / DB_NAME}"
                     + (f"; {res.interrupted} left running by a killed driver marked interrupted" if res.interrupted
                        else "") + "\n")
        stream.flush()
        if res.trials < spec.trials:
            t_start = time.monotonic()
            with dask_client(scheduler, workers, None) as client:
                res.cluster_start_s = time.monotonic() - t_start
                res.workers = sum((w.get("nthreads") or 1) for w in client.scheduler_info().get("workers", {}).values())
                try:
                    _run(client, spec, study, res, stream, evaluate, poll_s, out, bounds)
                except KeyboardInterrupt:
                    res.end_state = "interrupted"
                    res.interrupted += mark_interrupted(study)
    res.wall_s = time.monotonic() - t0
    return res


def _run(client, spec, study, res: TuneSession, stream, evaluate, poll_s: float, out: Path,
         bounds: dict | None) -> None:
    from distributed import as_completed
    dist = distributions(spec)
    token = hashlib.sha256(f"{out.resolve()}\0{time.time()}".encode()).hexdigest()[:8]
    done = res.trials
    with ProgressBar(spec.trials, f"tune {spec.name}", stream=stream, unit="trials") as bar:
        bar.update(done)
        while done < spec.trials:
            trials = [study.ask(dist) for _ in range(min(spec.batch, spec.trials - done))]
            futures = {client.submit(evaluate, task_of(spec, t.params, spec.training, t.number,
                                                       None if bounds is None else bounds["training"]),
                                     key=f"hil-trial-{spec.name}-{t.number}-{token}", pure=False): t for t in trials}
            for f in as_completed(list(futures)):
                trial = futures.pop(f)
                r = _result(f)
                line = _tell(study, trial, r)
                done += 1
                res.ran += 1
                res.failed += "error" in r
                res.eval_wall_s += r.get("wall_s") or 0.0
                bar.update(done)
                _line(bar, stream, f"[{done}/{spec.trials}] {line}")
            best = _best_line(study)
            bar.label = f"tune {spec.name}: {done}/{spec.trials} trials{best}"
            if bar.bar is not None:
                bar.bar.set_description_str(bar.label, refresh=False)


def _result(future) -> dict:
    """A finished task's result, or an error result for one Dask gave up on (its workers died)."""
    try:
        return future.result()
    except Exception as exc:             # KilledWorker, a result that cannot be read
        return {"error": f"{type(exc).__name__}: {exc}"}
    finally:
        future.release()


def _tell(study, trial, r: dict) -> str:
    """Record one evaluation in the study; returns its progress line."""
    from optuna.trial import TrialState
    if "error" in r:
        trial.set_user_attr("error", r["error"])
        if r.get("traceback"):
            trial.set_user_attr("traceback", r["traceback"][-4000:])
        study.tell(trial, state=TrialState.FAIL)
        return f"trial #{trial.number}: FAILED: {r['error']}"
    cons = [float(r["violation_samples"]), float(r["excess"]), float(r["false_cues_over"])]
    trial.set_constraint("violation_samples", cons[0])     # feasible: every constraint <= 0
    trial.set_constraint("excess", cons[1])
    trial.set_constraint("false_cues_over", cons[2])       # the false-cue share above its budget
    trial.set_user_attr("training", {k: {"score": v["score"], "w": v["w"], "false_cue_share": v["false_cue_share"],
                                         "workspace": v["workspace"], "violation_samples": v["violation_samples"],
                                         "violations": v["violations"]}
                                     for k, v in r["laps"].items()})
    trial.set_user_attr("violation_samples", r["violation_samples"])
    trial.set_user_attr("wall_s", r.get("wall_s"))
    study.tell(trial, [r["score"], r["workspace"]])
    ok = ("feasible" if max(cons) <= 0 else f"{r['violation_samples']} violating samples" if max(cons[:2]) > 0
          else f"false cues {cons[2]:+.3f} over the budget")
    return (f"trial #{trial.number}: score {r['score']:.4f}, workspace {r['workspace']:.3f}, {ok}"
            f"  {r.get('wall_s', 0):.1f} s")


def _best_line(study) -> str:
    best = chosen_trial(study)
    return "" if best is None else f", best #{best.number} score {best.values[0]:.4f}"
