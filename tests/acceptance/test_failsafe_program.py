"""Issue 9 item 4: fixtures/plc/three_axis_failsafe.awl through the whole loop (sender, wire, the
program, the platform controller, physics with the platform body), with the bench's fault
injections: sender stall, supply drop, encoder fault. Each trip must end in the documented safe
state within the stated time, inside 10..130 mm, and the platform must resume only after an
acknowledgement, and only when no fault is left.

The synthetic 3-DOF lap runs in CI; the DR2 lap runs where the shared telemetry is.
Every figure is read off the recording (setpoint words, actual strokes, FW200 as recorded).
"""
from __future__ import annotations

import numpy as np
import pytest

import hil_fixtures
from hil.acceptance.lap_run import run_lap
from hil.acceptance.measurement import TestResult
from hil.acceptance.safe_state import REACH_LIMIT_S, reports_safe_state, safe_state_measurements
from hil.bench import safe_state as S
from hil.bench.lockstep import RunFaults
from hil.report.writer import write_report
from hil.rig.virtual_rig import DEFAULT_RIG

pytestmark = pytest.mark.hil

FAILSAFE = hil_fixtures.THREE_AXIS_FAILSAFE
LEVEL_TOL_MM = 1.0          # "at the level stroke": inside the CMAX's 1 mm MC band
LATENCY_SCANS = 10          # 20 ms of 2 ms scans


def _lap(faults, lap="synthetic", duration=20.0, program=FAILSAFE):
    return run_lap(lap, "3dof", "3dof", DEFAULT_RIG, program=program, faults=faults, load="driver",
                   duration_s=duration, progress=False, control="platform")


def _m(result, name):
    return next(m for m in result.measurements if m.name == name)


def _lap_t(run):
    return run.recording.t - run.lap_start_s


def _word(run):
    return run.recording["plc.safe_status"].astype(np.int64)


def _first(mask):
    idx = np.flatnonzero(mask)
    return int(idx[0]) if len(idx) else None


def _following(run, k, t0, t1):
    """Fraction of samples in [t0, t1) lap time whose frame byte x 100 is axis k's setpoint word within
    the next ``LATENCY_SCANS`` scans (the program passes a frame on in up to 10 ms: P0 restarts P3
    and P4 every third scan, P3 takes two)."""
    rec, lt = run.recording, _lap_t(run)
    idx = np.flatnonzero((lt >= t0) & (lt < t1))
    word = np.append(rec[f"a{k}.setpoint_word"], np.full(LATENCY_SCANS, np.nan))
    ahead = np.lib.stride_tricks.sliding_window_view(word, LATENCY_SCANS)[idx]
    return float(np.mean(np.any(ahead == 100 * rec[f"a{k}.frame_byte"][idx, None], axis=1)))


def _resumed_to_frames(run, result, taken):
    """Lap time [s] at which every axis follows the frames again after the acknowledgement taken at
    sample ``taken`` (FW200 from .10 alone to 0), checked against the ramp's own bound: each axis
    covers at most 0.4 mm per 10 ms tick; and the way back judged inside Table 5-1."""
    rec, lt, word = run.recording, _lap_t(run), _word(run)
    back = _first((np.arange(len(word)) > taken) & (word == 0))
    assert back is not None
    far_mm = max(abs(rec[f"a{k}.frame_byte"][back] - rec[f"a{k}.setpoint_word"][taken] / 100) for k in (1, 2, 3))
    assert lt[back] - lt[taken] >= far_mm / 40.0 - 0.05               # no faster than 0.04 m/s
    assert abs(result["safe.resume_to_frames_s"].value - (lt[back] - lt[taken])) < 0.01
    for name in ("setpoint", "actual"):
        for key in ("velocity_peak_m_s", "acceleration_peak_m_s2"):
            assert result[f"safe.resume_{name}.{key}"].outcome == "PASS", (name, key)
    return float(lt[back])


def _check_safe_state_measurements(result):
    assert _m(result, "safe.reached_after_fault_s").value <= REACH_LIMIT_S
    assert _m(result, "safe.actual_min_mm").outcome == "PASS"
    assert _m(result, "safe.actual_max_mm").outcome == "PASS"
    assert _m(result, "safe.setpoints_before_ack").value == 0


def test_stall_goes_level_to_the_zero_point_and_waits_for_the_acknowledgement(report_dir):
    # frames stop 5..6 s and come back; the program must not resume by itself when they do
    run, result = _lap(RunFaults(stall_at_s=5.0, stall_ms=1000.0))
    write_report(result, run.recording, report_dir("failsafe-stall-no-ack", expect="FAIL"), kind="lap")
    rec, lt, word = run.recording, _lap_t(run), _word(run)
    _check_safe_state_measurements(result)
    trip = _first(word >> S.ACTIVE & 1)
    assert trip is not None and 5.25 <= lt[trip] <= 5.4           # the 0.3 s watchdog
    assert word[trip] & 0xF == 1 << 3                              # the cause: frame stall only
    reached = _first(word >> S.REACHED & 1)
    assert reached is not None and lt[reached] - 5.0 <= REACH_LIMIT_S
    for k in (1, 2, 3):
        assert abs(rec[f"a{k}.actual_mm"][reached] - S.SAFE_STROKE_MM) <= LEVEL_TOL_MM
        # frames are back from 6 s, but no setpoint from them reaches an axis: held to the end
        held = rec[f"a{k}.setpoint_word"][trip + 1:]
        assert np.all(held == 100 * S.SAFE_STROKE_MM), k
    assert _following(run, 1, 7.0, 20.0) < 0.2
    assert S.bit(word[-1], S.ACTIVE)


def test_stall_resumes_after_the_acknowledgement_only(report_dir):
    run, result = _lap(RunFaults(stall_at_s=5.0, stall_ms=1000.0, ack_at_s=(9.0,)))
    write_report(result, run.recording, report_dir("failsafe-stall-ack", expect="FAIL"), kind="lap")
    lt, word = _lap_t(run), _word(run)
    _check_safe_state_measurements(result)
    taken = _first((lt >= 9.0) & (word >> S.ACTIVE & 1 == 0))
    assert taken is not None and lt[taken] - 9.0 < 0.2               # the 50 ms RESET pulse, then START
    assert word[taken] == 1 << S.RESUMING                             # resuming: ramping to the frames
    assert np.all(word[(lt > 5.4) & (lt < 9.0)] != 0)                 # not before the acknowledgement
    back = _resumed_to_frames(run, result, taken)
    for k in (1, 2, 3):
        assert _following(run, k, 6.5, 9.0) < 0.2, k                  # frames back, setpoints not
        assert _following(run, k, back + 0.1, 20.0) > 0.95, k         # after the ramp: from the frames again


def test_the_way_back_to_the_frames_is_ramped_inside_table_5_1(report_dir):
    # issue 26 item 9: 2 s of stall at 20 s, acknowledged at 26 s; the frames have moved meanwhile
    # (a3 from 70 to about 118 mm). Jumping to them (the program before the ramp) put 0.96 m/s and
    # 19.7 m/s^2 into a3's setpoint word; now each axis ramps and the way back is judged
    run, result = _lap(RunFaults(stall_at_s=20.0, stall_ms=2000.0, ack_at_s=(26.0,)), duration=40.0)
    write_report(result, run.recording, report_dir("failsafe-resume-ramp", expect="FAIL"), kind="lap")
    rec, lt, word = run.recording, _lap_t(run), _word(run)
    taken = _first((lt >= 26.0) & (word >> S.ACTIVE & 1 == 0))
    back = _resumed_to_frames(run, result, taken)
    end = _first(lt >= back) + 1
    for k in (1, 2, 3):   # while further from its frame than a step (and the frame's 1 mm), a step at a time
        sp = rec[f"a{k}.setpoint_word"][taken:end]
        far = np.abs(sp - 100 * rec[f"a{k}.frame_byte"][taken:end])[:-1] > 140
        assert far.any() and np.all(np.abs(np.diff(sp))[far] <= 40), k
    far = max(abs(rec[f"a{k}.frame_byte"][taken + 50] * 100 - rec[f"a{k}.setpoint_word"][taken]) for k in (1, 2, 3))
    assert far > 2000                                                   # a way back worth ramping: > 20 mm
    for k in (1, 2, 3):   # the sender's command is judged without the jump across its own stall
        assert result[f"a{k}.cmd.velocity_peak_m_s"].outcome == "PASS", k
        assert result[f"a{k}.cmd.acceleration_peak_m_s2"].outcome == "PASS", k
    failed = {m.name for m in result.measurements if m.outcome == "FAIL"}
    assert failed == {"frozen_s"}       # the safe state while frames arrived, and nothing else


def test_encoder_fault_holds_the_platform_level_on_the_stuck_leg_and_refuses_the_ack(report_dir):
    # a rear leg loses its encoder: the other two come level with it; the fault persists, so an
    # acknowledgement is refused and the platform stays in the safe state
    run, result = _lap(RunFaults(encoder_fault_at_s=5.0, encoder_axis=2, ack_at_s=(9.0,)))
    write_report(result, run.recording, report_dir("failsafe-encoder", expect="FAIL"), kind="lap")
    rec, lt, word = run.recording, _lap_t(run), _word(run)
    _check_safe_state_measurements(result)
    trip = _first(word >> S.ACTIVE & 1)
    assert lt[trip] - 5.0 < 0.05 and word[trip] & 0xF == 1 << 1       # axis 2, at once
    reached = _first(word >> S.REACHED & 1)
    stuck = rec["a2.actual_mm"][trip]
    for k in (1, 3):
        assert abs(rec[f"a{k}.actual_mm"][reached] - stuck) <= LEVEL_TOL_MM, k
    assert abs(rec["body.roll_rad"][reached]) < 0.01                   # level: no leg pulled away
    assert S.bit(word[-1], S.REFUSED) and S.bit(word[-1], S.ACTIVE)
    assert _m(result, "safe.acks_refused").value == 1
    assert _following(run, 1, 9.5, 20.0) < 0.2


def test_supply_drop_refuses_the_ack_until_the_supply_is_back(report_dir):
    run, result = _lap(RunFaults(supply_drop_at_s=5.0, supply_restore_at_s=9.0, ack_at_s=(8.0, 10.0)))
    write_report(result, run.recording, report_dir("failsafe-supply", expect="FAIL"), kind="lap")
    lt, word = _lap_t(run), _word(run)
    _check_safe_state_measurements(result)
    trip = _first(word >> S.ACTIVE & 1)
    assert word[trip] & 0x7 == 0x7                                     # every axis faulted
    assert S.bit(word[_first(lt >= 8.5)], S.REFUSED)                   # the first ack: refused
    taken = _first((lt >= 10.0) & (word >> S.ACTIVE & 1 == 0))
    assert taken is not None and lt[taken] - 10.0 < 0.2                # the second: taken
    back = _resumed_to_frames(run, result, taken)
    for k in (1, 2, 3):
        assert _following(run, k, back + 0.1, 20.0) > 0.95, k


def test_the_as_built_program_freezes_where_the_failsafe_one_goes_level(report_dir):
    # the contrast the issue starts from: three_axis.awl leaves the healthy legs wherever they were
    faults = RunFaults(encoder_fault_at_s=5.0, encoder_axis=2)
    run, result = _lap(faults, program=hil_fixtures.THREE_AXIS)
    assert "safe.trips" not in {m.name for m in result.measurements}
    assert not run.recording["plc.safe_status"].any()
    judged = TestResult("as-built judged as fail-safe")      # the measurements can fail: on this run they do
    safe_state_measurements(judged, run, faults)
    assert judged["safe.reached_after_fault_s"].outcome == "FAIL"
    assert result["frozen_s"].value > 5.0
    rec, lt = run.recording, _lap_t(run)
    end = lt >= 15.0
    spread = np.ptp([rec[f"a{k}.actual_mm"][end].mean() for k in (1, 2, 3)])
    run_fs, _ = _lap(faults)
    rec_fs = run_fs.recording
    end_fs = _lap_t(run_fs) >= 15.0
    spread_fs = np.ptp([rec_fs[f"a{k}.actual_mm"][end_fs].mean() for k in (1, 2, 3)])
    assert spread_fs < LEVEL_TOL_MM < spread


@pytest.mark.parametrize("faults", [
    RunFaults(stall_at_s=30.0, stall_ms=2000.0, ack_at_s=(36.0,)),
    RunFaults(encoder_fault_at_s=30.0, encoder_axis=3, ack_at_s=(36.0,)),
    RunFaults(supply_drop_at_s=30.0, supply_restore_at_s=34.0, ack_at_s=(36.0,)),
], ids=["stall", "encoder", "supply"])
def test_dr2_lap_each_fault_ends_in_the_safe_state(faults, dr2_npz, report_dir):
    run, result = _lap(faults, lap=str(dr2_npz), duration=60.0)
    name = "-".join(faults.describe())
    write_report(result, run.recording, report_dir(f"failsafe-dr2-{name}", expect="FAIL"), kind="lap")
    _check_safe_state_measurements(result)
    word = _word(run)
    lt = _lap_t(run)
    if faults.encoder_fault_at_s is None:          # the cause is gone: resumed after the ack
        taken = _first((lt >= 36.0) & (word >> S.ACTIVE & 1 == 0))
        assert taken is not None and lt[taken] - 36.0 < 0.2
        back = _resumed_to_frames(run, result, taken)
        assert all(_following(run, k, back + 0.1, 60.0) > 0.95 for k in (1, 2, 3))
    else:                                          # the encoder stays lost: refused, still safe
        assert S.bit(word[-1], S.ACTIVE) and S.bit(word[-1], S.REFUSED)


def test_only_the_failsafe_program_is_judged_as_one():
    assert reports_safe_state(FAILSAFE)
    assert not reports_safe_state(hil_fixtures.THREE_AXIS) and not reports_safe_state(hil_fixtures.APPENDIX_C)


def test_an_axis_that_lost_its_reference_is_not_resumed_even_when_its_encoder_is_back(report_dir):
    # homing again from the level stroke under frames that go on would be a 100 mm step: refused
    run, result = _lap(RunFaults(encoder_fault_at_s=5.0, encoder_axis=2, encoder_restore_at_s=7.0, ack_at_s=(9.0,)))
    word = _word(run)
    _check_safe_state_measurements(result)
    assert run.recording["a2.fault_code"][-1] == 0                     # the fault itself is gone
    assert S.bit(word[-1], S.ACTIVE) and S.bit(word[-1], S.REFUSED)    # still refused: no reference
    assert _following(run, 1, 9.5, 20.0) < 0.2


def test_a_stall_shorter_than_the_watchdog_does_not_trip(report_dir):
    run, result = _lap(RunFaults(stall_at_s=5.0, stall_ms=100.0))
    lt, word = _lap_t(run), _word(run)
    assert not np.any(word[(lt > 5.0) & (lt < 20.0)])                  # no trip until the frames end
    assert "safe.reached_after_fault_s" not in {m.name for m in result.measurements}
    assert result.outcome == "PASS"


def test_the_level_stroke_is_the_same_with_signed_comparisons(monkeypatch):
    # CompileOptions.signed_compare (README, Reconstructions): the level must not read a position
    # above 327.67 mm... nor a word with bit 15 clear as negative
    from plc_emulator.cpu import CpuOptions
    from plc_emulator.station import Station
    from plc_emulator.stl.compiler import CompileOptions
    signed = CpuOptions(compile=CompileOptions(signed_compare=True))
    original = Station.from_file.__func__

    def with_signed(cls, program, *a, **k):
        return original(cls, program, *a, **{**k, "options": signed})
    monkeypatch.setattr(Station, "from_file", classmethod(with_signed))
    run, _ = _lap(RunFaults(encoder_fault_at_s=5.0, encoder_axis=2))
    rec, word = run.recording, _word(run)
    trip = _first(word >> S.ACTIVE & 1)
    stuck = rec["a2.actual_mm"][trip]
    assert stuck > 20.0
    level = rec["a1.setpoint_word"][trip + 1] / 100
    assert abs(level - stuck) < 0.05, (level, stuck)
