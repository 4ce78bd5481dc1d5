"""Helpers for the PLC tests: build frames to the default layout and bring Appendix C up."""
from __future__ import annotations

import struct
from pathlib import Path

from plc_emulator.loopback import LoopbackModule
from plc_emulator.station import Station

REPO = Path(__file__).resolve().parents[1]
APPENDIX_C = REPO / "fixtures" / "plc" / "appendix_c.awl"
THREE_AXIS = REPO / "fixtures" / "plc" / "three_axis.awl"
SCAN_S = 0.002


def frame(s1: int, s2: int = 70, s3: int = 70, pose=(0, 0, 0)) -> bytes:
    """The default USO frame (REFERENCE section 4): three records 'An' int16 pose, uint16 stroke, big-endian."""
    return struct.pack(">2shH2shH2shH", b"A1", pose[0], s1, b"A2", pose[1], s2, b"A3", pose[2], s3)


class Rig:
    """Appendix C in a station with loopback modules, on simulated time."""

    def __init__(self, program: Path = APPENDIX_C, n_modules: int = 1):
        self.station = Station.from_file(program)
        self.modules = [LoopbackModule() for _ in range(n_modules)]
        for k, m in enumerate(self.modules, start=1):
            self.station.plug(k, m)
        self.t = 0.0

    def scan(self, n: int = 1) -> None:
        for _ in range(n):
            self.station.scan(self.t)
            self.t += SCAN_S

    def word(self, name: str) -> int:
        return self.station.memory.word(name)

    def start_up(self, max_scans: int = 200) -> int:
        """Scan until P4 is waiting for frames (ACK seen); returns scans used."""
        for k in range(max_scans):
            self.scan()
            if self.station.memory.bit("I128.9") and self.station.cpu.step[1] == 6:
                return k + 1
        raise AssertionError("Appendix C did not reach its run step")

    def send(self, datagram: bytes, scans: int = 6) -> int:
        """Push one datagram and scan long enough for P0's 3-scan loop to pass it to OW130."""
        self.station.receiver.push(datagram)
        self.scan(scans)
        return self.word("OW130")
