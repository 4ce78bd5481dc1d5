"""Property tests of the PLC's UDP and EasyIP paths (hypothesis; profile from HYPOTHESIS_PROFILE)."""
from __future__ import annotations

from hypothesis import given
from hypothesis import strategies as st
from hypothesis.stateful import RuleBasedStateMachine, invariant, rule

from plc_emulator.net.easyip import (
    FLAG_RESPONSE, TYPE_FLAG, TYPE_INPUT, TYPE_OUTPUT, TYPE_REGISTER, Header, handle, request_packet,
    send_packet, unpack_words,
)

from plc_helpers import Rig, frame

BASE, AREA_BYTES = 13, 128


def _ready_rig() -> Rig:
    rig = Rig()
    rig.start_up()
    return rig


def _flags_outside_area(rig: Rig) -> list[int]:
    f = rig.station.memory.areas["F"]
    return f[:BASE] + f[BASE + AREA_BYTES // 2:]


@given(st.binary(min_size=0, max_size=2000))
def test_any_datagram_never_raises_or_writes_outside(data):
    rig = _ready_rig()
    before_out = _flags_outside_area(rig)
    previous = rig.word("OW130")
    rig.station.receiver.push(data)
    rig.scan(6)
    assert _flags_outside_area(rig) == before_out
    ow = rig.word("OW130")
    assert ow == previous or (ow % 100 == 0 and 10 <= ow // 100 <= 130)
    if len(data) > AREA_BYTES:
        assert rig.station.udp.stats.truncated == 1


@given(st.builds(Header, *[st.integers(0, 255)] * 2, *[st.integers(0, 0xFFFF)] * 2,
                 *[st.integers(0, 255)] * 2, *[st.integers(0, 0xFFFF)] * 2, *[st.integers(0, 255)] * 2,
                 *[st.integers(0, 0xFFFF)] * 3))
def test_easyip_header_round_trips(h):
    raw = h.pack()
    assert len(raw) == 20 and Header.unpack(raw) == h and Header.unpack(raw).pack() == raw


class PlcMachine(RuleBasedStateMachine):
    """Interleave datagrams, scans and EasyIP requests; check the invariants after every step."""

    def __init__(self):
        super().__init__()
        self.rig = _ready_rig()
        self.outside = _flags_outside_area(self.rig)
        self.last_ow = self.rig.word("OW130")

    @rule(data=st.binary(max_size=300))
    def datagram(self, data):
        self.rig.station.receiver.push(data)

    @rule(stroke=st.integers(0, 0xFFFF))
    def frame(self, stroke):
        self.rig.station.receiver.push(frame(stroke))

    @rule(n=st.integers(1, 8))
    def scan(self, n):
        self.rig.scan(n)
        ow = self.rig.word("OW130")
        assert ow == self.last_ow or (ow % 100 == 0 and 10 <= ow // 100 <= 130)
        self.last_ow = ow

    @rule(typ=st.sampled_from([TYPE_OUTPUT, TYPE_INPUT, TYPE_REGISTER, TYPE_FLAG]),
          offset=st.integers(0, 600), size=st.integers(0, 300))
    def request(self, typ, offset, size):
        mem = self.rig.station.memory
        reply = handle(request_packet(typ, offset, size), mem)
        h = Header.unpack(reply)
        assert h.flags & FLAG_RESPONSE
        area = {TYPE_OUTPUT: "O", TYPE_INPUT: "I", TYPE_REGISTER: "R", TYPE_FLAG: "F"}[typ]
        if h.error == 0:
            assert unpack_words(reply) == mem.areas[area][offset:offset + size]
        else:
            assert offset + size > len(mem.areas[area]) or size > 256

    @rule(data=st.binary(max_size=80))
    def garbage_easyip(self, data):
        mem = self.rig.station.memory
        before = {k: list(v) for k, v in mem.areas.items()}
        reply = handle(data, mem)
        if reply is not None and Header.unpack(reply).error:
            assert {k: list(v) for k, v in mem.areas.items()} == before
        else:   # random bytes can make a valid send: the writer is then EasyIP, not the program
            self.outside = _flags_outside_area(self.rig)

    @rule(offset=st.integers(200, 300), words=st.lists(st.integers(0, 0xFFFF), max_size=8))
    def write_flag_words_is_read_back(self, offset, words):
        mem = self.rig.station.memory
        handle(send_packet(TYPE_FLAG, offset, words), mem)
        self.outside = _flags_outside_area(self.rig)
        assert unpack_words(handle(request_packet(TYPE_FLAG, offset, len(words)), mem)) == words

    @invariant()
    def program_output_visible_over_easyip(self):
        mem = self.rig.station.memory
        assert unpack_words(handle(request_packet(TYPE_OUTPUT, 130, 1), mem)) == [mem.word("OW130")]

    @invariant()
    def nothing_written_outside_receive_area(self):
        assert _flags_outside_area(self.rig) == self.outside


TestPlcMachine = PlcMachine.TestCase
