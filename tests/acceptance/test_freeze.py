"""A frozen platform through the real chain: a CMAX fault drops ACK, P4 waits at STEP 0, frames keep coming.

three_axis.awl's P4 STEP 0 waits for ACK on all three axes before every write (fixtures/plc), and
a CMAX fault clears ACK (REFERENCE 3, hil/control/cmax.py); nothing in the program sends RESET. So an
encoder fault on axis 3 must freeze all three setpoint words to the end of the run while the
sender's frames keep arriving, and frozen_intervals must say so with the program step and the
fault. A normal 2-DOF lap must have no frozen interval.
"""
from __future__ import annotations

import json
import re

import pytest

from hil.acceptance.lap import lap_measurements
from hil.acceptance.freeze import freeze_finding, frozen_in_run, frozen_intervals, live_mask
from hil.bench.lockstep import RunFaults, run_lockstep
from hil.cueing.source import FrameSource
from hil.telemetry.laps import load_lap
from hil.report.writer import write_report
from hil.rig.virtual_rig import DEFAULT_RIG, VirtualRig

pytestmark = pytest.mark.hil

PROGRAMS = {"2dof": "appendix_c.awl", "3dof": "three_axis.awl"}
CUEING = {"2dof": "2dof", "3dof": "appendix-d"}
FAULT_AT_S = 5.0     # lap clock


def _run(repo, platform: str, faults: RunFaults = RunFaults(), duration_s: float | None = None):
    source = FrameSource(load_lap("synthetic"), CUEING[platform])
    frames = [f for f in source if duration_s is None or f.t_s < duration_s]
    rig = VirtualRig.from_files(repo / "fixtures" / "plc" / PROGRAMS[platform], DEFAULT_RIG, platform=platform)
    return run_lockstep(rig, frames, faults, source.layout)


def test_encoder_fault_on_axis_3_freezes_all_three_axes_at_p4_step_0(repo, report_dir):
    run = _run(repo, "3dof", RunFaults(encoder_fault_at_s=FAULT_AT_S, encoder_axis=3), duration_s=14.0)
    assert run.driven_axes == (1, 2, 3)
    frozen = frozen_in_run(run)
    assert sorted(f.axis for f in frozen) == [1, 2, 3], frozen
    lap_end = run.recording.t[-1] - run.lap_start_s
    for f in frozen:
        # to the end of the frames (the last is sent just before 14 s), not into the settling after them
        assert f.to_end and 14.0 - 0.02 <= f.lap_t_end_s <= 14.0 + 0.1 + 0.01 < lap_end
        # the first frame after the fault whose byte differs from the stale word shows it
        assert FAULT_AT_S <= f.lap_t_start_s < lap_end - 2.0
        assert f.frames_received > 100                                   # frames kept arriving
        assert [str(s) for s in f.stalled] == ["P4 STEP 0"]             # P1/P2/P5 on STEP 6 are not stalls
        (stall,) = f.stalled
        assert stall.since_s - run.lap_start_s == pytest.approx(FAULT_AT_S, abs=0.01)
        assert f.fault is not None and f.fault.axis == 3 and f.fault.code == "encoder"
        assert f.fault.t_s - run.lap_start_s == pytest.approx(FAULT_AT_S, abs=0.01)
        assert set(f.left_at_mm) == {1, 2, 3}
        for k, x in f.left_at_mm.items():
            assert x == pytest.approx(run.recording[f"a{k}.actual_mm"][-1])
    earliest = min(f.lap_t_start_s for f in frozen)
    assert earliest == pytest.approx(FAULT_AT_S, abs=0.05)   # axes 2, 3 move every frame there
    text = freeze_finding(frozen, run.lap_start_s)
    assert text.count("frozen platform") == 1, text
    assert "no setpoint reached axes 1, 2, 3 while frames kept arriving: P4 stalled at STEP 0 after the " \
           f"encoder fault of axis 3 at {FAULT_AT_S:.2f} s" in text, text
    live = live_mask(run.recording, frozen, run.driven_axes)
    t_lap = run.recording.t - run.lap_start_s
    assert all(not m[t_lap > earliest + 2.0].all() and m[t_lap < FAULT_AT_S].all() for m in live.values())
    result = lap_measurements(run, "freeze: 3-DOF synthetic lap, encoder fault on axis 3")
    assert result["frozen_s"].outcome == "FAIL" and result.outcome == "FAIL"   # a frozen platform FAILs
    assert result.metadata["findings"] == [text]
    out = report_dir("freeze-3dof-encoder-a3", expect="FAIL")
    files = write_report(result, run.recording, out, kind="lap", save_recording=True)
    page = files.html.read_text()
    charts = json.loads(re.search(r'id="hil-charts-data">(.*?)</script>', page, re.S).group(1))["charts"]
    for f in frozen:         # every frozen axis's stroke chart shades its interval
        spans = [s for s in next(c for c in charts if c["id"] == f"a{f.axis}-stroke")["spans"] if s[2] == "frozen"]
        assert [s[:2] for s in spans] == [[round(f.t_start_s, 3), round(f.t_end_s, 3)]], (f, spans)


def test_supply_drop_freezes_the_2dof_rig_although_frames_keep_coming(repo):
    # Appendix C's P4 STEP 0 waits for ACK of axis 1; the supply fault (below PNU 1141's 3.0 bar)
    # clears it, so OW130 is no longer written: the program does not keep writing it
    run = _run(repo, "2dof", RunFaults(supply_drop_at_s=FAULT_AT_S), duration_s=12.0)
    (f,) = frozen_in_run(run)
    assert f.axis == 1 and f.to_end and [str(s) for s in f.stalled] == ["P4 STEP 0"]
    assert f.fault is not None and f.fault.code == "supply_pressure"
    assert f.fault.t_s - run.lap_start_s == pytest.approx(FAULT_AT_S, abs=0.01)
    assert f.lap_t_start_s == pytest.approx(FAULT_AT_S, abs=0.1)
    word = run.recording["a1.setpoint_word"][run.recording.t >= f.t_start_s]
    assert (word == word[0]).all()


def test_normal_2dof_synthetic_lap_has_no_frozen_interval(repo):
    run = _run(repo, "2dof")
    assert run.driven_axes == (1,)
    assert frozen_in_run(run) == []
    # the rear pair is not driven: its setpoint words never follow its frame bytes, and that is no freeze
    assert {f.axis for f in frozen_intervals(run.recording, (1, 2, 3), lap_start_s=run.lap_start_s)} == {2, 3}
