"""PNG plots of a run (matplotlib, Agg canvas, no pyplot global state).

Long signals are min/max decimated to a few thousand points per line before drawing, so a
200 s, 1 kHz run plots as fast as a short one and no peak is lost from a limit plot.
"""
from __future__ import annotations

import textwrap
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from hil import table_5_1
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

#: Table 5-1 actuator motion limits: position (m), velocity (m/s), acceleration (m/s^2)
TABLE_5_1 = table_5_1.BY_NAME
DPI = 100


def decimate_minmax(t: np.ndarray, y: np.ndarray, max_points: int = 4000) -> tuple[np.ndarray, np.ndarray]:
    """Reduce (t, y) to at most ~max_points by keeping each bin's min and max in time order."""
    t = np.asarray(t, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    n = t.size
    bins = max(max_points // 2, 1)
    if n <= max_points:
        return t, y
    size = int(np.ceil(n / bins))
    pad = bins * size - n
    yp = np.concatenate([y, np.full(pad, np.nan)]).reshape(bins, size)
    tp = np.concatenate([t, np.full(pad, t[-1])]).reshape(bins, size)
    ok = ~np.all(np.isnan(yp), axis=1)
    yp, tp = yp[ok], tp[ok]
    filled = np.where(np.isnan(yp), np.inf, yp)
    imin = np.argmin(filled, axis=1)
    imax = np.argmax(np.where(np.isnan(yp), -np.inf, yp), axis=1)
    first = np.minimum(imin, imax)
    second = np.maximum(imin, imax)
    rows = np.arange(yp.shape[0])
    td = np.column_stack([tp[rows, first], tp[rows, second]]).ravel()
    yd = np.column_stack([yp[rows, first], yp[rows, second]]).ravel()
    return td, yd


def _save(fig: Figure, path: Path) -> Path:
    FigureCanvasAgg(fig)
    fig.savefig(path, dpi=DPI)
    return path


def _line(ax, t, y, max_points, **kw) -> None:
    td, yd = decimate_minmax(t, y, max_points)
    ax.plot(td, yd, **kw)


#: shading of the tracking plots per kind of interval: axvspan style and legend label; FAULT is
#: hatched so that it stays readable where it overlaps a frozen interval
SPAN_STYLE = {"fault": ({"facecolor": "none", "edgecolor": "tab:red", "hatch": "///", "alpha": 0.6},
                        "axis FAULT (SCON bit 3)"),
              "frozen": ({"facecolor": "tab:gray", "alpha": 0.25}, "frozen: frames arrive, setpoint does not follow")}


def _shade(axes, spans: dict[str, Sequence[tuple[float, float]]]) -> None:
    """Shade each kind's spans on every axis, labelled once (on the first axis) for the legend."""
    for kind, items in spans.items():
        style, label = SPAN_STYLE[kind]
        for j, ax in enumerate(axes):
            for i, (a, b) in enumerate(items):
                ax.axvspan(a, b, lw=0, gid=kind, label=label if i == 0 and j == 0 else None, **style)


def tracking_figure(t: np.ndarray, nominal_mm: np.ndarray, actual_mm: np.ndarray, k: int,
                    tolerance_mm: float = 1.0, max_points: int = 4000, *, commanded_mm: np.ndarray | None = None,
                    fault_spans: Sequence[tuple[float, float]] = (),
                    frozen_spans: Sequence[tuple[float, float]] = ()) -> Figure:
    """Commanded (frame), CMAX nominal and actual stroke (mm) with the +-tolerance band, and the errors
    actual - commanded and actual - nominal (mm), vs time (s); FAULT and frozen spans (s) shaded
    (patches with gid "fault" / "frozen")."""
    fig = Figure(figsize=(11, 6), layout="constrained")
    ax1, ax2 = fig.subplots(2, 1, sharex=True, height_ratios=[2, 1])
    _shade((ax1, ax2), {"fault": fault_spans, "frozen": frozen_spans})
    td, nd = decimate_minmax(t, nominal_mm, max_points)
    ax1.fill_between(td, nd - tolerance_mm, nd + tolerance_mm, color="tab:blue", alpha=0.15, lw=0,
                     label=f"nominal ± {tolerance_mm:g} mm (Table 3-1)")
    if commanded_mm is not None:
        _line(ax1, t, commanded_mm, max_points, color="tab:green", lw=0.9, label="commanded (frame stroke)")
    ax1.plot(td, nd, color="tab:blue", lw=1.2, label="CMAX nominal")
    _line(ax1, t, actual_mm, max_points, color="tab:red", lw=1.0, label="actual")
    ax1.set_ylabel("stroke (mm)")
    ax1.set_title(f"Actuator {k}: commanded, nominal and actual position")
    ax1.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    ax1.grid(True, alpha=0.3)
    actual = np.asarray(actual_mm, dtype=np.float64)
    if commanded_mm is not None:
        _line(ax2, t, actual - np.asarray(commanded_mm, dtype=np.float64), max_points, color="tab:green",
              lw=0.9, label="actual - commanded")
    _line(ax2, t, actual - np.asarray(nominal_mm, dtype=np.float64), max_points, color="tab:purple",
          lw=0.9, label="actual - nominal")
    for s in (-tolerance_mm, tolerance_mm):
        ax2.axhline(s, color="k", ls="--", lw=0.8)
    ax2.set_ylabel("error (mm)")
    ax2.set_xlabel("time (s)")
    ax2.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    ax2.grid(True, alpha=0.3)
    return fig


def held_figure(t: np.ndarray, actual_mm: np.ndarray, k: int, max_points: int = 4000) -> Figure:
    """An axis the program does not drive: its position (mm) vs time (s) as a labelled 'held' line."""
    fig = Figure(figsize=(9, 3), layout="constrained")
    ax = fig.subplots()
    y = np.asarray(actual_mm, dtype=np.float64)
    at = float(np.nanmedian(y)) if np.isfinite(y).any() else float("nan")
    _line(ax, t, y, max_points, color="tab:gray", lw=1.2, label=f"held at {at:.2f} mm (not driven)")
    if np.isfinite(at):   # a flat line, not a magnified encoder count
        ax.set_ylim(at - 5.0, at + 5.0)
    ax.set_title(f"Actuator {k}: held, not driven by the program (no tracking to judge)")
    ax.set_ylabel("stroke (mm)")
    ax.set_xlabel("time (s)")
    ax.legend(loc="best", fontsize=8)
    ax.grid(True, alpha=0.3)
    return fig


def plot_tracking(path: Path, t: np.ndarray, nominal_mm: np.ndarray, actual_mm: np.ndarray, k: int,
                  tolerance_mm: float = 1.0, max_points: int = 4000, *, commanded_mm: np.ndarray | None = None,
                  fault_spans: Sequence[tuple[float, float]] = (),
                  frozen_spans: Sequence[tuple[float, float]] = ()) -> Path:
    """:func:`tracking_figure` (strokes in mm, times in s) written to ``path`` as PNG."""
    fig = tracking_figure(t, nominal_mm, actual_mm, k, tolerance_mm, max_points, commanded_mm=commanded_mm,
                          fault_spans=fault_spans, frozen_spans=frozen_spans)
    return _save(fig, path)


def plot_held(path: Path, t: np.ndarray, actual_mm: np.ndarray, k: int, max_points: int = 4000) -> Path:
    """:func:`held_figure` written to ``path`` (PNG)."""
    return _save(held_figure(t, actual_mm, k, max_points), path)


def plot_motion_limits(path: Path, t: np.ndarray, position_m: np.ndarray, velocity_m_s: np.ndarray,
                       accel_m_s2: np.ndarray, k: int, limits: dict[str, float] | None = None,
                       max_points: int = 4000) -> Path:
    """Stroke about the reference (m), velocity (m/s), acceleration (m/s^2) against the Table 5-1 limits."""
    lim = limits or TABLE_5_1
    fig = Figure(figsize=(9, 7), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    series = [(position_m, lim["position_m"], "position (m)"),
              (velocity_m_s, lim["velocity_m_s"], "velocity (m/s)"),
              (accel_m_s2, lim["acceleration_m_s2"], "acceleration (m/s²)")]
    for ax, (y, bound, label) in zip(axes, series, strict=True):
        _line(ax, t, y, max_points, color="tab:green", lw=0.9)
        for s in (-bound, bound):
            ax.axhline(s, color="tab:red", ls="--", lw=0.9)
        peak = float(np.nanmax(np.abs(y))) if np.isfinite(y).any() else float("nan")
        ax.set_ylabel(label)
        ax.set_title(f"peak |{label.split()[0]}| = {peak:.4g}, limit ±{bound:g} (Table 5-1)",
                     fontsize=9, loc="left")
        ax.grid(True, alpha=0.3)
    axes[0].set_title(f"Actuator {k}: motion against Table 5-1", loc="right", fontsize=10)
    axes[-1].set_xlabel("time (s)")
    return _save(fig, path)


def plot_step(path: Path, t: np.ndarray, nominal_mm: np.ndarray, actual_mm: np.ndarray, k: int,
              max_points: int = 4000) -> Path:
    """Step response in the style of seed Fig 3-9: nominal and actual position (mm) vs time (s)."""
    fig = Figure(figsize=(8, 5), layout="constrained")
    ax = fig.subplots()
    _line(ax, t, nominal_mm, max_points, color="tab:blue", lw=1.4, label="Nominal")
    _line(ax, t, actual_mm, max_points, color="tab:red", lw=1.2, label="Actual")
    fin_a, fin_n = _last_finite(actual_mm), _last_finite(nominal_mm)
    ax.text(0.98, 0.05, f"final actual {fin_a:.2f} mm\nfinal nominal {fin_n:.2f} mm\n"
            f"error {fin_a - fin_n:+.2f} mm", transform=ax.transAxes, ha="right", va="bottom",
            fontsize=9, bbox={"boxstyle": "round", "fc": "white", "alpha": 0.8})
    ax.set_title(f"Actuator {k} Position Control Tracking")
    ax.set_xlabel("Time (s)")
    ax.set_ylabel("Position (mm)")
    ax.legend(loc="upper left")
    ax.grid(True, alpha=0.4)
    return _save(fig, path)


def plot_channels(path: Path, t: np.ndarray, columns: Sequence[tuple[str, str, np.ndarray]], title: str,
                  max_points: int = 4000) -> Path:
    """Any (name, units, values) channels vs time (s), one subplot per distinct units."""
    by_units: dict[str, list[tuple[str, np.ndarray]]] = {}
    for name, units, y in columns:
        by_units.setdefault(units, []).append((name, y))
    fig = Figure(figsize=(9, 2.2 + 1.8 * len(by_units)), layout="constrained")
    axes = np.atleast_1d(fig.subplots(len(by_units), 1, sharex=True, squeeze=False)[:, 0])
    for ax, (units, items) in zip(axes, by_units.items(), strict=True):
        for name, y in items:
            _line(ax, t, y, max_points, lw=0.9, label=name)
        ax.set_ylabel(units)
        ax.legend(loc="best", fontsize=8)
        ax.grid(True, alpha=0.3)
    axes[0].set_title(textwrap.fill(title, 95), fontsize=10)
    axes[-1].set_xlabel("time (s)")
    return _save(fig, path)


def _last_finite(y: np.ndarray) -> float:
    y = np.asarray(y, dtype=np.float64)
    ok = np.flatnonzero(np.isfinite(y))
    return float(y[ok[-1]]) if ok.size else float("nan")
