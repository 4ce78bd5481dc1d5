"""Codemasters "extradata" telemetry: decode packets, derive specific force, angles and rates.

The derivation follows telemetry/CODEMASTERS_DERIVED_COLUMNS.txt: world re-mapped to Z up,
body axes from the right (11-13) and forward (14-16) vectors, f = dV/dt + (0,0,g) from world
velocity (8-10) by np.gradient at the game's own time stamps, ZYX Euler angles, body rates from
the derivatives of the body axes. Results are converted to the seed frame (telemetry.py).
"""
from __future__ import annotations

import socket
from pathlib import Path

import numpy as np

from hil.cueing.errors import TelemetryError
from hil.cueing.telemetry import Stream, sae_to_seed, sanitize_resample

FIELD_COUNTS = (66, 70)
DEFAULT_PORT = 20777
G0_MPS2 = 9.80665
TELEPORT_M = 50.0     # a position jump beyond speed*dt + this is a teleport


def _world(v: np.ndarray) -> np.ndarray:
    """Game world (y up) -> Z-up world: (X, Y, Z) = (x, -z, y)."""
    return np.stack([v[..., 0], -v[..., 2], v[..., 1]], axis=-1)


def decode_packets(buf: bytes, n_fields: int | None = None, source: str = "<bytes>") -> np.ndarray:
    """Decode concatenated little-endian float32 packets into an array (N, fields)."""
    if n_fields is None:
        fits = [n for n in FIELD_COUNTS if len(buf) % (4 * n) == 0 and len(buf)]
        if not fits:
            raise TelemetryError(source, f"size {len(buf)} bytes is not a whole number of 66- or "
                                 "70-field float32 packets")
        n_fields = fits[0]
        if len(fits) > 1:   # both fit: the record size whose run_time column increases wins
            a66 = np.frombuffer(buf, "<f4").reshape(-1, 66)[:, 0]
            n_fields = 66 if np.mean(np.diff(a66) >= 0) > 0.9 else 70
    if len(buf) % (4 * n_fields):
        raise TelemetryError(source, f"size {len(buf)} is not a multiple of {4 * n_fields} bytes")
    return np.frombuffer(buf, "<f4").reshape(-1, n_fields).astype(float)


def derive(samples: np.ndarray, source: str = "") -> Stream:
    """Derive a resampled Stream from decoded packets (N, >=36), rules of telemetry.sanitize_resample."""
    s = np.asarray(samples, float)
    counts = {"duplicates": 0}
    t = s[:, 0]
    # duplicate packets: identical time stamp and payload, or a stamp that does not increase
    keep = np.ones(len(t), bool)
    last = -np.inf
    breaks = np.zeros(len(t), bool)
    seen: set[bytes] = set()
    for k in range(len(t)):
        key = s[k].tobytes()
        if key in seen:           # the very same packet again (UDP duplicate), wherever it arrives
            keep[k] = False
            counts["duplicates"] += 1
            continue
        seen.add(key)
        if not np.isfinite(t[k]):
            continue
        if t[k] < last - 1.0:
            breaks[k] = True      # a reset: the game clock restarted
        elif t[k] <= last:
            keep[k] = False
            counts["duplicates"] += 1
            continue
        last = t[k]
    s, t, breaks = s[keep], t[keep], breaks[keep]
    pos, vel = _world(s[:, 4:7]), _world(s[:, 8:11])
    rt, fw = _world(s[:, 11:14]), _world(s[:, 14:17])
    # teleport: position jump that velocity cannot explain
    jump = np.linalg.norm(np.diff(pos, axis=0), axis=1)
    dt = np.diff(t)
    speed = np.linalg.norm(vel[:-1], axis=1)
    tele = np.concatenate([[False], np.nan_to_num(jump, nan=0.0) > speed * np.abs(dt) + TELEPORT_M])
    tele &= ~breaks
    counts["teleports"] = int(tele.sum())
    counts["resets"] = int(breaks.sum())
    breaks |= tele
    with np.errstate(all="ignore"):
        fw = fw / np.linalg.norm(fw, axis=1, keepdims=True)
        rt = rt - np.sum(rt * fw, axis=1, keepdims=True) * fw
        rt = rt / np.linalg.norm(rt, axis=1, keepdims=True)
        up = np.cross(rt, fw)
        down = -up
        seg = np.cumsum(breaks)
        dv = np.zeros_like(vel)
        dF, dR, dD = np.zeros_like(fw), np.zeros_like(rt), np.zeros_like(down)
        for sg in np.unique(seg):
            m = seg == sg
            if m.sum() < 2:
                continue
            tm = t[m]
            dv[m] = np.gradient(vel[m], tm, axis=0)
            dF[m] = np.gradient(fw[m], tm, axis=0)
            dR[m] = np.gradient(rt[m], tm, axis=0)
            dD[m] = np.gradient(down[m], tm, axis=0)
        f_world = dv + np.array([0.0, 0.0, G0_MPS2])
        f_sae = np.column_stack([np.sum(f_world * fw, 1), np.sum(f_world * rt, 1), np.sum(f_world * down, 1)])
        pitch = np.arcsin(np.clip(fw[:, 2], -1, 1))
        roll = np.arctan2(-rt[:, 2], up[:, 2])
        yaw = np.arctan2(fw[:, 0], fw[:, 1])
        rates = np.column_stack([np.sum(dR * down, 1), np.sum(dD * fw, 1), np.sum(dF * rt, 1)])
    f, ang, rts = sae_to_seed(f_sae, np.column_stack([roll, pitch, yaw]), rates)
    return sanitize_resample(t, f, ang, rts, source=source, counts=counts, breaks=breaks)


def read_npz(path) -> Stream:
    """Read a dr2_logger .npz log ('samples' (66|70, N)) into a Stream."""
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as z:
            if "samples" not in z.files:
                raise TelemetryError(path, f"missing key 'samples' (keys: {', '.join(z.files)})")
            a = np.asarray(z["samples"], float)
    except TelemetryError:
        raise
    except Exception as exc:   # zipfile/numpy errors on corrupt files
        raise TelemetryError(path, f"not a readable .npz: {exc}") from None
    if a.ndim != 2 or a.shape[0] < 17:
        raise TelemetryError(path, f"key 'samples' has shape {a.shape}, expected (66|70, N)")
    return derive(a.T, source=str(path))


def read_capture(path) -> Stream:
    """Read a raw capture file of concatenated float32 packets (66 or 70 fields) into a Stream."""
    path = Path(path)
    try:
        buf = path.read_bytes()
    except OSError as exc:
        raise TelemetryError(path, f"cannot read: {exc.strerror}") from None
    return derive(decode_packets(buf, source=str(path)), source=str(path))


def receive_udp(duration_s: float, port: int = DEFAULT_PORT, bind: str = "127.0.0.1",
                clock=None, sock: socket.socket | None = None) -> np.ndarray:
    """Collect live packets for duration_s (clock injected, monotonic seconds) -> array (N, fields)."""
    import time
    clock = clock or time.monotonic
    own = sock is None
    if own:
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sock.bind((bind, port))
    sock.settimeout(0.1)
    rows, end = [], clock() + duration_s
    try:
        while clock() < end:
            try:
                data = sock.recv(2048)
            except TimeoutError:
                continue
            if len(data) in (4 * n for n in FIELD_COUNTS):
                rows.append(np.frombuffer(data, "<f4").astype(float))
    finally:
        if own:
            sock.close()
    width = min((len(r) for r in rows), default=66)
    return np.array([r[:width] for r in rows]).reshape(-1, width)
