"""Run a station in real time: scans on absolute monotonic deadlines, EasyIP served between scans."""
from __future__ import annotations

import math
import select
import signal
import time
from dataclasses import dataclass
from typing import Callable


@dataclass
class RealtimeStats:
    """Counters of a real-time run."""

    scans: int = 0
    overruns: int = 0        # scans started more than one period late (missed slots are skipped)
    missed_scans: int = 0    # the scan slots skipped by those overruns
    max_late_s: float = 0.0
    seconds: int = 0         # whole seconds run
    behind_s: int = 0        # of those, the seconds whose scan rate fell under BEHIND_FRACTION of the nominal
    last_rate: float = math.nan   # scans per second since the previous status point (a status line reads it)


#: a second with fewer scans than this share of 1 / period is behind real time (overruns skip slots,
#: so the program's timers and the frames' pace no longer match the rig's)
BEHIND_FRACTION = 0.95


class RealtimeLoop:
    """Paces ``step(t_s)`` (e.g. a station scan) to ``period_s`` on the monotonic clock; overruns counted.

    ``clock`` and ``wait`` are injectable; ``wait(fds, timeout_s)`` returns the ready file objects.
    """

    def __init__(self, step: Callable[[float], None], period_s: float, servers=(),
                 clock: Callable[[], float] = time.monotonic, wait=None):
        self.step, self.period_s, self.servers = step, period_s, list(servers)
        self.clock = clock
        self.wait = wait or (lambda fds, timeout: select.select(fds, [], [], timeout)[0])
        self.stats = RealtimeStats()
        self.running = False

    def run(self, duration_s: float = math.inf, on_second: Callable[[float], None] | None = None) -> None:
        """Scan until ``duration_s`` has passed or :meth:`stop` is called; ``on_second(t)`` once a second."""
        self.running = True
        t0 = self.clock()
        k = 0
        next_report = 1.0
        while self.running:
            deadline = t0 + k * self.period_s
            while True:
                now = self.clock()
                if now >= deadline:
                    break
                ready = self.wait(self.servers, deadline - now) if self.servers else time.sleep(deadline - now)
                for srv in ready or ():
                    srv.serve_pending()
            t = now - t0
            if t >= duration_s:
                break
            # the scan first, at its deadline; then one bounded serve, so a client is answered even
            # when every scan is late (servers bound their own work per call)
            self.step(t)
            self.stats.scans += 1
            for srv in self.servers:
                srv.serve_pending()
            late = now - deadline
            self.stats.max_late_s = max(self.stats.max_late_s, late)
            if late > self.period_s:
                self.stats.overruns += 1
                k_now = int((now - t0) / self.period_s)
                self.stats.missed_scans += k_now - k
                k = k_now
            k += 1
            if t >= next_report:     # once per second; after a stall, once for all the seconds it took
                whole = math.floor(t)
                self._count_seconds(t, int(whole - next_report) + 1)
                if on_second:
                    on_second(t)
                next_report = whole + 1.0

    def serve(self, duration_s: float, on_second, sockets, datagrams) -> str:
        """Run (see :meth:`run`), close ``sockets`` however it ends, and return the summary line;
        ``datagrams()`` gives the count of datagrams received."""
        try:
            self.run(duration_s, on_second)
        finally:
            for sock in sockets:
                sock.close()
        st = self.stats
        behind = (f"; BEHIND real time in {st.behind_s} of {st.seconds} s (fewer than "
                  f"{BEHIND_FRACTION * 100:.0f} % of {1 / self.period_s:.0f} scans/s)" if st.behind_s else "")
        return (f"stopped after {st.scans} scans, {datagrams()} datagrams, {st.overruns} "
                f"overruns, {st.missed_scans} missed scans (max late {st.max_late_s * 1e3:.2f} ms){behind}")

    def _count_seconds(self, t_s: float, n: int) -> None:
        """``n`` whole seconds have passed since the last count (more than one after a stall): all of
        them behind when the scans over that stretch fell short."""
        scans, t0 = getattr(self, "_second_mark", (0, 0.0))
        self._second_mark = (self.stats.scans, t_s)
        st = self.stats
        st.seconds += n
        st.last_rate = (st.scans - scans) / max(t_s - t0, 1e-9)
        if st.last_rate < BEHIND_FRACTION / self.period_s:
            st.behind_s += n

    def behind_note(self) -> str:
        """'' or a warning that the last whole second ran behind real time (for a status line)."""
        st = self.stats
        if not st.last_rate < BEHIND_FRACTION / self.period_s:
            return ""
        return f"  BEHIND real time: {st.last_rate:.0f} of {1 / self.period_s:.0f} scans/s"

    def stop_on_signals(self) -> None:
        """Let SIGINT (Ctrl-C) and SIGTERM end the run cleanly after the current scan."""
        signal.signal(signal.SIGINT, lambda *_: self.stop())
        signal.signal(signal.SIGTERM, lambda *_: self.stop())

    def stop(self) -> None:
        """Ask the loop to end after the current scan (safe from a signal handler)."""
        self.running = False
