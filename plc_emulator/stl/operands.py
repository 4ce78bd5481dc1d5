"""Operand addresses of the CPX-FEC/CEC STL language: kinds, ranges, and parsing of ``I128.9``."""
from __future__ import annotations

import re
from dataclasses import dataclass

#: word areas and how many 16-bit words each holds (addresses 0..n-1)
AREA_WORDS = {
    "I": 512,    # input words (CPX backplane inputs, e.g. CMAX axis 1 at I128..I131)
    "O": 512,    # output words
    "F": 10000,  # flag words FW0..FW9999
    "R": 256,    # registers R0..R255
    "FU": 256,   # function-unit words (results of CFM calls, e.g. FU32)
    "TP": 256,   # timer preselects, 0.01 s units
}
N_TIMERS = 256
N_PROGRAMS = 16
BITS_PER_WORD = 16

_RE = re.compile(r"^(IW|OW|FW|TP|FU|I|O|F|R|T|V|P)(\d+)(?:\.(\d+))?$")


@dataclass(frozen=True)
class Operand:
    """One parsed operand: ``area`` (I, O, F, R, FU, TP, T, V, P), ``index`` and optional ``bit``."""

    area: str
    index: int
    bit: int | None = None
    text: str = ""

    @property
    def is_bit(self) -> bool:
        """True for a single bit (``I128.9``) or a timer/program status (``T51``, ``P3``)."""
        return self.bit is not None or self.area in ("T", "P")

    @property
    def is_word(self) -> bool:
        """True for a 16-bit word operand or a constant."""
        return not self.is_bit


def parse_operand(text: str) -> Operand:
    """Parse an operand; raises ValueError with the reason when unknown or out of range."""
    up = text.upper()
    m = _RE.match(up)
    if not m:
        raise ValueError(f"unknown operand {text!r}")
    kind, num, bit = m.group(1), int(m.group(2)), m.group(3)
    if kind in ("IW", "OW", "FW"):
        if bit is not None:
            raise ValueError(f"word operand {text!r} cannot take a bit number")
        kind = kind[0]
        bit_n = None
    elif kind in ("I", "O", "F"):
        if bit is None:
            raise ValueError(f"bit operand {text!r} needs a bit number, e.g. {kind}{num}.0 "
                             f"(or use {kind}W{num} for the word)")
        bit_n = int(bit)
        if bit_n >= BITS_PER_WORD:
            raise ValueError(f"bit {bit_n} out of range 0..15 in {text!r}")
    else:
        if bit is not None:
            raise ValueError(f"operand {text!r} cannot take a bit number")
        bit_n = None
    if kind == "V":
        if num > 0xFFFF:
            raise ValueError(f"constant {text!r} out of range 0..65535")
    elif kind == "T":
        if num >= N_TIMERS:
            raise ValueError(f"timer {text!r} out of range T0..T{N_TIMERS - 1}")
    elif kind == "P":
        if num >= N_PROGRAMS:
            raise ValueError(f"program {text!r} out of range P0..P{N_PROGRAMS - 1}")
    elif num >= AREA_WORDS[kind]:
        raise ValueError(f"address {text!r} out of range 0..{AREA_WORDS[kind] - 1}")
    return Operand(kind, num, bit_n, up)
