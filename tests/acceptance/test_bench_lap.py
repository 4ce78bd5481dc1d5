"""Live-lap acceptance through the whole chain (issue 4): sender -> wire -> PLC -> axes -> platform."""
from __future__ import annotations

import numpy as np
import pytest

from hil.acceptance.lap import P95_LIMIT_MM
from hil.bench.lockstep import RunFaults
from hil.acceptance.lap_run import run_lap
from hil.report.writer import write_report
from hil.rig.virtual_rig import DEFAULT_RIG
from hil.bench.wire import WireFaults

pytestmark = pytest.mark.hil


def _value(result, name):
    return next(m for m in result.measurements if m.name == name)


def _save(result, run, report_dir, name, expect="PASS"):
    write_report(result, run.recording, report_dir(name, expect), kind="lap", save_recording=True)


#: what the shipped rig's 2-DOF laps fail on (issue 19 item 3): the 0.17 s tracking filter lags the
#: sender's command by about 0.34 s (limit 0.15 s); the CMAX's own nominal is tracked
COMMAND_ONLY = {"a1.cmd_lag_s", "a1.cmd_tracking_p95_mm"}
#: the tracking filter and gain factor that follow the command (README "Tracking mode")
FOLLOWS = {"tracking_filter_time": 0.04, "gain_factor": 1.4}


def _failed(result) -> set[str]:
    return {m.name for m in result.measurements if m.outcome == "FAIL"}


def test_synthetic_lap_2dof_fails_only_on_the_senders_command(report_dir):
    run, result = run_lap("synthetic", None, "2dof", DEFAULT_RIG, progress=False)
    _save(result, run, report_dir, "lap-synthetic-2dof", expect="FAIL")
    assert _failed(result) and _failed(result) <= COMMAND_ONLY, _failed(result)
    assert _value(result, "a1.cmd_lag_s").value > 0.15
    assert _value(result, "a1.tracking_p95_mm").value < P95_LIMIT_MM
    c = run.counts
    assert c["frames_sent"] == c["frames_received"] + c["frames_lost"] == c["frames_generated"]
    rec = run.recording
    lap = rec.t > run.lap_start_s + 0.01
    for ch in ("vest.vehicle_fx", "vest.sim_fx", "vest.vehicle_wy", "vest.sim_wy"):
        # NaN only during the sender's short ramp-in, before the first telemetry sample
        assert np.mean(np.isfinite(rec[ch][lap])) > 0.95, ch
    assert np.all(np.isfinite(rec["pose.pitch_rad"]))
    # the otolith passes a sustained surge force (gain K = 0.4 at DC, Table 4-2): sensed is non-trivial
    assert np.nanmax(np.abs(rec["vest.vehicle_fx"])) > 0.17


def test_dr2_lap_2dof_follows_the_command_with_the_short_tracking_filter_and_more_gain(dr2_npz, report_dir):
    """Issue 19 item 2: lag <= 0.15 s and p95 after it <= 2 mm on the 2-DOF DR2 lap with the driver,
    the CMAX nominal p95 <= 2 mm too, with the tracking filter 0.04 s and a 140 % gain factor."""
    run, result = run_lap(str(dr2_npz), None, "2dof", DEFAULT_RIG, progress=False, axis_overrides=FOLLOWS)
    _save(result, run, report_dir, "lap-dr2-2dof-follows")
    assert result.outcome == "PASS", _failed(result)
    assert _value(result, "a1.cmd_lag_s").value <= 0.15 and _value(result, "a1.cmd_tracking_p95_mm").value <= 2.0


def test_dr2_lap_2dof_fails_only_on_the_senders_command(dr2_npz, report_dir):
    run, result = run_lap(str(dr2_npz), None, "2dof", DEFAULT_RIG, progress=False)
    _save(result, run, report_dir, "lap-dr2-2dof", expect="FAIL")
    assert _failed(result) == COMMAND_ONLY, _failed(result)
    assert _value(result, "a1.tracking_p95_mm").value < P95_LIMIT_MM   # issue 4: p95 under 2 mm
    # against the frame's stroke (seed 6.3's nominal) the report carries the lag and the after-lag figures
    assert 0.0 < _value(result, "a1.cmd_lag_s").value <= 1.0
    # the lag and the after-lag p95 against an independent computation from the recording (issue 19
    # item 6: "p95 after the lag < raw p95" held by construction, the best lag includes lag 0)
    lag, p95, raw = _lag_by_hand(run)
    assert _value(result, "a1.cmd_lag_s").value == pytest.approx(lag, abs=2e-3)     # one PLC scan
    assert _value(result, "a1.cmd_tracking_p95_mm").value == pytest.approx(p95, abs=0.05)
    assert _value(result, "a1.cmd_tracking_p95_raw_mm").value == pytest.approx(raw, abs=1e-9)
    assert run.recording.t[-1] - run.lap_start_s > 195.0                # the whole 199.6 s stage ran


def _lag_by_hand(run, k=1, max_lag_s=1.0):
    """(lag [s], p95 after it, raw p95 [mm]) of a{k}.actual against a{k}.stroke_cmd over the lap while
    ACK is set, computed here without hil.acceptance.lagged_tracking: the mean square of
    actual(t) - commanded(t - L) with commanded interpolated (np.interp) on a 1 ms grid of L, refined
    on a 0.02 ms grid around the best; the p95 (np.percentile) at that L over the samples whose
    delayed command lies in the record. For a run without a frozen interval (the lap's live mask)."""
    rec = run.recording
    t, cmd, act = rec.t, rec[f"a{k}.stroke_cmd_mm"], rec[f"a{k}.actual_mm"]
    ack = (rec[f"a{k}.spos"].astype(np.int64) >> 1) & 1          # SPOS bit 1 (I128 bit 9): ACK
    live = (t >= run.lap_start_s) & ack.astype(bool) & np.isfinite(cmd) & np.isfinite(act)
    scored = live & (t - max_lag_s >= t[0])                       # the same samples for every L

    def ms(lag):
        return float(np.mean((act[scored] - np.interp(t[scored] - lag, t, cmd)) ** 2))

    coarse = np.arange(0.0, max_lag_s + 1e-9, 1e-3)
    best = coarse[int(np.argmin([ms(L) for L in coarse]))]
    fine = np.arange(max(0.0, best - 1e-3), best + 1e-3, 2e-5)
    lag = float(fine[int(np.argmin([ms(L) for L in fine]))])
    usable = live & (t - lag >= t[0])
    after = np.abs(act[usable] - np.interp(t[usable] - lag, t, cmd))
    return lag, float(np.percentile(after, 95)), float(np.percentile(np.abs(act[live] - cmd[live]), 95))


def test_a_known_wire_delay_comes_back_as_lag():
    """A constant delay on the wire (0.12 s: 60 PLC scans, 12 frames, a whole number of P0's three-scan
    cycles, so every frame meets the program in the same phase) shifts the actual behind the commanded
    stroke by that much: the reported lag grows by 0.12 s within one scan, and the error after the lag
    stays what it was, while the raw error grows."""
    plain = run_lap("synthetic", None, "2dof", DEFAULT_RIG, progress=False)[1]
    late = run_lap("synthetic", None, "2dof", DEFAULT_RIG, faults=RunFaults(WireFaults(delay_s=0.12)),
                   progress=False)[1]
    lag0, lag1 = _value(plain, "a1.cmd_lag_s").value, _value(late, "a1.cmd_lag_s").value
    assert 0.2 < lag0 < 0.5                                                # the 0.17 s PT2 and the profile
    assert lag1 - lag0 == pytest.approx(0.12, abs=0.002)                   # measured: 0.1212 s
    p0, p1 = _value(plain, "a1.cmd_tracking_p95_mm").value, _value(late, "a1.cmd_tracking_p95_mm").value
    assert p1 == pytest.approx(p0, abs=0.1)                                # measured: 3.41 / 3.38 mm
    assert _value(late, "a1.cmd_tracking_p95_raw_mm").value > _value(plain, "a1.cmd_tracking_p95_raw_mm").value + 1.0


def test_dr2_lap_3dof_cueing_rear_pair_grows_front_tracks(dr2_npz, report_dir):
    """Issue 8 / seed 6.2 with `driver` and the decentralised CMAX law, on the 3-DOF DR2 lap with the
    3dof cueing: the rear pair's antiphase error grows (1 s p2p doubles over >= 3 s, reaches 10 mm)
    while axis 1 stays within 2 mm p95 of its nominal."""
    run, result = run_lap(str(dr2_npz), "3dof", "3dof", DEFAULT_RIG, load="driver", progress=False)
    _save(result, run, report_dir, "lap-dr2-3dof-cueing-3dof", expect="FAIL")
    assert _value(result, "rear.antiphase_unstable").outcome == "FAIL"
    assert _value(result, "rear.antiphase_unexplained_max_mm").value >= 10.0
    assert _value(result, "rear.antiphase_10mm_at_s").value - _value(result, "rear.antiphase_from_s").value >= 3.0
    assert 0.5 <= _value(result, "rear.antiphase_freq_hz").value <= 3.0
    assert _value(result, "a1.tracking_p95_mm").value <= 2.0
    assert any("rear-pair instability" in f for f in result.metadata["findings"])


def test_dr2_lap_3dof_cueing_empty_rig_is_stable(dr2_npz, report_dir):
    """The same lap without a driver: the rear pair's antiphase error stays small (validation)."""
    run, result = run_lap(str(dr2_npz), "3dof", "3dof", DEFAULT_RIG, load="empty", progress=False)
    _save(result, run, report_dir, "lap-dr2-3dof-cueing-3dof-empty")
    assert _value(result, "rear.antiphase_unstable").outcome == "PASS"
    assert _value(result, "rear.antiphase_p2p_max_mm").value < 5.0
    assert not any("rear-pair instability" in f for f in result.metadata["findings"])


def test_dr2_lap_3dof_shows_rear_pair_instability(dr2_npz, report_dir):
    run, result = run_lap(str(dr2_npz), None, "3dof", DEFAULT_RIG, progress=False)
    _save(result, run, report_dir, "lap-dr2-3dof", expect="FAIL")
    assert run.recording.t[-1] - run.lap_start_s > 195.0, "the run completes, it does not hang"
    # seed 6.2, with a driver aboard (load case `driver`): the rear pair's antiphase error grows
    unstable = _value(result, "rear.antiphase_unstable")
    assert unstable.outcome == "FAIL", [(m.name, m.value) for m in result.measurements if m.name.startswith("rear.")]
    assert _value(result, "rear.antiphase_unexplained_max_mm").value >= 10.0
    # the rear pair is asked for strokes it cannot follow (Table 5-1 broken by the plugin's clamps)
    assert _value(result, "a2.tracking_p95_mm").outcome == _value(result, "a3.tracking_p95_mm").outcome == "FAIL"
    # (until issue 19 a rear position-control timeout froze the platform here, P4 STEP 0 waiting for
    # ACK; with the timeout counted from the end of the setpoint generation (PNU 1153) none comes.
    # The freeze after a fault is tested in test_freeze.py and with the supply drop below.)
    assert result.outcome == "FAIL"
    assert any("rear-pair instability" in f for f in result.metadata["findings"])


def test_lockstep_is_repeatable_bit_for_bit():
    f = RunFaults(WireFaults(loss=0.05, jitter_s=0.003, seed=3))
    a, _ = run_lap("synthetic", None, "2dof", DEFAULT_RIG, faults=f, duration_s=8.0, progress=False)
    b, _ = run_lap("synthetic", None, "2dof", DEFAULT_RIG, faults=f, duration_s=8.0, progress=False)
    assert a.recording.channels == b.recording.channels
    for ch in a.recording.channels:
        assert np.array_equal(a.recording[ch], b.recording[ch], equal_nan=True), ch
    assert a.counts == b.counts


@pytest.mark.parametrize("name,faults", [
    ("loss", RunFaults(WireFaults(loss=0.2, seed=1))),
    ("duplicate", RunFaults(WireFaults(duplicate=0.3, seed=2))),
    ("reorder", RunFaults(WireFaults(reorder=0.2, seed=3))),
    ("delay", RunFaults(WireFaults(delay_s=0.05, jitter_s=0.01, seed=4))),
    ("stall", RunFaults(stall_at_s=4.0, stall_ms=1500.0)),
    ("supply", RunFaults(supply_drop_at_s=5.0, supply_bar=2.0)),
    ("encoder", RunFaults(encoder_fault_at_s=5.0, encoder_axis=1)),
])
def test_faults_never_crash_and_counts_add_up(name, faults, report_dir):
    run, result = run_lap("synthetic", None, "2dof", DEFAULT_RIG, faults=faults, duration_s=10.0, progress=False)
    # supply and encoder faults freeze the as-built program (asserted below): an expected FAIL
    _save(result, run, report_dir, f"fault-{name}", expect="FAIL" if name in ("supply", "encoder") else "PASS")
    c = run.counts
    assert c["frames_sent"] == c["frames_received"] + c["frames_lost"]
    assert c["frames_generated"] == c["frames_sent"] + c["frames_stalled"]
    assert _value(result, "frames.accounting_error").value == 0
    findings = result.metadata["findings"]
    assert len(findings) >= 2 and any("software end positions" in f for f in findings)
    if name in ("supply", "encoder"):   # P4 waits for ACK after the fault: a frozen platform, reported
        assert _value(result, "frozen_s").outcome == "FAIL"
        assert any(f.startswith("frozen platform") and "P4 stalled at STEP 0" in f for f in findings), findings
    if name == "stall":
        assert 140 <= c["frames_stalled"] <= 151   # 1.5 s at 10 ms
        assert "held the last setpoint" in findings[0]
    if name == "loss":
        assert 0.15 < c["frames_lost"] / c["frames_sent"] < 0.25
    if name == "reorder":   # a datagram held back 15 ms is overtaken by the next one, 10 ms later
        assert 0 < c["datagrams_out_of_order"] <= c["datagrams_reordered"]
    if name in ("supply", "encoder"):
        assert ("FAULT raised on axes 1" if name == "supply" else "the CMAX raised FAULT") in findings[0], findings[0]


def test_frames_still_on_the_wire_at_the_end_are_counted_not_received():
    # 3 s of latency against the 1 s the run goes on after the last frame: the tail never arrives
    run, result = run_lap("synthetic", None, "2dof", DEFAULT_RIG, faults=RunFaults(WireFaults(delay_s=3.0)),
                          duration_s=6.0, progress=False)
    c = run.counts
    assert 150 <= c["frames_in_flight"] <= 250          # about 2 s of 10 ms frames
    assert c["frames_received"] == c["frames_sent"] - c["frames_in_flight"]
    assert _value(result, "frames.accounting_error").value == 0
