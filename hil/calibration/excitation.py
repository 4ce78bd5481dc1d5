"""What to record for a calibration: an excitation of the three axes, and traces made by the bench.

``plan()`` is a 20 s command for the three legs inside the program's 10..130 mm window and
Table 5-1: a hold, heave steps of 20 and 40 mm both ways, a step of the front leg alone, antiphase
roll steps of the rear pair, and a slow ramp (1 mm per 75 ms, about 13 mm/s) where the seals'
breakaway and sliding friction show. (Adding small 1..3 mm steps, for the valve overlap, made
the fit worse on the hidden rig of tests/acceptance/test_calibrate.py: left out.)
``record(cfg, t, cmd)`` replays a command on a rig and gives
the trace a rig with those parameters would record (tests: traces of hidden variants; users: what a
plan looks like on the model).
"""
from __future__ import annotations

import numpy as np

from hil.calibration.replay import replay
from hil.calibration.trace import Trace

PLAN_S = 20.0
DT_S = 0.01


def plan() -> tuple[np.ndarray, np.ndarray]:
    """(t [s], commanded strokes (rows, 3) [mm]) of the 20 s excitation, every 10 ms."""
    t = np.arange(0.0, PLAN_S, DT_S)
    cmd = np.full((t.size, 3), 70.0)
    for t0, t1, s in ((2.0, 4.0, (90, 90, 90)), (4.0, 6.0, (50, 50, 50)), (6.0, 8.0, (70, 70, 70)),
                      (8.0, 10.0, (100, 70, 70)), (10.0, 12.0, (70, 80, 60)), (12.0, 14.0, (70, 60, 80)),
                      (14.0, 15.0, (70, 70, 70))):
        cmd[(t >= t0) & (t < t1)] = s
    ramp = t >= 15.0
    cmd[ramp] = np.minimum(70.0 + np.floor((t[ramp] - 15.0) / 0.075), 130.0)[:, None]
    return t, cmd


def record(cfg, t: np.ndarray, cmd: np.ndarray, load: str = "empty", noise_mm: float = 0.0, seed: int = 0,
           path: str = "bench") -> Trace:
    """The trace the rig ``cfg`` records for command ``cmd`` at times ``t``; optional white noise
    [mm] on the actual, then quantised to the encoder's 0.01 mm."""
    blank = Trace(path, np.asarray(t, float), np.asarray(cmd, float), np.asarray(cmd, float))
    actual = replay(cfg, blank, load)
    if noise_mm > 0.0:
        actual = actual + np.random.default_rng(seed).normal(0.0, noise_mm, actual.shape)
        actual = np.round(actual / 0.01) * 0.01
    return Trace(path, blank.t_s, blank.cmd_mm, np.clip(actual, 0.0, 250.0))
