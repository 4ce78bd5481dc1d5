"""CFM 2 receive rules: newest datagram wins, older ones counted; oversized truncated to the area."""
from __future__ import annotations

import socket
import time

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
    for kwargs in ({"area_bytes": 0}, {"base_flag_word": -1}):
        with pytest.raises(ValueError, match="at least one byte at a non-negative flag word"):
            UdpReceive(Memory(), QueueReceiver(), **kwargs)
    for kwargs in ({"base_flag_word": AREA_WORDS["F"] - 10, "area_bytes": 22},    # 11 words from 10 before the end
                   {"base_flag_word": AREA_WORDS["F"] - 10, "area_bytes": 21}):   # an odd byte needs its word too
        with pytest.raises((ValueError, IndexError)):
            UdpReceive(Memory(), QueueReceiver(), **kwargs)
    UdpReceive(Memory(), QueueReceiver(), base_flag_word=AREA_WORDS["F"] - 10, area_bytes=20)   # exactly fits
    UdpReceive(Memory(), QueueReceiver(), base_flag_word=0, area_bytes=1)                     # the smallest


def _rmem_max() -> int | None:
    try:
        return int(open("/proc/sys/net/core/rmem_max").read())
    except (OSError, ValueError):
        return None


def test_the_frame_socket_asks_for_a_one_megabyte_receive_buffer():
    """A burst of frames while a scan runs must wait in the socket, not be dropped: the receiver asks
    for 1 MiB; Linux grants min(asked, rmem_max) and reports twice that (socket(7))."""
    cap = _rmem_max()
    if cap is None:
        pytest.skip("no /proc/sys/net/core/rmem_max: the kernel's cap on SO_RCVBUF is unknown here")
    rx = UdpReceiver("127.0.0.1", 0)
    try:
        assert rx.sock.getsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF) == 2 * min(1 << 20, cap)
    finally:
        rx.close()


def test_an_icmp_error_on_the_socket_is_not_data_and_does_not_stop_receiving():
    """A peer's port unreachable (reported on a connected UDP socket as ECONNREFUSED) ends a drain
    without raising; the next datagram is received as usual."""
    peer = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    peer.bind(("127.0.0.1", 0))
    closed = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    closed.bind(("127.0.0.1", 0))
    closed_port = closed.getsockname()[1]
    closed.close()                                        # nobody listens there now
    rx = UdpReceiver("127.0.0.1", 0)
    try:
        rx.sock.connect(("127.0.0.1", closed_port))
        rx.sock.send(b"x")                                # answered by ICMP port unreachable
        time.sleep(0.2)                                   # the ICMP answer arrives (SO_ERROR would clear it)
        assert rx.drain() == [] and rx.stats.received == 0
        rx.sock.connect(peer.getsockname())               # a peer that sends
        peer.sendto(b"frame", ("127.0.0.1", rx.port))
        got, deadline = [], time.monotonic() + 2.0
        while time.monotonic() < deadline and not got:
            got = rx.drain()
        assert got == [b"frame"]
    finally:
        rx.close()
        peer.close()


def test_the_frame_receiver_listens_on_the_seeds_port_by_default():
    """REFERENCE: the plugin sends its frames to UDP port 1024 (read, not bound: another test or a
    running emulator may hold the port)."""
    import inspect
    assert inspect.signature(UdpReceiver).parameters["port"].default == 1024
