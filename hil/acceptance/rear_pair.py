"""The rear pair moving together on the platform body (seed 6.2): antiphase roll motion and its growth.

Seed 6.2: each rear loop tracked alone, and "became unstable" when both moved together. The rear
pair of three_axis.awl is driven in antiphase roll (front held at 70 mm): a +-amplitude sine
(the seals keep sliding, as on a lap) or a step that is then held. The antiphase tracking error
(e2 - e3) / 2 is measured in 1 s windows of raw, detrended peak-to-peak (signals.oscillation_growth).

Coulomb friction holds a small oscillation at rest, so a step that is held decays even where the
loop and body are unstable; ``friction=False`` removes it to expose the linear behaviour of loop +
body. ``python -m hil.acceptance.rear_pair`` prints the sweep over roll inertia.
"""
from __future__ import annotations

import argparse
import math
from dataclasses import dataclass

import numpy as np

from plc_emulator.station import Station

from ..axis.measure import drive, start_up
from ..platform_body import LoadCase, leg_mass_matrix
from ..rig import DEFAULT_RIG, VirtualRig
from ..rig_config import RigConfig, load_rig_config
from . import signals
from .step import THREE_AXIS

WINDOW_S = 1.0
#: a window may dip this much below the previous one inside a growth episode: the steady part of a
#: noisy limit cycle on the DR2 lap varies by up to ~20 % from window to window
MAX_DROP = 0.25
GROWTH_FACTOR, GROWTH_MIN_S, GROWTH_MIN_MM = 2.0, 3.0, 10.0
NO_FRICTION = {"friction_coulomb": 0.0, "friction_static": 0.0}


@dataclass(frozen=True)
class RearMotion:
    """Antiphase error growth [mm per 1 s window], faults, antiphase modal mass [kg/leg], front error [mm]."""

    growth: signals.OscillationGrowth
    faults: tuple
    antiphase_mass_kg: float
    front_max_mm: float

    @property
    def growing(self) -> bool:
        """The issue-8 criterion (:func:`is_unstable`)."""
        return is_unstable(self.growth)

    @property
    def rate_per_s(self) -> float:
        """Initial exponential rate [1/s] of the window p2p (least squares of log p2p over the first 4 s)."""
        p = np.maximum(self.growth.window_p2p[:5], 1e-3)
        return float(np.polyfit(np.arange(p.size) * self.growth.window_s, np.log(p), 1)[0])


def antiphase_growth(t, e2_mm, e3_mm) -> signals.OscillationGrowth:
    """Growth of the rear pair's antiphase tracking error (e2 - e3) / 2 [mm] in 1 s windows."""
    return signals.oscillation_growth(t, 0.5 * (np.asarray(e2_mm) - np.asarray(e3_mm)), WINDOW_S, MAX_DROP)


def is_unstable(growth: signals.OscillationGrowth) -> bool:
    """The issue-8 criterion: the 1 s p2p at least doubles over 3 s or more and reaches 10 mm."""
    return signals.is_growing(growth, GROWTH_FACTOR, GROWTH_MIN_S, GROWTH_MIN_MM)


def rear_motion(cfg: RigConfig, load: LoadCase, motion: str = "sine", amplitude_mm: int = 10,
                freq_hz: float = 0.25, seconds: float = 15.0, friction: bool = True) -> RearMotion:
    """Rear pair in antiphase from 70 mm through three_axis.awl: a sine [mm, Hz] or a held step."""
    if motion not in ("sine", "step"):
        raise ValueError(f"motion must be 'sine' or 'step', got {motion!r}")
    if not friction:
        cfg = cfg.with_axis(**NO_FRICTION)
    rig = VirtualRig(Station.from_file(THREE_AXIS), cfg, "3dof", load)
    start_up(rig, 70, axes=(1, 2, 3))
    drive(rig, lambda t: (70, 70, 70), 2.0, record=False)
    t0 = rig.t_s

    def strokes(t: float) -> tuple[int, int, int]:
        s = amplitude_mm if motion == "step" else int(round(amplitude_mm * math.sin(2 * math.pi * freq_hz * (t - t0))))
        return 70, 70 + s, 70 - s

    tr = drive(rig, strokes, seconds)
    e = (tr.actual_m - tr.nominal_m) * 1e3
    m = leg_mass_matrix(load, rig.platform.platform_joints_m)
    return RearMotion(antiphase_growth(tr.t_s, e[:, 1], e[:, 2]), tuple(a.fault for a in rig.axes),
                      float(m[1, 1] - m[1, 2]), float(np.abs(e[:, 0]).max()))


def _row(label: str, inertia: float, linear: RearMotion, sliding: RearMotion) -> str:
    p = sliding.growth.window_p2p
    return (f"| {label} | {inertia:g} | {linear.antiphase_mass_kg:.0f} | {linear.rate_per_s:+.2f} | "
            f"{'yes' if linear.growing else 'no'} | {p[0]:.1f} -> {p.max():.1f} | "
            f"{'yes' if sliding.growing else 'no'} | {sliding.front_max_mm:.2f} |")


def main(argv=None) -> None:
    """Print the roll-inertia sweep as a markdown table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rig", default=str(DEFAULT_RIG), help="rig YAML")
    ap.add_argument("--loads", default="empty,driver", help="load cases to sweep (comma list)")
    ap.add_argument("--inertias", default="4,8,14.5,25,40", help="roll inertias about the CG [kg m^2]")
    args = ap.parse_args(argv)
    cfg = load_rig_config(args.rig)
    print("| load | roll inertia about the CG [kg m^2] | antiphase mass [kg/leg] | linear rate, friction off [1/s] "
          "| grows, friction off | +-10 mm 0.25 Hz sine: p2p first -> max [mm] | grows | front max error [mm] |")
    print("|---|---|---|---|---|---|---|---|")
    for name in args.loads.split(","):
        base = cfg.load_case(name)
        extra = [float(v) for v in args.inertias.split(",") if float(v) != base.inertia_roll_kg_m2]
        for inertia in sorted([base.inertia_roll_kg_m2] + extra):
            load = base.with_roll_inertia(inertia)
            linear = rear_motion(cfg, load, amplitude_mm=1, friction=False)
            sliding = rear_motion(cfg, load)
            label = f"{name}{' (case)' if inertia == base.inertia_roll_kg_m2 else ''}"
            print(_row(label, inertia, linear, sliding), flush=True)


if __name__ == "__main__":
    main()
