"""The rear pair moving together on the platform body: antiphase roll steps and their growth.

Seed 6.2: each rear loop tracked alone, and became unstable when both moved together. Here the
rear pair of three_axis.awl gets a +-10 mm antiphase roll step (front held at 70 mm) and the
antiphase tracking error (e2 - e3) / 2 is measured in 1 s windows of raw, detrended peak-to-peak.
``sweep`` repeats it over roll inertia: `python -m hil.acceptance.rear_pair` prints the table.
"""
from __future__ import annotations

import argparse
from dataclasses import dataclass

import numpy as np

from plc_emulator.station import Station

from ..axis.measure import drive, start_up
from ..platform_body import LoadCase, leg_mass_matrix
from ..rig import DEFAULT_RIG, VirtualRig
from ..rig_config import RigConfig, load_rig_config
from .step import THREE_AXIS

WINDOW_S = 1.0


@dataclass(frozen=True)
class RollStep:
    """Antiphase error p2p per 1 s window [mm], the faults, and the antiphase modal mass [kg/leg]."""

    window_p2p_mm: np.ndarray
    faults: tuple
    antiphase_mass_kg: float
    front_max_mm: float

    @property
    def growth(self) -> float:
        """p2p of the last window over the first [-]: < 1 decays, > 1 grows."""
        return float(self.window_p2p_mm[-1] / max(self.window_p2p_mm[0], 1e-9))


def _detrended_p2p(t: np.ndarray, x: np.ndarray) -> float:
    line = np.polyval(np.polyfit(t - t[0], x, 1), t - t[0])
    return float(np.ptp(x - line))


def roll_step(cfg: RigConfig, load: LoadCase, amplitude_mm: int = 10, seconds: float = 8.0) -> RollStep:
    """Rear pair +-amplitude antiphase from 70 mm, held for ``seconds``, through three_axis.awl."""
    rig = VirtualRig(Station.from_file(THREE_AXIS), cfg, "3dof", load)
    start_up(rig, 70, axes=(1, 2, 3))
    drive(rig, lambda t: (70, 70, 70), 2.0, record=False)
    t0 = rig.t_s
    tr = drive(rig, lambda t: (70, 70 + amplitude_mm, 70 - amplitude_mm), seconds)
    e = (tr.actual_m - tr.nominal_m) * 1e3
    anti = 0.5 * (e[:, 1] - e[:, 2])
    p2p = []
    for w in range(int(seconds / WINDOW_S)):
        sel = (tr.t_s >= t0 + w * WINDOW_S) & (tr.t_s < t0 + (w + 1) * WINDOW_S)
        p2p.append(_detrended_p2p(tr.t_s[sel], anti[sel]))
    m = leg_mass_matrix(load, rig.platform.platform_joints_m)
    return RollStep(np.array(p2p), tuple(a.fault for a in rig.axes), float(m[1, 1] - m[1, 2]),
                    float(np.abs(e[:, 0]).max()))


def sweep(cfg: RigConfig, load: LoadCase, inertias_kg_m2, gain_velocity=None) -> list[tuple[float, RollStep]]:
    """roll_step for each roll inertia [kg m^2] about the centre of gravity (optionally another Kv [s/m])."""
    if gain_velocity is not None:
        cfg = cfg.with_axis(gain_velocity=gain_velocity)
    return [(float(i), roll_step(cfg, load.with_roll_inertia(i))) for i in inertias_kg_m2]


def main(argv=None) -> None:
    """Print the roll-inertia sweep as a markdown table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rig", default=str(DEFAULT_RIG))
    ap.add_argument("--load", default="driver")
    ap.add_argument("--inertias", default="4,8,14.5,25,40,60", help="roll inertias about the CG [kg m^2]")
    ap.add_argument("--gain-velocity", default=None, help="comma list of Kv [s/m] to compare (default: the YAML)")
    args = ap.parse_args(argv)
    cfg = load_rig_config(args.rig)
    load = cfg.load_case(args.load)
    kvs = [None] if args.gain_velocity is None else [float(v) for v in args.gain_velocity.split(",")]
    print("| Kv [s/m] | roll inertia [kg m^2] | antiphase modal mass [kg/leg] | antiphase error p2p per 1 s "
          "[mm] | last/first | faults | front max error [mm] |")
    print("|---|---|---|---|---|---|---|")
    for kv in kvs:
        for inertia, r in sweep(cfg, load, [float(v) for v in args.inertias.split(",")], kv):
            kv_txt = f"{kv:g}" if kv is not None else f"{cfg.axes[1]['gain_velocity']:g}"
            print(f"| {kv_txt} | {inertia:g} | {r.antiphase_mass_kg:.0f} | "
                  f"{' '.join(f'{v:.1f}' for v in r.window_p2p_mm)} | {r.growth:.2f} | "
                  f"{', '.join(str(f) for f in r.faults if f) or '-'} | {r.front_max_mm:.2f} |", flush=True)


if __name__ == "__main__":
    main()
