"""The FHPP direct-mode bit map and byte packing against REFERENCE section 3's CMAX I/O table
(found by `make mutate`: a bit number of CPOS or CDIR, the status bytes' masks and the position's
clamp could each be changed without any test failing).

The numbers are REFERENCE's table, typed in here, not read from the module under test.
"""
from __future__ import annotations

import struct

from hil.control import fhpp

#: REFERENCE section 3: O128 = CCON (bits 0..7) and CPOS (8..15); O129 low byte CDIR; I128 = SCON, SPOS
CCON = {"ENABLE": 0, "STOP": 1, "BRAKE": 2, "RESET": 3, "LOCK": 5, "OPM1": 6, "OPM2": 7}
CPOS = {"HALT": 8, "START": 9, "HOM": 10, "JOGP": 11, "JOGN": 12, "TEACH": 13, "CLEAR": 14}
CDIR = {"ABS": 0, "COM1": 1, "COM2": 2, "CONT": 3, "VLIM": 4, "XLIM": 5, "FAST": 6}
SCON = {"S_ENABLED": 0, "S_OPEN": 1, "S_WARN": 2, "S_FAULT": 3, "S_24VL": 4, "S_FCT_MMI": 5, "S_OPM1": 6,
        "S_OPM2": 7}
SPOS = {"S_HALT": 8, "S_ACK": 9, "S_MC": 10, "S_TEACH": 11, "S_MOV": 12, "S_DEV": 13, "S_STILL": 14, "S_REF": 15}


def test_every_bit_is_where_the_reference_table_puts_it():
    for table in (CCON, CPOS, CDIR, SCON, SPOS):
        for name, number in table.items():
            assert getattr(fhpp, name) == number, name


def test_output_bits_read_from_both_bytes_of_word_0_and_cdir():
    out = fhpp.parse_outputs(fhpp.pack_outputs(ccon=0b1000_0001, cpos=0b0000_0010, cdir=1 << 3))
    assert [n for n in range(16) if out.bit(n)] == [0, 7, 9]       # ENABLE, OPM2, START
    assert [n for n in range(8) if out.cdir_bit(n)] == [3]          # CONT
    both = fhpp.parse_outputs(fhpp.pack_outputs(ccon=0xFF, cpos=0xFF))
    assert all(both.bit(n) for n in range(16))                      # a bit set in both halves stays set
    assert fhpp.pack_outputs() == bytes(8)                          # nothing set by default
    full = fhpp.pack_outputs(ccon=0x1FF, cpos=0x1FF, cdir=0x1FF, speed_pct=0x1FF, setpoint=-1)
    assert full == bytes([0xFF] * 8)                                # every byte whole, masked to 8 bits
    assert all(fhpp.parse_outputs(full).cdir_bit(n) for n in range(8))


def test_inputs_pack_status_bytes_speed_and_position_at_their_limits():
    data = fhpp.pack_inputs(0x1FF, 0x1FE, 0x1FD, 300, 2 ** 40)
    assert struct.unpack("<BBBbi", data) == (0xFF, 0xFE, 0xFD, 127, 2 ** 31 - 1)
    data = fhpp.pack_inputs(0, 0x80, 0x7F, -300, -(2 ** 40))
    assert struct.unpack("<BBBbi", data) == (0, 0x80, 0x7F, -128, -(2 ** 31))
    assert struct.unpack("<BBBbi", fhpp.pack_inputs(3, 5, 9, -1, 12345)) == (3, 5, 9, -1, 12345)
