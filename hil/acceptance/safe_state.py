"""What a fail-safe program did in a run, read off the recording: the measurements and findings of
fixtures/plc/three_axis_failsafe.awl's contract (hil.bench.safe_state).

Judged, for a program that reports in FW200 (one that sets a bit of it):
- each injected fault (sender stall, supply drop, encoder fault) ends in the safe state (FW200.9,
  "reached") within ``REACH_LIMIT_S`` of the fault;
- no axis outside the 10..130 mm window while the safe state is active;
- from the trip until an acknowledgement is taken, every setpoint word holds the one level stroke
  the program chose at the trip (the platform does not resume on its own);
- going back to the stream after a taken acknowledgement is motion like any other: from the
  acknowledgement until every axis follows the frames again (FW200 from .10 alone to 0) and
  ``RESUME_SETTLE_S`` after, the setpoint words (what the program commands) and the actual strokes
  stay inside Table 5-1's velocity and acceleration, with the same smoothing as the lap's peaks.
INFO: trips, refused acknowledgements, and how long the way back to the frames took.
"""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from hil.bench.lockstep import BenchRun, RunFaults
from hil.bench import safe_state as S
from hil.acceptance import signals
from hil.acceptance.measurement import SEED_LIMITS, Measurement, TestResult
from hil.motion_smoothing import SMOOTH_S

#: the stated time: fault -> safe state reached [s]. The frame watchdog needs 0.3 s, the longest
#: move inside the window (120 mm, 10 -> 130) 2.0 s at 30 % of 0.2 m/s; 3 s leaves room for the ramps
REACH_LIMIT_S = 3.0
SRC_REACH = "README 'A three-axis program that fails safe': safe state within 3 s of the fault"
SRC_WINDOW = "issue 9: no axis outside 10..130 mm on the way to and in the safe state"
SRC_HOLD = "README 'A three-axis program that fails safe': resumes only after the acknowledgement"
SRC_RAMP = "README 'A three-axis program that fails safe': the way back to the frames, ramped"
#: how long after every axis follows the frames again the resume's motion is still judged [s]
RESUME_SETTLE_S = 0.5
_WRITES_STATUS = re.compile(rf"^[^\"]*\bSET\s+F{S.STATUS_WORD}\.\d+", re.IGNORECASE | re.MULTILINE)


def reports_safe_state(program: str | Path) -> bool:
    """True when the program sets a bit of the status word FW200 (outside a comment)."""
    try:
        return bool(_WRITES_STATUS.search(Path(program).read_text(errors="replace")))
    except OSError:
        return False


def _bits(word: np.ndarray, n: int) -> np.ndarray:
    """Bit n of each recorded status word."""
    return (word.astype(np.int64) >> n & 1).astype(bool)


def _rises(word: np.ndarray, n: int) -> np.ndarray:
    b = _bits(word, n)
    return np.flatnonzero(b[1:] & ~b[:-1]) + 1


def _falls(word: np.ndarray, n: int) -> np.ndarray:
    b = _bits(word, n)
    return np.flatnonzero(~b[1:] & b[:-1]) + 1


def _cleared(word: np.ndarray) -> np.ndarray:
    """Samples where the status word goes back to 0: every axis follows the frames again."""
    return np.flatnonzero((word[1:] == 0) & (word[:-1] != 0)) + 1


def expected_trips(faults: RunFaults, supply_min_bar: float) -> list[tuple[str, float]]:
    """The injected faults the program must trip on, (what, lap time [s]): an encoder fault, a
    supply drop below the CMAX's minimum, a sender stall at least as long as the watchdog."""
    out = []
    if faults.stall_at_s is not None and faults.stall_ms / 1e3 >= S.WATCHDOG_S:
        out.append(("sender stall", faults.stall_at_s))
    if faults.supply_drop_at_s is not None and faults.supply_bar < supply_min_bar:
        out.append(("supply drop", faults.supply_drop_at_s))
    if faults.encoder_fault_at_s is not None:
        out.append(("encoder fault", faults.encoder_fault_at_s))
    return sorted(out, key=lambda x: x[1])


def safe_state_measurements(res: TestResult, run: BenchRun, faults: RunFaults, supply_min_bar: float = 3.0) -> None:
    """Add the fail-safe measurements and findings of one run to ``res`` (``supply_min_bar``: the
    CMAX's minimum supply, PNU 1141, below which a drop must trip)."""
    rec, lap0 = run.recording, run.lap_start_s
    t, word = rec.t, rec["plc.safe_status"]
    lap_t = t - lap0
    trips, reached, refused = (_rises(word, n) for n in (S.ACTIVE, S.REACHED, S.REFUSED))
    resumed = _falls(word, S.ACTIVE)        # an acknowledgement taken with no fault left
    findings = res.metadata.setdefault("findings", [])
    res.add(Measurement("safe.trips", float(len(trips)), "1", source=SRC_REACH, informational=True))
    res.add(Measurement("safe.acks_refused", float(len(refused)), "1", source=SRC_HOLD, informational=True))
    expected = expected_trips(faults, supply_min_bar)
    took = []       # fault -> "reached" after a trip that began within the limit; none: NaN, a FAIL
    for what, at in expected:
        trip = trips[(lap_t[trips] >= at) & (lap_t[trips] <= at + REACH_LIMIT_S)]
        after = reached[lap_t[reached] >= lap_t[trip[0]]] if len(trip) else reached[:0]
        took.append(float(lap_t[after[0]] - at) if len(after) else float("nan"))
        if not len(after):
            findings.append(f"fail-safe program: the {what} at {at:g} s did not end in the safe state "
                            f"({'no trip' if not len(trip) else 'tripped, never reached'} within {REACH_LIMIT_S:g} s).")
    if expected:
        worst = float(np.max(took))          # NaN if any was never reached
        res.add(Measurement("safe.reached_after_fault_s", worst, "s", None, REACH_LIMIT_S, SRC_REACH))
    axes = run.driven_axes
    active = _bits(word, S.ACTIVE)
    if active.any():
        lo = min(float(rec[f"a{k}.actual_mm"][active].min()) for k in axes)
        hi = max(float(rec[f"a{k}.actual_mm"][active].max()) for k in axes)
        window = SEED_LIMITS["stroke_mm"]
        res.add(Measurement("safe.actual_min_mm", lo, "mm", window.low, None, SRC_WINDOW))
        res.add(Measurement("safe.actual_max_mm", hi, "mm", None, window.high, SRC_WINDOW))
    # from the scan after each trip (P6 STEP 1 writes the level stroke) until the acknowledgement is
    # taken, every driven axis's setpoint word must hold that one stroke
    moved = np.zeros(len(t), bool)
    for i in trips:
        ends = resumed[resumed > i]
        span = slice(i + 1, ends[0] if len(ends) else len(t))
        level = rec["a1.setpoint_word"][min(i + 1, len(t) - 1)]
        for k in run.driven_axes:
            moved[span] |= rec[f"a{k}.setpoint_word"][span] != level
    res.add(Measurement("safe.setpoints_before_ack", float(np.count_nonzero(moved)), "scans", None, 0.0, SRC_HOLD))
    _resume_motion(res, run, word, resumed, trips)
    last_frame = run.lap_end_s - lap0
    for i in trips:
        findings.append(_trip_sentence(rec, run, i, word, reached, resumed, refused, lap_t, last_frame))


def _resume_motion(res: TestResult, run: BenchRun, word: np.ndarray, resumed: np.ndarray, trips: np.ndarray) -> None:
    """Table 5-1 on the way back to the frames: each span from a taken acknowledgement until every axis
    follows the frames again (or the next trip) plus RESUME_SETTLE_S, over the driven axes' setpoint
    words and actual strokes; the longest way back, informational."""
    if not len(resumed):
        return
    rec, t = run.recording, run.recording.t
    following = _cleared(word)
    took, spans = [], np.zeros(t.size, dtype=bool)
    for i in resumed:
        back = following[following > i]
        trip = trips[trips > i]
        end = min(int(back[0]) if len(back) else len(t) - 1, int(trip[0]) if len(trip) else len(t) - 1)
        took.append(float(t[end] - t[i]) if len(back) and back[0] == end else float("nan"))
        spans[i:int(np.searchsorted(t, t[end] + RESUME_SETTLE_S, side="right"))] = True
    peaks = {}
    for what, ch, scale in (("setpoint", "setpoint_word", 1e-5), ("actual", "actual_mm", 1e-3)):
        for k in run.driven_axes:   # differentiated over the whole run, read in the spans: no edge of a span
            _, _, v, a = signals.motion_series(t, rec[f"a{k}.{ch}"] * scale, SMOOTH_S)
            for key, d in (("velocity_peak_m_s", v), ("acceleration_peak_m_s2", a)):
                peaks[what, key] = max(peaks.get((what, key), 0.0), float(np.max(np.abs(d[spans]))))
    res.add(Measurement("safe.resume_to_frames_s", float(np.max(took)), "s", source=SRC_RAMP, informational=True,
                        description="acknowledgement taken -> every axis follows the frames again (NaN: never)"))
    for (what, key), val in peaks.items():
        res.add(SEED_LIMITS[key].measure(f"safe.resume_{what}.{key}", val,
                                         description=f"the {what} strokes on the way back to the frames"))


def _trip_sentence(rec, run: BenchRun, i: int, word, reached, resumed, refused, lap_t, last_frame) -> str:
    """One finding for the trip at sample i: cause, safe state, what each axis did, the acknowledgement."""
    end = resumed[resumed > i]
    stop = end[0] if len(end) else len(word) - 1
    causes = S.causes(int(word[max(stop - 1, i)]))
    got = reached[(reached > i) & (reached <= stop)]
    where = ", ".join(f"a{k} {rec[f'a{k}.actual_mm'][got[0] if len(got) else stop]:.2f} mm" for k in run.driven_axes)
    cause = ", ".join(causes) or "no latched cause"
    if lap_t[i] > last_frame:
        cause += f" (the run's frames ended at {last_frame:.2f} s)"
    out = f"fail-safe program: tripped at {lap_t[i]:.2f} s (lap time) on {cause}; "
    out += (f"safe state reached at {lap_t[got[0]]:.2f} s ({where})" if len(got)
            else f"safe state NOT reached by the end ({where})")
    n_ref = int(np.count_nonzero((refused > i) & (refused <= stop)))
    if n_ref:
        out += f"; {n_ref} acknowledgement(s) refused (a fault persisted or an axis had lost its reference)"
    out += (f"; acknowledgement taken at {lap_t[end[0]]:.2f} s with no fault left: START again, setpoints "
            "from frames again" if len(end) else "; held there to the end (no acknowledgement taken)")
    return out + "."
