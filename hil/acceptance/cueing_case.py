"""One cueing mode on one lap, scored and checked: sensed-motion scores against the vehicle
(hil.perception.fidelity) and the hard constraints on the commanded strokes (Table 5-1 as `hil fidelity`
and `hil lap` measure it, the program's stroke window, the tilt-rate thresholds). What the mpc
comparison, the classical baseline's tuner and `hil tune` all judge a mode by."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hil.acceptance import signals
from hil.acceptance.fidelity import TABLE_5_1
from hil.cueing import kinematics as kin
from hil.cueing.config import FIXTURES, load_config
from hil.cueing.modes import NEUTRAL_LEGS_M, CueingMode, CueResult, motion_limits
from hil.cueing.realised_pose import simulator_motion
from hil.motion_smoothing import SMOOTH_S
from hil.perception.fidelity import headline, sense
from hil.perception.stimulus import vehicle_motion
from hil.stroke_window import STROKE_WINDOW_MM
from hil.telemetry.stream import DT_S, Stream

#: the moving actuators (1-based) of each platform
MOVING = {"3dof": (1, 2, 3), "2dof": (1,)}
TILT_RATE_RADPS = tuple(np.deg2rad((3.0, 3.6)))   # roll, pitch: canal thresholds (4.4.1)
LAP_REF_MM = 70.0                         # the lap report's position reference (zero point)

#: the commanded strokes of the platform at rest (the neutral pose through the plugin's IK) [mm]
REST_STROKES_MM = kin.legs_to_stroke_mm(NEUTRAL_LEGS_M) + kin.STROKE_OFFSET_MM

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
    samples: int = 0
    headline: dict = field(default_factory=dict)   # hil.perception.fidelity.headline, without its channels

    def to_dict(self) -> dict:
        """JSON-ready."""
        return {"label": self.label, "weighted_rmse": self.weighted, "weighted_rmse_all": self.weighted_all,
                "headline": self.headline, "scores": self.scores, "violations": self.violations,
                "excess": self.excess, "counts": self.counts, "timing": self.timing, "samples": self.samples}


def _case(label: str, veh: np.ndarray, sim: np.ndarray, result: CueResult, platform: str) -> Case:
    h = headline(veh, sim, platform)
    case = Case(label, h.pop("channels"), h["w"], h["w6"], constraint_violations(result, platform),
                dict(result.counts), dict(result.timing), headline=h)
    case.excess = constraint_excess(result, platform)
    case.samples = len(sim)
    return case


def sensed(stream: Stream, result: CueResult | None = None) -> np.ndarray:
    """Sensed motion (N, 6), thresholded, as `hil fidelity`: the vehicle's, or the simulator's of result."""
    return sense(*(vehicle_motion(stream) if result is None else simulator_motion(result)))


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
    cols = [k - 1 for k in MOVING[platform]]
    s = np.asarray(result.stroke_mm, float)
    rest = REST_STROKES_MM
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
    return _case(label, veh, sensed(stream, res), res, platform)


def rest_case(stream: Stream, platform: str, veh: np.ndarray | None = None) -> Case:
    """A platform that does not move (strokes at rest throughout), scored like a mode."""
    from hil.cueing.modes import pose_fields, quantise_strokes
    n = len(stream)
    rest = REST_STROKES_MM
    strokes = np.tile(rest, (n, 1))
    z = np.zeros(n)
    res = CueResult("rest", stream.t_s, (), np.zeros((n, 0)), ("heave_m", "roll_rad", "pitch_rad"),
                    np.zeros((n, 3)), strokes, quantise_strokes(strokes), pose_fields(z, z, z))
    veh = sensed(stream) if veh is None else veh
    return _case("rest", veh, sensed(stream, res), res, platform)


def mpc_mode(platform: str, reference: str = "held", earlier: str | None = None) -> CueingMode:
    """The shipped mpc configuration on a platform with a reference (held | preview), or the shipped
    mpc-aligned one (lap-aligned; ``earlier``, a LAP, instead of its preview_lap if given)."""
    if reference == "lap-aligned":
        cfg = load_config(FIXTURES / "mpc-aligned.yaml").replace(platform=platform)
        cfg = cfg if earlier is None else cfg.replace(preview_lap=earlier)
    else:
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
