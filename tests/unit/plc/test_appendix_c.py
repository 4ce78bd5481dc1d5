"""Appendix C runs unmodified against a loopback CMAX: start-up handshake and the stroke window."""
from __future__ import annotations

import struct

import pytest

from plc_emulator.stl.operands import parse_operand

from plc_helpers import THREE_AXIS, Rig, frame


def test_start_up_waits_for_each_handshake_bit():
    rig = Rig(n_modules=0)  # nothing plugged in: the program must wait at P1 step 1
    rig.scan(50)
    assert rig.station.cpu.step[1] == 1, "P1 must wait for ENABLED before going on"
    assert rig.station.memory.bit("O128.0"), "STEP 0 sets ENABLE"
    mem = rig.station.memory
    mem.set_bit("I128.0", True)                  # ENABLED only: sentence 1 runs, sentence 2 waits
    rig.scan(3)
    assert mem.bit("O128.1") and mem.bit("O128.2") and mem.bit("O128.6") and mem.bit("O129.6")
    assert not mem.bit("O128.10") and rig.station.cpu.step[1] == 1
    for b in ("I128.1", "I128.4", "I128.6"):     # OPEN, 24V, OPM1
        mem.set_bit(b, True)
    mem.set_bit("I128.3", True)                  # but FAULT: still waits
    rig.scan(3)
    assert rig.station.cpu.step[1] == 1
    mem.set_bit("I128.3", False)
    rig.scan(1)
    assert mem.bit("O128.10"), "HOM is set once the drive is open and fault-free"
    rig.scan(20)
    assert rig.station.cpu.step[1] == 2, "waits for REF"
    mem.set_bit("I128.15", True)
    rig.scan(5)
    assert rig.station.cpu.step[1] == 3, "waits for MC"
    mem.set_bit("I128.10", True)
    rig.scan(3)
    assert rig.word("OW130") == 1100, "STEP 4 loads V1100 (11.00 mm) to OW130"
    assert rig.word("OW129") >> 8 == 100, "secondary setpoint bits 10+13+14 = 100 %"
    assert mem.bit("O129.3") and not mem.bit("O128.10"), "CONT set, HOM reset"
    assert mem.bit("O128.9") and rig.station.cpu.step[1] == 6, "START set, P1 parks in STEP 6"
    assert mem.bit("T51", rig.t - 0.002 + 0.05) and not mem.bit("T51", rig.t + 0.2), "T51 runs 0.1 s"
    # P4 has not written a frame yet: it waits for ACK
    rig.station.receiver.push(frame(70))
    rig.scan(10)
    assert rig.word("OW130") == 1100
    mem.set_bit("I128.9", True)
    rig.station.receiver.push(frame(70))
    rig.scan(10)
    assert rig.word("OW130") == 7000


def test_loopback_start_up_and_module_sees_outputs():
    rig = Rig()
    scans = rig.start_up()
    assert scans < 40
    ctrl, cdir, setpoint = struct.unpack("<HHi", rig.modules[0].history[-1])
    assert ctrl & 1 and ctrl >> 9 & 1 and not ctrl >> 10 & 1   # ENABLE, START, HOM cleared
    assert cdir >> 3 & 1 and cdir >> 8 == 100 and setpoint == 1100


@pytest.mark.parametrize("stroke", list(range(10, 131)))
def test_window_accepts_10_to_130_as_stroke_times_100(stroke):
    rig = Rig()
    rig.start_up()
    assert rig.send(frame(stroke)) == 100 * stroke


@pytest.mark.parametrize("stroke", list(range(0, 10)) + list(range(131, 256)))
def test_window_refuses_outside_and_holds_previous(stroke):
    rig = Rig()
    rig.start_up()
    assert rig.send(frame(55)) == 5500
    assert rig.send(frame(stroke)) == 5500


def test_edges_and_plugin_extremes():
    rig = Rig()
    rig.start_up()
    assert rig.send(frame(9)) == 1100      # refused: OW130 keeps the start-up 11.00 mm
    assert rig.send(frame(10)) == 1000
    assert rig.send(frame(130)) == 13000
    assert rig.send(frame(131)) == 13000   # the plugin's +60 mm extreme is refused by the as-built window
    assert rig.send(frame(11)) == 1100     # the plugin's -60 mm extreme is accepted


def test_swap_and_high_byte_mask():
    rig = Rig()
    rig.start_up()
    # big-endian 0x0146 = 326: after SWAP R103 = 0x0146, AND V255 keeps 0x46 = 70
    assert rig.send(frame(0x0146)) == 7000
    assert rig.word("R103") == 0x0146 and rig.word("R106") == 70
    # FW15 holds the bytes as received: low byte = first (most significant) byte
    assert rig.word("FW15") == 0x4601
    # 0xFF0A -> masked to 10: accepted; 0x0109 -> 9: refused
    assert rig.send(frame(0xFF0A)) == 1000
    assert rig.send(frame(0x0109)) == 1000


def test_nothing_new_keeps_setpoint_and_fu32_zero():
    rig = Rig()
    rig.start_up()
    rig.send(frame(80))
    assert rig.word("FU32") == 0  # later calls found nothing new
    rig.scan(100)
    assert rig.word("OW130") == 8000


def test_fu32_gets_length_then_zero():
    rig = Rig()
    rig.start_up()
    rig.station.receiver.push(frame(80))
    lengths = []
    for _ in range(4):
        rig.scan()
        lengths.append(rig.word("FU32"))
    assert 18 in lengths and lengths[-1] == 0


def test_short_datagram_leaves_old_stroke_bytes():
    rig = Rig()
    rig.start_up()
    rig.send(frame(90))
    assert rig.send(b"A1\x00\x00") == 9000  # strokes not in the datagram: flag words keep old bytes


def test_three_axis_variant_writes_all_slots():
    rig = Rig(THREE_AXIS, n_modules=3)
    for _ in range(300):
        rig.scan()
    assert all(m.ack for m in rig.modules)
    rig.send(frame(20, 40, 120))
    assert [rig.word(w) for w in ("OW130", "OW134", "OW138")] == [2000, 4000, 12000]
    rig.send(frame(20, 131, 9))
    assert [rig.word(w) for w in ("OW130", "OW134", "OW138")] == [2000, 4000, 12000]
    assert parse_operand("OW134").index == 134
