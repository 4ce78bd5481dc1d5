"""Program objects of the FST STL language, as the parser produces them and the compiler reads them."""
from __future__ import annotations

from dataclasses import dataclass, field

from .operands import Operand


@dataclass(frozen=True)
class Pos:
    """Where a construct starts in its source file."""

    file: str
    line: int
    col: int


# --- word expressions (the accumulator) -------------------------------------------------------
@dataclass(frozen=True)
class Ref:
    """A word operand or constant, or a bit read as 0/1."""

    operand: Operand


@dataclass(frozen=True)
class Swap:
    """SWAP: exchange the high and low byte of the accumulator."""

    value: object


@dataclass(frozen=True)
class BinOp:
    """A 16-bit operation on the accumulator: AND, OR, EXOR, +, -, *, /."""

    op: str
    left: object
    right: object


# --- conditions ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class Nop:
    """NOP as a condition: always true."""


@dataclass(frozen=True)
class Bit:
    """A bit (I/O/F bit, timer running status, program active status) tested as a condition."""

    operand: Operand


@dataclass(frozen=True)
class Not:
    """N: negation of the following term."""

    term: object


@dataclass(frozen=True)
class All:
    """AND of terms."""

    terms: tuple


@dataclass(frozen=True)
class Any:
    """OR of terms."""

    terms: tuple


@dataclass(frozen=True)
class Compare:
    """A word comparison: =, <>, <, <=, >, >=."""

    op: str
    left: object
    right: object


# --- actions ------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SetBit:
    """SET / RESET of an output or flag bit."""

    operand: Operand
    value: bool


@dataclass(frozen=True)
class SetTimer:
    """SET Tn [WITH t] starts timer n (preselect in seconds, or the TP word when None); RESET stops it."""

    index: int
    start: bool
    preselect_s: float | None = None


@dataclass(frozen=True)
class SetProgram:
    """SET Pn starts program n at step 0; RESET Pn stops it."""

    index: int
    start: bool
    pos: Pos | None = None


@dataclass(frozen=True)
class Load:
    """LOAD expr TO dest [TO dest ...]."""

    expr: object
    dests: tuple


@dataclass(frozen=True)
class Jump:
    """JMP TO step (a step number as written, or a label)."""

    target: str
    pos: Pos


@dataclass(frozen=True)
class Cfm:
    """CFM n WITH arg ...: call function module n."""

    number: int
    args: tuple
    pos: Pos


@dataclass(frozen=True)
class NopAction:
    """NOP as an action: nothing."""


@dataclass
class Sentence:
    """IF condition THEN actions [OTHRW actions]."""

    cond: object
    then: list
    othrw: list | None
    pos: Pos


@dataclass
class Step:
    """STEP [number|label]: a list of sentences."""

    name: str | None
    sentences: list
    pos: Pos


@dataclass
class Program:
    """One program Pn: its steps, in order."""

    number: int
    steps: list = field(default_factory=list)
    pos: Pos | None = None
