"""Festo EasyIP (UDP port 995): header pack/unpack and request handling against the operand image.

Transport-free: :func:`handle` takes one packet and returns the response bytes (or None), so
the protocol is tested without sockets; :mod:`plc_emulator.net.easyip_server` carries it.
"""
from __future__ import annotations

import struct
from dataclasses import dataclass, field

from ..memory import Memory

HEADER = struct.Struct("<BBHHBBHHBBHHH")
HEADER_BYTES = HEADER.size  # 20
MAX_WORDS = 256

FLAG_OR, FLAG_AND, FLAG_NO_ACK, FLAG_RESPONSE = 0x02, 0x04, 0x40, 0x80
ERR_OPERAND, ERR_OFFSET, ERR_SIZE, ERR_NO_SUPPORT = 0x01, 0x02, 0x04, 0x10
TYPE_FLAG, TYPE_INPUT, TYPE_OUTPUT, TYPE_REGISTER, TYPE_TIMER, TYPE_STRING = 1, 2, 3, 4, 5, 11
#: EasyIP operand type -> operand-image area
AREAS = {TYPE_FLAG: "F", TYPE_INPUT: "I", TYPE_OUTPUT: "O", TYPE_REGISTER: "R", TYPE_TIMER: "TP"}


@dataclass(frozen=True)
class Header:
    """The 20-byte EasyIP header (all fields little-endian)."""

    flags: int = 0
    error: int = 0
    counter: int = 0
    index: int = 0
    spare1: int = 0
    send_type: int = 0
    send_size: int = 0
    send_offset: int = 0
    spare2: int = 0
    req_type: int = 0
    req_size: int = 0
    req_offset_server: int = 0
    req_offset_client: int = 0

    def pack(self) -> bytes:
        """The header as 20 bytes."""
        return HEADER.pack(*(getattr(self, f) for f in self.__dataclass_fields__))

    @classmethod
    def unpack(cls, data: bytes) -> Header:
        """Read the first 20 bytes; raises ValueError when shorter."""
        if len(data) < HEADER_BYTES:
            raise ValueError(f"EasyIP packet of {len(data)} bytes is shorter than the 20-byte header")
        return cls(*HEADER.unpack_from(data))


def pack_packet(header: Header, words: list[int] = ()) -> bytes:
    """Header plus little-endian 16-bit payload words."""
    return header.pack() + struct.pack(f"<{len(words)}H", *[w & 0xFFFF for w in words])


def unpack_words(data: bytes) -> list[int]:
    """Payload words of a packet (after the header)."""
    body = data[HEADER_BYTES:]
    return list(struct.unpack(f"<{len(body) // 2}H", body[: len(body) // 2 * 2]))


@dataclass
class EasyIpStats:
    """What the server did with the packets it got."""

    packets: int = 0
    sends: int = 0
    requests: int = 0
    dropped: dict = field(default_factory=lambda: {"short": 0, "response": 0})
    deferred_calls: int = 0     # serve calls that hit their packet limit with more waiting
    errors: dict = field(default_factory=lambda: {ERR_OPERAND: 0, ERR_OFFSET: 0, ERR_SIZE: 0, ERR_NO_SUPPORT: 0})


def _check(memory: Memory, typ: int, offset: int, size: int) -> int:
    """0 when (type, offset, size) is servable, else the EasyIP error code."""
    if typ == TYPE_STRING:
        return ERR_NO_SUPPORT
    if typ not in AREAS:
        return ERR_OPERAND
    if size > MAX_WORDS:
        return ERR_SIZE
    if offset + size > len(memory.areas[AREAS[typ]]):
        return ERR_OFFSET
    return 0


def handle(packet: bytes, memory: Memory, stats: EasyIpStats | None = None) -> bytes | None:
    """Serve one EasyIP packet; returns the response, or None when dropped or no-ack.

    Everything is validated before anything is written: a packet answered with an error code
    changes no state. A send is stored (plain, OR-ed or AND-ed with the old words) and answered
    with an empty response; a request is answered with the words; the counter is echoed.
    """
    st = stats if stats is not None else EasyIpStats()
    st.packets += 1
    try:
        h = Header.unpack(packet)
    except ValueError:
        st.dropped["short"] += 1
        return None
    if h.flags & FLAG_RESPONSE:
        st.dropped["response"] += 1
        return None
    payload = packet[HEADER_BYTES:]
    err = 0
    if h.send_type or h.send_size:
        err = _check(memory, h.send_type, h.send_offset, h.send_size)
        if not err and len(payload) != 2 * h.send_size:
            err = ERR_SIZE
    if not err and (h.req_type or h.req_size):
        err = _check(memory, h.req_type, h.req_offset_server, h.req_size)
    # the answer echoes the request fields exactly as received (some clients parse the payload
    # with them); for a request the send fields describe the payload as well (docs/easyip.md)
    reply = Header(flags=FLAG_RESPONSE, error=err, counter=h.counter, index=h.index, req_type=h.req_type,
                   req_size=h.req_size, req_offset_server=h.req_offset_server,
                   req_offset_client=h.req_offset_client)
    if err:
        st.errors[err] += 1
        return None if h.flags & FLAG_NO_ACK else reply.pack()
    if h.send_size:
        area = AREAS[h.send_type]
        new = list(struct.unpack(f"<{h.send_size}H", payload))
        if h.flags & (FLAG_OR | FLAG_AND):
            old = memory.read_words(area, h.send_offset, h.send_size)
            new = [o | n for o, n in zip(old, new)] if h.flags & FLAG_OR else [o & n for o, n in zip(old, new)]
        memory.write_words(area, h.send_offset, new)
        st.sends += 1
    words: list[int] = []
    if h.req_size:
        words = memory.read_words(AREAS[h.req_type], h.req_offset_server, h.req_size)
        reply = Header(flags=FLAG_RESPONSE, counter=h.counter, index=h.index, send_type=h.req_type,
                       send_size=h.req_size, send_offset=h.req_offset_client, req_type=h.req_type,
                       req_size=h.req_size, req_offset_server=h.req_offset_server,
                       req_offset_client=h.req_offset_client)
        st.requests += 1
    if h.flags & FLAG_NO_ACK:
        return None
    return pack_packet(reply, words)


def answer_words(data: bytes) -> tuple[int, int, list[int]]:
    """(type, client offset, words) of an answer, whichever fields its server used to describe them.

    A server may describe the payload in the send fields (this emulator, and others) or leave them
    empty and echo the request fields (some third-party servers); both are accepted. Raises
    ValueError when the payload is shorter than the size the answer states.
    """
    h = Header.unpack(data)
    if h.send_size:
        typ, offset, size = h.send_type, h.send_offset, h.send_size
    else:
        typ, offset, size = h.req_type, h.req_offset_client, h.req_size
    words = unpack_words(data)
    if len(words) < size:
        raise ValueError(f"EasyIP answer states {size} words but carries {len(words)}")
    return typ, offset, words[:size]


def request_packet(typ: int, offset: int, size: int, counter: int = 0) -> bytes:
    """A client's request for ``size`` words of type ``typ`` from ``offset``."""
    return Header(counter=counter, req_type=typ, req_size=size, req_offset_server=offset).pack()


def send_packet(typ: int, offset: int, words: list[int], counter: int = 0, flags: int = 0) -> bytes:
    """A client's send of ``words`` to type ``typ`` at ``offset``."""
    return pack_packet(Header(flags=flags, counter=counter, send_type=typ, send_size=len(words),
                              send_offset=offset), words)
