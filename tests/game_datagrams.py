"""Datagrams of each game the bench reads, built from the formats' layouts as docs/game_formats.md gives
them (typed here again, not taken from the readers), for a known motion (the game-reader tests).

The offsets are the documents'; the senses are too where a source states them. Where none does
(Forza's Yaw, Pitch and Roll; Assetto Corsa's lateral accG, one empirical source), the builders take
the same inferred sense as the readers, so the sign tests cannot catch that inference being wrong:
only a logged turn of the real game can (docs/game_formats.md)."""
from __future__ import annotations

import socket
import struct
import threading
import time

import numpy as np

RATE_HZ = 60.0
G = 9.80665

#: F1 (docs/game_formats.md Part 2, 2.1 and 2.2): year -> header bytes, packetId offset, sessionTime
#: offset, playerCarIndex offset, cars, player-only tail bytes after the car array
F1_LAYOUT = {2018: (21, 3, 12, 20, 20, 120), 2019: (23, 5, 14, 22, 20, 120), 2020: (24, 5, 14, 22, 22, 120),
             2021: (24, 5, 14, 22, 22, 120), 2022: (24, 5, 14, 22, 22, 120), 2023: (29, 6, 15, 27, 22, 0),
             2024: (29, 6, 15, 27, 22, 0)}
#: F1 lap data (Part 2, 2.3): year -> bytes per car, currentLapTime (offset, code, unit s), lapDistance
#: offset, trailing bytes after the car array
F1_LAP = {2018: (41, 4, "f", 1.0, 20, 0), 2019: (41, 4, "f", 1.0, 20, 0), 2020: (53, 4, "f", 1.0, 32, 0),
          2021: (43, 4, "I", 1e-3, 12, 0), 2022: (43, 4, "I", 1e-3, 12, 2), 2023: (50, 4, "I", 1e-3, 18, 2),
          2024: (57, 4, "I", 1e-3, 20, 2)}


def motion(kind: str, seconds: float = 4.0):
    """(t, speed [m/s], heading psi [rad, + to the left], slope theta [rad, + nose down], bank phi
    [rad, + right side down]) of one manoeuvre."""
    t = np.arange(0.0, seconds, 1.0 / RATE_HZ)
    zero = 0.0 * t
    if kind == "accelerate":             # 2 m/s^2 straight ahead from 10 m/s
        return t, 10.0 + 2.0 * t, zero, zero, zero
    if kind == "left":                   # 20 m/s, yaw rate 0.5 rad/s to the left: 10 m/s^2 to the left
        return t, 20.0 + zero, 0.5 * t, zero, zero
    if kind == "brake-downhill":         # 3 m/s^2 braking from 25 m/s, 0.1 rad nose down
        return t, 25.0 - 3.0 * t, zero, 0.1 + zero, zero
    if kind == "bank":                   # 15 m/s straight on a road banked 0.1 rad right side down
        return t, 15.0 + zero, zero, zero, 0.1 + zero
    raise ValueError(kind)


def drive(kinds):
    """Manoeuvres one after the other: time and heading run on (speeds and slopes jump as given)."""
    kinds = (kinds,) if isinstance(kinds, str) else tuple(kinds)
    parts, t0, psi0 = [], 0.0, 0.0
    for kind in kinds:
        t, speed, psi, theta, phi = motion(kind)
        parts.append((t0 + t, speed, psi0 + psi, theta, phi))
        t0, psi0 = t0 + t[-1] + 1.0 / RATE_HZ, psi0 + psi[-1]
    return tuple(np.concatenate([p[i] for p in parts]) for i in range(5))


def _world_y_up(speed, psi, theta, phi):
    """Codemasters / F1 world (y up, right = forward x up on a level car): forward, right, velocity,
    position."""
    fwd = np.column_stack([np.sin(psi) * np.cos(theta), -np.sin(theta), np.cos(psi) * np.cos(theta)])
    right0 = np.cross(fwd, [0.0, 1.0, 0.0])
    right0 /= np.linalg.norm(right0, axis=1, keepdims=True)
    up0 = np.cross(right0, fwd)
    right = np.cos(phi)[:, None] * right0 - np.sin(phi)[:, None] * up0       # right side down: right tilts down
    vel = fwd * speed[:, None]
    pos = np.cumsum(vel, axis=0) / RATE_HZ
    return fwd, right, vel, pos


def f1_packets(kinds, fmt: int = 2022, player: int = 3, lap_data: bool = False) -> list[tuple[float, bytes]]:
    """F1 motion packets of the manoeuvres; with ``lap_data``, each followed by its frame's lap data
    packet (lap time 30 s + t, lap distance 500 m + the distance driven, as the Codemasters builder)."""
    t, speed, psi, theta, phi = drive(kinds)
    fwd, right, vel, pos = _world_y_up(speed, psi, theta, phi)
    head, pid_at, time_at, player_at, cars, tail = F1_LAYOUT[fmt]
    car, time_off, code, unit, dist_off, trail = F1_LAP[fmt]
    out = []
    for k in range(t.size):
        buf = bytearray(head + 60 * cars + tail)
        struct.pack_into("<H", buf, 0, fmt)
        buf[pid_at] = 0                                  # the motion packet
        struct.pack_into("<f", buf, time_at, 100.0 + t[k])
        buf[player_at] = player
        struct.pack_into("<3f3f3h3h", buf, head + 60 * player, *pos[k], *vel[k],
                         *np.rint(fwd[k] * 32767).astype(int), *np.rint(right[k] * 32767).astype(int))
        out.append((t[k], bytes(buf)))
        if lap_data:
            lap = bytearray(buf[:head]) + bytearray(car * cars + trail)
            lap[pid_at] = 2
            value = (30.0 + t[k]) / unit
            struct.pack_into("<" + code, lap, head + car * player + time_off, value if code == "f" else round(value))
            struct.pack_into("<f", lap, head + car * player + dist_off, 500.0 + np.sum(speed[:k]) / RATE_HZ)
            out.append((t[k], bytes(lap)))
    return out


def f1_laps(kinds) -> list[tuple[float, bytes]]:
    """F1 2022 motion and lap data packets."""
    return f1_packets(kinds, lap_data=True)


def codemasters_packets(kinds) -> list[tuple[float, bytes]]:
    t, speed, psi, theta, phi = drive(kinds)
    fwd, right, vel, pos = _world_y_up(speed, psi, theta, phi)
    out = []
    for k in range(t.size):
        row = np.zeros(66, np.float32)
        row[0], row[4:7], row[7], row[8:11], row[11:14], row[14:17] = t[k], pos[k], speed[k], vel[k], right[k], fwd[k]
        row[1], row[2] = 30.0 + t[k], 500.0 + np.sum(speed[:k]) / RATE_HZ            # lap time, lap distance
        out.append((t[k], row.tobytes()))
    return out


def beamng_packets(kinds) -> list[tuple[float, bytes]]:
    """BeamNG MotionSim, 88 bytes: b"BNG1" and 21 float32: world position and velocity (z up), the
    acceleration in the vehicle frame (x right, y forward, z up) without gravity, the up vector, roll
    (+ right side down), pitch (+ nose up), yaw (heading, + clockwise from +y), then rates and
    angular accelerations."""
    t, speed, psi, theta, phi = drive(kinds)
    dv = np.gradient(speed, t)
    heading = -psi                                    # a left turn: the heading runs counter-clockwise
    fwd = np.column_stack([np.sin(heading) * np.cos(theta), np.cos(heading) * np.cos(theta), -np.sin(theta)])
    vel = fwd * speed[:, None]
    pos = np.cumsum(vel, axis=0) / RATE_HZ
    lateral = -speed * np.gradient(psi, t)            # to the right: minus the centripetal to the left
    out = []
    for k in range(t.size):
        v = [*pos[k], *vel[k], lateral[k], dv[k], 0.0, 0.0, 0.0, 1.0, phi[k], -theta[k], heading[k],
             0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        out.append((t[k], struct.pack("<4s21f", b"BNG1", *v)))
    return out


def ac_packets(kinds, lap_ms: int = 61_000, laps: int = 2, last_ms: int = 95_000) -> list[tuple[float, bytes]]:
    """Assetto Corsa RTCarInfo, 328 bytes (docs/game_formats.md Part 1, 1.4): 'a' at 0, int32 size 328
    at 4, speed km/h, mph, m/s (float32 at 8/12/16), accG vertical, horizontal (+ to the left) and
    frontal (float32 at 28/32/36, g, without gravity), lapTime, lastLap (int32 ms at 40/44), lapCount
    (int32 at 52), carCoordinates (3 float32 at 316, world, Y up). The lap time starts at ``lap_ms``
    into lap ``laps``; the last lap took ``last_ms``."""
    t, speed, psi, theta, phi = drive(kinds)
    dv = np.gradient(speed, t)
    fwd = np.column_stack([np.sin(psi) * np.cos(theta), -np.sin(theta), np.cos(psi) * np.cos(theta)])
    pos = np.cumsum(fwd * speed[:, None], axis=0) / RATE_HZ
    left = speed * np.gradient(psi, t)
    out = []
    for k in range(t.size):
        buf = bytearray(328)
        buf[0] = ord("a")
        struct.pack_into("<i3f", buf, 4, 328, speed[k] * 3.6, speed[k] / 0.44704, speed[k])
        struct.pack_into("<3f", buf, 28, 0.0, left[k] / G, dv[k] / G)
        struct.pack_into("<4i", buf, 40, lap_ms + int(round(t[k] * 1000)), last_ms, 90_000, laps)
        struct.pack_into("<3f", buf, 316, *pos[k])
        out.append((t[k], bytes(buf)))
    return out


#: Forza Data Out sizes (docs/game_formats.md Part 2, 1.1 and 1.2) -> offset of PositionX (None: Sled)
FORZA_POSITION = {232: None, 311: 232, 324: 244, 331: 232}


def forza_packets(kinds, size: int = 324) -> list[tuple[float, bytes]]:
    """Forza Data Out: IsRaceOn (s32 at 0), TimestampMS (u32 at 4), acceleration and velocity in the
    car's frame (X right, Y up, Z forward; without gravity; f32 at 20 and 32), angular velocity (44),
    Yaw, Pitch, Roll (f32 at 56; the senses taken as Direct3D's: + pitch nose down, + roll right side
    up, + yaw to the right); a Dash packet's PositionX/Y/Z and Speed (f32) where FORZA_POSITION says."""
    t, speed, psi, theta, phi = drive(kinds)
    dv = np.gradient(speed, t)
    rate = np.gradient(psi, t)
    heading = -psi
    world = np.column_stack([np.sin(heading), 0.0 * t, np.cos(heading)]) * speed[:, None]
    pos = np.cumsum(world, axis=0) / RATE_HZ
    out = []
    for k in range(t.size):
        buf = bytearray(size)
        struct.pack_into("<iI", buf, 0, 1, 5_000_000 + int(round(t[k] * 1000)))
        struct.pack_into("<3f3f3f3f", buf, 20, -speed[k] * rate[k], 0.0, dv[k], 0.0, 0.0, speed[k],
                         0.0, -rate[k], 0.0, heading[k], theta[k], -phi[k])
        if FORZA_POSITION[size] is not None:       # and DistanceTraveled, CurrentLap 48 and 60 bytes on
            struct.pack_into("<4f", buf, FORZA_POSITION[size], *pos[k], speed[k])
            struct.pack_into("<f", buf, FORZA_POSITION[size] + 48, 500.0 + np.sum(speed[:k]) / RATE_HZ)
            struct.pack_into("<f", buf, FORZA_POSITION[size] + 60, 30.0 + t[k])
        out.append((t[k], bytes(buf)))
    return out


BUILDERS = {"codemasters": codemasters_packets, "f1": f1_laps, "beamng": beamng_packets, "ac": ac_packets,
            "forza": forza_packets}


class AssettoCorsaGame(threading.Thread):
    """A game on loopback that speaks Assetto Corsa's session: it answers a HANDSHAKE with a 408-byte
    response, streams its packets to whoever SUBSCRIBEs, stops on DISMISS; it keeps the operations seen."""

    def __init__(self, packets, gap_s: float = 0.002):
        super().__init__(daemon=True)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(60.0)
        self.port, self.packets, self.ops, self.gap_s = self.sock.getsockname()[1], packets, [], gap_s

    def run(self):
        with self.sock:
            while 3 not in self.ops:
                data, peer = self.sock.recvfrom(64)
                self.ops.append(struct.unpack("<iii", data)[2])
                if self.ops[-1] == 0:
                    self.sock.sendto(bytes(408), peer)
                elif self.ops[-1] == 1:                # on an absolute schedule: a late sleep does not add up
                    t0 = time.monotonic()
                    for k, (_, d) in enumerate(self.packets):
                        self.sock.sendto(d, peer)
                        time.sleep(max(0.0, t0 + (k + 1) * self.gap_s - time.monotonic()))
