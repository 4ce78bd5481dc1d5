"""A recorded trace of a rig: time, the strokes commanded to each axis, and where each axis was.

Two formats (issue 21): a CSV with a header naming its columns, ``t_s``, ``a1.stroke_cmd_mm``,
``a1.actual_mm`` and the same for axes 2 and 3 (the channel names a `hil bench` / `hil lap` /
`hil step-test` recording uses; other columns are ignored), or such a recording itself
(recording.npz, from the lap start its report.json names). Time in s, strokes in mm from the
retracted stop. Each trace is checked: time strictly increasing and finite, every stroke finite
and inside the 0..250 mm stroke, at most ``MAX_S`` seconds and ``MAX_ROWS`` rows; a bad one is a
one-line error naming the file, the line and the column.
"""
from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from plc_emulator.input_error import InputError

AXES = (1, 2, 3)
TIME = "t_s"
COLUMNS = tuple(f"a{k}.{q}" for k in AXES for q in ("stroke_cmd_mm", "actual_mm"))
STROKE_MM = (0.0, 250.0)
MAX_S = 1800.0
MAX_ROWS = 400_000
MAX_BYTES = 64 * 1024 * 1024


class TraceError(InputError):
    """A trace that cannot be used; the message names the file (and line, column)."""


@dataclass(frozen=True)
class Trace:
    """One trace: time from its start [s], commanded and actual strokes (rows, 3) [mm]."""

    path: str
    t_s: np.ndarray
    cmd_mm: np.ndarray
    actual_mm: np.ndarray

    @property
    def name(self) -> str:
        return Path(self.path).name

    @property
    def duration_s(self) -> float:
        return float(self.t_s[-1] - self.t_s[0])


def _check(path: str, t: np.ndarray, cols: dict[str, np.ndarray], lines) -> Trace:
    """``lines``: the file line of each row (a CSV), or the first row's number (a recording)."""
    line = (lambda i: int(lines[i])) if isinstance(lines, np.ndarray) else (lambda i: lines + int(i))  # noqa: E731
    if t.size < 2:
        raise TraceError(f"{path}: needs at least two rows")
    if t.size > MAX_ROWS:
        raise TraceError(f"{path}: {t.size} rows, more than the {MAX_ROWS} a trace may have")
    bad = np.flatnonzero(~np.isfinite(t))
    if bad.size:
        raise TraceError(f"{path}:{line(bad[0])}: column {TIME!r}: not a finite time")
    back = np.flatnonzero(np.diff(t) <= 0.0)
    if back.size:
        raise TraceError(f"{path}:{line(back[0] + 1)}: column {TIME!r}: time does not increase")
    if t[-1] - t[0] > MAX_S:
        raise TraceError(f"{path}: {t[-1] - t[0]:.0f} s long, more than the {MAX_S:.0f} s a trace may be")
    lo, hi = STROKE_MM
    for name, v in cols.items():
        bad = np.flatnonzero(~np.isfinite(v) | (v < lo) | (v > hi))
        if bad.size:
            raise TraceError(f"{path}:{line(bad[0])}: column {name!r}: {v[bad[0]]!r} is not a stroke in "
                             f"{lo:g}..{hi:g} mm")
    cmd = np.column_stack([cols[f"a{k}.stroke_cmd_mm"] for k in AXES])
    act = np.column_stack([cols[f"a{k}.actual_mm"] for k in AXES])
    return Trace(path, t - t[0], cmd, act)


def _csv(path: str) -> Trace:
    try:
        size = Path(path).stat().st_size
    except OSError as exc:
        raise TraceError(f"{path}: cannot read: {exc.strerror or exc}") from None
    if size > MAX_BYTES:
        raise TraceError(f"{path}: larger than {MAX_BYTES} bytes, the limit for a trace")
    header, idx, data, lines = None, {}, {}, []
    try:
        with open(path, newline="", encoding="utf-8") as f:
            for n, line in enumerate(f, start=1):
                if not line.strip() or line.lstrip().startswith("#"):
                    continue               # blank lines and comments, counted in the line numbers
                row = next(csv.reader([line]))
                if header is None:
                    header = [h.strip() for h in row]
                    missing = [c for c in (TIME, *COLUMNS) if c not in header]
                    if missing:
                        raise TraceError(f"{path}: header: no column {missing[0]!r} (a trace needs {TIME} and "
                                         f"a{{1,2,3}}.stroke_cmd_mm / .actual_mm)")
                    idx = {c: header.index(c) for c in (TIME, *COLUMNS)}
                    data = {c: [] for c in idx}
                    continue
                if len(lines) >= MAX_ROWS:
                    raise TraceError(f"{path}: more than {MAX_ROWS} rows, the most a trace may have")
                lines.append(n)
                for c, i in idx.items():
                    try:
                        data[c].append(float(row[i]))
                    except (IndexError, ValueError):
                        raise TraceError(f"{path}:{n}: column {c!r}: not a number") from None
    except UnicodeDecodeError:
        raise TraceError(f"{path}: not UTF-8 text") from None
    if header is None:
        raise TraceError(f"{path}: empty: no header")
    cols = {c: np.asarray(v, dtype=float) for c, v in data.items()}
    return _check(path, cols.pop(TIME), cols, np.asarray(lines, dtype=int))


def _npz(path: str) -> Trace:
    """A recording from its first lap frame on (the lap start is in the report.json beside it: the
    rows before are the rig's start-up, which a replay does itself)."""
    import json
    from hil.bench.recorder import Recorder, RecordingError
    try:
        rec = Recorder.load(path)
    except RecordingError as exc:
        raise TraceError(str(exc)) from None
    missing = [c for c in COLUMNS if c not in rec.channels]
    if missing:
        raise TraceError(f"{path}: no channel {missing[0]!r} in the recording")
    report = Path(path).with_name("report.json")
    try:
        start = float(json.loads(report.read_text())["metadata"]["lap_start_s"])
    except (OSError, ValueError, KeyError, TypeError):
        raise TraceError(f"{path}: no report.json with metadata.lap_start_s beside it: where the lap starts "
                         "in the recording is not known") from None
    t = np.asarray(rec.t, dtype=float)
    keep = t >= start
    first = int(np.argmax(keep)) + 1
    return _check(path, t[keep], {c: np.asarray(rec[c], dtype=float)[keep] for c in COLUMNS}, first)


def load_trace(path: str | Path) -> Trace:
    """Read and check one trace (.csv or a recording .npz)."""
    path = str(path)
    if not Path(path).is_file():
        raise TraceError(f"{path}: no such file")
    return _npz(path) if path.endswith(".npz") else _csv(path)


def write_trace_csv(path: str | Path, t_s, cmd_mm, actual_mm) -> Path:
    """Write a trace CSV (the format load_trace reads)."""
    path = Path(path)
    cmd, act = np.asarray(cmd_mm, float), np.asarray(actual_mm, float)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow([TIME, *COLUMNS])
        for i, t in enumerate(np.asarray(t_s, float)):
            w.writerow([repr(float(t))] + [repr(float(x)) for k in range(3) for x in (cmd[i, k], act[i, k])])
    return path
