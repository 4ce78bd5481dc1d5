"""What the report's interactive time charts show: the judged signals, decimated without losing a peak.

``chart_data(recording, result, ...)`` returns the JSON the page embeds (format ``hil-charts/1``;
drawn by hil.report.chart_page): a list of charts and, for every failed measurement that a chart
shows, a link to that chart zoomed to where it happens. Per chart: ``id``, ``title``, ``caption``,
``y_label``, a shared time axis ``t`` [s, recording time] and ``series`` (label, colour, values,
optional ``dash``, ``scale`` and ``unit`` for the legend), horizontal ``lines`` (y, label: the
limits the verdict uses) and shaded ``spans`` ([t0, t1, kind, label]; kinds ``fault``, ``frozen``,
``safe`` (a fail-safe program's safe state and way back), ``unexplained``, ``growth``, ``unjudged``).

Charts per actuator k with ``a{k}.actual_mm``:

* ``a{k}-stroke``: the frame's stroke (``a{k}.stroke_cmd_mm``), the CMAX nominal and the actual
  stroke, with the 10 / 130 mm software end positions (seed 6.2, Fig 6-14), FAULT (SCON bit 3)
  and frozen intervals; a held axis shows its actual stroke only;
* ``a{k}-error``: actual - commanded after removing the measured lag ``a{k}.cmd_lag_s`` (the
  judged figure, over the lap), the raw actual - commanded, and actual - nominal, with the
  +-1 mm band of Table 3-1;
* ``a{k}-motion``: the actual stroke about 70 mm, its velocity and acceleration as fractions of
  their Table 5-1 limits (the legend gives the values in m, m/s, m/s^2), taken as the measurement
  takes them (window, smoothing: ``result.metadata['motion']``); their peaks are
  ``plotted_peaks``;
* ``a{k}-valve``: the valve spool position (``a{k}.spool``) where recorded;

and ``spool-spectrum``, the one chart whose x axis is frequency (``"x": "frequency"``; not synced
with the time charts): each driven spool's power spectral density over the lap, above 10 Hz shaded.

On a three-legged platform with both rear legs driven: ``antiphase`` (the rear pair's antiphase
error (e2 - e3) / 2 and its 1 s window peak-to-peak, unexplained windows and the growth the verdict
found; hil.acceptance.antiphase) and ``roll`` / ``pitch`` (commanded and actual, from the strokes,
and the roll error after its lag, as hil.acceptance.lap_run judges it). ``extra`` charts are
(title, channel names[, id]).

Decimation (:func:`decimate_aligned`): every series of a chart shares the time axis, so each
bin of samples gives two time points, its first and last sample's time, and each series puts the
earlier of its bin's minimum and maximum at the first, the later at the second. Every peak keeps
its value; its time moves by less than a bin (``max_points`` / 2 bins over the recording).
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from hil import table_5_1
from hil.acceptance.antiphase import antiphase
from hil.acceptance.lagged_tracking import delayed_by
from hil.acceptance.signals import motion_series
from hil.control.fhpp import S_ACK
from hil.report.html import json_floats
from hil.report.channels import SPAN_RESOLUTION, actuators_in, channel, fault_spans, frozen_spans, is_held, mask_spans
from hil.stroke_window import STROKE_REF_MM, STROKE_WINDOW_MM

#: points per series drawn over the whole recording (two per bin: a bin's min and max)
MAX_POINTS = 5000
#: seed 6.2, Fig 6-14: the CMAX software end positions of every axis [mm]
SOFT_END_MM = tuple(float(v) for v in STROKE_WINDOW_MM)
#: the spool spectrum chart shows frequencies up to this [Hz]
SPECTRAL_SPLIT_FMAX_HZ = 100.0
#: a failure link shows this much either side of where it happens [s]
LINK_HALF_SPAN_S = 4.0
COLOURS = {"cmd": "#2ca02c", "nominal": "#ff7f0e", "actual": "#1f77b4", "raw": "#9467bd", "judged": "#d62728",
           "other": "#8c564b", "grey": "#7f7f7f"}


def decimate_aligned(t: np.ndarray, ys: Sequence[np.ndarray], max_points: int = MAX_POINTS
                     ) -> tuple[np.ndarray, list[np.ndarray]]:
    """(t, ys) reduced to at most ``max_points`` shared time points keeping every bin's min and max (module doc)."""
    t = np.asarray(t, dtype=np.float64)
    n = t.size
    if n <= max_points:
        return t, [np.asarray(y, dtype=np.float64) for y in ys]
    bins = max(max_points // 2, 1)
    size = int(math.ceil(n / bins))
    bins = int(math.ceil(n / size))
    pad = bins * size - n
    first = np.arange(bins) * size
    last = np.minimum(first + size - 1, n - 1)
    td = np.column_stack([t[first], t[last]]).ravel()
    out = []
    for y in ys:
        yp = np.concatenate([np.asarray(y, dtype=np.float64), np.full(pad, np.nan)]).reshape(bins, size)
        empty = np.isnan(yp).all(axis=1)
        imin = np.argmin(np.where(np.isnan(yp), np.inf, yp), axis=1)
        imax = np.argmax(np.where(np.isnan(yp), -np.inf, yp), axis=1)
        rows = np.arange(bins)
        lo, hi = yp[rows, imin], yp[rows, imax]
        early = np.where(imin <= imax, lo, hi)
        late = np.where(imin <= imax, hi, lo)
        early[empty] = np.nan
        late[empty] = np.nan
        out.append(np.column_stack([early, late]).ravel())
    return td, out


def _series(label: str, colour: str, values: np.ndarray, digits: int = 3, **kw) -> dict:
    return {"label": label, "colour": colour, "values": values, "digits": digits, **kw}


def _spans(t: np.ndarray, mask: np.ndarray, kind: str, label: str) -> list[list]:
    """[t0, t1, kind, label] of the runs where ``mask`` holds (runs closer than a pixel merged)."""
    pixel_s = (t[-1] - t[0]) / SPAN_RESOLUTION if t.size > 1 else 0.0
    return [[round(a, 3), round(b, 3), kind, label] for a, b in mask_spans(t, mask, pixel_s)]


class _Charts:
    """The charts of one recording, built in page order; ``at[name]`` says where a measurement is seen."""

    def __init__(self, recording, result, max_points: int, time_channel: str, limits: Mapping[str, float],
                 stroke_ref_mm: float):
        self.rec, self.result, self.max_points = recording, result, max_points
        self.limits, self.stroke_ref_mm = dict(limits), stroke_ref_mm
        self.meta = result.metadata if result is not None else {}
        self.t = np.asarray(recording[time_channel], dtype=np.float64)
        self.charts: list[dict] = []
        self.at: dict[str, tuple[str, float, float]] = {}
        self.peaks: dict[str, dict] = {}
        lap = self.meta.get("lap_start_s")
        self.lap_start = float(lap) if isinstance(lap, (int, float)) and math.isfinite(lap) else float(self.t[0])
        self.in_lap = self.t >= self.lap_start

    def judged(self, k: int, ack: bool = True, passing: bool = True) -> np.ndarray:
        """Where axis k's tracking is judged (hil.acceptance.lap ``_axis``): in the lap, ACK set (SPOS, where
        recorded; ``ack``), setpoints live (outside its frozen intervals) and the program passing the frames
        on (``passing``). Roll takes all but ACK (lap_run.roll_measurements), the rear pair only the lap
        and live setpoints (lap ``_rear_pair``)."""
        t, m = self.t, self.in_lap.copy()
        spos = channel(self.rec, f"a{k}.spos") if ack else None
        if spos is not None:
            m &= ((np.nan_to_num(spos).astype(np.int64) >> (S_ACK - 8)) & 1).astype(bool)
        for f in self.meta.get("frozen") or ():
            d = f if isinstance(f, Mapping) else vars(f)
            if int(d["axis"]) == k:
                t0, t1 = float(d.get("t_start_s", d.get("t_start"))), float(d.get("t_end_s", d.get("t_end")))
                m &= ~((t >= t0) & (True if d.get("to_end") else (t < t1)))
        safe = channel(self.rec, "plc.safe_status") if passing else None
        if safe is not None:
            m &= safe == 0
        return m

    def _measurement(self, name: str):
        """The result's measurement called ``name`` (TestResult's own lookup), or None."""
        try:
            return self.result[name] if self.result is not None else None
        except KeyError:
            return None

    def value(self, name: str) -> float | None:
        m = self._measurement(name)
        return float(m.value) if m is not None and m.value is not None and math.isfinite(m.value) else None

    def limit(self, name: str) -> float | None:
        m = self._measurement(name)
        return float(m.high) if m is not None and m.high is not None else None

    def add(self, cid: str, title: str, caption: str, y_label: str, t: np.ndarray, series: list[dict],
            lines: Sequence[dict] = (), spans: Sequence[list] = ()) -> None:
        td, ys = decimate_aligned(t, [s["values"] for s in series], self.max_points)
        out = []
        for s, y in zip(series, ys):
            d = {k: v for k, v in s.items() if k not in ("values", "digits")}
            d["values"] = json_floats(y, s["digits"])
            out.append(d)
        self.charts.append({"id": cid, "title": title, "caption": caption, "y_label": y_label,
                            "t": json_floats(td, 3), "series": out, "lines": list(lines), "spans": list(spans)})

    def see(self, names: Sequence[str], cid: str, t: np.ndarray, y: np.ndarray | None = None,
            where: str = "absmax", mask: np.ndarray | None = None) -> None:
        """Measurements ``names`` are seen on chart ``cid``, at the peak of ``y`` where ``mask`` holds (the
        samples the measurement takes), or over all of ``t``."""
        if y is not None and mask is not None:
            y = np.where(mask, y, np.nan)
        if y is None or not np.isfinite(y).any():
            t0, t1 = float(t[0]), float(t[-1])
        else:
            yy = np.where(np.isfinite(y), y, np.nan)
            i = int({"absmax": lambda: np.nanargmax(np.abs(yy)), "max": lambda: np.nanargmax(yy),
                     "min": lambda: np.nanargmin(yy)}[where]())
            t0 = max(float(t[i]) - LINK_HALF_SPAN_S, float(t[0]))
            t1 = min(float(t[i]) + LINK_HALF_SPAN_S, float(t[-1]))
        for n in names:
            self.at.setdefault(n, (cid, round(t0, 3), round(t1, 3)))

    # --- per actuator ---------------------------------------------------------------------------
    def actuator(self, k: int, tolerance_mm: float, smooth_s: float | None) -> None:
        t, a = self.t, f"a{k}"
        actual = channel(self.rec, f"{a}.actual_mm")
        nominal = channel(self.rec, f"{a}.nominal_mm")
        cmd = channel(self.rec, f"{a}.stroke_cmd_mm")
        held = is_held(self.rec, k, self.meta)
        spans = self.fault_spans(k) + [[round(x, 3), round(y, 3), "frozen", "frozen: frames arriving, setpoint "
                                        "not following"] for x, y in frozen_spans(self.meta, k)] + self.safe_spans()
        ends = [{"y": y, "label": f"software end position {y:g} mm (seed 6.2, Fig 6-14)"} for y in SOFT_END_MM]
        if held:
            self.add(f"{a}-stroke", f"Actuator {k}: held", f"Actuator {k} is held, not driven by the program: "
                     "its actual stroke, no tracking to judge.", "stroke [mm]", t,
                     [_series("actual", COLOURS["actual"], actual, 2)], ends, spans)
            return
        series = []
        if cmd is not None:
            series.append(_series("commanded (frame)", COLOURS["cmd"], cmd, 2))
        if nominal is not None:
            series.append(_series("CMAX nominal", COLOURS["nominal"], nominal, 2))
        series.append(_series("actual", COLOURS["actual"], actual, 2))
        self.add(f"{a}-stroke", f"Actuator {k}: stroke",
                 f"Actuator {k}: the frame's stroke, the CMAX nominal and the actual stroke, with the software end "
                 "positions; FAULT intervals red, frozen ones grey.", "stroke [mm]", t, series, ends, spans)
        self.see([f"{a}.actual_max_mm"], f"{a}-stroke", t, actual, "max", self.in_lap)
        self.see([f"{a}.actual_min_mm"], f"{a}-stroke", t, actual, "min", self.in_lap)
        fault = [s for s in spans if s[2] == "fault"]
        if fault:
            self.at.setdefault(f"{a}.fault_events", (f"{a}-stroke", max(fault[0][0] - 2.0, float(t[0])),
                                                     min(fault[0][1] + 2.0, float(t[-1]))))
        safe = [s for s in spans if s[2] == "safe"]
        if safe:        # the fail-safe program's figures (of every axis) on the first driven axis's chart
            where = (f"{a}-stroke", max(safe[0][0] - 2.0, float(t[0])), min(safe[-1][1] + 2.0, float(t[-1])))
            for m in (self.result.measurements if self.result is not None else []):
                if m.name.startswith("safe."):
                    self.at.setdefault(m.name, where)
        frozen = [s for s in spans if s[2] == "frozen"]
        if frozen:
            self.at.setdefault("frozen_s", (f"{a}-stroke", max(frozen[0][0] - 2.0, float(t[0])),
                                            min(frozen[0][1] + 2.0, float(t[-1]))))
        self.error(k, t, actual, nominal, cmd, tolerance_mm)
        self.motion(k, t, actual, smooth_s)
        spool = channel(self.rec, f"{a}.spool")
        if spool is not None:
            self.add(f"{a}-valve", f"Actuator {k}: valve spool", f"Actuator {k}: the proportional valve's spool "
                     "position the controller commanded (-1..1, 0 = centre).", "spool [1]", t,
                     [_series("spool", COLOURS["other"], spool, 3)], [{"y": 0.0, "label": "centre"}], spans)

    def safe_spans(self) -> list[list]:
        """Where a fail-safe program held its safe state or ramped back (FW200 <> 0, ``plc.safe_status``)."""
        st = channel(self.rec, "plc.safe_status")
        return [] if st is None else _spans(self.t, np.nan_to_num(st) != 0, "safe",
                                            "fail-safe program: safe state or the way back (FW200 <> 0)")

    def fault_spans(self, k: int) -> list[list]:
        return [[round(a, 3), round(b, 3), "fault", "FAULT (SCON bit 3)"] for a, b in fault_spans(self.rec, k, self.t)]

    def error(self, k, t, actual, nominal, cmd, tolerance_mm) -> None:
        a = f"a{k}"
        series = []
        lag = self.value(f"{a}.cmd_lag_s")
        judged, live = None, self.judged(k)
        if cmd is not None:
            if lag is not None:
                delayed = delayed_by(t, cmd, lag)
                judged = np.where(live, actual - delayed, np.nan)
                series.append(_series(f"actual - commanded, {lag:.3f} s lag removed (judged)", COLOURS["judged"],
                                      judged, 3))
            series.append(_series("actual - commanded (raw)", COLOURS["raw"], actual - cmd, 3, dash=[4, 3]))
        if nominal is not None:
            series.append(_series("actual - CMAX nominal", COLOURS["nominal"], actual - nominal, 3))
        if not series:
            return
        spans = _spans(t, ~live, "unjudged", "not judged: before the lap, no ACK, frozen or the program's safe "
                       "state")
        band = [{"y": s * tolerance_mm, "label": f"{'+-'[s < 0]}{tolerance_mm:g} mm (Table 3-1)"} for s in (1, -1)]
        self.add(f"{a}-error", f"Actuator {k}: tracking error",
                 f"Actuator {k}: actual - commanded after the measured lag (the judged {a}.cmd_tracking_* figures, "
                 "drawn where they are taken), the same without the lag removed, and actual - CMAX nominal; what is "
                 "not judged shaded.", "error [mm]", t, series, band, spans)
        if judged is not None:
            self.see([f"{a}.cmd_lag_s", f"{a}.cmd_tracking_p95_mm", f"{a}.cmd_tracking_rms_mm",
                      f"{a}.cmd_tracking_max_mm"], f"{a}-error", t, judged)
        if nominal is not None:
            self.see([f"{a}.tracking_p95_mm", f"{a}.tracking_rms_mm", f"{a}.tracking_max_mm",
                      f"{a}.final_error_mm"], f"{a}-error", t, actual - nominal, mask=live)

    def motion(self, k, t, actual, smooth_s) -> None:
        a = f"a{k}"
        spec = self.meta.get("motion", {}) or {}
        window = t >= spec.get("from_s", -np.inf)
        if np.count_nonzero(window) < 3:
            return
        smooth = spec.get("smooth_s", smooth_s)
        tw, pos, vel, acc = motion_for_plot(t[window], (actual[window] - self.stroke_ref_mm) / 1000.0, smooth,
                                            spec.get("resample_s"))
        self.peaks[a] = {"position_m": peak(pos), "velocity_m_s": peak(vel), "acceleration_m_s2": peak(acc)}
        lim = self.limits
        series = [_series("position", COLOURS["actual"], pos / lim["position_m"], 4, scale=lim["position_m"], unit="m"),
                  _series("velocity", COLOURS["nominal"], vel / lim["velocity_m_s"], 4, scale=lim["velocity_m_s"],
                          unit="m/s"),
                  _series("acceleration", COLOURS["cmd"], acc / lim["acceleration_m_s2"], 4,
                          scale=lim["acceleration_m_s2"], unit="m/s^2")]
        lines = [{"y": s, "label": f"Table 5-1 limit ({lim['position_m']:g} m, {lim['velocity_m_s']:g} m/s, "
                  f"{lim['acceleration_m_s2']:g} m/s^2)"} for s in (1.0, -1.0)]
        self.add(f"{a}-motion", f"Actuator {k}: Table 5-1",
                 f"Actuator {k}: the actual stroke about {self.stroke_ref_mm:g} mm, its velocity and acceleration as "
                 f"fractions of their Table 5-1 limits (smoothing {smooth or 0:g} s, as measured; the legend gives "
                 "the values).", "fraction of the limit", tw, series, lines)
        for key, y in (("position_peak_m", pos), ("velocity_peak_m_s", vel), ("acceleration_peak_m_s2", acc)):
            self.see([f"{a}.actual.{key}"], f"{a}-motion", tw, y)     # the commanded peaks: not drawn here

    # --- the platform -----------------------------------------------------------------------------
    def platform(self, platform_joints_m) -> None:
        rec, t = self.rec, self.t
        if not all(f"a{k}.actual_mm" in rec for k in (1, 2, 3)) or any(is_held(rec, k, self.meta) for k in (2, 3)):
            return
        self.rear_pair()
        from hil.report.view3d import pose_from_strokes
        b = np.asarray(platform_joints_m, dtype=np.float64)
        span_mm = 1e3 * float(b[1][1] - b[2][1])        # roll as the verdict takes it: stroke2 - stroke3
        cmd = [channel(rec, f"a{k}.stroke_cmd_mm") for k in (1, 2, 3)]
        act = [channel(rec, f"a{k}.actual_mm") for k in (1, 2, 3)]
        lag = self.value("roll.cmd_lag_s")
        roll_series, pitch_series = [], []
        act_roll = np.degrees((act[1] - act[2]) / span_mm)
        # pitch: the small-angle pose of the strokes over the platform joints (hil.report.view3d)
        pitch = lambda s: np.degrees(pose_from_strokes(np.column_stack(s), b, self.stroke_ref_mm)[:, 2])  # noqa: E731
        if all(c is not None for c in cmd):
            cmd_roll = np.degrees((cmd[1] - cmd[2]) / span_mm)
            roll_series.append(_series("commanded", COLOURS["cmd"], cmd_roll, 3))
            pitch_series.append(_series("commanded", COLOURS["cmd"], pitch(cmd), 3))
        roll_series.append(_series("actual", COLOURS["actual"], act_roll, 3))
        pitch_series.append(_series("actual", COLOURS["actual"], pitch(act), 3))
        err = None
        if roll_series[0]["label"] == "commanded" and lag is not None:
            live = self.judged(2, ack=False) & self.judged(3, ack=False)
            err = np.where(live, act_roll - delayed_by(t, roll_series[0]["values"], lag), np.nan)
            roll_series.append(_series(f"actual - commanded, {lag:.3f} s lag removed (judged)", COLOURS["judged"],
                                       err, 3))
        for name, body in (("roll", "body.roll_rad"), ("pitch", "body.pitch_rad")):
            y = channel(rec, body)
            if y is not None:
                (roll_series if name == "roll" else pitch_series).append(
                    _series("platform body", COLOURS["grey"], np.degrees(y), 3, dash=[2, 2]))
        lim = self.limit("roll.error_rms_deg")
        lines = [{"y": s * lim, "label": f"roll.error_rms_deg limit +-{lim:g} deg (on the RMS)"}
                 for s in (1, -1)] if lim is not None else []
        self.add("roll", "Platform roll", "Roll from the rear pair (stroke2 - stroke3 over the rear joints' span): "
                 "commanded, actual, the error the verdict judges (after the measured lag), and the platform body's.",
                 "roll [deg]", t, roll_series, lines)
        self.see(["roll.error_rms_deg", "roll.gain", "roll.cmd_lag_s"], "roll", t, err)
        self.add("pitch", "Platform pitch", "Pitch from the strokes (their small-angle pose over the platform "
                 "joints): commanded, actual and the platform body's.", "pitch [deg]", t, pitch_series)

    def rear_pair(self) -> None:
        """As hil.acceptance.lap ``_rear_pair``: over the lap, the errors NaN where a rear axis is not live."""
        rec, t, sel = self.rec, self.t, self.in_lap
        n = [channel(rec, f"a{k}.nominal_mm") for k in (2, 3)]
        if any(x is None for x in n) or np.count_nonzero(sel) < 10:
            return
        both = self.judged(2, ack=False, passing=False) & self.judged(3, ack=False, passing=False)
        e = [np.where(both, channel(rec, f"a{k}.actual_mm") - n[i], np.nan) for i, k in enumerate((2, 3))]
        err = 0.5 * (e[0] - e[1])
        ap = antiphase(t[sel], e[0][sel], e[1][sel], n[0][sel], n[1][sel])
        wt = np.asarray(ap.window_t, dtype=np.float64)
        p2p = np.full(t.size, np.nan)
        if wt.size:
            i = np.searchsorted(wt, t, side="right") - 1
            ok = (i >= 0) & (t < wt[np.clip(i, 0, None)] + 1.0) & sel
            p2p[ok] = np.asarray(ap.error_p2p)[i[ok]]
        spans = [[round(float(w), 3), round(float(w) + 1.0, 3), "unexplained", "window the nominal does not explain"]
                 for w, u in zip(wt, ap.unexplained) if u]
        if ap.unstable:
            spans.append([round(ap.from_s, 3), round(ap.reach_s + 1.0, 3), "growth",
                          f"growth {ap.from_mm:.1f} -> {ap.reach_mm:.1f} mm"])
        self.add("antiphase", "Rear pair: antiphase error",
                 "The rear pair's antiphase tracking error (e2 - e3) / 2 (actual - CMAX nominal) and its detrended "
                 "peak-to-peak in 1 s windows; windows the antiphase nominal cannot explain shaded, the growth the "
                 "verdict found marked (hil.acceptance.antiphase).", "error [mm]", t,
                 [_series("(e2 - e3) / 2", COLOURS["actual"], err, 3),
                  _series("1 s peak-to-peak", COLOURS["judged"], p2p, 3)],
                 [{"y": 10.0, "label": "10 mm: the growth must reach it (issue 8)"}], spans)
        if ap.unstable:
            self.at.setdefault("rear.antiphase_unstable", ("antiphase", round(max(ap.from_s - 2.0, float(t[0])), 3),
                                                           round(min(ap.reach_s + 8.0, float(t[-1])), 3)))
        else:
            self.see(["rear.antiphase_unstable"], "antiphase", t, p2p)

    def spool_spectra(self) -> None:
        """One frequency chart: each driven axis's spool spectrum over the lap (hil.acceptance.valve_cost's
        ``spectrum``, whose share above 10 Hz is judged), the part above 10 Hz shaded."""
        from hil.acceptance.valve_cost import SPECTRAL_SPLIT_HZ, spectrum
        if self.t.size < 64:
            return
        fs = 1.0 / float(np.median(np.diff(self.t)))
        f, series = None, []
        for j, k in enumerate(actuators_in(self.rec)):
            spool = channel(self.rec, f"a{k}.spool")
            if spool is None or is_held(self.rec, k, self.meta):
                continue
            x = spool[self.in_lap & np.isfinite(spool)]
            if x.size < 64:
                continue
            spec = spectrum(x, fs)
            if spec is None:
                continue
            f, pxx = spec
            series.append(_series(f"actuator {k}", list(COLOURS.values())[j % len(COLOURS)],
                                  np.where(pxx > 0, pxx, np.nan), 10))
        if not series:
            return
        top = f <= SPECTRAL_SPLIT_FMAX_HZ
        for sr in series:
            sr["values"] = sr["values"][top]
        spans = [[SPECTRAL_SPLIT_HZ, float(f[top][-1]), "unexplained", f"above {SPECTRAL_SPLIT_HZ:g} Hz"]]
        self.charts.append({"id": "spool-spectrum", "title": "Valve spools: spectrum", "x": "frequency",
                            "caption": "Power spectral density of each driven axis's spool position over the lap "
                            f"(Welch, mean removed; up to {SPECTRAL_SPLIT_FMAX_HZ:g} Hz): the share above "
                            f"{SPECTRAL_SPLIT_HZ:g} Hz (shaded) is a{{k}}.spool_power_above_10hz.",
                            "y_label": "PSD [1/Hz]", "t": json_floats(f[top], 3),
                            "series": [{**{k: v for k, v in sr.items() if k not in ("values", "digits")},
                                        "values": json_floats(sr["values"], 12)} for sr in series],
                            "lines": [], "spans": spans})

    def extra(self, specs: Sequence[tuple], units: Mapping[str, str]) -> None:
        for i, spec in enumerate(specs):
            title, names = spec[0], spec[1]
            cid = spec[2] if len(spec) > 2 else f"extra_{i}"
            series = []
            for j, n in enumerate(names):
                y = channel(self.rec, n)
                if y is None:
                    raise ValueError(f"extra plot {title!r}: unknown channel {n!r}")
                colour = list(COLOURS.values())[j % len(COLOURS)]
                series.append(_series(f"{n} [{units.get(n, '')}]", colour, y, 4))
            self.add(cid, title, title, "", self.t, series)


def chart_data(recording, result=None, *, tolerance_mm: float = 1.0, smooth_s: float | None = 0.02,
               max_points: int = MAX_POINTS, extra: Sequence[tuple] = (), time_channel: str = "t_s",
               platform_joints_m=None, limits: Mapping[str, float] | None = None,
               stroke_ref_mm: float = STROKE_REF_MM) -> dict[str, Any] | None:
    """The page's charts (JSON-able, ``hil-charts/1``; module doc), or None without samples.

    ``limits``: Table 5-1 by name (default hil.table_5_1); ``platform_joints_m``: for roll and pitch
    (default the run's ``metadata['platform_joints_m']``, else seed 2.3.1). ``links``: per failed
    measurement a chart shows, {chart, t0, t1}; ``plotted_peaks``: per actuator the Table 5-1 peaks
    its motion chart shows.
    """
    if recording is None or time_channel not in recording or len(recording[time_channel]) < 2:
        return None
    c = _Charts(recording, result, max_points, time_channel, limits or table_5_1.BY_NAME, stroke_ref_mm)
    for k in actuators_in(recording):
        c.actuator(k, tolerance_mm, smooth_s)
    if platform_joints_m is None:
        from hil.report.view3d import SEED_GEOMETRY
        platform_joints_m = c.meta.get("platform_joints_m") or SEED_GEOMETRY["platform_joints_m"]
    c.spool_spectra()
    c.platform(platform_joints_m)
    units = getattr(recording, "units", {}) or {}
    c.extra(extra, units)
    failed = [m.name for m in result.measurements if m.outcome == "FAIL"] if result is not None else []
    links = {n: {"chart": c.at[n][0], "t0": c.at[n][1], "t1": c.at[n][2]} for n in failed if n in c.at}
    return {"format": "hil-charts/1", "charts": c.charts, "links": links, "plotted_peaks": c.peaks,
            "lap_start_s": c.lap_start if c.lap_start > c.t[0] else None}


def motion_for_plot(t: np.ndarray, pos_m: np.ndarray, smooth_s: float | None, resample_s: float | None):
    """signals.motion_series as the measurement takes it; NaN samples bridged by linear interpolation
    first (and NaN again in the result when nothing was resampled)."""
    ok = np.isfinite(pos_m)
    if ok.sum() < 3:
        nan = np.full_like(pos_m, np.nan)
        return t, pos_m, nan, nan
    filled = pos_m if ok.all() else np.interp(t, t[ok], pos_m[ok])
    tt, x, v, a = motion_series(t, filled, smooth_s, resample_s)
    if not ok.all() and not resample_s:
        x, v, a = pos_m, np.where(ok, v, np.nan), np.where(ok, a, np.nan)
    return tt, x, v, a


def peak(y: np.ndarray) -> float | None:
    return float(np.nanmax(np.abs(y))) if np.isfinite(y).any() else None
