"""The backplane Module protocol: what a CPX slot (for example a CMAX axis) implements."""
from __future__ import annotations

from typing import Protocol, runtime_checkable

#: bytes exchanged per bus cycle in each direction (CPX-CMAX: 8 out, 8 in)
SLOT_BYTES = 8


@runtime_checkable
class Module(Protocol):
    """A module in a CPX backplane slot.

    Once per PLC scan the station calls :meth:`bus_cycle` with the slot's 8 output bytes
    (PLC -> module, little-endian words O(n)..O(n+3)) and stores the 8 bytes it returns as the
    slot's input bytes (module -> PLC, words I(n)..I(n+3)). A module that keeps its own time
    (a CMAX control cycle, the physics) is advanced by the scheduler that owns simulated time,
    not by the station.
    """

    def bus_cycle(self, outputs: bytes) -> bytes:
        """Take the 8 output bytes of this slot and return its 8 input bytes."""
        ...
