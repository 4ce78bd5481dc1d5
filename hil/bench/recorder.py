"""Run recorder: every bench signal as a float64 column on one time base (the control cycle).

Rows are appended once per control tick into a preallocated buffer that grows by doubling; the
buffer is column-major (one contiguous row of the array per channel), so reading a channel is a
contiguous view and a whole run's columns (:meth:`Recorder.extend_columns`) are copied in without a
rows x channels temporary. ``save`` writes one compressed
``.npz`` per run (one array per channel plus a JSON ``__meta__`` entry with units, channel order
and run metadata); ``Recorder.load`` restores the same channels bit for bit.
"""
from __future__ import annotations

import json
import math
import re
import zipfile
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

#: key of the JSON metadata entry inside the saved .npz
META_KEY = "__meta__"
#: zlib level of recording.npz: 1 writes a 200 s lap's 15 MB in about 0.5 s, numpy's default (6) in
#: about 0.9 s for 4 % less (measured on the DR2 3-DOF lap); the arrays are the same either way
NPZ_COMPRESSLEVEL = 1
#: format tag stored in the metadata, checked on load
FORMAT = "hil-recording/1"
#: the default time channel (simulated seconds)
TIME_CHANNEL = "t_s"

_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_.\-]*$")


class RecordingError(ValueError):
    """Bad recorder input: unknown or missing channel, wrong row length, non-finite or non-increasing time."""


def actuator_channels(k: int) -> dict[str, str]:
    """The per-actuator channel names and units of the bench convention for actuator ``k`` (1..3)."""
    p = f"a{k}."
    return {
        p + "stroke_cmd_mm": "mm", p + "frame_byte": "1", p + "setpoint_word": "0.01 mm",
        p + "nominal_mm": "mm", p + "actual_mm": "mm", p + "p1_bar": "bar", p + "p2_bar": "bar",
        p + "scon": "1", p + "spos": "1",
    }


def bench_channels(n_actuators: int = 3, extra: Mapping[str, str] | None = None) -> dict[str, str]:
    """The standard bench channels (time, per-actuator, pose, PLC counters) plus ``extra`` name -> units."""
    ch: dict[str, str] = {TIME_CHANNEL: "s"}
    for k in range(1, n_actuators + 1):
        ch.update(actuator_channels(k))
    ch.update({"pose.roll_rad": "rad", "pose.pitch_rad": "rad", "pose.heave_m": "m",
               "plc.frames_received": "1", "plc.frames_refused": "1"})
    if extra:
        ch.update(extra)
    return ch


class Recorder:
    """Column store of named channels sampled on one time base; append one row per control tick."""

    def __init__(self, channels: Mapping[str, str], *, time_channel: str = TIME_CHANNEL,
                 capacity: int = 4096, metadata: Mapping[str, Any] | None = None) -> None:
        """Declare ``channels`` (name -> units string) up front; ``time_channel`` (s) must be among them."""
        if not channels:
            raise RecordingError("a recorder needs at least one channel")
        for name, units in channels.items():
            if not isinstance(name, str) or not _NAME.match(name) or name.startswith("__"):
                raise RecordingError(f"bad channel name {name!r}: use letters, digits, '_', '.', '-'")
            if not isinstance(units, str):
                raise RecordingError(f"channel {name!r}: units must be a string, got {units!r}")
        if time_channel not in channels:
            raise RecordingError(f"time channel {time_channel!r} is not among the declared channels")
        self._names: tuple[str, ...] = tuple(channels)
        self._units: dict[str, str] = dict(channels)
        self._index: dict[str, int] = {n: i for i, n in enumerate(self._names)}
        self.time_channel = time_channel
        self._ti = self._index[time_channel]
        self._buf = np.empty((len(self._names), max(int(capacity), 16)), dtype=np.float64)   # channels x rows
        self._n = 0
        self._last_t = -math.inf
        self._held: np.ndarray | None = None
        self.metadata: dict[str, Any] = dict(metadata or {})

    # -- declaration ------------------------------------------------------------------------
    @property
    def channels(self) -> tuple[str, ...]:
        """Channel names in declaration (= row) order."""
        return self._names

    @property
    def units(self) -> dict[str, str]:
        """Channel name -> units string."""
        return dict(self._units)

    def index(self, name: str) -> int:
        """Row position of channel ``name``, for filling rows built with ``new_row``."""
        try:
            return self._index[name]
        except KeyError:
            raise RecordingError(f"unknown channel {name!r}") from None

    def new_row(self) -> np.ndarray:
        """A NaN-filled float64 row of the right length, to fill by ``index`` and pass to ``append``."""
        return np.full(len(self._names), np.nan)

    # -- appending --------------------------------------------------------------------------
    def _grow(self, need: int) -> None:
        cap = self._buf.shape[1]
        while cap < need:
            cap *= 2
        if cap != self._buf.shape[1]:
            new = np.empty((self._buf.shape[0], cap), dtype=np.float64)
            new[:, : self._n] = self._buf[:, : self._n]
            self._buf = new

    def _check_t(self, t: float) -> None:
        if not math.isfinite(t):
            raise RecordingError(f"channel {self.time_channel!r}: time {t!r} is not finite (row {self._n})")
        if t <= self._last_t:
            raise RecordingError(f"channel {self.time_channel!r}: time {t!r} does not increase "
                                 f"(previous {self._last_t!r}, row {self._n})")

    def append(self, row: Sequence[float] | np.ndarray) -> None:
        """Append one row of values in channel order (units as declared)."""
        n = len(self._names)
        if len(row) != n:
            if len(row) < n:
                raise RecordingError(f"row has {len(row)} values, expected {n}: "
                                     f"missing channel {self._names[len(row)]!r} and after")
            raise RecordingError(f"row has {len(row)} values, expected {n}: no channel for value "
                                 f"{len(row)} (last channel is {self._names[-1]!r})")
        t = row[self._ti]
        try:
            t = float(t)
        except (TypeError, ValueError):
            raise RecordingError(f"channel {self.time_channel!r}: time {t!r} is not a number") from None
        self._check_t(t)
        if self._n >= self._buf.shape[1]:
            self._grow(self._n + 1)
        try:
            self._buf[:, self._n] = row
        except (TypeError, ValueError):
            for i, v in enumerate(row):
                try:
                    float(v)
                except (TypeError, ValueError):
                    raise RecordingError(f"channel {self._names[i]!r}: value {v!r} is not a number") from None
            raise
        self._n += 1
        self._last_t = t

    def append_dict(self, values: Mapping[str, float], *, hold: bool = False) -> None:
        """Append a row as name -> value; ``hold``: a missing channel repeats its last value (or NaN)."""
        if hold:
            row = self._held.copy() if self._held is not None else self.new_row()
        else:
            row = np.empty(len(self._names))
            missing = [n for n in self._names if n not in values]
            if missing:
                raise RecordingError(f"missing channel {missing[0]!r} (and {len(missing) - 1} more); "
                                     "pass hold=True to repeat last values")
        for name, v in values.items():
            i = self._index.get(name)
            if i is None:
                raise RecordingError(f"unknown channel {name!r}")
            try:
                row[i] = v
            except (TypeError, ValueError):
                raise RecordingError(f"channel {name!r}: value {v!r} is not a number") from None
        if hold and self.time_channel not in values:
            raise RecordingError(f"missing channel {self.time_channel!r}: every row needs its time")
        self.append(row)
        if hold:
            self._held = row

    def extend(self, block: np.ndarray) -> None:
        """Append many rows at once from a 2-D array (rows x channels, channel order)."""
        block = np.asarray(block, dtype=np.float64)
        if block.ndim != 2 or block.shape[1] != len(self._names):
            raise RecordingError(f"block shape {block.shape} does not match {len(self._names)} channels")
        if block.shape[0] == 0:
            return
        self._check_block_t(block[:, self._ti])
        self._grow(self._n + block.shape[0])
        self._buf[:, self._n: self._n + block.shape[0]] = block.T
        self._n += block.shape[0]
        self._last_t = float(block[-1, self._ti])

    def extend_columns(self, columns: Mapping[str, Sequence[float] | np.ndarray]) -> None:
        """Append many rows at once from name -> 1-D array (all of one length, units as declared);
        a declared channel not among ``columns`` is NaN on those rows, the time channel is required."""
        unknown = [name for name in columns if name not in self._index]
        if unknown:
            raise RecordingError(f"unknown channel {unknown[0]!r}")
        if self.time_channel not in columns:
            raise RecordingError(f"missing channel {self.time_channel!r}: every row needs its time")
        cols = {name: np.asarray(v, dtype=np.float64) for name, v in columns.items()}
        m = len(cols[self.time_channel])
        for name, v in cols.items():
            if v.shape != (m,):
                raise RecordingError(f"channel {name!r}: shape {v.shape} does not match {m} rows of "
                                     f"{self.time_channel!r}")
        if m == 0:
            return
        self._check_block_t(cols[self.time_channel])
        self._grow(self._n + m)
        rows = self._buf[:, self._n: self._n + m]
        rows[[self._index[n] for n in self._names if n not in cols]] = np.nan
        for name, v in cols.items():
            rows[self._index[name]] = v
        self._n += m
        self._last_t = float(cols[self.time_channel][-1])

    def _check_block_t(self, t: np.ndarray) -> None:
        """A block's times: finite and increasing, from after the last row's."""
        bad = ~np.isfinite(t)
        if bad.any():
            raise RecordingError(f"channel {self.time_channel!r}: non-finite time at block row "
                                 f"{int(np.argmax(bad))}")
        if t[0] <= self._last_t or (t.size > 1 and np.any(np.diff(t) <= 0)):
            raise RecordingError(f"channel {self.time_channel!r}: time does not increase within the block")

    # -- reading ----------------------------------------------------------------------------
    def __len__(self) -> int:
        """Number of rows recorded."""
        return self._n

    def __contains__(self, name: object) -> bool:
        """Whether ``name`` is a declared channel."""
        return name in self._index

    def __iter__(self) -> Iterator[str]:
        """Iterate over channel names."""
        return iter(self._names)

    def __getitem__(self, name: str) -> np.ndarray:
        """Read-only view of channel ``name`` over the recorded rows (declared units)."""
        col = self._buf[self.index(name), : self._n]
        col.flags.writeable = False
        return col

    def column(self, name: str) -> np.ndarray:
        """A contiguous copy of channel ``name`` (declared units)."""
        return self._buf[self.index(name), : self._n].copy()

    @property
    def t(self) -> np.ndarray:
        """The time channel (s)."""
        return self[self.time_channel]

    def as_dict(self) -> dict[str, np.ndarray]:
        """All channels as name -> contiguous copy."""
        return {n: self.column(n) for n in self._names}

    def get(self, name: str, default: Any = None) -> np.ndarray | Any:
        """Channel ``name`` if declared, else ``default``."""
        return self[name] if name in self._index else default

    # -- persistence ------------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        """Write the run to one compressed ``.npz`` (columns + JSON metadata); returns the path written."""
        path = Path(path)
        if path.suffix != ".npz":
            path = path.with_name(path.name + ".npz")
        path.parent.mkdir(parents=True, exist_ok=True)
        meta = {"format": FORMAT, "channels": list(self._names), "units": self._units,
                "time_channel": self.time_channel, "rows": self._n, "metadata": self.metadata}
        arrays = {n: self.column(n) for n in self._names}
        arrays[META_KEY] = np.array(json.dumps(meta, default=_json_default))
        # np.savez_compressed's layout (one NAME.npy per array in a deflated zip), at NPZ_COMPRESSLEVEL
        with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED, compresslevel=NPZ_COMPRESSLEVEL) as z:
            for name, a in arrays.items():
                with z.open(name + ".npy", "w", force_zip64=True) as f:
                    np.lib.format.write_array(f, np.asanyarray(a), allow_pickle=False)
        return path

    @classmethod
    def load(cls, path: str | Path) -> Recorder:
        """Read a recording written by ``save``; errors name the file and the broken entry."""
        path = Path(path)
        try:
            npz = np.load(path, allow_pickle=False)
        except (OSError, ValueError) as exc:
            raise RecordingError(f"{path}: not a readable recording ({exc})") from None
        with npz:
            if META_KEY not in npz.files:
                raise RecordingError(f"{path}: no {META_KEY} entry; not a hil recording")
            meta = json.loads(str(npz[META_KEY][()]))
            if meta.get("format") != FORMAT:
                raise RecordingError(f"{path}: format {meta.get('format')!r}, expected {FORMAT!r}")
            names = meta["channels"]
            rec = cls({n: meta["units"][n] for n in names}, time_channel=meta["time_channel"],
                      capacity=max(int(meta["rows"]), 16), metadata=meta.get("metadata") or {})
            cols = []
            for n in names:
                if n not in npz.files:
                    raise RecordingError(f"{path}: channel {n!r} is listed but not stored")
                cols.append(npz[n])
        rows = int(meta["rows"])
        if any(c.shape != (rows,) for c in cols):
            raise RecordingError(f"{path}: channel lengths do not match {rows} rows")
        if rows:
            for i, c in enumerate(cols):
                rec._buf[i, :rows] = c
            rec._n = rows
            rec._last_t = float(rec._buf[rec._ti, rows - 1])
        return rec


def _json_default(obj: Any) -> Any:
    """JSON fallback for numpy scalars/arrays and paths in metadata."""
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    return str(obj)
