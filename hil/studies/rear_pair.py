"""The rear pair moving together on the platform body (seed 6.2): antiphase roll motion and its growth.

Seed 6.2: each rear loop tracked alone, and "became unstable" when both moved together. The rear
pair of three_axis.awl is driven in antiphase roll (front held at 70 mm): a +-amplitude sine
(the seals keep sliding, as on a lap) or a step that is then held, and judged by
hil.acceptance.antiphase. Coulomb friction holds a small oscillation at rest, so a held step decays
even where loop and body are unstable; ``friction=False`` makes the rear seals frictionless to
expose the linear behaviour of loop + body. ``python -m hil.studies.rear_pair`` prints the sweep over roll inertia.
"""
from __future__ import annotations

import argparse
import math
from dataclasses import dataclass

import numpy as np

from plc_emulator.station import Station

from hil.rig.trace import drive, start_up
from hil.plant.platform_body import LoadCase, leg_mass_matrix
from hil.rig.virtual_rig import DEFAULT_RIG, VirtualRig
from hil.rig.config import RigConfig, load_rig_config
from hil.acceptance.antiphase import Antiphase, antiphase
from hil.acceptance.step import THREE_AXIS
from hil.studies.tool import tool_main

NO_FRICTION = {"friction_coulomb": 0.0, "friction_static": 0.0}
SETTLE_LIMIT_S = 10.0


@dataclass(frozen=True)
class RearMotion:
    """The antiphase measure of one run, its faults, the antiphase modal mass [kg/leg] and front error [mm]."""

    antiphase: Antiphase
    faults: tuple
    antiphase_mass_kg: float
    front_max_mm: float

    @property
    def unstable(self) -> bool:
        """The issue-8 criterion (hil.acceptance.antiphase)."""
        return self.antiphase.unstable


def _rear_without_friction(cfg: RigConfig) -> RigConfig:
    """A copy with the rear pair's seals frictionless (the front leg keeps its friction)."""
    out = cfg.with_axis()
    for i in (1, 2):
        out.axes[i] = dict(out.axes[i], **NO_FRICTION)
    return out


MOTIONS = ("sine", "step", "steps")
STEP_HOLD_S = 2.0


def rear_motion(cfg: RigConfig, load: LoadCase, motion: str = "sine", amplitude_mm: int = 10,
                freq_hz: float = 0.25, seconds: float = 15.0, friction: bool = True) -> RearMotion:
    """Rear pair in antiphase through three_axis.awl: a sine [mm, Hz] or one held step from 70 mm,
    or full steps between -amplitude and +amplitude every ``STEP_HOLD_S`` s (from -amplitude).

    All three axes first stand still with motion complete; ``friction=False`` makes the rear
    pair's seals frictionless (the front keeps its own).
    """
    if motion not in MOTIONS:
        raise ValueError(f"motion must be one of {MOTIONS}, got {motion!r}")
    rig = VirtualRig(Station.from_file(THREE_AXIS), cfg if friction else _rear_without_friction(cfg), "3dof", load)
    start_up(rig, 70, axes=(1, 2, 3))
    # the repeated steps start from -amplitude, so that every step is a full one (2 x amplitude)
    hold = (70, 70 - amplitude_mm, 70 + amplitude_mm) if motion == "steps" else (70, 70, 70)
    t_settle = rig.t_s
    while not rig.ready((1, 2, 3), motion_complete=True) or rig.t_s - t_settle < 1.0:
        if rig.t_s - t_settle > SETTLE_LIMIT_S:
            raise TimeoutError(f"the axes did not settle at {hold} mm within {SETTLE_LIMIT_S:g} s")
        drive(rig, lambda t: hold, 0.1, record=False)
    t0 = rig.t_s

    def strokes(t: float) -> tuple[int, int, int]:
        if motion == "sine":
            s = int(round(amplitude_mm * math.sin(2 * math.pi * freq_hz * (t - t0))))
        elif motion == "steps":
            s = amplitude_mm if int((t - t0) // STEP_HOLD_S) % 2 == 0 else -amplitude_mm
        else:
            s = amplitude_mm
        return 70, 70 + s, 70 - s

    tr = drive(rig, strokes, seconds)
    e = (tr.actual_m - tr.nominal_m) * 1e3
    n = tr.nominal_m * 1e3
    m = leg_mass_matrix(load, rig.platform.platform_joints_m)
    return RearMotion(antiphase(tr.t_s, e[:, 1], e[:, 2], n[:, 1], n[:, 2]), tuple(a.fault for a in rig.axes),
                      float(m[1, 1] - m[1, 2]), float(np.abs(e[:, 0]).max()))


def linear_rear_test(cfg: RigConfig, load: LoadCase) -> RearMotion | None:
    """The linear test of loop and body: a 1 mm antiphase step of the rear pair, then held, with the
    rear seals frictionless; None if the axes did not stand still at 70 mm first (a leg hums)."""
    try:
        return rear_motion(cfg, load, motion="step", amplitude_mm=1, friction=False)
    except TimeoutError:
        return None


def _row(label: str, inertia: float, linear: RearMotion, sliding: RearMotion, steps: RearMotion) -> str:
    p = sliding.antiphase.error_p2p
    runs = (linear, sliding, steps)
    faults = ", ".join(sorted({f for r in runs for f in r.faults if f})) or "-"
    yes = lambda r: "yes" if r.unstable else "no"  # noqa: E731
    return (f"| {label} | {inertia:g} | {linear.antiphase_mass_kg:.0f} | {linear.antiphase.rate_per_s:+.2f} | "
            f"{np.nanmax(linear.antiphase.error_p2p):.1f} | {yes(linear)} | "
            f"{p[0]:.1f} -> {np.nanmax(p):.1f} | {yes(sliding)} | {np.nanmax(steps.antiphase.error_p2p):.1f} | "
            f"{yes(steps)} | {max(r.front_max_mm for r in runs):.2f} | {faults} |")


@tool_main
def main(argv=None) -> None:
    """Print the roll-inertia sweep as a markdown table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rig", default=str(DEFAULT_RIG), help="rig YAML")
    ap.add_argument("--loads", default="empty,driver", help="load cases to sweep (comma list)")
    ap.add_argument("--inertias", default="4,8,14.5,25,40", help="roll inertias about the CG [kg m^2]")
    args = ap.parse_args(argv)
    cfg = load_rig_config(args.rig)
    bases = [cfg.load_case(name) for name in args.loads.split(",")]     # bad input before any output
    print("| load | roll inertia about the CG [kg m^2] | antiphase mass [kg/leg] | 1 mm step, rear frictionless: "
          "rate [1/s] | max p2p [mm] | unstable | +-10 mm 0.25 Hz sine with friction: p2p first -> max [mm] | "
          "unstable | +-10 mm steps every 2 s with friction: max p2p [mm] | unstable | front max error [mm] | "
          "faults |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for name, base in zip(args.loads.split(","), bases):
        extra = [float(v) for v in args.inertias.split(",") if float(v) != base.inertia_roll_kg_m2]
        for inertia in sorted([base.inertia_roll_kg_m2] + extra):
            load = base.with_roll_inertia(inertia)
            linear = rear_motion(cfg, load, motion="step", amplitude_mm=1, friction=False)
            sliding = rear_motion(cfg, load)
            steps = rear_motion(cfg, load, motion="steps", seconds=20.0)
            label = f"{name}{' (case)' if inertia == base.inertia_roll_kg_m2 else ''}"
            print(_row(label, inertia, linear, sliding, steps), flush=True)


if __name__ == "__main__":
    main()
