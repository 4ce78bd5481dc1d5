"""Telemetry inputs on the sender's 10 ms grid: one Stream of SI samples per lap, bad samples counted.

Sources: Codemasters captures (.f32le raw packets, .npz logs, live UDP; see codemasters.py), CSV
in physical units, X-Sim raw CSV, and the project's synthetic lap. Every reader ends in
`sanitize_resample`, which applies the documented rules (docs/cueing.md, "Bad telemetry"):
duplicates dropped; non-finite values held at the last finite value; gaps held; resets and
teleports faded to neutral; values clamped to physical ranges; all counted in Stream.counts.
"""
from __future__ import annotations

import csv
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hil.cueing import xsim
from hil.cueing.xsim import G_MPS2
from hil.cueing.errors import TelemetryError

DT_S = 0.01
#: physical clamps applied before anything reaches a cueing mode
F_LIMIT_MPS2 = 50.0
ANGLE_LIMIT_RAD = np.pi
RATE_LIMIT_RADPS = 20.0
GAP_S = 0.25
MAX_DURATION_S = 6 * 3600.0   # a lap longer than this is a corrupt time stamp, not a drive
FADE_S = 0.5
PHYSICAL_COLUMNS = ("t_s", "fx_mps2", "fy_mps2", "fz_mps2", "roll_rad", "pitch_rad", "yaw_rad")
RATE_COLUMNS = ("p_radps", "q_radps", "r_radps")
XSIM_COLUMNS = ("t_s",) + xsim.RAW_COLUMNS
COUNT_KEYS = ("duplicates", "nonfinite", "gaps", "resets", "teleports", "clamped")


@dataclass
class Stream:
    """Uniform 10 ms telemetry: t_s (N,), specific force (N,3) m/s^2, angles (N,3) rad, rates or None.

    Seed frame: x forward, y left, z up, f_z = +9.81 at rest; roll right-side-down +, pitch
    nose-down +, yaw nose-left +. `raw` holds X-Sim raw values when the source was X-Sim.
    """

    t_s: np.ndarray
    f_mps2: np.ndarray
    angles_rad: np.ndarray
    rates_radps: np.ndarray | None = None
    raw: np.ndarray | None = None
    counts: dict = field(default_factory=lambda: dict.fromkeys(COUNT_KEYS, 0))
    source: str = ""

    def __len__(self) -> int:
        return len(self.t_s)

    def xsim_raw(self) -> np.ndarray:
        """The six X-Sim raw inputs (N,6) the appendix-d plugin receives."""
        return self.raw if self.raw is not None else xsim.si_to_raw(self.f_mps2, self.angles_rad)


def sae_to_seed(f, angles, rates=None):
    """Convert body x-fwd/y-right/z-down (SAE, CSV) values to the seed frame (x fwd, y left, z up)."""
    s = np.array([1.0, -1.0, -1.0])
    return f * s, angles * s, (None if rates is None else rates * s)


def _hold_nonfinite(x: np.ndarray, counts: dict) -> np.ndarray:
    """Replace non-finite entries by the last finite value in the column (0 before any)."""
    bad = ~np.isfinite(x)
    if not bad.any():
        return x
    counts["nonfinite"] += int(bad.any(axis=1).sum()) if x.ndim == 2 else int(bad.sum())
    x = x.copy()
    for c in range(x.shape[1]):
        col = x[:, c]
        ok = np.isfinite(col)
        idx = np.where(ok, np.arange(len(col)), 0)
        np.maximum.accumulate(idx, out=idx)
        col = np.where(ok[idx], col[idx], 0.0) if ok.any() else np.zeros_like(col)
        x[:, c] = col
    return x


def sanitize_resample(t_s, f, angles, rates=None, source: str = "", counts: dict | None = None,
                      breaks: np.ndarray | None = None) -> Stream:
    """Apply the bad-telemetry rules and resample onto the uniform 10 ms grid (source-clock multiples).

    `breaks` marks samples that start a new segment (reset/teleport detected by the reader);
    samples with non-increasing time are dropped as duplicates, or start a new segment when
    time runs backwards by more than 1 s (a reset).
    """
    counts = dict.fromkeys(COUNT_KEYS, 0) | (counts or {})
    t = np.asarray(t_s, float)
    cols = [np.asarray(f, float), np.asarray(angles, float)]
    cols += [np.asarray(rates, float)] if rates is not None else []
    data = np.column_stack(cols) if len(t) else np.zeros((0, 9 if rates is not None else 6))
    if len(t) == 0:
        raise TelemetryError(source, "no samples")
    brk = np.zeros(len(t), bool) if breaks is None else np.asarray(breaks, bool).copy()
    # time stamps: non-finite time -> drop the sample (counted as non-finite)
    ok_t = np.isfinite(t)
    counts["nonfinite"] += int((~ok_t).sum())
    t, data, brk = t[ok_t], data[ok_t], brk[ok_t]
    data = _hold_nonfinite(data, counts)
    # duplicates and resets, keep a running "segment time" so the grid never goes backwards
    keep = np.ones(len(t), bool)
    tt = t.copy()
    offset, last = 0.0, -np.inf
    for k in range(len(t)):
        tk = t[k] + offset
        if brk[k] or (t[k] + offset < last - 1.0):
            if not brk[k]:
                counts["resets"] += 1
            offset = last + DT_S - t[k]
            tk = t[k] + offset
            brk[k] = True
        elif tk <= last:
            keep[k] = False
            counts["duplicates"] += 1
            continue
        tt[k] = tk
        last = tk
    tt, data, brk = tt[keep], data[keep], brk[keep]
    if len(tt) == 0:
        raise TelemetryError(source, "no usable samples")
    if tt[-1] - tt[0] > MAX_DURATION_S:
        raise TelemetryError(source, f"time stamps span {tt[-1] - tt[0]:.3g} s, more than the "
                             f"{MAX_DURATION_S / 3600:g} h a lap may last (a corrupt time stamp?)")
    # grid on whole multiples of 10 ms of the source clock, from the first sample on
    g0 = np.ceil(tt[0] / DT_S - 1e-6) * DT_S
    grid = g0 + DT_S * np.arange(max(int(np.floor((tt[-1] - g0) / DT_S + 1e-6)) + 1, 1))
    # yaw unwrap per segment so interpolation never spins through +-pi
    seg = np.cumsum(brk)
    for s in np.unique(seg):
        m = seg == s
        data[m, 5] = np.unwrap(data[m, 5])
    out = np.column_stack([np.interp(grid, tt, data[:, c]) for c in range(data.shape[1])])
    # gaps: hold the last sample before the gap (zero-order) instead of interpolating across it
    dt = np.diff(tt)
    for k in np.nonzero(dt > GAP_S)[0]:
        if brk[k + 1]:
            continue
        counts["gaps"] += 1
        m = (grid > tt[k]) & (grid < tt[k + 1])
        out[m] = data[k]
    # segment boundaries: fade roll/pitch/rates/f to neutral across the joint, keep yaw continuous
    neutral = np.zeros(out.shape[1])
    neutral[2] = G_MPS2
    for k in np.nonzero(brk)[0]:
        if k == 0:
            continue
        tb = tt[k]
        after = grid >= tb
        out[after, 5] += out[~after][-1, 5] - out[after][0, 5] if after.any() and (~after).any() else 0.0
        w = np.clip(np.abs(grid - tb) / FADE_S, 0.0, 1.0)[:, None]
        yaw = out[:, 5].copy()
        out = w * out + (1.0 - w) * neutral
        out[:, 5] = yaw
    # clamps: nothing outside physical ranges reaches a mode
    lim = np.array([F_LIMIT_MPS2] * 3 + [ANGLE_LIMIT_RAD] * 2 + [np.inf] + [RATE_LIMIT_RADPS] * 3)
    lim = lim[:out.shape[1]]
    over = np.abs(out) > lim
    counts["clamped"] += int(over.any(axis=1).sum())
    out = np.clip(out, -lim, lim)
    rates_out = out[:, 6:9] if out.shape[1] == 9 else None
    return Stream(grid - grid[0], out[:, 0:3], out[:, 3:6], rates_out, None, counts, source)


def _read_csv(path: Path, required: tuple[str, ...], integer: bool = False):
    """Read a numeric CSV: (header, array (N, len(header))); errors name file, line and column."""
    try:
        fh = path.open(newline="", encoding="utf-8")
    except OSError as exc:
        raise TelemetryError(path, f"cannot open: {exc.strerror}") from None
    with fh:
        rows = csv.reader(fh)
        try:
            header = [h.strip() for h in next(rows)]
        except StopIteration:
            raise TelemetryError(path, "empty file", 1) from None
        except (csv.Error, UnicodeDecodeError) as exc:
            raise TelemetryError(path, f"not a CSV file: {exc}", 1) from None
        for c in required:
            if c not in header:
                raise TelemetryError(path, f"missing column (need {', '.join(required)})", 1, c)
        idx = [header.index(c) for c in required]
        out = []
        try:
            for lineno, row in enumerate(rows, start=2):
                if not row or all(not c.strip() for c in row):
                    continue
                if len(row) < len(header):
                    raise TelemetryError(path, f"{len(row)} cells, header has {len(header)}", lineno)
                vals = []
                for i, name in zip(idx, required, strict=True):
                    cell = row[i].strip()
                    try:
                        v = int(cell) if integer and name != "t_s" else float(cell)
                    except ValueError:
                        kind = "an integer" if integer and name != "t_s" else "a number"
                        raise TelemetryError(path, f"not {kind}: {cell!r}", lineno, name) from None
                    if integer and name != "t_s" and not xsim.INT32_MIN <= v <= xsim.INT32_MAX:
                        raise TelemetryError(path, f"{v} is outside the 32-bit range X-Sim sends", lineno, name)
                    vals.append(v)
                out.append(vals)
        except (csv.Error, UnicodeDecodeError) as exc:
            raise TelemetryError(path, f"unreadable CSV: {exc}", lineno) from None
    if not out:
        raise TelemetryError(path, "no data rows", 2)
    return required, np.array(out, dtype=float)


def _header(path: Path) -> list[str]:
    """The column names of a CSV's first line; errors name the file and line 1."""
    try:
        with path.open(newline="", encoding="utf-8") as fh:
            return [h.strip() for h in fh.readline().split(",")]
    except OSError as exc:
        raise TelemetryError(path, f"cannot open: {exc.strerror}") from None
    except UnicodeDecodeError as exc:
        raise TelemetryError(path, f"not a UTF-8 text CSV ({exc.reason})", 1) from None


def read_physical_csv(path) -> Stream:
    """Read a physical-units CSV (columns in docs/cueing.md; SAE body axes) into a Stream."""
    path = Path(path)
    header = _header(path)
    has_rates = all(c in header for c in RATE_COLUMNS)
    _, a = _read_csv(path, PHYSICAL_COLUMNS + (RATE_COLUMNS if has_rates else ()))
    f, ang, rates = sae_to_seed(a[:, 1:4], a[:, 4:7], a[:, 7:10] if has_rates else None)
    return sanitize_resample(a[:, 0], f, ang, rates, source=str(path))


def read_xsim_csv(path) -> Stream:
    """Read an X-Sim raw CSV (t_s + six integer raw values) into a Stream keeping the raw values."""
    path = Path(path)
    _, a = _read_csv(path, XSIM_COLUMNS, integer=True)
    f, ang = xsim.raw_to_si(a[:, 1:7])
    s = sanitize_resample(a[:, 0], f, ang, None, source=str(path))
    t = a[:, 0] - a[0, 0]
    clean = (len(t) == len(s.t_s) and not any(s.counts.values())
             and np.allclose(t, s.t_s, atol=1e-6))
    # a clean 10 ms file keeps its integers exactly (what the plugin saw); anything the rules had
    # to touch (jitter, duplicates, NaN, gaps, resets) is taken from the sanitised stream instead,
    # so the raw values and the counts describe the same samples
    s.raw = a[:, 1:7].astype(np.int64) if clean else xsim.si_to_raw(s.f_mps2, s.angles_rad)
    return s


def write_xsim_csv(path, stream: Stream) -> None:
    """Write a Stream's X-Sim raw values as the X-Sim CSV format."""
    raw = stream.xsim_raw()
    with Path(path).open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(XSIM_COLUMNS)
        for t, r in zip(stream.t_s, raw, strict=True):
            w.writerow([f"{t:.2f}"] + [int(v) for v in r])


def _live_udp(spec: str) -> Stream:
    """'udp[:PORT[:SECONDS]]': listen on 127.0.0.1:PORT (default 20777) for SECONDS (default 60)."""
    from hil.cueing import codemasters
    parts = spec.split(":")
    try:
        port = int(parts[1]) if len(parts) > 1 and parts[1] else codemasters.DEFAULT_PORT
        seconds = float(parts[2]) if len(parts) > 2 else 60.0
    except ValueError:
        raise TelemetryError(spec, "live LAP is udp[:PORT[:SECONDS]]") from None
    try:
        samples = codemasters.receive_udp(seconds, port)
    except OSError as exc:
        raise TelemetryError(spec, f"cannot listen on UDP port {port}: {exc.strerror}") from None
    if len(samples) < 2:
        raise TelemetryError(spec, f"fewer than 2 Codemasters packets arrived in {seconds:g} s")
    return codemasters.derive(samples, source=spec)


def load_lap(lap: str | Path) -> Stream:
    """Load a LAP: 'synthetic', 'udp[:PORT[:SECONDS]]' (live), a .npz / .f32le capture, or a CSV."""
    from hil.cueing import codemasters, synthetic
    if str(lap) == "synthetic":
        return synthetic.synthetic_lap()
    if str(lap).startswith("udp"):
        return _live_udp(str(lap))
    path = Path(lap)
    if not path.exists():
        raise TelemetryError(path, "no such file (LAP is 'synthetic' or a .npz/.f32le/.csv path)")
    suffix = path.suffix.lower()
    if suffix == ".npz":
        return codemasters.read_npz(path)
    if suffix in (".f32le", ".bin", ".raw"):
        return codemasters.read_capture(path)
    if suffix == ".csv":
        header = _header(path)
        if all(c in header for c in XSIM_COLUMNS[1:]):
            return read_xsim_csv(path)
        return read_physical_csv(path)
    raise TelemetryError(path, f"unknown LAP type {suffix!r} (expected .npz, .f32le, .csv or 'synthetic')")
