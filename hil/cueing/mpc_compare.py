"""mpc against the classical washout: sensed-motion scores and hard-constraint checks, per lap and platform.

    python -m hil.cueing.mpc_compare [--lap dr2|PATH|manoeuvre:NAME ...] [--platforms 3dof,2dof]
                                     [--reference held,preview] [--json FILE]

prints, for every case (lap x platform), one table: per channel RMSE / correlation / false-cue
episodes of `mpc` (each reference asked for), the tuned classical baseline
(fixtures/cueing/<platform>-tuned.yaml) and the shipped classical mode (fixtures/cueing/<platform>.yaml);
the weighted sensed-motion RMSE; the hard-constraint violations; for mpc the fallbacks and solve times.

Scores are exactly `hil fidelity`'s (hil.cueing.fidelity: vehicle_motion, simulator_motion, scores,
Vestibular). The weighted sensed-motion RMSE is sqrt(mean over the platform's channels of
(RMSE_c / threshold_c)^2): each channel in units of its perception threshold (Tables 4-1, 4-2),
over the channels the platform can move (3dof fx fy fz wx wy; 2dof fx fz wy); `W6` is the same over
all six channels. The constraint checks are on the commanded strokes, with the measurements the
reports use (see `constraint_violations`).
"""
from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hil.cueing import kinematics as kin
from hil.cueing.config import FIXTURES, load_config
from hil.cueing.fidelity import CHANNELS, TABLE_5_1, scores
from hil.cueing.stimulus import simulator_motion, vehicle_motion
from hil.cueing.modes import CueingMode, CueResult, motion_limits
from hil.cueing.telemetry import DT_S, Stream
from hil.cueing.vestibular import CANAL_THRESHOLD_RADPS, OTO_THRESHOLD_MPS2, Vestibular
from hil.stroke_window import STROKE_WINDOW_MM

THRESHOLDS = dict(zip((c for c, _ in CHANNELS), (*OTO_THRESHOLD_MPS2, *CANAL_THRESHOLD_RADPS)))
#: the channels each platform can move (no yaw; the partial 2-DOF has no roll)
METRIC_CHANNELS = {"3dof": ("fx", "fy", "fz", "wx", "wy"), "2dof": ("fx", "fz", "wy")}
ALL_CHANNELS = tuple(c for c, _ in CHANNELS)
#: the moving actuators (1-based) of each platform
MOVING = {"3dof": (1, 2, 3), "2dof": (1,)}
TILT_RATE_RADPS = tuple(np.deg2rad((3.0, 3.6)))   # roll, pitch: canal thresholds (4.4.1)
LAP_REF_MM = 70.0                         # the lap report's position reference (zero point)


@dataclass
class Case:
    """One cueing run scored: per-channel scores, weighted RMSE, violations, solver statistics."""

    label: str
    scores: dict
    weighted: float
    weighted_all: float
    violations: dict
    counts: dict = field(default_factory=dict)
    timing: dict = field(default_factory=dict)
    excess: float = 0.0

    def to_dict(self) -> dict:
        """JSON-ready."""
        return {"label": self.label, "weighted_rmse": self.weighted, "weighted_rmse_all": self.weighted_all,
                "scores": self.scores, "violations": self.violations, "excess": self.excess,
                "counts": self.counts, "timing": self.timing}


def sensed(stream: Stream, result: CueResult | None = None) -> np.ndarray:
    """Sensed motion (N, 6), thresholded, as `hil fidelity`: the vehicle's, or the simulator's of result."""
    vest = Vestibular(DT_S)
    f, w = vehicle_motion(stream) if result is None else simulator_motion(result)
    return np.column_stack([vest.sense_force(f), vest.sense_rotation(w)])


def weighted_rmse(channel_scores: dict, channels) -> float:
    """sqrt(mean over channels of (RMSE / perception threshold)^2): RMSE in threshold units."""
    return float(np.sqrt(np.mean([(channel_scores[c]["rmse"] / THRESHOLDS[c]) ** 2 for c in channels])))


def constraint_series(result: CueResult, platform: str) -> dict:
    """Each hard constraint's measured series on the commanded strokes of the moving legs, with its
    limit: {name: (|values| (samples,), limit)}. The measurements:

    * `table5_1_*`: |stroke - rest| <= 0.1 m, |v| <= 0.2 m/s, |a| <= 2 m/s^2 of the unquantised
      strokes by np.gradient (the `hil fidelity` verdict, hil.cueing.modes.motion_limits);
    * `lap_*`: the same limits on the frame strokes as `hil lap` measures the commanded stroke
      (hil.acceptance.lap: 10 ms samples, 50 ms moving average, position about the 70 mm zero point;
      velocity and acceleration without the few samples at each end of the lap, where `hil lap`'s
      series continues into the ramps and this one stops);
    * `window_low`, `window_high`: frame and unquantised strokes inside the 10..130 mm program window
      / software end positions (as the distance below 10 mm and above 130 mm);
    * `tilt_rate_*`: |d roll/dt| <= 3 deg/s, |d pitch/dt| <= 3.6 deg/s (np.gradient) of the pose the
      strokes give (FK, as `hil fidelity`'s simulator motion).
    """
    from hil.acceptance import signals
    from hil.acceptance.lap import SMOOTH_S
    cols = [k - 1 for k in MOVING[platform]]
    s = np.asarray(result.stroke_mm, float)
    rest = kin.legs_to_stroke_mm(kin.ik3_legs(0.0, 0.0, 0.0)) + kin.STROKE_OFFSET_MM
    sm = s[:, cols] / 1000.0
    v = np.gradient(sm, DT_S, axis=0)
    a = np.gradient(v, DT_S, axis=0)
    out = {"table5_1_stroke": (np.abs(sm - rest[cols] / 1000.0), TABLE_5_1["stroke_m"]),
           "table5_1_velocity": (np.abs(v), TABLE_5_1["velocity_mps"]),
           "table5_1_acceleration": (np.abs(a), TABLE_5_1["acceleration_mps2"])}
    frame = np.asarray(result.frame_strokes, float)
    t = DT_S * np.arange(len(frame))
    # in `hil lap` the frames go on into the ramps; here the series ends with the lap, so the
    # samples whose smoothing windows the ends cut short (the window shrinks there) are left out
    edge = 2 * (int(round(SMOOTH_S / DT_S)) // 2) + 1
    inner = slice(edge, max(edge, len(frame) - edge))
    lap = {"position": [], "velocity": [], "acceleration": []}
    for c in cols:
        _, xa, vv, aa = signals.motion_series(t, frame[:, c] / 1000.0, SMOOTH_S)
        lap["position"].append(np.abs(xa - LAP_REF_MM / 1000.0))
        lap["velocity"].append(np.abs(vv[inner]))
        lap["acceleration"].append(np.abs(aa[inner]))
    for k, lim in (("position", "stroke_m"), ("velocity", "velocity_mps"), ("acceleration", "acceleration_mps2")):
        out[f"lap_{k}"] = (np.column_stack(lap[k]), TABLE_5_1[lim])
    lo, hi = STROKE_WINDOW_MM
    both = np.concatenate([frame, s], axis=1)
    out["window_low"] = (np.max(lo - both, axis=1), 0.0)
    out["window_high"] = (np.max(both - hi, axis=1), 0.0)
    fk = kin.fk3(kin.stroke_mm_to_legs(s - kin.STROKE_OFFSET_MM))
    for name, ang, lim in (("roll", fk.roll_rad, TILT_RATE_RADPS[0]), ("pitch", fk.pitch_rad, TILT_RATE_RADPS[1])):
        bad = ~np.isfinite(ang)       # a pose FK cannot find counts as a violation of both
        rate = np.abs(np.gradient(np.nan_to_num(ang), DT_S))
        out[f"tilt_rate_{name}"] = (np.where(bad, np.inf, rate), lim)
    return out


def constraint_violations(result: CueResult, platform: str) -> dict:
    """Samples breaking each hard constraint (constraint_series), on the commanded strokes."""
    eps = 1e-9
    return {k: int(np.count_nonzero(np.any(x.reshape(len(x), -1) > lim + eps, axis=1)))
            for k, (x, lim) in constraint_series(result, platform).items()}


def constraint_excess(result: CueResult, platform: str) -> float:
    """How far the worst sample of each constraint is beyond its limit, summed (relative to the limit;
    the window in units of 10 mm): 0 when every constraint holds; the tuner's penalty."""
    total = 0.0
    for k, (x, lim) in constraint_series(result, platform).items():
        peak = float(np.max(x)) if np.size(x) else 0.0
        scale = 10.0 if k.startswith("window") else lim
        total += max(0.0, peak - lim) / scale if np.isfinite(peak) else 10.0
    return total


def max_motion(result: CueResult) -> dict:
    """Per-actuator maxima the fidelity report shows (m, m/s, m/s^2), for the tables."""
    return {k: [round(float(x), 4) for x in v] for k, v in motion_limits(result).items()}


def evaluate(stream: Stream, mode: CueingMode, platform: str, label: str, veh: np.ndarray | None = None) -> Case:
    """Run one mode on one lap and score it against the vehicle."""
    veh = sensed(stream) if veh is None else veh
    res = mode.run(stream)
    sim = sensed(stream, res)
    ch = {c: scores(veh[:, i], sim[:, i], veh[:, i]) for i, c in enumerate(ALL_CHANNELS)}
    case = Case(label, ch, weighted_rmse(ch, METRIC_CHANNELS[platform]), weighted_rmse(ch, ALL_CHANNELS),
                constraint_violations(res, platform), dict(res.counts), dict(res.timing))
    case.excess = constraint_excess(res, platform)
    return case


def rest_case(stream: Stream, platform: str, veh: np.ndarray | None = None) -> Case:
    """A platform that does not move (strokes at rest throughout), scored like a mode."""
    from hil.cueing.modes import pose_fields, quantise_strokes
    n = len(stream)
    rest = kin.legs_to_stroke_mm(kin.ik3_legs(0.0, 0.0, 0.0)) + kin.STROKE_OFFSET_MM
    strokes = np.tile(rest, (n, 1))
    z = np.zeros(n)
    res = CueResult("rest", stream.t_s, (), np.zeros((n, 0)), ("heave_m", "roll_rad", "pitch_rad"),
                    np.zeros((n, 3)), strokes, quantise_strokes(strokes), pose_fields(z, z, z))
    veh = sensed(stream) if veh is None else veh
    sim = sensed(stream, res)
    ch = {c: scores(veh[:, i], sim[:, i], veh[:, i]) for i, c in enumerate(ALL_CHANNELS)}
    return Case("rest", ch, weighted_rmse(ch, METRIC_CHANNELS[platform]), weighted_rmse(ch, ALL_CHANNELS),
                constraint_violations(res, platform))


def mpc_mode(platform: str, reference: str = "held") -> CueingMode:
    """The shipped mpc configuration on a platform with a reference (held | preview)."""
    cfg = load_config("mpc").replace(platform=platform, reference=reference)
    if platform == "2dof":
        cfg = cfg.replace(name="mpc-2dof")
    return CueingMode("mpc", cfg)


def baseline_modes(platform: str) -> dict:
    """The classical configurations compared against: tuned (if present) and shipped."""
    out = {}
    tuned = FIXTURES / f"{platform}-tuned.yaml"
    if tuned.exists():
        out[f"{platform}-tuned"] = CueingMode(str(tuned))
    out[platform] = CueingMode(platform)
    return out


def laps(names) -> dict:
    """Streams by name: 'dr2' (skipped if absent), 'manoeuvre:NAME', 'manoeuvres' (all four), or a path."""
    from hil.cueing.lap_names import named_lap
    from hil.cueing.manoeuvres import MANOEUVRES, PREFIX, manoeuvre
    from hil.cueing.laps import load_lap
    out = {}
    for name in names:
        if name == "manoeuvres":
            out.update({PREFIX + k: f() for k, f in MANOEUVRES.items()})
        elif name.startswith(PREFIX):
            out[name] = manoeuvre(name)
        elif name == "dr2":
            path = named_lap("dr2")
            if path.exists():
                out["dr2"] = load_lap(path)
            else:
                print(f"dr2: {path} not found, skipped", file=sys.stderr)
        else:
            out[Path(name).name] = load_lap(name)
    return out


def compare(streams: dict, platforms=("3dof", "2dof"), references=("held",)) -> dict:
    """Every case: {lap: {platform: [Case, ...]}} (mpc per reference, tuned, shipped)."""
    out: dict = {}
    for lap, stream in streams.items():
        veh = sensed(stream)
        out[lap] = {}
        for plat in platforms:
            cases = [evaluate(stream, mpc_mode(plat, ref), plat, f"mpc ({ref})", veh) for ref in references]
            cases += [evaluate(stream, m, plat, name, veh) for name, m in baseline_modes(plat).items()]
            out[lap][plat] = cases
    return out


def render(lap: str, platform: str, cases: list) -> str:
    """One case's table: channels x modes (RMSE / corr / false cues), weighted RMSE, violations."""
    w = 24
    lines = [f"== {lap}, platform {platform} (weighted over {' '.join(METRIC_CHANNELS[platform])})",
             f"{'channel':10s}" + "".join(f"{c.label:>{w}s}" for c in cases)]
    for ch, unit in CHANNELS:
        cells = [f"{c.scores[ch]['rmse']:.3f}/{c.scores[ch]['corr']:+.2f}/{c.scores[ch]['false_cues']}"
                 for c in cases]
        lines.append(f"{ch + ' ' + unit:10s}" + "".join(f"{x:>{w}s}" for x in cells))
    base = next((c for c in cases if c.label.endswith("-tuned")), cases[-1])
    lines.append(f"{'W':10s}" + "".join(f"{c.weighted:>{w}.3f}" for c in cases))
    rel = [f"{100 * (c.weighted / base.weighted - 1):.1f}%" if base.weighted > 0 else "n/a" for c in cases]
    lines.append(f"{'vs ' + base.label:10s}" + "".join(f"{x:>{w}s}" for x in rel))
    lines.append(f"{'W6':10s}" + "".join(f"{c.weighted_all:>{w}.3f}" for c in cases))
    lines.append(f"{'violations':10s}" + "".join(f"{sum(c.violations.values()):>{w}d}" for c in cases))
    for c in cases:
        bad = {k: v for k, v in c.violations.items() if v}
        if bad:
            lines.append(f"  {c.label}: {bad}")
        if c.timing:
            t = c.timing
            lines.append(f"  {c.label}: fallbacks {c.counts.get('fallbacks', 0)}, "
                         f"clipped {c.counts.get('clipped', 0)}, "
                         f"over {t['budget_ms']:g} ms {t['over_budget']}; solve p50 {t['solve_ms_p50']:.3f} ms "
                         f"p99 {t['solve_ms_p99']:.3f} ms max {t['solve_ms_max']:.3f} ms; "
                         f"real-time factor {t.get('realtime_factor', float('nan')):.1f}")
    lines.append("  cells: RMSE / correlation / false-cue episodes (hil fidelity's scores)")
    return "\n".join(lines)


def main(argv=None) -> int:
    """Print the comparison table of every case; optionally write it as JSON."""
    p = argparse.ArgumentParser(prog="python -m hil.cueing.mpc_compare", description=__doc__.split("\n\n")[0])
    p.add_argument("--lap", action="append", default=None,
                   help="dr2, manoeuvres, manoeuvre:NAME or a LAP path (repeatable; default dr2 and manoeuvres)")
    p.add_argument("--platforms", default="3dof,2dof")
    p.add_argument("--reference", default="held", help="comma list of held, preview")
    p.add_argument("--json", default=None, metavar="FILE")
    args = p.parse_args(argv)
    platforms = tuple(x for x in args.platforms.split(",") if x)
    refs = tuple(x for x in args.reference.split(",") if x)
    if any(x not in METRIC_CHANNELS for x in platforms) or any(r not in ("held", "preview") for r in refs):
        print("python -m hil.cueing.mpc_compare: --platforms from 3dof,2dof; --reference from held,preview",
              file=sys.stderr)
        return 2
    result = compare(laps(args.lap or ["dr2", "manoeuvres"]), platforms, refs)
    for lap, per in result.items():
        for plat, cases in per.items():
            print(render(lap, plat, cases))
            print()
    if args.json:
        Path(args.json).write_text(json.dumps({lap: {plat: [c.to_dict() for c in cases] for plat, cases in per.items()}
                                               for lap, per in result.items()}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
