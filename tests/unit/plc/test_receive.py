"""CFM 2 receive rules: newest datagram wins, older ones counted; oversized truncated to the area."""
from __future__ import annotations

import socket

import pytest

from plc_emulator.net.receive import UdpReceiver
from plc_helpers import Rig, frame


def test_newest_datagram_between_scans_wins_and_older_are_counted():
    rig = Rig()
    rig.start_up()
    for s in (20, 30, 40):
        rig.station.receiver.push(frame(s))
    rig.scan(6)
    assert rig.word("OW130") == 4000
    st = rig.station.receiver.stats
    assert (st.received, st.superseded, st.delivered) == (3, 2, 1)


def test_oversized_datagram_truncated_to_area_and_counted():
    rig = Rig()
    rig.start_up()
    area = rig.station.config.receive_area_bytes
    big = frame(50) + bytes([0xAA]) * 1000
    before = rig.station.memory.areas["F"][13 + area // 2:]
    rig.station.receiver.push(big)
    rig.scan()
    assert rig.station.udp.stats.truncated == 1
    assert rig.station.memory.areas["F"][13 + area // 2:] == before
    assert rig.word(f"FW{13 + area // 2 - 1}") == 0xAAAA
    rig.scan(5)
    assert rig.word("OW130") == 5000


def test_empty_datagram_is_counted_and_copies_nothing():
    rig = Rig()
    rig.start_up()
    rig.send(frame(60))
    rig.send(b"")
    assert rig.station.udp.stats.empty == 1 and rig.word("OW130") == 6000


def test_udp_receiver_on_loopback_socket():
    rx = UdpReceiver("127.0.0.1", 0)
    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        assert rx.poll() is None
        for k in range(5):
            tx.sendto(bytes([k]) * 3, ("127.0.0.1", rx.port))
        got = None
        for _ in range(1000):
            got = rx.poll() or got
            if rx.stats.received == 5:
                break
        assert got == bytes([4]) * 3 and rx.stats.received == 5
    finally:
        tx.close()
        rx.close()


def test_cfm2_receive_area_defaults_and_its_checks_at_load_time():
    # found by make mutate: the README's receive area (bytes from FW13, 128 of them) and its load-time
    # checks were not pinned by any test
    from plc_emulator.functions import UdpReceive
    from plc_emulator.memory import AREA_WORDS, Memory
    from plc_emulator.net.receive import QueueReceiver
    mem, q = Memory(), QueueReceiver()
    cfm = UdpReceive(mem, q)
    q.push(bytes(range(1, 131)))                          # 130 bytes: two past the area
    cfm.call((1024, 4))
    F = mem.areas["F"]
    assert F[12] == 0 and F[13] == 0x0201 and F[13 + 63] == (128 << 8 | 127) and F[13 + 64] == 0
    assert mem.areas["FU"][32] == 128 and cfm.stats.truncated == 1
    for kwargs in ({"area_bytes": 0}, {"base_flag_word": -1},
                   {"base_flag_word": AREA_WORDS["F"] - 10, "area_bytes": 22}):   # 11 words from 10 before the end
        with pytest.raises((ValueError, IndexError)):
            UdpReceive(Memory(), QueueReceiver(), **kwargs)
    UdpReceive(Memory(), QueueReceiver(), base_flag_word=AREA_WORDS["F"] - 10, area_bytes=20)   # exactly fits
    UdpReceive(Memory(), QueueReceiver(), base_flag_word=0, area_bytes=1)                     # the smallest
