"""The wire between sender and PLC in lock-step runs, with deterministic fault injection.

Datagrams are the exact bytes a socket would carry. Each one gets an arrival time; faults
(loss, duplication, reordering, fixed delay and jitter) are drawn from a seeded generator, so a
run is repeatable bit for bit. Counts always add up: ``sent = delivered_unique + lost + in_flight``.
"""
from __future__ import annotations

import heapq
from dataclasses import dataclass, field

import numpy as np

from plc_emulator.net.receive import ReceiveStats, take_newest
from plc_emulator.input_error import InputError


@dataclass(frozen=True)
class WireFaults:
    """Fault rates of the wire (probabilities per datagram, times in seconds)."""

    loss: float = 0.0
    duplicate: float = 0.0
    reorder: float = 0.0      # the datagram is held back by ``reorder_s`` so the next one overtakes it
    reorder_s: float = 0.015
    delay_s: float = 0.0
    jitter_s: float = 0.0
    seed: int = 0

    def __post_init__(self):
        for name in ("loss", "duplicate", "reorder"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise InputError(f"wire fault '{name}' = {v} must be a probability in 0..1")
        for name in ("reorder_s", "delay_s", "jitter_s"):
            v = getattr(self, name)
            if not 0.0 <= v <= 10.0:
                raise InputError(f"wire fault '{name}' = {v} s must be within 0..10 s")

    @property
    def any(self) -> bool:
        """True when any fault is switched on."""
        return bool(self.loss or self.duplicate or self.reorder or self.delay_s or self.jitter_s)


@dataclass
class WireStats:
    """What happened on the wire."""

    sent: int = 0              # datagrams the sender handed to the wire
    lost: int = 0
    duplicated: int = 0        # extra copies made
    reordered: int = 0
    delivered: int = 0         # datagrams handed to the receiver, copies included
    delivered_unique: int = 0  # distinct sent datagrams that arrived at least once
    out_of_order: int = 0      # arrived after a datagram that was sent later
    latency_s: list = field(default_factory=list)


class Wire:
    """An in-memory datagram link: ``send(t, bytes)`` on one end, ``deliver(t)`` on the other."""

    def __init__(self, faults: WireFaults = WireFaults()):
        self.faults = faults
        self.rng = np.random.default_rng(faults.seed)
        self.stats = WireStats()
        self._heap: list[tuple[float, int, int, float, bytes]] = []
        self._seq = 0
        self._seen: set[int] = set()
        self._newest_id = 0

    def send(self, t_s: float, datagram: bytes) -> None:
        """Put one datagram on the wire at time ``t_s`` [s]."""
        f = self.faults
        self.stats.sent += 1
        frame_id = self.stats.sent
        if f.loss and self.rng.random() < f.loss:
            self.stats.lost += 1
            return
        copies = 1
        if f.duplicate and self.rng.random() < f.duplicate:
            copies = 2
            self.stats.duplicated += 1
        for _ in range(copies):
            delay = f.delay_s + (self.rng.random() * f.jitter_s if f.jitter_s else 0.0)
            if f.reorder and self.rng.random() < f.reorder:
                delay += f.reorder_s
                self.stats.reordered += 1
            self._seq += 1
            heapq.heappush(self._heap, (t_s + delay, self._seq, frame_id, t_s, bytes(datagram)))

    def deliver(self, t_s: float) -> list[bytes]:
        """Datagrams that have arrived by ``t_s`` [s], in arrival order."""
        out = []
        heap = self._heap
        while heap and heap[0][0] <= t_s:
            arrive, _, frame_id, sent_t, data = heapq.heappop(heap)
            out.append(data)
            self.stats.delivered += 1
            self.stats.latency_s.append(arrive - sent_t)
            if frame_id not in self._seen:
                self._seen.add(frame_id)
                self.stats.delivered_unique += 1
            if frame_id < self._newest_id:
                self.stats.out_of_order += 1
            self._newest_id = max(self._newest_id, frame_id)
        return out

    def pass_through(self, datagrams: list[bytes]) -> None:
        """Send and deliver ``datagrams`` at once, as ``send(t, d)`` then ``deliver(t)`` at the same t leave
        the counts when no fault is switched on and nothing is in flight (each arrives when sent, in
        order, latency 0); hil.bench.compiled_run's plan uses it for a fault-free wire."""
        if self.faults.any or self._heap:
            raise RuntimeError("pass_through is for a fault-free wire with nothing in flight")
        m = len(datagrams)
        first = self.stats.sent + 1
        self.stats.sent += m
        self._seq += m
        self.stats.delivered += m
        self.stats.delivered_unique += m
        self.stats.latency_s.extend([0.0] * m)
        self._seen.update(range(first, first + m))
        if m:
            self._newest_id = max(self._newest_id, first + m - 1)

    @property
    def in_flight(self) -> int:
        """Distinct datagrams sent but not yet delivered (nor lost)."""
        return self.stats.sent - self.stats.lost - self.stats.delivered_unique


class FaultyReceiver:
    """A CFM 2 datagram source that passes a real socket's datagrams through a faulty :class:`Wire`.

    For real-time runs (``hil rig`` with fault options): every datagram drained from ``inner``
    is put on the wire at ``clock()``; what has arrived is handed out newest-first as CFM 2 expects.
    """

    def __init__(self, inner, faults: WireFaults, clock):
        self.inner, self.wire, self.clock = inner, Wire(faults), clock
        self.stats = ReceiveStats()

    def poll(self) -> bytes | None:
        """The newest datagram that has arrived through the wire, or None."""
        now = self.clock()
        for d in self.inner.drain():
            self.wire.send(now, d)
        got = self.wire.deliver(now)
        self.stats.received += len(got)
        return take_newest(got, self.stats)
