"""The fail-safe program's contract with the bench: its status word, its acknowledgement word, the
bits of the status, and the sentence a status word reads as.

fixtures/plc/three_axis_failsafe.awl documents the behaviour; this module is the one place the
bench names the words, for the lock-step run (which reads and writes the operand image) and for
EasyIP (`hil safe-status`, which reads and writes the same words over the network).
"""
from __future__ import annotations

#: flag word the program reports in (EasyIP type 1, FW200)
STATUS_WORD = 200
#: flag word an operator writes <> 0 to acknowledge (EasyIP type 1, FW201); the program clears it
ACK_WORD = 201

#: status bits, as the program's header lists them
FAULT_BITS = {0: "axis 1 fault", 1: "axis 2 fault", 2: "axis 3 fault", 3: "frame stall"}
ACTIVE, REACHED, RESUMING, REFUSED = 8, 9, 10, 11
STATE_BITS = {ACTIVE: "safe state active", REACHED: "safe state reached",
              RESUMING: "acknowledged, resuming (ramping to the frames)",
              REFUSED: "acknowledgement refused (a fault persists)"}

#: the program's frame watchdog: no new datagram for this long trips it [s] (timer T60)
WATCHDOG_S = 0.3
#: the program's level stroke with no faulted axis (the 70 mm zero point) and its speed (30 % of the CMAX's 0.2 m/s)
SAFE_STROKE_MM = 70.0
SAFE_SPEED_PCT = 30


def bit(word: int, n: int) -> bool:
    """Bit n of a status word."""
    return bool(int(word) >> n & 1)


def causes(word: int) -> list[str]:
    """The latched trip causes of a status word, in bit order."""
    return [text for n, text in FAULT_BITS.items() if bit(word, n)]


def describe(word: int) -> str:
    """One line for a status word: 'normal operation' or its state and causes."""
    word = int(word)
    if word == 0:
        return "normal operation (FW200 = 0)"
    state = [text for n, text in STATE_BITS.items() if bit(word, n)]
    return f"FW200 = 0x{word:04x}: " + "; ".join(state + causes(word))
