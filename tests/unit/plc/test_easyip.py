"""EasyIP: header layout, send/request semantics, error responses that change no state."""
from __future__ import annotations

import struct

import pytest

from plc_emulator.memory import Memory
from plc_emulator.net.easyip import (
    ERR_NO_SUPPORT, ERR_OFFSET, ERR_OPERAND, ERR_SIZE, FLAG_AND, FLAG_NO_ACK, FLAG_OR, FLAG_RESPONSE,
    HEADER_BYTES, TYPE_FLAG, TYPE_INPUT, TYPE_OUTPUT, TYPE_REGISTER, TYPE_STRING, TYPE_TIMER, EasyIpStats,
    Header, handle, request_packet, send_packet, unpack_words,
)


def snapshot(m: Memory):
    return {k: list(v) for k, v in m.areas.items()}


def test_header_is_20_bytes_little_endian():
    h = Header(flags=0x80, error=2, counter=0x1234, send_type=1, send_size=3, send_offset=0x0102,
               req_type=2, req_size=4, req_offset_server=130, req_offset_client=7)
    raw = h.pack()
    assert len(raw) == HEADER_BYTES == 20
    assert raw[0] == 0x80 and raw[1] == 2 and raw[2:4] == b"\x34\x12"
    assert raw[7] == 1 and raw[8:10] == b"\x03\x00" and raw[10:12] == b"\x02\x01"
    assert raw[13] == 2 and raw[16:18] == struct.pack("<H", 130)
    assert Header.unpack(raw) == h


@pytest.mark.parametrize("typ,area", [(TYPE_FLAG, "F"), (TYPE_INPUT, "I"), (TYPE_OUTPUT, "O"),
                                      (TYPE_REGISTER, "R"), (TYPE_TIMER, "TP")])
def test_send_then_request_each_type(typ, area):
    m = Memory()
    r = handle(send_packet(typ, 100, [1, 0xBEEF, 3], counter=41), m)
    h = Header.unpack(r)
    assert h.flags & FLAG_RESPONSE and h.error == 0 and h.counter == 41 and len(r) == 20
    assert m.areas[area][100:103] == [1, 0xBEEF, 3]
    r = handle(request_packet(typ, 101, 2, counter=42), m)
    h = Header.unpack(r)
    assert h.counter == 42 and h.send_size == 2 and unpack_words(r) == [0xBEEF, 3]


def test_or_and_flags_combine_with_old_words():
    m = Memory()
    m.set_word("FW5", 0b1010)
    handle(send_packet(TYPE_FLAG, 5, [0b0101], flags=FLAG_OR), m)
    assert m.word("FW5") == 0b1111
    handle(send_packet(TYPE_FLAG, 5, [0b0110], flags=FLAG_AND), m)
    assert m.word("FW5") == 0b0110


def test_no_ack_suppresses_response_but_stores():
    m = Memory()
    assert handle(send_packet(TYPE_REGISTER, 1, [9], flags=FLAG_NO_ACK), m) is None
    assert m.word("R1") == 9


@pytest.mark.parametrize("packet,code", [
    (Header(send_type=7, send_size=1).pack() + b"\1\0", ERR_OPERAND),
    (Header(req_type=9, req_size=1).pack(), ERR_OPERAND),
    (Header(send_type=TYPE_STRING, send_size=1).pack() + b"ab", ERR_NO_SUPPORT),
    (Header(send_type=TYPE_REGISTER, send_size=2, send_offset=255).pack() + b"\1\0\2\0", ERR_OFFSET),
    (Header(req_type=TYPE_INPUT, req_size=10, req_offset_server=510).pack(), ERR_OFFSET),
    (Header(send_type=TYPE_FLAG, send_size=3).pack() + b"\1\0", ERR_SIZE),
    (Header(req_type=TYPE_FLAG, req_size=257).pack(), ERR_SIZE),
    (Header(send_type=TYPE_FLAG, send_size=1, req_type=7, req_size=1).pack() + b"\1\0", ERR_OPERAND),
])
def test_bad_packets_get_error_and_change_nothing(packet, code):
    m = Memory()
    m.set_word("FW0", 77)
    before = snapshot(m)
    stats = EasyIpStats()
    h = Header.unpack(handle(packet, m, stats))
    assert h.flags & FLAG_RESPONSE and h.error == code
    assert snapshot(m) == before and stats.errors[code] == 1


def test_short_and_response_packets_are_dropped_and_counted():
    m, stats = Memory(), EasyIpStats()
    assert handle(b"\0" * 19, m, stats) is None
    assert handle(Header(flags=FLAG_RESPONSE).pack(), m, stats) is None
    assert stats.dropped == {"short": 1, "response": 1}
