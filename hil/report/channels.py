"""What a recording and its metadata say about each actuator: which ones there are, which were
held, where they were frozen, where a bit was set. Shared by the report's plots, charts and 3-D view."""
from __future__ import annotations

import re
from collections.abc import Mapping

import numpy as np

from hil.acceptance.signals import bit
from hil.bench.recorder import Recorder
from hil.control.fhpp import S_FAULT

#: an axis whose actual position spans no more than this is drawn as held when the metadata does
#: not say which axes were driven: one 0.01 mm position unit of the CMAX (FHPP)
HELD_PTP_MM = 0.01
#: FAULT intervals closer than 1/SPAN_RESOLUTION of the plotted time are shaded as one (about a pixel)
SPAN_RESOLUTION = 2000

_ACT = re.compile(r"^a(\d+)\.actual_mm$")


def actuators_in(recording: Recorder | Mapping[str, np.ndarray]) -> list[int]:
    """Actuator numbers k that have an ``a{k}.actual_mm`` channel, ascending."""
    ks = [int(m.group(1)) for name in recording if (m := _ACT.match(name))]
    return sorted(ks)


def channel(recording: Recorder | Mapping[str, np.ndarray], name: str) -> np.ndarray | None:
    """Channel ``name`` as float64, or None if the recording has none."""
    if name not in recording:
        return None
    return np.asarray(recording[name], dtype=np.float64)


def is_held(recording: Recorder | Mapping[str, np.ndarray], k: int, metadata: Mapping) -> bool:
    """Whether actuator k was held, not driven: absent from ``metadata['driven_axes']`` if given, else its
    ``a{k}.actual_mm`` spans at most ``HELD_PTP_MM`` [mm]."""
    driven = metadata.get("driven_axes")
    if driven is not None:
        return k not in {int(a) for a in driven}
    x = channel(recording, f"a{k}.actual_mm")
    x = x[np.isfinite(x)] if x is not None else np.empty(0)
    return bool(x.size) and float(np.ptp(x)) <= HELD_PTP_MM


def frozen_spans(metadata: Mapping, k: int) -> list[tuple[float, float]]:
    """(start, end) [s, recording time] of axis k's frozen intervals in ``metadata['frozen']`` (dicts
    with axis, t_start_s, t_end_s as written by ``Frozen.to_dict``, or t_start/t_end; or Frozen objects)."""
    out = []
    for f in metadata.get("frozen") or ():
        d = f if isinstance(f, Mapping) else vars(f)
        if int(d["axis"]) == k:
            out.append((float(d.get("t_start_s", d.get("t_start"))), float(d.get("t_end_s", d.get("t_end")))))
    return out


def mask_spans(t: np.ndarray, mask: np.ndarray, min_gap_s: float = 0.0) -> list[tuple[float, float]]:
    """The (start, end) times [s] of the runs of True in ``mask``; a run ends at the next sample's time.

    Runs less than ``min_gap_s`` [s] apart are merged (a flickering bit stays a few patches).
    """
    t = np.asarray(t, dtype=np.float64)
    m = np.asarray(mask, dtype=bool)
    if not m.any():
        return []
    d = np.diff(np.r_[0, m.astype(np.int8), 0])
    starts, ends = np.flatnonzero(d == 1), np.flatnonzero(d == -1)
    out: list[tuple[float, float]] = []
    for a, b in zip(starts, ends, strict=True):
        t0, t1 = float(t[a]), float(t[min(b, t.size - 1)])
        if out and t0 - out[-1][1] < min_gap_s:
            out[-1] = (out[-1][0], t1)
        else:
            out.append((t0, t1))
    return out


def fault_mask(recording: Recorder | Mapping[str, np.ndarray], k: int) -> np.ndarray | None:
    """Where axis k had FAULT (SCON bit 3 of ``a{k}.scon``), or None without that channel."""
    scon = channel(recording, f"a{k}.scon")
    return None if scon is None else bit(np.nan_to_num(scon), S_FAULT)


def fault_spans(recording: Recorder | Mapping[str, np.ndarray], k: int, t: np.ndarray,
                mask: np.ndarray | None = None) -> list[tuple[float, float]]:
    """(start, end) [s] of axis k's FAULT intervals on ``t``, merged closer than a pixel (SPAN_RESOLUTION);
    ``mask``: its :func:`fault_mask` where the caller has it already."""
    f = fault_mask(recording, k) if mask is None else mask
    if f is None or not f.any():
        return []
    return mask_spans(t, f, (t[-1] - t[0]) / SPAN_RESOLUTION)
