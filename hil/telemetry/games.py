"""The games whose telemetry the bench reads over UDP, by name: decode their datagrams into one Stream.

``--game NAME`` (hil lap, hil cue, hil capture) and a capture's header name one of ``GAMES``; each
reader turns (arrival time, datagram) records into a Stream with its rules for wrong, repeated and
restarted traffic (each counted in Stream.counts): ``codemasters`` (DiRT Rally 1/2 and F1 2016
extradata, hil.telemetry.codemasters), ``f1`` (F1 2018..24 motion packets, hil.telemetry.f1_udp),
``beamng`` (BeamNG.drive MotionSim, hil.telemetry.beamng), ``ac`` (Assetto Corsa remote
telemetry, hil.telemetry.assetto_corsa), ``forza`` (Forza Motorsport 7 / 2023 and Horizon 4 / 5
Data Out, hil.telemetry.forza); the layouts, frames and signs with their sources in
docs/game_formats.md.

Three ways in: a capture (``.hilcap``, hil.telemetry.game_capture: the datagrams with their arrival
times, replayed exactly), a file of packets back to back (games whose packets carry a time of their
own: codemasters, f1, ac, forza), and live UDP (``udp[:PORT[:SECONDS]]`` with --game). Live, the
bench listens on 127.0.0.1:PORT for the games that send to it, and for Assetto Corsa, which sends
only to a client that asked, it asks the game at 127.0.0.1:PORT (the handshake) from a port of its own.
"""
from __future__ import annotations

from pathlib import Path
from typing import Callable, NamedTuple

from hil.errors import TelemetryError
from hil.telemetry import assetto_corsa, beamng, codemasters, f1_udp, forza, game_capture
from hil.telemetry.stream import MAX_SAMPLES, Stream


def _codemasters(records, source: str = "") -> Stream:
    ok = [d for _, d in records if codemasters.is_packet(d)]
    if not ok:
        raise TelemetryError(source, "no Codemasters extradata packet (66 or 70 float32)")
    stream = codemasters.derive(codemasters.packet_rows(ok), source=source)
    stream.counts["rejected"] = len(records) - len(ok)
    return stream


def check_game(name: str, source="--game") -> str:
    """``name`` if the bench reads that game, else a one-line error listing those it does."""
    if name not in GAMES:
        raise TelemetryError(source, f"game {name!r}: not one the bench reads ({', '.join(GAMES)})")
    return name


def decode(game: str, records, source: str = "") -> Stream:
    """The Stream of ``game``'s (arrival time, datagram) records."""
    return GAMES[check_game(game)].decode(list(records), source)


def read_game_capture(path, game: str | None = None) -> Stream:
    """A capture's Stream, decoded as the game its header names (``game``, if given, must be that one)."""
    cap = game_capture.read_capture(path)
    check_game(cap.game, path)
    if game is not None and check_game(game) != cap.game:
        raise TelemetryError(path, f"a capture of {cap.game}, not {game} (drop --game: the capture names its game)")
    return decode(cap.game, cap.records, str(path))


def _f1_packets(path) -> Stream:
    """A file of F1 motion and lap data packets back to back, each's size from its header."""
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > 2 * MAX_SAMPLES * max(f[5] for f in f1_udp.FORMATS.values()):
            raise TelemetryError(path, f"size {size} bytes is more than {MAX_SAMPLES} packets of motion and lap data")
        buf = path.read_bytes()
    except OSError as exc:
        raise TelemetryError(path, f"cannot read: {exc.strerror}") from None
    out, at = [], 0
    only = "a file back to back holds motion and lap data packets only"
    while at < len(buf):
        where = f"packet {len(out) + 1} (byte {at})"
        try:
            size = f1_udp.packet_bytes(buf[at:at + 64])
        except ValueError as exc:
            raise TelemetryError(path, f"{where}: {exc} ({only})") from None
        if size is None:
            raise TelemetryError(path, f"{where}: not a motion or lap data packet ({only}; record other packets "
                                 "with hil capture)")
        if at + size > len(buf):
            raise TelemetryError(path, f"{where}: truncated, {len(buf) - at} of the {size} bytes of an F1 "
                                 f"{f1_udp.header(buf[at:at + 64])} packet of its id")
        out.append((0.0, buf[at:at + size]))   # the packets carry the game's session time
        at += size
    return f1_udp.decode(out, str(path))


class Game(NamedTuple):
    """How the bench reads one game."""

    decode: Callable            # (records, source) -> Stream
    port: int                   # the game's default UDP port
    read_packets: Callable | None   # (path) -> Stream of a file of packets back to back; None: no time in them
    client: bool = False        # the game sends only to a client that asks it (hello / bye below)


GAMES = {
    "codemasters": Game(_codemasters, codemasters.DEFAULT_PORT, codemasters.read_capture),
    f1_udp.NAME: Game(f1_udp.decode, f1_udp.DEFAULT_PORT, _f1_packets),
    beamng.NAME: Game(beamng.decode, beamng.DEFAULT_PORT, None),
    assetto_corsa.NAME: Game(assetto_corsa.decode, assetto_corsa.DEFAULT_PORT, assetto_corsa.read_packets, True),
    forza.NAME: Game(forza.decode, forza.DEFAULT_PORT, forza.read_packets),
}


def receive_game(game: str, port: int | None, seconds: float, what: str, stats: dict, say: Callable) -> list:
    """Receive ``game``'s datagrams for ``seconds``: listening on 127.0.0.1:``port`` (default the
    game's), or, for a game that sends only to a client, asking it at 127.0.0.1:``port`` from a
    port of the bench's own (and dismissing it after); ``say(text)`` once the socket is bound.
    OSError naming the port on failure."""
    from plc_emulator.net.udp import bound_udp_socket
    spec = GAMES[check_game(game)]
    port = port or spec.port
    if not spec.client:
        with bound_udp_socket("127.0.0.1", port, what, "udp:PORT (as the lap)") as sock:
            say(f"listening for {game} telemetry on udp://127.0.0.1:{port} for {seconds:g} s")
            return game_capture.receive(seconds, port, sock=sock, stats=stats)
    addr = ("127.0.0.1", port)
    with bound_udp_socket("127.0.0.1", 0, what, "udp:PORT (as the lap)") as sock:
        say(f"asking {game} at udp://127.0.0.1:{port} for telemetry, then listening for {seconds:g} s")
        try:
            return game_capture.receive(seconds, port, sock=sock, stats=stats,
                                        hello=lambda s: assetto_corsa.handshake(s, addr))
        finally:
            assetto_corsa.dismiss(sock, addr)


def looks_like_f1(path) -> bool:
    """Does the file start with an F1 motion or lap data packet header (its packetFormat and id)?"""
    try:
        with open(path, "rb") as fh:
            return f1_udp.packet_bytes(fh.read(64)) is not None
    except (OSError, ValueError):
        return False


def read_packets(path, game: str) -> Stream:
    """A file of ``game``'s packets back to back."""
    read = GAMES[check_game(game)].read_packets
    if read is None:
        raise TelemetryError(path, f"{game} packets carry no time stamp: record them with hil capture --game {game} "
                             "(a .hilcap keeps each one's arrival time)")
    return read(path)


def live(game: str, port: int | None, seconds: float, source: str = "") -> Stream:
    """Read ``game`` live on loopback for ``seconds`` (``receive_game``) and decode what came."""
    import sys
    stats: dict = {}
    try:
        records = receive_game(game, port, seconds, f"the {game} telemetry receiver", stats,
                               lambda text: print(f"hil: {text}", file=sys.stderr, flush=True))
    except OSError as exc:
        raise TelemetryError(source, str(exc)) from None
    port = port or GAMES[game].port
    if stats["full"]:
        raise TelemetryError(source, f"{len(records)} datagrams arrived in {seconds:g} s, more than a lap may have")
    if len(records) < 2:
        raise TelemetryError(source, f"fewer than 2 datagrams arrived on UDP port {port} in {seconds:g} s")
    return decode(game, records, source)
