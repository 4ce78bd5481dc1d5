"""F1 2018..F1 24 UDP motion packets (issue 27): the player's car, derived as the Codemasters extradata is.

Layouts (docs/game_formats.md, Part 2 section 2, with sources): every packet starts with a header
whose ``packetFormat`` (uint16 at byte 0, the year) says where the rest is; the motion packet
(``packetId`` 0) carries one 60-byte CarMotionData per car and the header's ``playerCarIndex``
says which is the player's. Used per car: worldPosition (3 float32, m), worldVelocity (3 float32,
m/s), worldForwardDir and worldRightDir (3 int16 each, unit vector x 32767), in the game's world
frame: y up, right = forward x up (a real F1 22 packet of a car on the grid: forward +z, right -x;
DiRT Rally 2.0's extradata, which the bench derives from the same way, has the same rule: the
mean of right . (forward x up) over the recorded DR2 run is 0.997).

Not used, on purpose: the packet's g-forces and yaw / pitch / roll, whose signs no public source
states (docs/game_formats.md): the specific force, the angles and the body rates come from the
world velocity and the two body vectors at the header's session time, by
hil.telemetry.codemasters.derive, with its rules for duplicates (a paused game repeats its
session time), resets (time running back: a restart, a flashback) and teleports.

The lap data packet (``packetId`` 2, one LapData per car, docs/game_formats.md 2.3) gives the
player's current lap time and lap distance (``Stream.travel``): a motion packet takes the values of
the lap data packet of its own frame (the same session time, whichever of the two arrived first),
else holds the last one read; the count of lap data packets read is ``lap_data``. A game whose lap
data is switched off (or a file of motion packets alone) leaves both NaN.

Datagrams of the other packet ids are skipped and counted (``other_packets``); a datagram too short
for its header, of an unknown packetFormat, of the wrong size for its year's motion or lap data
packet, or naming a player car beyond the array, is rejected and counted (``rejected``); a lap with
no motion packet is an error.
"""
from __future__ import annotations

import struct

import numpy as np

from hil.errors import TelemetryError
from hil.telemetry import codemasters
from hil.telemetry.datagrams import parsed
from hil.telemetry.stream import Stream

NAME = "f1"
DEFAULT_PORT = 20777
CAR_BYTES = 60
#: packetFormat -> (header bytes, packetId offset, sessionTime offset, playerCarIndex offset, cars,
#: motion packet bytes)
FORMATS = {
    2018: (21, 3, 12, 20, 20, 1341),
    2019: (23, 5, 14, 22, 20, 1343),
    2020: (24, 5, 14, 22, 22, 1464),
    2021: (24, 5, 14, 22, 22, 1464),
    2022: (24, 5, 14, 22, 22, 1464),
    2023: (29, 6, 15, 27, 22, 1349),
    2024: (29, 6, 15, 27, 22, 1349),
}
MOTION_ID = 0
LAP_ID = 2
#: packetFormat -> (lap data packet bytes, bytes per car, currentLapTime offset in the car's record,
#: its struct code, its unit in s, lapDistance offset); 2018..2020 send the lap time as float32 s,
#: 2021 on as uint32 ms (docs/game_formats.md 2.3)
LAPS = {
    2018: (841, 41, 4, "f", 1.0, 20),
    2019: (843, 41, 4, "f", 1.0, 20),
    2020: (1190, 53, 4, "f", 1.0, 32),
    2021: (970, 43, 4, "I", 1e-3, 12),
    2022: (972, 43, 4, "I", 1e-3, 12),
    2023: (1131, 50, 4, "I", 1e-3, 18),
    2024: (1285, 57, 4, "I", 1e-3, 20),
}
_CAR = struct.Struct("<3f3f3h3h")
#: the extradata columns hil.telemetry.codemasters.derive reads: 0 time, 1 lap time, 2 lap distance,
#: 4..6 position, 7 speed, 8..10 velocity, 11..13 right, 14..16 forward (world, y up)
ROW = 17


def header(data: bytes) -> int:
    """The packetFormat of a datagram that starts with a whole F1 2018..2024 header; ValueError (with
    the reason) for one that does not."""
    if len(data) < 2:
        raise ValueError(f"{len(data)} bytes: shorter than a packet header")
    fmt = struct.unpack_from("<H", data, 0)[0]
    if fmt not in FORMATS:
        raise ValueError(f"packetFormat {fmt}: not an F1 2018..2024 packet")
    if len(data) < FORMATS[fmt][0]:
        raise ValueError(f"{len(data)} bytes: shorter than the {fmt} header ({FORMATS[fmt][0]} bytes)")
    return fmt


def packet_bytes(data: bytes) -> int | None:
    """The size a datagram starting with this F1 header must have: its year's motion or lap data
    packet's, None for another packet id; ValueError as ``header``."""
    fmt = header(data)
    pid = data[FORMATS[fmt][1]]
    return FORMATS[fmt][5] if pid == MOTION_ID else LAPS[fmt][0] if pid == LAP_ID else None


def _player(data: bytes, fmt: int, size: int, what: str) -> int:
    if len(data) != size:
        raise ValueError(f"a {len(data)}-byte {what} packet: F1 {fmt}'s is {size} bytes")
    player, cars = data[FORMATS[fmt][3]], FORMATS[fmt][4]
    if player >= cars:
        raise ValueError(f"playerCarIndex {player}: beyond the {cars} cars of F1 {fmt}")
    return player


def packet(data: bytes) -> tuple[str, np.ndarray] | None:
    """``("motion", row)``: the player's car of a motion packet as an extradata row (lap time and
    distance NaN); ``("lap", [session time, lap time s, lap distance m])`` of a lap data packet; None
    for a datagram of another packet id; ValueError (with the reason) for a broken one."""
    fmt = header(data)
    head, pid_at, time_at, player_at, cars, motion = FORMATS[fmt]
    t = struct.unpack_from("<f", data, time_at)[0]
    if data[pid_at] == LAP_ID:
        size, car, time_off, code, unit, dist_off = LAPS[fmt]
        at = head + car * _player(data, fmt, size, "lap data")
        lap = struct.unpack_from("<" + code, data, at + time_off)[0] * unit
        return "lap", np.array([t, lap, struct.unpack_from("<f", data, at + dist_off)[0]])
    if data[pid_at] != MOTION_ID:
        return None
    v = _CAR.unpack_from(data, head + CAR_BYTES * _player(data, fmt, motion, "motion"))
    pos, vel = np.array(v[0:3]), np.array(v[3:6])
    fwd, right = np.array(v[6:9]) / 32767.0, np.array(v[9:12]) / 32767.0
    row = np.full(ROW, np.nan)
    row[0] = t
    row[4:7], row[7], row[8:11], row[11:14], row[14:17] = pos, np.linalg.norm(vel), vel, right, fwd
    return "motion", row


def _with_lap_data(kept: list) -> list[np.ndarray]:
    """The motion rows in arrival order, each with the lap time and distance of its frame's lap data
    packet, else of the last one before it (module docstring)."""
    rows: list[np.ndarray] = []
    lap = None
    for _, (kind, value), _ in kept:
        if kind == "lap":
            lap = value
            if rows and rows[-1][0] == lap[0]:
                rows[-1][1:3] = lap[1:3]
            continue
        if lap is not None:
            value[1:3] = lap[1:3]
        rows.append(value)
    return rows


def decode(records, source: str = "") -> Stream:
    """A Stream from (arrival time, datagram) records (the arrival times are not used: the packets
    carry the game's session time)."""
    counts: dict = {}
    kept, first_bad = parsed(records, packet, counts)
    counts["lap_data"] = sum(kind == "lap" for _, (kind, _), _ in kept)
    rows = _with_lap_data(kept)
    if not rows:
        raise TelemetryError(source, "no F1 motion packet" + (f" (first rejected: {first_bad})" if first_bad else ""))
    stream = codemasters.derive(np.array(rows), source=source)
    stream.counts.update(counts)
    return stream
