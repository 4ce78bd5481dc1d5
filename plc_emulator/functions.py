"""CFM function modules callable from STL; CFM 2 receives a UDP datagram into flag words."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from .memory import Memory


@dataclass
class FunctionModule:
    """A callable function module: how many WITH arguments it takes and what it does."""

    n_args: int
    call: Callable[[tuple], None]


@dataclass
class UdpReceiveStats:
    """What CFM 2 did with the datagrams it was handed."""

    calls: int = 0
    copied: int = 0      # datagrams copied into the flag words
    truncated: int = 0   # longer than the receive area: cut to it
    empty: int = 0       # zero-length datagrams: nothing copied, FU32 = 0


class UdpReceive:
    """CFM 2 (``CFM 2 WITH V<port> WITH V<n>``): copy the newest datagram into the flag words.

    Byte k of the datagram goes to the low byte of ``FW(base + k//2)`` for even k and the high
    byte for odd k; FU32 gets the number of bytes copied, or 0 when nothing new arrived. The
    receive area is ``area_bytes`` long; a longer datagram is truncated to it and counted, so
    nothing is ever written past it. The WITH arguments (the program's port and a second value
    the seed does not explain) are checked for count at load time and otherwise not used: the
    socket is the one the station was given.
    """

    n_args = 2

    def __init__(self, memory: Memory, source, base_flag_word: int = 13, area_bytes: int = 128,
                 result_unit: int = 32):
        if area_bytes <= 0 or base_flag_word < 0:
            raise ValueError("receive area must be at least one byte at a non-negative flag word")
        memory.read_words("F", base_flag_word, (area_bytes + 1) // 2)  # range check at load time
        self.memory, self.source = memory, source
        self.base, self.area_bytes, self.result_unit = base_flag_word, area_bytes, result_unit
        self.stats = UdpReceiveStats()
        self.last_args: tuple = ()

    def call(self, args: tuple) -> None:
        """One CFM 2 call from the program."""
        self.stats.calls += 1
        self.last_args = args
        fu = self.memory.areas["FU"]
        data = self.source.poll()
        if data is None:
            fu[self.result_unit] = 0
            return
        if not data:
            self.stats.empty += 1
            fu[self.result_unit] = 0
            return
        if len(data) > self.area_bytes:
            data = data[:self.area_bytes]
            self.stats.truncated += 1
        self.memory.write_bytes("F", self.base, data)
        fu[self.result_unit] = len(data)
        self.stats.copied += 1

    def module(self) -> FunctionModule:
        """This CFM as a registry entry."""
        return FunctionModule(self.n_args, self.call)
