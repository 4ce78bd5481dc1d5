"""The CPX operand image: 16-bit words of inputs, outputs, flags, registers, function units, timers."""
from __future__ import annotations

import math
import struct

from .stl.operands import AREA_WORDS, N_TIMERS, Operand, parse_operand

WORD_MASK = 0xFFFF


class Memory:
    """Operand image with word and bit views; every word holds an unsigned 16-bit value.

    Areas are plain lists so that compiled programs index them directly. Timers keep their
    end time in seconds of the injected clock (``-inf`` when stopped).
    """

    def __init__(self) -> None:
        self.areas: dict[str, list[int]] = {name: [0] * n for name, n in AREA_WORDS.items()}
        self.timer_end_s: list[float] = [-math.inf] * N_TIMERS

    # --- word view -------------------------------------------------------------------------
    def word(self, name: str | Operand) -> int:
        """Read a word operand such as ``"OW130"``, ``"R106"``, ``"FU32"`` (unsigned 16 bit)."""
        op = parse_operand(name) if isinstance(name, str) else name
        if op.area == "V":
            return op.index
        if op.is_bit:
            raise ValueError(f"{op.text} is a bit, not a word")
        return self.areas[op.area][op.index]

    def set_word(self, name: str | Operand, value: int) -> None:
        """Write a word operand; the value is taken modulo 2**16."""
        op = parse_operand(name) if isinstance(name, str) else name
        if op.is_bit or op.area == "V":
            raise ValueError(f"{op.text} is not a writable word")
        self.areas[op.area][op.index] = int(value) & WORD_MASK

    # --- bit view --------------------------------------------------------------------------
    def bit(self, name: str | Operand, now_s: float = 0.0) -> bool:
        """Read a bit such as ``"I128.9"``; a timer ``"T51"`` reads 1 while running at ``now_s``."""
        op = parse_operand(name) if isinstance(name, str) else name
        if op.area == "T":
            return now_s < self.timer_end_s[op.index]
        if op.bit is None:
            raise ValueError(f"{op.text} is not a bit")
        return bool(self.areas[op.area][op.index] >> op.bit & 1)

    def set_bit(self, name: str | Operand, value: bool) -> None:
        """Set or clear one bit of a word."""
        op = parse_operand(name) if isinstance(name, str) else name
        if op.bit is None:
            raise ValueError(f"{op.text} is not a bit")
        words = self.areas[op.area]
        if value:
            words[op.index] |= 1 << op.bit
        else:
            words[op.index] &= ~(1 << op.bit) & WORD_MASK

    # --- block view (bus and EasyIP) -------------------------------------------------------
    def read_words(self, area: str, offset: int, count: int) -> list[int]:
        """Copy ``count`` words of ``area`` from ``offset``; raises IndexError when out of range."""
        words = self.areas[area]
        if offset < 0 or count < 0 or offset + count > len(words):
            raise IndexError(f"{area}{offset}..{area}{offset + count - 1} out of range 0..{len(words) - 1}")
        return words[offset:offset + count]

    def write_words(self, area: str, offset: int, values: list[int]) -> None:
        """Store words into ``area`` from ``offset``; raises IndexError (and writes nothing) when out of range."""
        words = self.areas[area]
        if offset < 0 or offset + len(values) > len(words):
            raise IndexError(f"{area}{offset}..{area}{offset + len(values) - 1} out of range 0..{len(words) - 1}")
        words[offset:offset + len(values)] = [int(v) & WORD_MASK for v in values]

    def read_bytes(self, area: str, offset: int, count_words: int) -> bytes:
        """Words as little-endian bytes (low byte first), as the CPX backplane carries them."""
        return struct.pack(f"<{count_words}H", *self.read_words(area, offset, count_words))

    def write_bytes(self, area: str, offset: int, data: bytes) -> None:
        """Store bytes into words from ``offset``: byte k -> low byte of word k//2 for even k, high for odd.

        An odd-length block leaves the high byte of its last word as it was. Raises IndexError
        (and writes nothing) when the block does not fit.
        """
        n = (len(data) + 1) // 2
        words = self.read_words(area, offset, n)
        if not len(data) % 2:  # the common case (a bus cycle, an even datagram): one unpack
            self.areas[area][offset:offset + n] = struct.unpack(f"<{n}H", data)
            return
        for k, b in enumerate(data):
            w = words[k >> 1]
            words[k >> 1] = (w & 0xFF00 | b) if k % 2 == 0 else (w & 0x00FF | b << 8)
        self.areas[area][offset:offset + n] = words
