"""`hil tune TUNE.yaml --out DIR [--scheduler ADDRESS] [--workers N] [--trials N]`."""
from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import hil_fixtures

from plc_emulator.arguments import count_arg, workers_arg
from hil.tuning.budget import MAX_TRIALS

EXIT_OK, EXIT_FAIL, EXIT_BAD_INPUT = 0, 1, 2


def cmd_tune(args) -> int:
    """Run the study up to its budget, then write and print the report."""
    from hil.bench.commands import input_errors
    from hil.tuning.driver import open_study, run_tune
    from hil.tuning.report import build_report, render_terminal
    from hil.tuning.spec import load_tune
    out = Path(args.out)
    try:
        spec = load_tune(args.tune)
        if args.trials is not None:      # the budget is not part of what a study continues on
            spec = dataclasses.replace(spec, trials=args.trials)
        res = run_tune(spec, out, args.scheduler, args.workers)
        summary = build_report(spec, open_study(spec, out), out)
    except input_errors() as exc:
        print(f"hil: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    print(render_terminal(summary, out))
    if res.ran:
        rate = 60.0 * res.ran / res.wall_s if res.wall_s > 0 else float("nan")
        print(f"this session: {res.ran} trials in {res.wall_s:.1f} s on {res.workers} worker(s) ({rate:.1f} "
              f"trials/min; the evaluations took {res.eval_wall_s:.1f} s summed)"
              + (f"; {res.end_state}: start again to continue" if res.end_state != "finished" else ""))
    n = summary["trials"]["complete"] + summary["trials"]["failed"]
    finished = res.end_state == "finished" and n >= spec.trials
    return EXIT_OK if finished and summary["chosen"] is not None else EXIT_FAIL


def register(sub) -> None:
    """Add `tune` to the `hil` subcommands."""
    p = sub.add_parser(
        "tune", help="tune a cueing configuration for vestibular fidelity under Table 5-1 (Optuna on Dask, resumable)",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Tune the parameters of one classical-washout configuration (scalings, force limits, filter "
        "cut-offs and damping, tilt-rate limit; the file names them and their ranges) for the best vestibular "
        "fidelity score on the training laps, with the workspace used as a second objective, subject to the hard "
        "constraints on the commanded strokes of every moving actuator: Table 5-1 (0.1 m, 0.2 m/s, 2 m/s^2), the "
        "10..130 mm window and the tilt-rate thresholds, and the false-cue budget (the file's false_cue_budget, "
        "default 0.05). The fidelity score is the one `hil fidelity`, `hil lap` (cueing.fidelity_score) and the mpc "
        "comparison report, 1 - eta of sensed simulator against sensed vehicle: W^2 / W_rest^2 against a platform "
        "at rest (0 perfect, 1 no better than rest), or against each lap's physical-limit lower bound with "
        "`against: bound` (README 'Tuning the cueing').\n\n"
        "The Optuna study lives in DIR/tune.sqlite: started again with the same file and DIR it continues up to "
        "the file's `trials` (finished trials are not run again; one left running by a killed driver is marked "
        "failed and replaced). Trials are evaluated in batches on Dask: an embedded local cluster (one worker "
        "process per core) or the cluster at --scheduler. Writes DIR/tuned.yaml (for `--cueing`), "
        "DIR/summary.json, DIR/report.md, DIR/index.html and DIR/pareto.png: the training and validation scores "
        "of the start configuration and the chosen trial, and the Pareto front. docs/tuning.md.\n"
        "Exit: 0 the budget done and a feasible configuration written, 1 none feasible or interrupted, "
        "2 bad input.")
    p.add_argument("tune", metavar="TUNE.yaml", type=hil_fixtures.tuning,
                   help="the tuning file (docs/tuning.md), or a shipped one by name (example, baseline-3dof, "
                        "baseline-2dof)")
    p.add_argument("--out", required=True, metavar="DIR", help="the study and the report: tune.sqlite, tuned.yaml, ...")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="a running Dask scheduler, e.g. tcp://host:8786 (its workers need this package and the "
                   "laps and cueing files at the same paths); default: an embedded local cluster")
    p.add_argument("--workers", type=workers_arg, default=None, metavar="N",
                   help="worker processes of the embedded cluster (default: one per core)")
    p.add_argument("--trials", type=count_arg("trials", 1, MAX_TRIALS), default=None, metavar="N",
                   help=f"the budget instead of the file's `trials` (1..{MAX_TRIALS}; a study in DIR continues "
                   "up to it, as with an edited file)")
    p.set_defaults(func=cmd_tune)

