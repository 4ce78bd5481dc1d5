"""Drive a VirtualRig through the PLC program with frames and measure step/coupling figures (SI)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import fhpp as F

#: X-Sim sends one datagram per 10 ms (seed 5.2.2)
FRAME_PERIOD_S = 0.010


@dataclass
class Trace:
    """Per-control-cycle columns recorded from a rig (SI, axis coordinates)."""

    t_s: np.ndarray
    nominal_m: np.ndarray      # (n, 3)
    actual_m: np.ndarray       # (n, 3)
    target_m: np.ndarray       # (n, 3)
    mode: np.ndarray           # (n, 3)
    status: np.ndarray         # (n, 3)
    p1_pa: np.ndarray
    p2_pa: np.ndarray


def drive(rig, strokes_fn, seconds: float, record: bool = True) -> Trace | None:
    """Run ``seconds`` pushing frames strokes_fn(t) -> (s1, s2, s3) [mm, int] every 10 ms."""
    cols: dict[str, list] = {k: [] for k in Trace.__dataclass_fields__}
    next_frame = rig.t_s

    def rec(r):
        st = r.state()
        cols["t_s"].append(st.t_s)
        cols["nominal_m"].append(st.nominal_m)
        cols["actual_m"].append(st.actual_m)
        cols["target_m"].append(st.target_m)
        cols["mode"].append(st.mode)
        cols["status"].append(st.status_word)
        cols["p1_pa"].append(st.p1_pa)
        cols["p2_pa"].append(st.p2_pa)

    end = rig.t_s + seconds - 1e-9
    while rig.t_s < end:
        if rig.t_s >= next_frame - 1e-9:
            rig.push_frame(tuple(int(v) for v in strokes_fn(rig.t_s)))
            next_frame += FRAME_PERIOD_S
        rig.step_scan(rec if record else None)
    if not record:
        return None
    return Trace(**{k: np.array(v) for k, v in cols.items()})


def started(rig, axes=(1,)) -> bool:
    """True once each axis is referenced and has acknowledged START (the program's P4 is live)."""
    return rig.ready(axes)


def start_up(rig, stroke_mm: int = 10, axes=(1,), limit_s: float = 10.0) -> float:
    """Power on and run the program's start-up with frames at stroke_mm; return the time [s] taken."""
    t0 = rig.t_s
    while not started(rig, axes):
        if rig.t_s - t0 > limit_s:
            raise TimeoutError(f"start-up not complete after {limit_s} s")
        drive(rig, lambda t: (stroke_mm,) * 3, 0.01, record=False)
    return rig.t_s - t0


@dataclass
class StepFigures:
    """Step-response figures of one axis [s, m]."""

    time_in_band_s: float       # from the step command to entering the band and staying
    final_error_m: float        # actual - commanded at the end
    max_tracking_error_m: float # |nominal - actual| max from the step to the end
    overshoot_after_entry_m: float  # max excursion beyond the band edge after first entry
    oscillation_after_mc_m: float   # peak-to-peak of actual after MC


def step_figures(tr: Trace, axis: int, t_step: float, target_m: float, band_m: float = 1e-3) -> StepFigures:
    """Measure a step on axis 1..3 commanded at t_step towards target_m."""
    i = axis - 1
    sel = tr.t_s >= t_step
    t = tr.t_s[sel] - t_step
    x = tr.actual_m[sel, i]
    xn = tr.nominal_m[sel, i]
    err = x - target_m
    inside = np.abs(err) <= band_m
    outside = np.nonzero(~inside)[0]
    if len(outside) == 0:
        t_in = 0.0
    elif outside[-1] + 1 < len(t):
        t_in = float(t[outside[-1] + 1])
    else:
        t_in = float("inf")
    first = np.nonzero(inside)[0]
    over = 0.0
    if len(first):
        beyond = np.abs(err[first[0]:]) - band_m
        over = float(max(0.0, beyond.max()))
    mc = (tr.status[sel, i] >> F.S_MC) & 1
    after = np.nonzero(mc & (t > 0.05))[0]
    osc = float(np.ptp(x[after[0]:])) if len(after) else float("nan")
    return StepFigures(t_in, float(err[-1]), float(np.abs(xn - x).max()), over, osc)


def oscillation_m(tr: Trace, axis: int, t_from: float) -> float:
    """Peak-to-peak [m] of (actual - nominal) of axis 1..3 after t_from."""
    sel = tr.t_s >= t_from
    e = tr.actual_m[sel, axis - 1] - tr.nominal_m[sel, axis - 1]
    return float(np.ptp(e)) if len(e) else 0.0


def single_axis_program(three_axis_text: str, axis: int) -> str:
    """A variant of fixtures/plc/three_axis.awl that sets up and waits for one axis (1..3) only."""
    setup = {1: '" AXIS 1 SETUP', 2: '" AXIS 2 SETUP', 3: '" AXIS 3 SETUP'}
    ack = {1: "I128.9", 2: "I132.9", 3: "I136.9"}
    out = []
    for line in three_axis_text.splitlines():
        if any(tag in line for n, tag in setup.items() if n != axis) and "SET" in line:
            continue
        if any(ack[n] in line for n in ack if n != axis) and "ACK" in line:
            continue
        if ack[axis] in line and "ACK" in line:
            line = f"  IF                {ack[axis]}      \" ACK AXIS {axis}"
        out.append(line)
    text = "\n".join(out) + "\n"
    # P0 STEP 0 must still start with THEN: the first remaining SET line of the step
    return text.replace("STEP 0\n       SET", "STEP 0\n  THEN SET", 1)
