"""The compiled CFM 2 and word helpers (plc_emulator/compiled_functions.py) against the Python
objects they twin, on random traffic (found by `make mutate`: the compiled CFM 2 was checked only
through whole compiled laps, and most one-line bugs in it survived the tests that run quickly).

Random sequences of datagrams (empty, short, odd and even lengths, longer than the receive area)
pushed between CFM 2 calls go to a QueueReceiver + UdpReceive on a Memory and to rx_push /
cfm2_receive on the arrays; after every call the flag words, FU32 and every counter must agree.
swap16, signed16 and div16 are compared with the CPU's own over the whole word range.
"""
from __future__ import annotations

import numpy as np
from hypothesis import example, given, settings
from hypothesis import strategies as st

from plc_emulator import compiled_functions as CF
from plc_emulator.cpu import _s16, _swap
from plc_emulator.functions import UdpReceive
from plc_emulator.memory import Memory
from plc_emulator.net.receive import QueueReceiver

BASE, AREA, RESULT = 13, 24, 32          # a small receive area, so that truncation happens often
MAX_DG = 40

_datagram = st.binary(min_size=0, max_size=MAX_DG)
#: a run: before each CFM 2 call, the datagrams that arrive (often none, one, or several)
_runs = st.lists(st.lists(_datagram, max_size=4), min_size=1, max_size=25)


def _compiled(flag_words: list[int]):
    F = np.array(flag_words, dtype=np.int64)
    FU = np.zeros(64, dtype=np.int64)
    RX = np.zeros(CF.N_RX, dtype=np.int64)
    RX[CF.RX_BASE], RX[CF.RX_AREA], RX[CF.RX_RESULT] = BASE, AREA, RESULT
    return F, FU, RX


@settings(max_examples=300, deadline=None)
@given(_runs, st.lists(st.integers(0, 0xFFFF), min_size=BASE + AREA, max_size=BASE + AREA))
@example([[bytes(range(AREA))], [bytes(range(AREA + 1))], [bytes(AREA - 1)]], [0xFFFF] * (BASE + AREA))  # the edges
def test_compiled_cfm2_is_the_python_cfm2_call_by_call(runs, image):
    mem = Memory()
    mem.areas["F"][:len(image)] = image           # what the flag words held before: odd blocks keep a byte
    queue = QueueReceiver()
    cfm = UdpReceive(mem, queue, base_flag_word=BASE, area_bytes=AREA, result_unit=RESULT)
    F, FU, RX = _compiled(mem.areas["F"])
    table = [d for arrivals in runs for d in arrivals]
    DG = np.zeros((max(len(table), 1), MAX_DG), dtype=np.uint8)
    DGLEN = np.zeros(max(len(table), 1), dtype=np.int64)
    for j, d in enumerate(table):
        DG[j, :len(d)] = np.frombuffer(d, dtype=np.uint8)
        DGLEN[j] = len(d)
    j = 0
    for call, arrivals in enumerate(runs):
        for d in arrivals:
            queue.push(d)
            CF.rx_push(RX, j)
            j += 1
        cfm.call((1024, 4))
        CF.cfm2_receive(F, FU, RX, DG, DGLEN, 1024, 4)
        assert F.tolist() == mem.areas["F"], call
        assert int(FU[RESULT]) == mem.areas["FU"][RESULT], call
        got = {"received": RX[CF.RX_RECEIVED], "superseded": RX[CF.RX_SUPERSEDED], "delivered": RX[CF.RX_DELIVERED],
               "calls": RX[CF.RX_CALLS], "copied": RX[CF.RX_COPIED], "truncated": RX[CF.RX_TRUNCATED],
               "empty": RX[CF.RX_EMPTY], "pending": RX[CF.RX_PENDING]}
        want = {"received": queue.stats.received, "superseded": queue.stats.superseded,
                "delivered": queue.stats.delivered, "calls": cfm.stats.calls, "copied": cfm.stats.copied,
                "truncated": cfm.stats.truncated, "empty": cfm.stats.empty, "pending": len(queue._queue)}
        assert {k: int(v) for k, v in got.items()} == want, call
        assert (int(RX[CF.RX_ARG0]), int(RX[CF.RX_ARG1])) == cfm.last_args


def test_word_helpers_are_the_cpus_over_the_whole_word_range():
    words = np.arange(0x10000, dtype=np.int64)
    assert [CF.swap16(int(x)) for x in words] == [_swap(int(x)) for x in words]
    assert [CF.signed16(int(x)) for x in words] == [_s16(int(x)) for x in words]
    faults = np.zeros(1, dtype=np.int64)
    rng = np.random.default_rng(0)
    divisors = np.r_[0, 1, 0xFFFF, 0, rng.integers(0, 0x10000, 1996)]
    for a, b in zip(rng.integers(0, 0x10000, len(divisors)), divisors):
        assert CF.div16(int(a), int(b), faults) == (0xFFFF if b == 0 else int(a) // int(b))
    assert faults[0] == np.count_nonzero(divisors == 0)        # each division by zero counted once
