"""One trial's evaluation: a cueing configuration on a set of laps, scored and checked.

Per lap: the one fidelity measure (hil.perception.fidelity.headline, as `hil fidelity`, `hil lap`
and the mpc comparison report it: its score 1 - eta against a platform at rest, W, the false-cue
share), the hard constraints on the commanded strokes (hil.acceptance.cueing_case.constraint_violations:
Table 5-1 on every moving actuator, the 10..130 mm window, the tilt-rate thresholds) and the
workspace used. Over the set: the mean score of the laps that have something to cue (weighted by each lap's
``weight``, default 1), the largest
workspace, the violations summed, and the false-cue share above its budget (the largest over the
laps: a constraint like the others). Runs in a Dask worker; laps and their sensed vehicle motion are cached per process.
"""
from __future__ import annotations

import math
import os
import time
import traceback
from functools import lru_cache

import numpy as np

from plc_emulator.input_error import InputError

from hil.perception.fidelity import FALSE_CUE_BUDGET, METRIC_CHANNELS, headline
from hil.acceptance.lap_run import head
from hil.cueing.config import load_config
from hil.tuning.washout_params import with_params
from hil.telemetry.laps import load_lap
from hil.cueing.modes import CueingMode
from hil.acceptance.cueing_case import MOVING, STROKE_WINDOW_MM, constraint_excess, constraint_violations, sensed


@lru_cache(maxsize=32)
def lap_data(lap: str, duration_s: float | None) -> tuple:
    """(stream, sensed vehicle motion (N, 6)) of a lap as `hil lap LAP [--duration S]` loads it."""
    stream = load_lap(lap)
    if duration_s is not None:
        stream = head(stream, duration_s)
    return stream, sensed(stream)


@lru_cache(maxsize=8)
def _base(cueing: str):
    return load_config(cueing)


def workspace_used(stroke_mm: np.ndarray, platform: str) -> float:
    """Fraction [1] of the 10..130 mm window the moving actuators' strokes span (the largest)."""
    s = np.asarray(stroke_mm, float)[:, [k - 1 for k in MOVING[platform]]]
    lo, hi = STROKE_WINDOW_MM
    return float(np.max(np.ptp(s, axis=0)) / (hi - lo)) if len(s) else 0.0


def evaluate_config(cfg, platform: str, laps, false_cue_budget: float = FALSE_CUE_BUDGET,
                    bounds: dict | None = None) -> dict:
    """Score ``cfg`` (a WashoutConfig) on ``laps`` (dicts: label, lap, duration_s): per lap and over the
    set; ``bounds`` ({label: W_bound}, hil.tuning.lap_bounds) makes each lap's eta and score against
    its physical limit's lower bound instead of a platform at rest."""
    mode = CueingMode(cfg.name, cfg)
    per = {}
    for lap in laps:
        stream, veh = lap_data(lap["lap"], lap["duration_s"])
        res = mode.run(stream)
        sim = sensed(stream, res)
        bad = constraint_violations(res, platform)
        h = headline(veh, sim, platform, w_bound=(bounds or {}).get(lap["label"]), budget=false_cue_budget)
        per[lap["label"]] = {
            "score": h["score"], "w": h["w"], "w_rest": h["w_rest"], "w_bound": h["w_bound"], "eta": h["eta"],
            "false_cue_share": h["false_cue_share"],
            "channels": {c: {k: h["channels"][c][k] for k in ("rmse", "corr", "lag_s", "false_cues")}
                         for c in METRIC_CHANNELS[platform]},
            "violations": {k: v for k, v in bad.items() if v}, "violation_samples": int(sum(bad.values())),
            "excess": constraint_excess(res, platform), "workspace": workspace_used(res.stroke_mm, platform)}
    weights = {lap["label"]: lap.get("weight", 1.0) for lap in laps}
    scored = {k: v["score"] for k, v in per.items() if math.isfinite(v["score"])}
    mean = sum(weights[k] * v for k, v in scored.items()) / sum(weights[k] for k in scored) if scored else math.nan
    return {"score": float(mean),
            "workspace": max((v["workspace"] for v in per.values()), default=0.0),
            "violation_samples": sum(v["violation_samples"] for v in per.values()),
            "excess": float(sum(v["excess"] for v in per.values())),
            "false_cues_over": max((v["false_cue_share"] - false_cue_budget for v in per.values()), default=0.0),
            "laps": per}


def evaluate_task(task: dict) -> dict:
    """Run in a worker: the configuration of ``task`` (cueing, platform, params, laps) evaluated;
    ``error`` (one line) instead when it cannot be (bad input found now, or a bug: with its traceback)."""
    t0 = time.perf_counter()
    out = {"number": task.get("number"), "pid": os.getpid()}
    try:
        cfg = with_params(_base(task["cueing"]), task["params"])
        out.update(evaluate_config(cfg, task["platform"], task["laps"],
                                   task.get("false_cue_budget", FALSE_CUE_BUDGET), task.get("bounds")))
        if not math.isfinite(out["score"]):
            out["error"] = "no lap of the set has anything this platform can cue"
    except InputError as exc:
        out["error"] = str(exc)
    except Exception as exc:         # a bug: the trial fails with its traceback, the study goes on
        out["error"] = f"{type(exc).__name__}: {exc}"
        out["traceback"] = traceback.format_exc()
    out["wall_s"] = time.perf_counter() - t0
    return out
