"""RealtimeLoop on a fake clock: deadlines, overruns and the scan slots they skip (no real time)."""
from __future__ import annotations

import pytest

from plc_emulator.realtime import RealtimeLoop


class FakeClock:
    """Monotonic time that moves only when the loop waits or a scan takes time."""

    def __init__(self):
        self.now = 0.0

    def __call__(self) -> float:
        return self.now

    def wait(self, fds, timeout_s: float):
        self.now += timeout_s
        return []


class Server:
    def __init__(self):
        self.calls = 0

    def serve_pending(self) -> int:
        self.calls += 1
        return 0


def test_scans_on_deadlines_and_counts_missed_slots():
    clock, server = FakeClock(), Server()
    scans: list[float] = []

    def step(t: float) -> None:
        scans.append(t)
        if len(scans) == 10:
            clock.now += 0.0075        # the scan at 18 ms takes 7.5 ms: it ends at 25.5 ms

    loop = RealtimeLoop(step, 0.002, [server], clock=clock, wait=clock.wait)
    loop.run(0.1)
    st = loop.stats
    # the slots of 20, 22 and 24 ms have passed: one late scan at 25.5 ms stands for the 24 ms slot
    # (5.5 ms late), the 20 and 22 ms slots are missed, and the next scan is on the 26 ms deadline
    assert st.overruns == 1 and st.missed_scans == 2, st
    assert st.scans == 50 - 2, st                          # 0.1 s at 2 ms, less the missed slots
    assert abs(scans[1] - 0.002) < 1e-12 and abs(scans[9] - 0.018) < 1e-12
    assert abs(scans[10] - 0.0255) < 1e-12 and abs(scans[11] - 0.026) < 1e-12
    assert abs(st.max_late_s - 0.0055) < 1e-12
    assert server.calls >= st.scans                        # served after every scan (bounded per call)


def test_no_overrun_when_scans_are_quick():
    clock = FakeClock()
    loop = RealtimeLoop(lambda t: None, 0.002, [Server()], clock=clock, wait=clock.wait)
    loop.run(0.05)
    assert loop.stats.overruns == 0 and loop.stats.missed_scans == 0 and loop.stats.scans == 25


def test_seconds_with_too_few_scans_are_behind_real_time_and_the_summary_says_so():
    """issue 24: `hil rig` under load ran 357..497 scans/s of 500 with no word of it. From 1 s on each
    scan takes 2.5 ms (every other slot missed): those seconds are behind, the first is not."""
    clock, lines = FakeClock(), []

    def step(t: float) -> None:
        if t >= 1.0:
            clock.now += 0.0025

    loop = RealtimeLoop(step, 0.002, [Server()], clock=clock, wait=clock.wait)
    loop.run(3.5, on_second=lambda t: lines.append(loop.behind_note()))
    st = loop.stats
    assert st.seconds == 3 and st.behind_s == 2, st
    assert lines[0] == "" and lines[1].startswith("  BEHIND real time: ") and "of 500 scans/s" in lines[1]
    assert st.last_rate == pytest.approx(400, rel=0.01)      # one 2.5 ms scan per 2.5 ms
    summary = loop.serve(0.0, None, (), lambda: 0)
    assert "BEHIND real time in 2 of 3 s" in summary


def test_a_second_at_full_rate_is_not_behind():
    clock = FakeClock()
    loop = RealtimeLoop(lambda t: None, 0.002, [Server()], clock=clock, wait=clock.wait)
    loop.run(2.5)
    assert loop.stats.seconds == 2 and loop.stats.behind_s == 0 and loop.behind_note() == ""
    assert "BEHIND" not in loop.serve(0.0, None, (), lambda: 0)


def test_a_stall_of_several_seconds_counts_every_second_it_took():
    """A 5 s stall (the process stopped, the machine swapping): the seconds it took are behind, and
    the status line comes once for them, not once per scan while the loop catches up."""
    clock, lines = FakeClock(), []
    stalled = []

    def step(t: float) -> None:
        if t >= 1.5 and not stalled:
            stalled.append(t)
            clock.now += 5.0

    loop = RealtimeLoop(step, 0.002, [Server()], clock=clock, wait=clock.wait)
    loop.run(8.5, on_second=lambda t: lines.append(round(t, 6)))
    st = loop.stats
    assert st.seconds == 8 and st.behind_s == 5, st               # seconds 2..6 went into the stall
    assert lines == [1.0, 6.5, 7.0, 8.0]                          # one line for the stall, not one per scan
