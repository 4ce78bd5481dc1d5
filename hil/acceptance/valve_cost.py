"""What a controller costs the hardware: valve activity, supply air and force ripple of a run (issue 25).

Per driven axis k, from the recording over the lap (``t >= lap start``) and the rig's parameter rows
as they were before the run:

* ``a{k}.spool_reversals_per_s``: turning points of the spool position where it has moved by more
  than ``REVERSAL_SWING`` (10 % of its full travel -1..1, i.e. 0.2) since the last one;
* ``a{k}.overlap_crossings_per_s``: passages from one side of the valve's overlap (deadband
  ``P_DB``, where the spool is closed) to the other;
* ``a{k}.spool_travel_strokes_per_s``: the spool's path length in full strokes (-1 to +1) per second;
* ``a{k}.spool_power_above_10hz``: the share of the spool signal's power (:func:`spectrum`) above
  ``SPECTRAL_SPLIT_HZ``;
* ``a{k}.supply_air_nl_min``: the air drawn from the supply port (ISO 6358 flow of the valve model,
  hil.plant.valve.supply_flow, from the recorded spool and chamber pressures), as normal litres per
  minute at ISO 8778 reference conditions; ``valve.supply_air_nl_min`` the sum over the driven axes;
  not taken on a run whose supply pressure a fault changed (the supply is not recorded);
* ``a{k}.force_ripple_above_8hz_n``: RMS of the cylinder's pneumatic force (p1 A1 - p2 A2 - patm
  (A1 - A2), from the recorded pressures) above ``RIPPLE_HZ`` (4th-order Butterworth high-pass,
  forward and back);

and, with the platform body recorded, ``body.head_accel_above_8hz_m_s2``: RMS above ``RIPPLE_HZ`` of
the acceleration of a point ``HEAD_ABOVE_M`` above the platform frame (the driver's head, small
angles: displacement (h pitch, -h roll, heave)).

All are informational: neither the seed nor any stored Festo text gives a rated switching frequency,
cycle life or air budget for the VPWP or the rig's compressor, so there is no limit to name.
"""
from __future__ import annotations

import math

import numpy as np

from hil.plant import layout as L
from hil.plant.valve import RHO0_KG_M3, supply_flow_series

#: a spool reversal: a turning point after a swing of more than this (10 % of the travel -1..1)
REVERSAL_SWING = 0.2
#: the spool's spectrum is split here [Hz]
SPECTRAL_SPLIT_HZ = 10.0
#: force ripple and head acceleration are taken above this [Hz]
RIPPLE_HZ = 8.0
#: the driver's head above the platform frame [m] (a reconstruction: a seated adult's head over the
#: seat mounting plane; README "Reconstructions")
HEAD_ABOVE_M = 0.85
SRC = ("issue 25: no limit; the seed and the stored Festo texts give no rated switching frequency, cycle "
       "life or air budget for the VPWP or the compressor")


def reversals(x: np.ndarray, swing: float = REVERSAL_SWING) -> int:
    """Turning points of ``x`` after a swing of more than ``swing`` (hysteresis): once ``x`` has spanned
    more than ``swing`` its direction is known; each retreat by more than ``swing`` from the extreme
    reached since is one reversal."""
    x = np.asarray(x, dtype=np.float64)
    x = x[np.isfinite(x)]
    if x.size < 3:
        return 0
    d = np.diff(x)
    nz = np.flatnonzero(d)            # the local extrema are where the slope's sign changes: fewer points
    keep = np.r_[0, nz[1:][np.sign(d[nz[1:]]) != np.sign(d[nz[:-1]])], x.size - 1] if nz.size else [0]
    pts = x[np.unique(keep)]
    count, direction, lo, hi, ext = 0, 0, pts[0], pts[0], pts[0]
    for v in pts[1:]:
        if direction == 0:
            lo, hi = min(lo, v), max(hi, v)
            if hi - lo > swing:
                direction, ext = (1, hi) if v == hi else (-1, lo)
        elif direction == 1:
            if v > ext:
                ext = v
            elif ext - v > swing:
                count, direction, ext = count + 1, -1, v
        else:
            if v < ext:
                ext = v
            elif v - ext > swing:
                count, direction, ext = count + 1, 1, v
    return count


def overlap_crossings(x: np.ndarray, deadband: float) -> int:
    """Passages of ``x`` from above +deadband to below -deadband or back (time inside the band between)."""
    x = np.asarray(x, dtype=np.float64)
    side = np.where(x > deadband, 1, np.where(x < -deadband, -1, 0))
    side = side[side != 0]
    return int(np.count_nonzero(side[1:] != side[:-1])) if side.size > 1 else 0


def travel_strokes(x: np.ndarray) -> float:
    """Path length of ``x`` in full strokes of the travel -1..1 (2 units)."""
    x = np.asarray(x, dtype=np.float64)
    x = x[np.isfinite(x)]
    return float(np.sum(np.abs(np.diff(x)))) / 2.0 if x.size > 1 else 0.0


#: Welch segments of about 2 s at the 2 ms scan: many averaged over a lap
SEGMENT = 1024


def spectrum(x: np.ndarray, fs: float) -> tuple[np.ndarray, np.ndarray] | None:
    """(f, PSD) of ``x`` (mean removed; Welch, Hann segments of ``SEGMENT`` samples half overlapping),
    the signal zero-padded to a whole number of segments so its end is looked at as its middle is;
    None for fewer than 16 samples."""
    from scipy.signal import welch
    x = np.asarray(x, dtype=np.float64)
    x = x[np.isfinite(x)]
    if x.size < 16:
        return None
    n = min(SEGMENT, x.size)
    step = n // 2
    pad = (-(x.size - n)) % step if x.size > n else 0
    return welch(np.r_[x - x.mean(), np.zeros(pad)], fs=fs, nperseg=n)


def power_above(x: np.ndarray, fs: float, split_hz: float = SPECTRAL_SPLIT_HZ) -> float:
    """Share of the power of ``x`` (:func:`spectrum`) above ``split_hz``; NaN for a constant signal."""
    spec = spectrum(x, fs)
    if spec is None:
        return math.nan
    f, pxx = spec
    total = float(np.sum(pxx))
    return float(np.sum(pxx[f > split_hz]) / total) if total > 0 else math.nan


def rms_above(x: np.ndarray, fs: float, cut_hz: float = RIPPLE_HZ) -> float:
    """RMS of ``x`` above ``cut_hz`` (4th-order Butterworth high-pass, forward and back)."""
    from scipy.signal import butter, sosfiltfilt
    x = np.asarray(x, dtype=np.float64)
    if x.size < 64 or not np.isfinite(x).all() or cut_hz >= fs / 2:
        return math.nan
    sos = butter(4, cut_hz, "highpass", fs=fs, output="sos")
    return float(np.sqrt(np.mean(sosfiltfilt(sos, x) ** 2)))


def valve_cost_measurements(result, run, params: np.ndarray, supply_changed: bool = False) -> None:
    """Add this module's measurements (module doc) for the run's driven axes; ``params`` are the
    rig's parameter rows (``VirtualRig.P``) as they were before the run; ``supply_changed``: a fault
    changed the supply pressure during the run, so the air drawn is not estimated."""
    rec = run.recording
    t = rec.t
    sel = t >= run.lap_start_s
    duration = float(t[sel][-1] - t[sel][0]) if np.count_nonzero(sel) > 1 else 0.0
    if duration <= 0.0:
        return
    fs = 1.0 / run.metadata["scan_s"]
    total_air = 0.0
    for k in run.driven_axes:
        a, p = f"a{k}", params[k - 1]
        if f"{a}.spool" not in rec:
            continue
        spool = np.asarray(rec[f"{a}.spool"], dtype=np.float64)[sel]
        patm = p[L.P_PATM]
        p1 = np.asarray(rec[f"{a}.p1_bar"], dtype=np.float64)[sel] * 1e5 + patm
        p2 = np.asarray(rec[f"{a}.p2_bar"], dtype=np.float64)[sel] * 1e5 + patm
        res = result.measure
        res(f"{a}.spool_reversals_per_s", reversals(spool) / duration, "1/s", informational=True, source=SRC,
            description=f"spool turning points after a swing of more than {REVERSAL_SWING:g} (of -1..1)")
        res(f"{a}.overlap_crossings_per_s", overlap_crossings(spool, p[L.P_DB]) / duration, "1/s",
            informational=True, source=SRC, description=f"passages across the valve's overlap (+-{p[L.P_DB]:g})")
        res(f"{a}.spool_travel_strokes_per_s", travel_strokes(spool) / duration, "1/s", informational=True,
            source=SRC, description="the spool's path in full strokes (-1 to +1) per second")
        res(f"{a}.spool_power_above_10hz", power_above(spool, fs), "1", informational=True, source=SRC,
            description=f"share of the spool signal's power above {SPECTRAL_SPLIT_HZ:g} Hz (Welch)")
        if not supply_changed:
            flow = supply_flow_series(spool, p1, p2, p[L.P_PS], p[L.P_C], p[L.P_B], p[L.P_LAM], p[L.P_DB],
                                      p[L.P_T])
            air = float(np.mean(flow)) / RHO0_KG_M3 * 1000.0 * 60.0
            total_air += air
            res(f"{a}.supply_air_nl_min", air, "Nl/min", informational=True, source=SRC,
                description="mean air drawn from the supply (ISO 6358 valve model, ISO 8778 normal litres)")
        force = p1 * p[L.P_A1] - p2 * p[L.P_A2] - patm * (p[L.P_A1] - p[L.P_A2])
        res(f"{a}.force_ripple_above_8hz_n", rms_above(force, fs), "N", informational=True, source=SRC,
            description=f"RMS of the pneumatic force above {RIPPLE_HZ:g} Hz")
    if not supply_changed:
        result.measure("valve.supply_air_nl_min", total_air, "Nl/min", informational=True, source=SRC,
                       description="air drawn from the supply by the driven axes together")
    if all(f"body.{c}" in rec for c in ("heave_mm", "roll_rad", "pitch_rad")):
        heave = np.asarray(rec["body.heave_mm"], dtype=np.float64)[sel] * 1e-3
        roll = np.asarray(rec["body.roll_rad"], dtype=np.float64)[sel]
        pitch = np.asarray(rec["body.pitch_rad"], dtype=np.float64)[sel]
        dt = 1.0 / fs
        acc = [np.gradient(np.gradient(d, dt), dt) for d in (HEAD_ABOVE_M * pitch, -HEAD_ABOVE_M * roll, heave)]
        hp = [rms_above(c, fs) for c in acc]
        result.measure("body.head_accel_above_8hz_m_s2", float(np.sqrt(np.sum(np.square(hp)))), "m/s^2",
                       informational=True, source=SRC,
                       description=f"RMS above {RIPPLE_HZ:g} Hz of the acceleration {HEAD_ABOVE_M:g} m above the "
                       "platform frame (the driver's head)")
