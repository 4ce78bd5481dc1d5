"""Live-lap acceptance: the measurements of one lock-step lap run, with limits and their sources.

Checks, per driven actuator: tracking of actual against the stroke the frame commanded (the
plugin's nominal, seed 6.3: best constant lag, then RMS / p95 / max; the lag and the p95 judged
against ``TrackingLimits``), first; tracking error against the CMAX's internal nominal profile
(RMS, p95, max; the p95 judged, a second figure); Table 5-1 on
commanded and actual motion; software end positions never crossed and
end stops never hit; faults. For the run: frames sent, received, lost and refused by the PLC
window, and that the counts add up. For the rear pair, when both are driven: growth of the
antiphase tracking error beyond what the commanded motion explains (hil.acceptance.antiphase),
the seed's 6.2 finding. The cueing's fidelity (hil.perception.fidelity.headline, INFO; its score is the one
`hil tune` minimises, README "Tuning the cueing"), from the sensed channels the lap records.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hil.control.fhpp import S_ACK, S_FAULT
from hil.bench.lockstep import FRAME_S, BenchRun
from hil.perception.fidelity import CHANNELS, FALSE_CUE_BUDGET, METRIC_CHANNELS, headline
from hil.cueing.source import ZERO_POINT_MM, ramp_mm
from hil.acceptance import signals
from hil.motion_smoothing import SMOOTH_S
from hil.acceptance.freeze import freeze_finding, frozen_in_run, live_mask
from hil.acceptance.lagged_tracking import lagged_tracking
from hil.acceptance.measurement import SEED_LIMITS, Measurement, TestResult
from hil.acceptance.antiphase import antiphase

P95_LIMIT_MM = 2.0
SRC_P95 = "README decision 'lap tracking': p95 |actual - CMAX nominal| under 2 mm"
#: seed 6.3: the nominal is the value sent from the plugin, and the rig's response time was "almost
#: perfect"; the limits on following the frame's stroke (issue 19: lag <= 0.15 s, p95 after it <= 2 mm)
LAG_LIMIT_S = 0.15
SRC_CMD = ("seed 6.3 (nominal = the value the plugin sent; 'almost perfect response time'); README decision "
           "'lap tracking': lag behind the frame's stroke <= 0.15 s, p95 after it <= 2 mm")
SRC_OSC = "seed 6.2; README decision 'rear-pair instability' (unexplained antiphase error doubles, reaches 10 mm)"
SRC_COUNTS = "README decision 'frame accounting': frames sent = received + lost + in flight"
SRC_FROZEN = "README decision 'frozen platform': setpoints stop while frames keep arriving"
SRC_STOPS = "seed 3.1: DNCI 250 mm stroke; end stops must never be hit"
SRC_FAULT = "Festo CMAX manual: a fault (e.g. the 2000 ms position-control timeout) stops the axis"
STROKE_REF_M = 0.070      # the reference zero point (seed 6.2, Fig 6-14)
#: the frame's stroke is the plugin's nominal (seed 6.3); lag searched up to 1 s
CMD_MAX_LAG_S = 1.0
SMALL_ANGLE_RAD = 0.15
SRC_FIDELITY = ("hil.perception.fidelity.headline: 1 - eta against a platform at rest, W^2 / W_rest^2 (the "
                "score `hil tune` minimises; README 'Tuning the cueing')")


@dataclass(frozen=True)
class TrackingLimits:
    """What a lap's tracking is judged against; a user tightens them with `hil lap --lag-limit / --p95-limit`."""

    lag_s: float = LAG_LIMIT_S
    p95_mm: float = P95_LIMIT_MM

    def source(self, what: str, base: str = SRC_CMD) -> str:
        """The source of one limit: ``base``, or the user's option when tightened or loosened."""
        own = {"lag": (self.lag_s, LAG_LIMIT_S, "--lag-limit"), "p95": (self.p95_mm, P95_LIMIT_MM, "--p95-limit")}
        value, default, option = own[what]
        return base if value == default else f"hil lap {option} {value:g} (default {default:g}: {base})"


def lap_measurements(run: BenchRun, name: str = "live lap", findings: list[str] | None = None,
                     limits: TrackingLimits = TrackingLimits()) -> TestResult:
    """Measure a lap run; returns the verdict with every measurement and the run metadata."""
    res = TestResult(name, metadata=dict(run.metadata, counts=run.counts, findings=findings or []))
    sel = run.recording.t >= run.lap_start_s
    _frames(res, run)
    live_setpoints = _freeze(res, run, sel)
    for k in run.driven_axes:
        _axis(res, run, k, sel, live_setpoints[k], limits)
    _body(res, run.recording, sel)
    # the report's motion plots draw the same signal, window and smoothing the peaks were taken on
    res.metadata["motion"] = {"smooth_s": SMOOTH_S, "from_s": float(run.lap_start_s)}
    if all(k in run.driven_axes for k in (2, 3)):
        _rear_pair(res, run, sel, live_setpoints[2] & live_setpoints[3])
    _fidelity(res, run)
    return res


def _frame_rows(run: BenchRun, first_row: int, n: int) -> np.ndarray:
    """Recording rows of n consecutive frames from the one recorded first at ``first_row`` (a frame's
    values are held from the scan after its send: the row a little before the next frame's)."""
    t, scan = run.recording.t, run.metadata["scan_s"]
    rows = np.searchsorted(t, t[first_row] + FRAME_S * np.arange(n) + 0.5 * (FRAME_S - scan))
    return np.clip(rows, 0, t.size - 1)


def _lap_frames(run: BenchRun, first_row: int) -> int | None:
    """How many lap frames the run sent (the recording marks where they start, not where they end):
    the frames after the first lap frame are the lap's, then the sender's ramp-out to the zero point
    (hil.cueing.source), which is recognised by its strokes. None if no split fits (a stall there)."""
    c, t, scan = run.counts, run.recording.t, run.metadata["scan_s"]
    ramp_in = int(round((t[first_row] - scan - run.lap_start_s) / FRAME_S))
    m = c["frames_generated"] - c["frames_preroll"] - ramp_in        # lap + ramp-out
    if m < 1:
        return None
    rows = _frame_rows(run, first_row, m)
    cmd = np.column_stack([run.recording[f"a{k}.stroke_cmd_mm"][rows] for k in (1, 2, 3)])
    longest = len(ramp_mm((0.0,) * 3, (1000.0,) * 3))               # a ramp over a metre: longer than any
    # a ramp's points come no further from the zero point, rounded or not: the split is at or after
    # the start of the run's last stretch whose distance to it never grows (fewer ramps to try)
    dist = np.abs(cmd - ZERO_POINT_MM)
    grows = np.flatnonzero(np.any(np.diff(dist, axis=0) > 0, axis=1))   # dist[i + 1] > dist[i] somewhere
    settled = int(grows[-1]) + 1 if grows.size else 0
    for n in range(max(1, m - longest, settled), m + 1):
        pts = np.rint(ramp_mm(cmd[n - 1], (ZERO_POINT_MM,) * 3))
        if len(pts) == m - n and np.array_equal(pts, cmd[n:]):
            return n
    return None


def _fidelity(res: TestResult, run: BenchRun) -> None:
    """The cueing's fidelity on this lap (INFO: the lap's verdict is the rig's), from the sensed
    channels the lap recorded: hil.perception.fidelity.headline, as `hil fidelity` and `hil tune`."""
    platform = run.metadata.get("platform")
    if platform not in METRIC_CHANNELS or "vest.vehicle_fx" not in run.recording:
        return
    live = np.flatnonzero(np.isfinite(run.recording["vest.vehicle_fx"]))
    n = _lap_frames(run, int(live[0])) if live.size else None
    nan = float("nan")
    h = {"score": nan, "w": nan, "w_rest": nan, "false_cue_share": nan}
    if n:
        rows = _frame_rows(run, int(live[0]), n)
        veh = np.column_stack([run.recording[f"vest.vehicle_{c}"][rows] for c, _ in CHANNELS])
        sim = np.column_stack([run.recording[f"vest.sim_{c}"][rows] for c, _ in CHANNELS])
        h = headline(veh, sim, platform)
    cut = "" if n else "; the lap frames could not be told from the ramp-out (NaN)"
    res.measure("cueing.fidelity_score", h["score"], "1", informational=True,
                description=f"{SRC_FIDELITY}; 0 the limit, 1 no better than a platform at rest" + cut)
    res.measure("cueing.w", h["w"], "1", informational=True,
                description="W: sensed RMSE in perception-threshold units over the platform's channels" + cut)
    res.measure("cueing.w_rest", h["w_rest"], "1", informational=True, description="W of a platform at rest" + cut)
    res.measure("cueing.false_cue_share", h["false_cue_share"], "1", informational=True,
                description=f"time of wrong-way sensed cues over the lap's time on the platform's channels (hil "
                            f"fidelity judges it against {FALSE_CUE_BUDGET:g})" + cut)


def _frames(res: TestResult, run: BenchRun) -> None:
    """Frame counts, their accounting, and the start-up time."""
    c = run.counts
    for key in ("generated", "sent", "received", "lost"):
        res.measure(f"frames.{key}", c[f"frames_{key}"], "1", informational=True)
    res.measure("frames.in_flight_at_end", c["frames_in_flight"], "1", informational=True)
    res.measure("frames.accounting_error",
                c["frames_sent"] - c["frames_received"] - c["frames_lost"] - c["frames_in_flight"], "1",
                0, 0, SRC_COUNTS)
    res.measure("startup_s", run.startup_s, "s", 0.0, 15.0, "README decision 'start-up time': within 15 s")


def _freeze(res: TestResult, run: BenchRun, sel: np.ndarray) -> dict[int, np.ndarray]:
    """The frozen-platform finding and measurement; returns per axis where setpoints were live."""
    t = run.recording.t
    frozen = frozen_in_run(run)
    res.metadata["frozen"] = [f.to_dict() for f in frozen]
    if frozen:
        res.metadata["findings"].append(freeze_finding(frozen, run.lap_start_s))
    any_frozen = np.zeros(t.size, dtype=bool)
    for f in frozen:       # while frames kept arriving (a freeze to the end stops with the frames)
        any_frozen |= (t >= f.t_start_s) & (t <= f.t_end_s)
    res.measure("frozen_s", float(np.count_nonzero(any_frozen & sel)) * run.metadata["scan_s"], "s", None, 0.0,
                SRC_FROZEN, description="time during which setpoints stopped reaching a driven axis while frames "
                "kept arriving")
    return live_mask(run.recording, frozen, run.driven_axes)


def _axis(res: TestResult, run: BenchRun, k: int, sel: np.ndarray, live_setpoints: np.ndarray,
          limits: TrackingLimits) -> None:
    """One driven axis: refusals, tracking (commanded first, then CMAX nominal), Table 5-1, limits, faults."""
    rec, t, a, c = run.recording, run.recording.t, f"a{k}", run.counts
    refused = c["refused_by_window"][k - 1]
    res.measure(f"{a}.frames_refused_by_window", refused, "1", informational=True)
    res.measure(f"{a}.refused_fraction", refused / max(c["datagrams_delivered"], 1), "1", informational=True)
    actual = rec[f"{a}.actual_mm"]
    spos = rec[f"{a}.spos"].astype(np.int64)
    live = sel & ((spos >> (S_ACK - 8)) & 1).astype(bool) & live_setpoints & passing_frames(rec)
    res.measure(f"{a}.live_s", float(np.count_nonzero(live)) * run.metadata["scan_s"], "s", informational=True,
                description="tracking figures below are over this much time: ACK set, setpoints live and the "
                "program passing the frames on")
    _tracking(res, a, t, rec[f"{a}.stroke_cmd_mm"], actual, rec[f"{a}.nominal_mm"], live, limits)
    _motion(res, run, a, sel)
    axis_safety(res, rec, a, sel)
    res.measure(f"{a}.mode_switches", float(np.ptp(rec[f"{a}.switches"][sel])), "1", informational=True)


def axis_safety(res: TestResult, rec, a: str, sel: np.ndarray) -> None:
    """What would harm a rig, on axis ``a`` where ``sel``: its actual stroke outside the 10..130 mm
    window, its piston on an end stop, a CMAX fault."""
    actual = rec[f"{a}.actual_mm"][sel]
    res.add(Measurement(f"{a}.actual_min_mm", float(actual.min()), "mm", SEED_LIMITS["stroke_mm"].low,
                        None, SEED_LIMITS["stroke_mm"].source))
    res.add(Measurement(f"{a}.actual_max_mm", float(actual.max()), "mm", None,
                        SEED_LIMITS["stroke_mm"].high, SEED_LIMITS["stroke_mm"].source))
    piston = rec[f"{a}.piston_mm"][sel]
    res.measure(f"{a}.piston_min_mm", float(piston.min()), "mm", 0.0, None, SRC_STOPS)
    res.measure(f"{a}.piston_max_mm", float(piston.max()), "mm", None, 250.0, SRC_STOPS)
    res.measure(f"{a}.fault_events", signals.rising_edges(signals.bit(rec[f"{a}.scon"], S_FAULT)), "1", None, 0,
                SRC_FAULT)


def _tracking(res: TestResult, a: str, t, commanded, actual, nominal, live, limits: TrackingLimits) -> None:
    """Against the frame's stroke (best lag removed; seed 6.3's nominal: judged), then the CMAX's own
    nominal (the p95 judged too: a second figure)."""
    lag = lagged_tracking(t, commanded, actual, CMD_MAX_LAG_S, live)
    res.measure(f"{a}.cmd_lag_s", lag.lag_s, "s", None, limits.lag_s, limits.source("lag"),
                description="best constant lag of actual behind the frame's stroke (tighten: --lag-limit)")
    res.measure(f"{a}.cmd_tracking_rms_mm", lag.rms, "mm", informational=True,
                description="actual - commanded stroke after removing the lag")
    res.measure(f"{a}.cmd_tracking_p95_mm", lag.p95_abs, "mm", None, limits.p95_mm, limits.source("p95"),
                description="actual - commanded stroke after removing the lag (tighten: --p95-limit)")
    res.measure(f"{a}.cmd_tracking_max_mm", lag.max_abs, "mm", informational=True)
    res.measure(f"{a}.cmd_tracking_p95_raw_mm", lag.p95_raw, "mm", informational=True,
                description="actual - commanded stroke, no lag removed")
    tr = signals.tracking_error(actual, nominal, live)
    res.measure(f"{a}.tracking_rms_mm", tr.rms, "mm", informational=True)
    res.measure(f"{a}.tracking_p95_mm", tr.p95_abs, "mm", None, limits.p95_mm,
                limits.source("p95", SRC_P95),
                description="actual - the CMAX's internal nominal (its setpoint filter's output)")
    res.measure(f"{a}.tracking_max_mm", tr.max_abs, "mm", informational=True)


def passing_frames(rec) -> np.ndarray:
    """True where the program passes the frames on: not while a fail-safe program reports its safe
    state or its way back to the frames (FW200 <> 0, ``plc.safe_status``), which are judged on their
    own (hil.acceptance.safe_state); always, for the programs that do not report one."""
    if "plc.safe_status" not in rec:
        return np.ones(len(rec), dtype=bool)
    return rec["plc.safe_status"] == 0


def _motion(res: TestResult, run: BenchRun, a: str, sel: np.ndarray) -> None:
    """Table 5-1 peaks of the commanded (10 ms samples) and the actual stroke. The sender's command
    is judged without the jump across its gaps (a stall the bench injected, ``sender_gaps_s``): it
    is not a motion the sender commanded, and where it reaches the rig (the PLC's setpoints, the
    actual stroke) it is judged there."""
    rec, t = run.recording, run.recording.t
    for what, ch in (("cmd", f"{a}.stroke_cmd_mm"), ("actual", f"{a}.actual_mm")):
        x = rec[ch][sel] * 1e-3
        if what == "cmd":  # the frame value changes every 10 ms: differentiate the 10 ms samples
            stride = max(1, round(FRAME_S / run.metadata["scan_s"]))
            tt, xx = t[sel][::stride], x[::stride]
            pk = _peaks_between_gaps(tt, xx, run.metadata.get("sender_gaps_s", []), run.lap_start_s)
        else:
            pk = signals.motion_peaks(t[sel], x, STROKE_REF_M, SMOOTH_S)
        for key, val in (("position_peak_m", pk.position), ("velocity_peak_m_s", pk.velocity),
                         ("acceleration_peak_m_s2", pk.acceleration)):
            res.add(SEED_LIMITS[key].measure(f"{a}.{what}.{key}", val))


def _peaks_between_gaps(t: np.ndarray, x: np.ndarray, gaps: list, lap_start_s: float) -> signals.MotionPeaks:
    """Table 5-1 peaks of (t, x), differentiated whole, leaving out the samples whose smoothing
    reaches across the end of a gap ([from, to] lap time [s]): the jump to the first frame after it
    (two moving averages of SMOOTH_S and two central differences reach less than 2 SMOOTH_S)."""
    _, xa, v, a = signals.motion_series(t, x, SMOOTH_S)
    keep = np.ones(t.size, dtype=bool)
    for _, hi in gaps:
        keep &= np.abs(t - (lap_start_s + hi)) > 2 * SMOOTH_S
    if not keep.any():
        keep[:] = True
    return signals.MotionPeaks(float(np.max(np.abs(xa[keep] - STROKE_REF_M))), float(np.max(np.abs(v[keep]))),
                               float(np.max(np.abs(a[keep]))))


def _body(res: TestResult, rec, sel: np.ndarray) -> None:
    """The largest tilt of the platform body, against the small-angle model's range."""
    if "body.roll_rad" in rec:
        tilt = float(np.max(np.abs(np.r_[rec["body.roll_rad"][sel], rec["body.pitch_rad"][sel]])))
        res.measure("body.max_tilt_rad", tilt, "rad", informational=True,
                    description=f"largest body roll or pitch; the body model is small-angle (qualitative above "
                    f"{SMALL_ANGLE_RAD} rad)")


def _rear_pair(res: TestResult, run: BenchRun, sel: np.ndarray, both_live: np.ndarray) -> None:
    """The rear pair's antiphase instability (hil.acceptance.antiphase), over live setpoints only."""
    rec, t = run.recording, run.recording.t
    both = both_live[sel]      # after a freeze the error is of a standstill
    e2 = np.where(both, rec["a2.actual_mm"][sel] - rec["a2.nominal_mm"][sel], np.nan)
    e3 = np.where(both, rec["a3.actual_mm"][sel] - rec["a3.nominal_mm"][sel], np.nan)
    for k, e in ((2, e2), (3, e3)):
        res.measure(f"a{k}.rear_tracking_rms_mm", float(np.sqrt(np.nanmean(e ** 2))), "mm", informational=True)
    ap = antiphase(t[sel], e2, e3, rec["a2.nominal_mm"][sel], rec["a3.nominal_mm"][sel])
    res.measure("rear.antiphase_p2p_max_mm", float(np.nanmax(ap.error_p2p)), "mm", informational=True,
                description="largest raw detrended 1 s peak-to-peak of (e2 - e3) / 2")
    res.measure("rear.antiphase_unexplained_max_mm", ap.max_mm, "mm", informational=True,
                description="largest window p2p the antiphase nominal cannot explain (hil.acceptance.antiphase)")
    res.measure("rear.antiphase_from_mm", ap.from_mm, "mm", informational=True)
    res.measure("rear.antiphase_from_s", ap.from_s - run.lap_start_s, "s", informational=True,
                description="lap time of the window the growth is measured from")
    res.measure("rear.antiphase_10mm_at_s", ap.reach_s - run.lap_start_s, "s", informational=True,
                description="lap time of the first unexplained window at or above 10 mm")
    res.measure("rear.antiphase_freq_hz", ap.freq_hz, "Hz", informational=True,
                description="crossing frequency of the antiphase error from where it reached 10 mm")
    res.measure("rear.antiphase_unstable", float(ap.unstable), "1", 0, 0, SRC_OSC)
