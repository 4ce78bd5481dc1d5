"""EasyIP at its edges, each value stated (found by `make mutate`: error codes, the size limit, the
no-ack flag among others, word masking and the counters survived one-line changes):

- the error code of each refusal by its number (operand 0x01, offset 0x02, size 0x04, string 0x10),
  a request of exactly MAX_WORDS words served, one more refused;
- an error is answered unless the request asked for no acknowledgement, whatever its other flags;
- payload words are masked to 16 bits (0xFFFF stays 0xFFFF) and a trailing odd byte is ignored;
- a fresh header is 20 zero bytes and fresh counters are zero; one request counts once.
"""
from __future__ import annotations

import pytest

from plc_emulator.memory import Memory
from plc_emulator.net.easyip import (FLAG_NO_ACK, FLAG_OR, HEADER_BYTES, MAX_WORDS, TYPE_FLAG, TYPE_STRING,
                                     EasyIpStats, Header, handle, pack_packet, unpack_words)


def _request(typ: int, offset: int, size: int, flags: int = 0) -> bytes:
    return pack_packet(Header(flags=flags, counter=7, req_type=typ, req_size=size, req_offset_server=offset))


@pytest.mark.parametrize("typ, offset, size, code", [
    (7, 0, 1, 0x01), (TYPE_FLAG, 65535, 1, 0x02), (TYPE_FLAG, 0, MAX_WORDS + 1, 0x04),
    (TYPE_STRING, 0, 1, 0x10)], ids=["operand", "offset", "size", "string"])
def test_each_refusal_answers_with_its_error_code(typ, offset, size, code):
    answer = handle(_request(typ, offset, size), Memory())
    assert answer is not None and Header.unpack(answer).error == code and Header.unpack(answer).counter == 7


def test_a_request_of_exactly_max_words_is_served():
    mem = Memory()
    mem.areas["F"][:MAX_WORDS] = list(range(MAX_WORDS))
    answer = handle(_request(TYPE_FLAG, 0, MAX_WORDS), mem)
    assert Header.unpack(answer).error == 0 and unpack_words(answer) == list(range(MAX_WORDS))


def test_no_ack_silences_an_error_answer_and_other_flags_do_not():
    assert handle(_request(7, 0, 1, flags=FLAG_NO_ACK), Memory()) is None
    for flags in (FLAG_OR, 0x01, 0x08, 0x20):         # any flag but no-ack (and response) is answered
        answer = handle(_request(7, 0, 1, flags=flags), Memory())
        assert answer is not None and Header.unpack(answer).error == 0x01, flags


def test_words_are_masked_to_16_bits_and_a_trailing_odd_byte_is_ignored():
    packet = pack_packet(Header(), [0xFFFF, 0x1FFFF, 0x10000, 0x8000])
    assert unpack_words(packet) == [0xFFFF, 0xFFFF, 0x0000, 0x8000]
    assert unpack_words(packet + b"\x01") == [0xFFFF, 0xFFFF, 0x0000, 0x8000]
    mem = Memory()
    write = pack_packet(Header(send_type=TYPE_FLAG, send_size=1, send_offset=5), [0xFFFF])
    assert Header.unpack(handle(write, mem)).error == 0 and mem.areas["F"][5] == 0xFFFF


def test_fresh_header_and_counters_are_zero_and_one_request_counts_once():
    assert Header().pack() == bytes(HEADER_BYTES)
    st = EasyIpStats()
    assert (st.packets, st.sends, st.requests, st.deferred_calls) == (0, 0, 0, 0)
    handle(_request(TYPE_FLAG, 0, 2), Memory(), st)
    assert (st.packets, st.sends, st.requests) == (1, 0, 1)


def test_the_size_limit_is_the_references_256_words():
    # REFERENCE (EasyIP): at most 256 words per packet (typed in here, not MAX_WORDS of the module)
    assert Header.unpack(handle(_request(TYPE_FLAG, 0, 256), Memory())).error == 0
    assert Header.unpack(handle(_request(TYPE_FLAG, 0, 257), Memory())).error == 0x04


def test_an_unknown_type_above_string_is_an_operand_error_not_unsupported():
    for typ in (0x0C, 0x20, 0xFF):
        assert Header.unpack(handle(_request(typ, 0, 1), Memory())).error == 0x01, typ


def test_a_send_whose_payload_is_longer_than_its_size_is_refused_and_changes_nothing():
    mem = Memory()
    packet = pack_packet(Header(send_type=TYPE_FLAG, send_size=1, send_offset=5), [0x1234, 0x5678])
    assert Header.unpack(handle(packet, mem)).error == 0x04 and mem.areas["F"][5] == 0


@pytest.mark.parametrize("flags, want", [(0x02, 0xF0F0 | 0x0FF0), (0x04, 0xF0F0 & 0x0FF0), (0, 0x0FF0)],
                         ids=["or", "and", "plain"])
def test_or_and_and_sends_combine_with_the_old_word_by_the_references_flag_values(flags, want):
    # REFERENCE (EasyIP): flag 0x02 OR-s, 0x04 AND-s the sent words into the old ones
    mem = Memory()
    mem.areas["F"][7] = 0xF0F0
    handle(pack_packet(Header(flags=flags, send_type=TYPE_FLAG, send_size=1, send_offset=7), [0x0FF0]), mem)
    assert mem.areas["F"][7] == want


def test_the_client_helpers_send_counter_0_and_no_flags_by_default():
    from plc_emulator.net.easyip import request_packet, send_packet
    assert Header.unpack(send_packet(TYPE_FLAG, 3, [1, 2])) == Header(send_type=TYPE_FLAG, send_size=2, send_offset=3)
    assert Header.unpack(request_packet(TYPE_FLAG, 3, 2)) == Header(req_type=TYPE_FLAG, req_size=2, req_offset_server=3)


@pytest.mark.parametrize("number, area", [(1, "F"), (2, "I"), (3, "O"), (4, "R"), (5, "TP")])
def test_each_operand_type_by_the_references_number_reads_its_area(number, area):
    """REFERENCE: 1 flag word, 2 input word, 3 output word, 4 register, 5 timer preselect (typed in,
    not taken from the module's constants, which a mutant changes along with the code)."""
    mem = Memory()
    mem.areas[area][3:5] = [0x1234, 0xBEEF]
    answer = handle(_request(number, 3, 2), mem)
    assert Header.unpack(answer).error == 0 and unpack_words(answer) == [0x1234, 0xBEEF]


def test_a_request_may_end_on_an_areas_last_word_and_not_one_past_it():
    mem = Memory()
    n = len(mem.areas["F"])
    mem.areas["F"][n - 1] = 0xABCD
    answer = handle(_request(TYPE_FLAG, n - 1, 1), mem)
    assert Header.unpack(answer).error == 0 and unpack_words(answer) == [0xABCD]
    assert Header.unpack(handle(_request(TYPE_FLAG, n - 1, 2), mem)).error == 0x02


def test_a_request_with_a_size_but_no_type_is_an_operand_error_and_a_type_with_size_0_is_checked():
    assert Header.unpack(handle(_request(0, 0, 3), Memory())).error == 0x01
    answer = Header.unpack(handle(_request(TYPE_FLAG, 65535, 0), Memory()))
    assert answer.error == 0x02                   # an offset past the area, even for no words


@pytest.mark.parametrize("flags", [0, FLAG_OR, 0x01, 0x08, 0x20])
def test_a_served_request_is_answered_unless_it_asks_for_no_ack(flags):
    mem = Memory()
    mem.areas["F"][0] = 5
    answer = handle(_request(TYPE_FLAG, 0, 1, flags=flags), mem)
    assert answer is not None and unpack_words(answer) == [5]
    stats = EasyIpStats()
    assert handle(_request(TYPE_FLAG, 0, 1, flags=flags | FLAG_NO_ACK), mem, stats) is None
    assert stats.requests == 1                    # served all the same, only not answered
