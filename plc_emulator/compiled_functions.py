"""Compiled (numba) twins of the CPU's helpers and of CFM 2, for the scan of stl/numba_codegen.py.

CFM 2 here is :class:`plc_emulator.functions.UdpReceive` on a :class:`~plc_emulator.net.receive.
QueueReceiver`, with the queue and every counter in one int64 array ``RX`` (the RX_* columns) and
the datagrams in a table: row j of ``DG`` (uint8) holds datagram j, ``DGLEN[j]`` its length. A
datagram arrives with :func:`rx_push` (QueueReceiver.push); the program's CFM 2 takes the newest
one since its last call and counts the others superseded (``take_newest``), exactly as the Python
objects do; the caller copies the counters back into them after a compiled run.
"""
from __future__ import annotations

from numba import njit

(RX_PENDING, RX_NEWEST, RX_RECEIVED, RX_SUPERSEDED, RX_DELIVERED, RX_CALLS, RX_COPIED, RX_TRUNCATED,
 RX_EMPTY, RX_ARG0, RX_ARG1, RX_BASE, RX_AREA, RX_RESULT) = range(14)
N_RX = 14


@njit(cache=True)
def swap16(x):
    """SWAP: exchange the bytes of a 16-bit word (Cpu's _swap)."""
    return (x & 0xFF) << 8 | x >> 8


@njit(cache=True)
def signed16(x):
    """A 16-bit word read as signed (Cpu's _s16)."""
    return x - 0x10000 if x & 0x8000 else x


@njit(cache=True)
def div16(a, b, FAULTS):
    """Unsigned division; by zero gives 0xFFFF and counts FAULTS[0] (Cpu._div)."""
    if b == 0:
        FAULTS[0] += 1
        return 0xFFFF
    return a // b


@njit(cache=True)
def rx_push(RX, j):
    """Datagram j of the table arrives (QueueReceiver.push)."""
    RX[RX_PENDING] += 1
    RX[RX_NEWEST] = j
    RX[RX_RECEIVED] += 1


@njit(cache=True)
def cfm2_receive(F, FU, RX, DG, DGLEN, a0, a1):
    """One CFM 2 call (UdpReceive.call): the newest datagram into the flag words, its length to FU."""
    RX[RX_CALLS] += 1
    RX[RX_ARG0] = a0
    RX[RX_ARG1] = a1
    res = RX[RX_RESULT]
    if RX[RX_PENDING] == 0:
        FU[res] = 0
        return
    j = RX[RX_NEWEST]
    RX[RX_SUPERSEDED] += RX[RX_PENDING] - 1
    RX[RX_DELIVERED] += 1
    RX[RX_PENDING] = 0
    n = DGLEN[j]
    if n == 0:
        RX[RX_EMPTY] += 1
        FU[res] = 0
        return
    if n > RX[RX_AREA]:
        n = RX[RX_AREA]
        RX[RX_TRUNCATED] += 1
    base = RX[RX_BASE]
    for w in range(n // 2):
        F[base + w] = DG[j, 2 * w] | DG[j, 2 * w + 1] << 8
    if n % 2:   # Memory.write_bytes: an odd block keeps the high byte of its last word
        last = base + n // 2
        F[last] = (F[last] & 0xFF00) | DG[j, n - 1]
    FU[res] = n
    RX[RX_COPIED] += 1
