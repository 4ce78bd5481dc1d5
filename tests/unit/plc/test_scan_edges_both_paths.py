"""Scan semantics at their edges, on the interpreted CPU and on the generated numba scan alike.

Each expectation is stated outright (not only that the two paths agree, which a bug shared by
both would pass): a timer is not running at its end time (SET T1 WITH 0s, then IF T1 in the same
scan); division by zero gives 0xFFFF and counts each time; SET Pn on a running program restarts it
at step 0 only with CpuOptions.set_restarts_active; RESET Pn stops the program and puts it back
to step 0; a program started by a lower-numbered one runs in the same scan.
"""
from __future__ import annotations

import pytest

from plc_emulator.cpu import CpuOptions
from stl_paths import BothPaths

PROGRAM = """
PROGRAM P0
STEP 0
  THEN SET P1 SET P2
STEP 1
  THEN SET T1 WITH 0s
  IF T1 THEN SET O1.0 OTHRW SET O1.1
  THEN LOAD IW1 / IW2 TO R1
  IF I1.0 THEN SET P1
  IF I1.1 THEN RESET P2
  THEN JMP TO 1
PROGRAM P1
STEP 0
  THEN LOAD R5 + V1 TO R5
STEP 1
  THEN LOAD R6 + V1 TO R6
STEP 2
  THEN JMP TO 1
PROGRAM P2
STEP 0
  THEN NOP
STEP 1
  THEN JMP TO 1
"""
PATHS = ("interpreted", "compiled")


class _View:
    """One path's image, read the same way for both."""

    def __init__(self, b: BothPaths, path: str):
        self.b, self.path = b, path

    def scan(self, now_s: float, iw1: int, iw2: int) -> None:
        self.b.set_word("I", 1, iw1)
        self.b.set_word("I", 2, iw2)
        (self.b.scan_interpreted if self.path == "interpreted" else self.b.scan_compiled)(now_s)

    def word(self, area: str, i: int) -> int:
        return self.b.cpu.memory.areas[area][i] if self.path == "interpreted" else int(self.b.A[area][i])

    @property
    def step(self) -> list[int]:
        return self.b.cpu.step if self.path == "interpreted" else self.b.STEP.tolist()

    @property
    def active(self) -> list[bool]:
        return self.b.cpu.active if self.path == "interpreted" else self.b.ACTIVE.tolist()

    @property
    def div_zero(self) -> int:
        return self.b.cpu.faults["div_zero"] if self.path == "interpreted" else int(self.b.FAULTS[0])


def _scenario(v: _View, restarts: bool) -> None:
    # scan 1: P0 starts P1 and P2, which run in the same scan (R5 = 1, both on to step 1)
    v.scan(0.0, 0, 0)
    assert v.step[:3] == [1, 1, 1] and v.active[:3] == [True, True, True] and v.word("R", 5) == 1
    # scans 2..4: P1 steps 1 -> 2 -> (JMP) 1 -> 2; every scan divides by IW2 = 0
    for k in (1, 2, 3):
        v.scan(0.01 * k, 0, 0)
    assert v.word("O", 1) & 0b11 == 0b10, "T1 set WITH 0s is not running at its end (O1.1, not O1.0)"
    assert v.word("R", 1) == 0xFFFF and v.div_zero == 3, "x / 0 is 0xFFFF, counted every time"
    assert v.step[1] == 2 and (v.word("R", 5), v.word("R", 6)) == (1, 2)
    # scan 5: I1.0 sets P1, which is running at step 2
    v.scan(0.04, 0x0001, 0)
    if restarts:   # back to step 0, and (started by P0) run from there in this scan: R5 += 1
        assert (v.step[1], v.word("R", 5), v.word("R", 6)) == (1, 2, 2)
    else:          # it keeps running: step 2 jumps to 1
        assert (v.step[1], v.word("R", 5), v.word("R", 6)) == (1, 1, 2)
    assert v.div_zero == 4
    # scan 6: I1.1 resets P2 (at step 1): stopped, back at step 0; 0xFFFF / 7
    v.scan(0.05, 0xFFFE, 7)
    assert not v.active[2] and v.step[2] == 0
    assert v.word("R", 1) == 0xFFFE // 7 and v.div_zero == 4


@pytest.mark.parametrize("restarts", [False, True], ids=["set_keeps_running", "set_restarts"])
def test_scan_edges_on_both_paths(tmp_path, restarts):
    b = BothPaths(PROGRAM, tmp_path, CpuOptions(set_restarts_active=restarts))
    for path in PATHS:
        _scenario(_View(b, path), restarts)
    assert not b.differences(), b.differences()


BIT_EDGES = """
PROGRAM P0
STEP 0
  THEN LOAD V0 TO O1.3
       LOAD V1 TO O2.15
  IF N N I1.0 THEN SET O3.0 OTHRW SET O3.1
  IF N N N I1.0 THEN SET O4.0 OTHRW SET O4.1
  IF N N N N I1.0 THEN SET O5.0 OTHRW SET O5.1
  THEN JMP TO 0
"""


@pytest.mark.parametrize("path", PATHS)
def test_a_bit_loaded_false_clears_only_that_bit_and_double_negation_cancels(tmp_path, path):
    # found by make mutate: a LOAD ... TO bit that cleared every bit from it up, and N N read as N,
    # survived the tests (every word they loaded a bit of had only that bit set)
    b = BothPaths(BIT_EDGES, tmp_path)
    view = _View(b, path)
    for i, w in ((1, 0xFFFF), (2, 0x0000), (3, 0), (4, 0), (5, 0)):
        b.set_word("O", i, w)
    view.scan(0.0, 0x0001, 0)                      # I1.0 set
    assert view.word("O", 1) == 0xFFFF ^ (1 << 3)  # only bit 3 cleared
    assert view.word("O", 2) == 1 << 15            # only bit 15 set
    assert view.word("O", 3) == 1                  # N N I1.0 is I1.0: true
    assert view.word("O", 4) == 2                  # N N N I1.0 is N I1.0: false
    assert view.word("O", 5) == 1                  # four: the parity, not "more than two"
