"""The CPX terminal: a CPU, its operand image, CFM 2 on a datagram source, and backplane slots."""
from __future__ import annotations

import struct
from pathlib import Path

from .cpu import Cpu, CpuOptions
from .functions import UdpReceive
from .memory import Memory
from .module import SLOT_BYTES, Module
from .net.receive import QueueReceiver
from .receive_config import ReceiveConfig, load_receive_config
from .stl import ast, parse_file

__all__ = ["Station", "Module", "SLOT_BYTES"]

#: first I/O word of slot 1 (CMAX axis 1 is O128..O131 / I128..I131); each slot takes 4 words
FIRST_SLOT_WORD = 128
WORDS_PER_SLOT = SLOT_BYTES // 2
_SLOT = struct.Struct(f"<{WORDS_PER_SLOT}H")


class Station:
    """A CPX terminal running STL programs.

    One :meth:`scan` runs the programs on the current input image, then exchanges each slot's
    8 output bytes with its module; the bytes a module returns are the slot's input image for
    the next scan. A slot with no module keeps its input words as they are, so an EasyIP client
    can write them and play the module.
    """

    def __init__(self, programs: list[ast.Program], receiver=None, config: ReceiveConfig = ReceiveConfig(),
                 n_slots: int = 3, options: CpuOptions = CpuOptions()):
        self.memory = Memory()
        self.receiver = receiver if receiver is not None else QueueReceiver()
        self.config = config
        self.udp = UdpReceive(self.memory, self.receiver, config.receive_base_flag_word,
                              config.receive_area_bytes)
        self.cpu = Cpu(programs, self.memory, {2: self.udp.module()}, options)
        self.slots: dict[int, Module | None] = {k: None for k in range(1, n_slots + 1)}

    @classmethod
    def from_file(cls, program: str | Path, receiver=None, frame_yaml: str | Path | None = None,
                  **kwargs) -> Station:
        """Load an .awl program (and the receive layout from the frame YAML) into a new station."""
        config = load_receive_config(frame_yaml) if frame_yaml else load_receive_config()
        return cls(parse_file(program), receiver, config, **kwargs)

    @staticmethod
    def slot_word(slot: int) -> int:
        """First I/O word of a slot: 128 for slot 1, 132 for slot 2, 136 for slot 3."""
        return FIRST_SLOT_WORD + WORDS_PER_SLOT * (slot - 1)

    def plug(self, slot: int, module: Module) -> None:
        """Plug a module into a slot (1-based)."""
        if slot not in self.slots:
            raise ValueError(f"slot {slot} does not exist (slots 1..{len(self.slots)})")
        if not isinstance(module, Module):
            raise TypeError(f"{module!r} does not implement bus_cycle(outputs) -> inputs")
        self.slots[slot] = module

    def scan(self, now_s: float) -> None:
        """One scan at simulated time ``now_s`` [s]: programs, then the backplane exchange."""
        self.cpu.scan(now_s)
        out_words, in_words = self.memory.areas["O"], self.memory.areas["I"]
        for slot, module in self.slots.items():
            if module is None:
                continue
            w = self.slot_word(slot)
            inputs = module.bus_cycle(_SLOT.pack(*out_words[w:w + WORDS_PER_SLOT]))
            if len(inputs) != SLOT_BYTES:
                raise ValueError(f"module in slot {slot} returned {len(inputs)} bytes, expected {SLOT_BYTES}")
            in_words[w:w + WORDS_PER_SLOT] = _SLOT.unpack(inputs)
