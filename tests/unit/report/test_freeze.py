"""frozen_intervals / live_mask / freeze_finding on synthetic recordings of a modelled PLC.

The model follows three_axis.awl (fixtures/plc): a frame every 10 ms (the seed's X-Sim rate) sets
the frame byte (R106..R108); while P4 runs, each axis's setpoint word becomes 100 x the byte one
2 ms scan later if the byte is inside 10..130 (P4 STEP 1), else it keeps its last value; P4 cycles
through STEP 0 / STEP 1 / not active. From ``stall_s`` on, P4 sits on STEP 0 (waiting for ACK) and
no word changes; P1 sits on STEP 6 (its JMP TO 6) throughout the lap.
"""
from __future__ import annotations

import json

import numpy as np
import pytest

from hil.acceptance.freeze import (
    FaultEdge,
    Stall,
    freeze_finding,
    frozen_intervals,
    live_mask,
)
from hil.bench.recorder import Recorder

SCAN_S, FRAME_S = 0.002, 0.010
FAULT_BIT = 1 << 3   # SCON bit 3 (FHPP)
CODES = [None, "supply_pressure", "encoder", "position_timeout", "software_limit"]


def _strokes(fn, t_end: float, n_axes: int = 1) -> np.ndarray:
    """Frame strokes [mm], one row per 10 ms frame, from fn(t, axis)."""
    tf = np.arange(0.0, t_end, FRAME_S)
    return np.column_stack([np.round(fn(tf, k)) for k in range(1, n_axes + 1)])


def _recording(strokes: np.ndarray, stall_s: float | None = None, resume_s: float | None = None,
               fault: tuple[int, float, str] | None = None, gap: tuple[float, float] | None = None,
               driven: tuple[int, ...] | None = None, t_end: float | None = None) -> Recorder:
    """The modelled run: ``strokes`` per frame and axis; P4 stalled over [stall_s, resume_s); FAULT
    (axis, time, code) from its time on; no frames during ``gap`` (s); ``driven`` axes written."""
    n_axes = strokes.shape[1]
    driven = driven or tuple(range(1, n_axes + 1))
    t_end = t_end or len(strokes) * FRAME_S + 0.5
    n = int(round(t_end / SCAN_S))
    ch = {"t_s": "s", "plc.frames_received": "1", "plc.p1_step": "1", "plc.p4_step": "1"}
    for k in range(1, n_axes + 1):
        ch |= {f"a{k}.{c}": "1" for c in ("frame_byte", "setpoint_word", "actual_mm", "scon", "fault_code")}
    rec = Recorder(ch, capacity=n, metadata={"fault_codes": CODES})
    fb, word = np.zeros(n_axes), np.full(n_axes, 1100.0)   # Appendix C parks at 11.00 mm
    received, pending = 0, False
    for i in range(n):
        t = (i + 1) * SCAN_S
        stalled = stall_s is not None and stall_s <= t and (resume_s is None or t < resume_s)
        if pending and not stalled:   # P4 STEP 1, one scan after P3 took the byte
            for k in driven:
                if 10 <= fb[k - 1] <= 130:
                    word[k - 1] = 100 * fb[k - 1]
        j = i // 5
        pending = False
        if i % 5 == 0 and j < len(strokes) and not (gap and gap[0] <= t < gap[1]):
            fb, received, pending = strokes[j].astype(float), received + 1, True
        row = {"t_s": t, "plc.frames_received": received, "plc.p1_step": 6.0,
               "plc.p4_step": 0.0 if stalled else (-1.0, 0.0, 1.0)[i % 3]}
        for k in range(1, n_axes + 1):
            faulted = fault is not None and fault[0] == k and t >= fault[1]
            row |= {f"a{k}.frame_byte": fb[k - 1], f"a{k}.setpoint_word": word[k - 1],
                    f"a{k}.actual_mm": word[k - 1] / 100, f"a{k}.scon": 0x13 | (FAULT_BIT if faulted else 0),
                    f"a{k}.fault_code": CODES.index(fault[2]) if faulted else 0}
        rec.append_dict(row)
    return rec


def _sine(t, k):
    return 70 + 40 * np.sin(2 * np.pi * 0.3 * t + k)


def test_live_following_is_not_frozen():
    rec = _recording(_strokes(_sine, 10.0, 3))
    assert frozen_intervals(rec, (1, 2, 3)) == []
    assert all(m.all() for m in live_mask(rec, [], (1, 2, 3)).values())
    assert freeze_finding([], 0.0).startswith("no frozen interval")


def test_constant_stroke_is_not_frozen_and_a_stall_shows_when_the_stroke_moves():
    const = _strokes(lambda t, k: 0 * t + 83, 10.0)
    assert frozen_intervals(_recording(const), (1,)) == []
    # the program stalls at 3 s, but while the stroke stays at 83 mm the word equals 100 x byte:
    # nothing can be seen (and the axis is where it is told to be) until the stroke moves at 6 s
    step = _strokes(lambda t, k: np.where(t < 6.0, 83, 95), 10.0)
    (f,) = frozen_intervals(_recording(step, stall_s=3.0), (1,))
    assert f.t_start_s == pytest.approx(6.0 + SCAN_S, abs=FRAME_S) and f.to_end
    assert f.stalled == (Stall(4, 0, pytest.approx(3.0, abs=SCAN_S)),)


def test_strokes_refused_by_the_window_are_not_frozen():
    # 140 mm and 5 mm frames are refused by P4's 10..130 window for 3 s each: the word holds
    refused = _strokes(lambda t, k: np.select([(t > 2) & (t < 5), (t > 6) & (t < 9)], [140, 5], _sine(t, k)), 12.0)
    rec = _recording(refused)
    stale = (rec["a1.frame_byte"] > 130) | (rec["a1.frame_byte"] < 10)
    assert stale.sum() * SCAN_S > 5.0 and np.any(rec["a1.setpoint_word"][stale] != 100 * rec["a1.frame_byte"][stale])
    assert frozen_intervals(rec, (1,)) == []


def test_one_scan_of_latency_is_not_frozen_but_min_s_is_the_limit():
    rec = _recording(_strokes(_sine, 5.0))
    mismatch = (rec["a1.setpoint_word"] != 100 * rec["a1.frame_byte"]) & (rec["a1.frame_byte"] >= 10)
    assert mismatch.sum() > 100          # every frame change is one scan late
    assert frozen_intervals(rec, (1,), min_s=SCAN_S / 2) == []   # runs of one sample span 0 s
    with pytest.raises(ValueError, match="min_s"):
        frozen_intervals(rec, (1,), min_s=0.0)


def test_a_real_freeze_to_the_end():
    rec = _recording(_strokes(_sine, 10.0), stall_s=4.0)
    (f,) = frozen_intervals(rec, (1,), lap_start_s=1.0)
    # to the end of the frames (the last one arrives at ~10 s), not into the settling after them
    assert f.axis == 1 and f.to_end and 10.0 - FRAME_S <= f.t_end_s <= 10.0 + 0.1 + SCAN_S < rec.t[-1]
    # the rounded sine moves by 0.5 mm a frame here: its byte changes every second frame
    assert 4.0 <= f.t_start_s <= 4.0 + 2 * FRAME_S + SCAN_S
    assert f.lap_t_start_s == pytest.approx(f.t_start_s - 1.0)
    assert f.frames_received == pytest.approx((10.0 - f.t_start_s) / FRAME_S, abs=2)
    assert f.stalled == (Stall(4, 0, pytest.approx(4.0, abs=SCAN_S)),)   # P1 on STEP 6 is not a stall
    assert f.fault is None
    assert f.left_at_mm == {1: pytest.approx(rec["a1.actual_mm"][-1])}
    m = live_mask(rec, [f], (1,))[1]
    assert m[rec.t < f.t_start_s].all() and not m[rec.t >= f.t_start_s].any()


def test_freeze_after_a_fault_on_axis_3_stops_all_three_axes():
    rec = _recording(_strokes(_sine, 12.0, 3), stall_s=3.004, fault=(3, 3.0, "position_timeout"))
    frozen = frozen_intervals(rec, (1, 2, 3), lap_start_s=0.5)
    assert sorted(f.axis for f in frozen) == [1, 2, 3]
    for f in frozen:
        assert f.to_end and f.fault == FaultEdge(3, pytest.approx(3.0, abs=SCAN_S), "position_timeout")
        assert [str(s) for s in f.stalled] == ["P4 STEP 0"]
    text = freeze_finding(frozen, 0.5)
    assert text.count("frozen platform") == 1, text
    assert "no setpoint reached axes 1, 2, 3 while frames kept arriving" in text
    assert "P4 stalled at STEP 0 after the position_timeout fault of axis 3 at 2.50 s" in text
    assert "to the end" in text
    left = " / ".join(f"{rec[f'a{k}.actual_mm'][-1]:.2f}" for k in (1, 2, 3))
    assert text.endswith(f"axes left at {left} mm.")


def test_a_freeze_that_ends_and_a_stroke_passing_the_stale_value():
    # stalled 3..7 s; the sine passes through the stale word many times and does not split it
    rec = _recording(_strokes(_sine, 12.0), stall_s=3.0, resume_s=7.0)
    (f,) = frozen_intervals(rec, (1,))
    held = rec["a1.setpoint_word"][(rec.t > 3.1) & (rec.t < 6.9)]
    passes = (rec["a1.frame_byte"] * 100 == held[0]) & (rec.t > 3.1) & (rec.t < 6.9)
    assert np.all(held == held[0]) and passes.any()
    assert not f.to_end and f.t_end_s == pytest.approx(7.0, abs=FRAME_S + SCAN_S)
    m = live_mask(rec, [f], (1,))[1]
    assert m[rec.t >= f.t_end_s].all() and m[rec.t < f.t_start_s].all()
    assert f"from {f.t_start_s:.2f} s (lap time) to {f.t_end_s:.2f} s, no setpoint reached axis 1" in \
        freeze_finding([f], 0.0)


def test_to_dict_is_json_and_a_fault_without_code_channel():
    rec = _recording(_strokes(_sine, 6.0), stall_s=2.0, fault=(1, 1.99, "encoder"))
    (f,) = frozen_intervals(rec, (1,))
    d = json.loads(json.dumps(f.to_dict()))
    assert d["axis"] == 1 and d["t_start_s"] == f.t_start_s and d["stalled"] == ["P4 STEP 0"]
    assert d["fault"] == {"axis": 1, "t_s": f.fault.t_s, "code": "encoder"}
    assert d["left_at_mm"] == {"1": f.left_at_mm[1]}
    bare = Recorder({c: rec.units[c] for c in rec.channels if c != "a1.fault_code"})
    bare.extend(np.column_stack([rec[c] for c in bare.channels]))
    (g,) = frozen_intervals(bare, (1,))
    assert g.fault == FaultEdge(1, f.fault.t_s, None) and "after a FAULT of axis 1" in freeze_finding([g], 0.0)


def test_a_sender_gap_inside_a_freeze_does_not_split_it_and_alone_is_not_one():
    strokes = _strokes(_sine, 12.0)
    assert frozen_intervals(_recording(strokes, gap=(4.0, 6.0)), (1,)) == []
    (f,) = frozen_intervals(_recording(strokes, stall_s=3.0, gap=(5.0, 7.0)), (1,))
    assert f.to_end and f.t_start_s < 3.1


def test_only_the_driven_axes_are_judged():
    # axis 2's frames carry in-window bytes but the program (Appendix C) never writes its word
    rec = _recording(_strokes(_sine, 6.0, 2), driven=(1,))
    assert frozen_intervals(rec, (1,)) == []
    (f,) = frozen_intervals(rec, (1, 2))
    assert f.axis == 2 and f.stalled == () and "no program step was seen to stall" in freeze_finding([f], 0.0)


def test_intervals_are_one_sentence_per_cause_and_one_per_axis_within_it():
    # found by make mutate: grouping frozen intervals by any key (not their own) survived; here the
    # same cause on axes 1 and 2 is one sentence, another cause (after a FAULT) is a second, and a
    # second interval of axis 1 with the first cause starts a sentence of its own
    from hil.acceptance.freeze import Frozen
    a = Frozen(1, 5.0, 6.0, 5.0, 6.0, False, 100, left_at_mm={1: 70.0, 2: 71.0})
    b = Frozen(2, 5.0, 6.0, 5.0, 6.0, False, 100, left_at_mm={1: 70.0, 2: 71.0})
    c = Frozen(3, 5.5, 7.0, 5.5, 7.0, False, 150, fault=FaultEdge(3, 5.4, "encoder"), left_at_mm={3: 90.0})
    d = Frozen(1, 8.0, 9.0, 8.0, 9.0, False, 100, left_at_mm={1: 72.0})
    text = freeze_finding([a, b, c, d], 0.0)
    assert text.count("frozen platform:") == 3, text
    assert "axes 1, 2" in text and "axis 3" in text and text.count("axis 1 ") == 1, text


# --- found by the full make mutate run ----------------------------------------------------------
def test_a_frame_exactly_arrival_s_ago_still_counts_as_arriving():
    from hil.acceptance.freeze import ARRIVAL_S, arriving
    assert ARRIVAL_S == 0.1
    rec = Recorder({"t_s": "s", "plc.frames_received": "1"}, capacity=5)
    for t, n in ((0.0, 0), (0.1, 1), (0.2, 1), (0.25, 1), (0.3, 1)):   # 0.2 - 0.1 is exactly 0.1
        rec.append_dict({"t_s": t, "plc.frames_received": n})
    assert arriving(rec).tolist() == [False, True, True, False, False]


def test_a_freeze_to_the_end_lasts_while_frames_arrive_even_refused_ones():
    """Stalled from 4 s; from 8 s the frames carry 140 mm (refused by the window, so they show
    nothing) until 10 s: the freeze lasts to the last frame, and its lap times are on the lap clock."""
    strokes = _strokes(lambda t, k: np.where(t < 8.0, _sine(t, k), 140), 10.0)
    rec = _recording(strokes, stall_s=4.0)
    (f,) = frozen_intervals(rec, (1,), lap_start_s=1.0)
    assert f.to_end and 10.0 - FRAME_S <= f.t_end_s <= 10.0 + 0.1 + SCAN_S
    assert f.lap_t_end_s == pytest.approx(f.t_end_s - 1.0)


def test_following_mask_finds_the_arrivals_itself_when_not_given():
    from hil.acceptance.freeze import arriving, following_mask
    rec = _recording(_strokes(_sine, 3.0))
    assert np.array_equal(following_mask(rec, (1,)), following_mask(rec, (1,), arriving(rec)))
    assert following_mask(rec, (1,)).any()


def _fault_recording(edge_at: int, n: int = 100) -> Recorder:
    rec = Recorder({"t_s": "s", "a2.scon": "1", "a2.fault_code": "1"}, capacity=n, metadata={"fault_codes": CODES})
    for i in range(n):
        on = i >= edge_at
        rec.append_dict({"t_s": i * SCAN_S, "a2.scon": 0x13 | (FAULT_BIT if on else 0),
                         "a2.fault_code": CODES.index("encoder") if on else 0})
    return rec


def test_the_cause_of_a_freeze_is_a_fault_raised_up_to_its_start_and_not_after():
    from hil.acceptance.freeze import last_fault
    rec = _fault_recording(50)
    assert last_fault(rec, 30) is None                           # raised 20 samples after: not the cause
    edge = last_fault(rec, 50)                                   # raised on the very sample: the cause
    assert edge == FaultEdge(2, pytest.approx(50 * SCAN_S), "encoder")
    assert last_fault(rec, 99) == edge


def _steps(changes: dict[int, float], n: int = 1500) -> Recorder:
    rec = Recorder({"t_s": "s", "plc.p4_step": "1"}, capacity=n)
    v = 0.0
    for i in range(n):
        v = changes.get(i, v)
        rec.append_dict({"t_s": i * SCAN_S, "plc.p4_step": v})
    return rec


def test_a_program_that_steps_after_the_grace_is_not_stalled_and_one_that_stops_is():
    """P4 steps while live (samples 0..400), the freeze starts at sample 500 (1.0 s): a step 0.2 s
    into it means P4 was still stepping; a step on the first sample after the 10 ms grace is the
    value it then stalls on."""
    from hil.acceptance.freeze import STALL_GRACE_S, stalled_programs
    assert STALL_GRACE_S == 0.010
    live = np.zeros(1500, dtype=bool)
    live[:450] = True
    early = {i: float(i % 3) for i in range(0, 400, 7)}
    assert stalled_programs(_steps({**early, 600: 5.0}), 500, 1499, live) == ()
    first_after_grace = 500 + int(round(STALL_GRACE_S / SCAN_S))    # 1.010 s
    (stall,) = stalled_programs(_steps({**early, first_after_grace: 5.0}), 500, 1499, live)
    assert stall.program == 4 and stall.step == 5
