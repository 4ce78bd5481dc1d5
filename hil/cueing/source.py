"""Socket-free, deterministic frame generation: ramp-in from the 70 mm zero point, the lap, ramp-out.

The lock-step bench and the real-time sender both iterate `iter_frames` / `FrameSource`.
"""
from __future__ import annotations

import math

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from hil.errors import CueingError
from hil.cueing.frame import DEFAULT_LAYOUT, FrameLayout, load_layout
from hil.cueing.modes import STROKE_MAX, STROKE_MIN, CueingMode, CueResult
from hil.cueing.shipped_modes import cueing_mode
from hil.telemetry.stream import DT_S, Stream
from hil.telemetry.laps import load_lap
from hil import table_5_1 as T51

ZERO_POINT_MM = 70          # reference zero point (6.2, Fig 6-14)
RAMP_V_MPS = 0.5 * T51.VELOCITY_M_S          # half of Table 5-1's 0.2 m/s
RAMP_A_MPS2 = 0.5 * T51.ACCELERATION_M_S2    # half of Table 5-1's 2 m/s^2


@dataclass(frozen=True)
class Frame:
    """One 10 ms sample: time s, pose (heave m, roll, pitch rad), strokes (3 ints, mm), datagram, phase."""

    t_s: float
    pose: tuple
    strokes: tuple
    frame_bytes: bytes
    phase: str


def ramp_mm(start_mm, end_mm, v_mps: float = RAMP_V_MPS, a_mps2: float = RAMP_A_MPS2,
            dt_s: float = DT_S) -> np.ndarray:
    """Trapezoidal move of all strokes together (M,3) mm, each within v_mps and a_mps2; excludes start."""
    start, end = np.asarray(start_mm, float), np.asarray(end_mm, float)
    dist = float(np.max(np.abs(end - start))) / 1000.0
    if dist == 0.0:
        return np.zeros((0, 3))
    t_acc = v_mps / a_mps2
    if a_mps2 * t_acc**2 >= dist:          # triangle
        t_acc = np.sqrt(dist / a_mps2)
        total = 2 * t_acc
    else:
        total = 2 * t_acc + (dist - a_mps2 * t_acc**2) / v_mps
    n = int(np.ceil(total / dt_s - 1e-9))
    t = np.minimum(dt_s * np.arange(1, n + 1), total)
    vpk = a_mps2 * t_acc
    s = np.where(t < t_acc, 0.5 * a_mps2 * t**2,
                 np.where(t <= total - t_acc, 0.5 * vpk * t_acc + vpk * (t - t_acc),
                          dist - 0.5 * a_mps2 * (total - t) ** 2))
    frac = np.clip(s / dist, 0.0, 1.0)
    return start + frac[:, None] * (end - start)


class FrameSource:
    """Deterministic frames of one lap through one mode; iterate for Frame objects, or park() to stop."""

    def __init__(self, lap: str | Stream, mode: str | CueingMode = "appendix-d",
                 layout: FrameLayout | str = DEFAULT_LAYOUT, ramp: bool = True):
        self.stream = lap if isinstance(lap, Stream) else load_lap(lap)
        self.mode = cueing_mode(mode)
        if not self.mode.sendable:
            raise CueingError(f"mode {self.mode.name!r} drives six legs: "
                             "it cannot be sent to the 3-actuator rig")
        self.layout = layout if isinstance(layout, FrameLayout) else load_layout(layout)
        self.result: CueResult = self.mode.run(self.stream)
        # every lap frame's fields as Python values now: iterating (in real time) does no bulk work
        self._rows = list(zip(map(tuple, self.result.frame_strokes.tolist()), self.result.frame_pose.tolist(),
                              map(tuple, self.result.pose[:, :3].tolist())))
        self.ramp = ramp
        self.last_strokes = (ZERO_POINT_MM,) * 3

    def encode(self, strokes, pose_words=(0, 0, 0)) -> bytes:
        """Datagram for strokes (3 ints) and pose words (roll mrad, pitch mrad, heave mm), range-guarded."""
        s = [int(min(STROKE_MAX, max(STROKE_MIN, v))) if math.isfinite(v) else ZERO_POINT_MM for v in strokes]
        return self.layout.encode_strokes(s, pose_words)

    def _ramp_frames(self, start, end, t0: float, phase: str) -> Iterator[Frame]:
        pts = np.rint(ramp_mm(start, end)).astype(int)
        for k, p in enumerate(pts):
            strokes = tuple(int(v) for v in p)
            self.last_strokes = strokes
            yield Frame(t0 + DT_S * (k + 1), (0.0, 0.0, 0.0), strokes, self.encode(strokes), phase)

    def __iter__(self) -> Iterator[Frame]:
        r = self.result
        t = 0.0
        if self.ramp:
            for fr in self._ramp_frames((ZERO_POINT_MM,) * 3, r.frame_strokes[0], -DT_S, "ramp-in"):
                t = fr.t_s
                yield fr
            t += DT_S
        for k, (strokes, words, pose) in enumerate(self._rows):
            self.last_strokes = strokes
            yield Frame(t + DT_S * k, pose, strokes, self.encode(strokes, words), "lap")
        t += DT_S * len(self._rows)
        if self.ramp:
            yield from self._ramp_frames(self.last_strokes, (ZERO_POINT_MM,) * 3, t - DT_S, "ramp-out")

    def park(self, t0_s: float = 0.0) -> Iterator[Frame]:
        """Frames that ramp from the last strokes yielded back to the 70 mm zero point (Ctrl-C)."""
        yield from self._ramp_frames(self.last_strokes, (ZERO_POINT_MM,) * 3, t0_s, "park")


def iter_frames(lap: str | Stream, mode: str = "appendix-d", layout: FrameLayout | str = DEFAULT_LAYOUT,
                ramp: bool = True) -> Iterator[tuple[float, tuple, tuple, bytes]]:
    """Yield (t_s, pose (heave m, roll rad, pitch rad), strokes (3 ints mm), frame_bytes) per 10 ms."""
    for fr in FrameSource(lap, mode, layout, ramp):
        yield fr.t_s, fr.pose, fr.strokes, fr.frame_bytes
