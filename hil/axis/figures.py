"""Measure the figures docs/axis.md reports: `python -m hil.axis.figures [--rig fixtures/rig.yaml]`."""
from __future__ import annotations

import argparse
import math
import tempfile
import time
from pathlib import Path

import numpy as np

from ..rig import VirtualRig
from ..rig_config import load_rig_config
from .measure import drive, oscillation_m, single_axis_program, start_up, step_figures

REPO = Path(__file__).resolve().parents[2]
PLC = REPO / "fixtures" / "plc"


def _program(axis: int, tmp: Path) -> Path:
    if axis == 1:
        return PLC / "appendix_c.awl"
    p = tmp / f"axis{axis}.awl"
    p.write_text(single_axis_program((PLC / "three_axis.awl").read_text(), axis))
    return p


def step_row(rig_yaml, axis, s_from, s_to, tmp, **kw):
    """Figures of one step through the program: (t_in, final, max track, overshoot) in s / mm."""
    kw.setdefault("coupling", 0.0 if axis != 1 else None)
    rig = VirtualRig.from_files(_program(axis, tmp), rig_yaml, **kw)
    start_up(rig, s_from, axes=(axis,))
    drive(rig, lambda t: (s_from,) * 3, 1.0, record=False)
    t0 = rig.t_s
    tr = drive(rig, lambda t: (s_to,) * 3, 4.0)
    f = step_figures(tr, axis, t0, s_to * 1e-3)
    return f.time_in_band_s, f.final_error_m * 1e3, f.max_tracking_error_m * 1e3, f.overshoot_after_entry_m * 1e3


def main(argv=None) -> None:
    """Print the measured figures as markdown tables."""
    ap = argparse.ArgumentParser()
    ap.add_argument("--rig", default=str(REPO / "fixtures" / "rig.yaml"))
    args = ap.parse_args(argv)
    cfg = load_rig_config(args.rig)
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        print("| step | axis | time into 1 mm band [s] | final error [mm] | max tracking error [mm] | overshoot [mm] |")
        print("|---|---|---|---|---|---|")
        for s_from, s_to in ((10, 70), (70, 10)):
            for axis in (1, 2, 3):
                r = step_row(args.rig, axis, s_from, s_to, tmp)
                print(f"| {s_from}->{s_to} | {axis} | {r[0]:.3f} | {r[1]:+.2f} | {r[2]:.2f} | {r[3]:.2f} |")
        print("\n| robustness (axis 1, 10->70) | time into band [s] | final [mm] | max tracking [mm] "
              "| overshoot [mm] |")
        print("|---|---|---|---|---|")
        a = cfg.axes[0]
        for name, keys in (("dead volume", ("dead_volume",)),
                           ("friction", ("friction_coulomb", "friction_static", "friction_viscous"))):
            for f in (0.7, 1.3):
                r = step_row(args.rig, 1, 10, 70, tmp, axis_overrides={k: a[k] * f for k in keys})
                print(f"| {name} x{f} | {r[0]:.3f} | {r[1]:+.2f} | {r[2]:.2f} | {r[3]:.2f} |")
        rig = VirtualRig.from_files(PLC / "appendix_c.awl", args.rig)
        t_h = start_up(rig, 10)
        print(f"\nstart-up (power-on -> REF and ACK, Appendix C): {t_h:.3f} s")
        print("\n| rear pair 10->70 together (three_axis.awl) | coupling [N/m] | faults | max error after 2.5 s [mm] |")
        print("|---|---|---|---|")
        for k in (None, 0.0):
            rig = VirtualRig.from_files(PLC / "three_axis.awl", args.rig, coupling=k)
            start_up(rig, 10, axes=(1, 2, 3))
            drive(rig, lambda t: (10, 10, 10), 1.0, record=False)
            t0 = rig.t_s
            tr = drive(rig, lambda t: (10, 70, 70), 5.0)
            late = tr.t_s >= t0 + 2.5
            err = np.abs(tr.actual_m[late, 1:] - 0.070).max(axis=0) * 1e3
            faults = [rig.axes[i].fault for i in (1, 2)]
            print(f"| | {rig.platform.coupling_n_per_m:.0e} | {faults} | {err[0]:.2f} / {err[1]:.2f} |")
        print("\n| rear pair 0.5 Hz +-20 mm sine together | coupling [N/m] | max tracking [mm] | error p-p [mm] |")
        print("|---|---|---|---|")
        for k in (None, 0.0):
            rig = VirtualRig.from_files(PLC / "three_axis.awl", args.rig, coupling=k)
            start_up(rig, 70, axes=(1, 2, 3))
            drive(rig, lambda t: (70, 70, 70), 1.0, record=False)
            t0 = rig.t_s
            tr = drive(rig, lambda t, t0=t0: (70,) + (int(round(70 + 20 * math.sin(math.pi * (t - t0)))),) * 2, 6.0)
            late = tr.t_s >= t0 + 2.0
            e = np.abs(tr.actual_m[late, 1:] - tr.nominal_m[late, 1:]).max(axis=0) * 1e3
            pp = [oscillation_m(tr, a, t0 + 2.0) * 1e3 for a in (2, 3)]
            print(f"| | {rig.platform.coupling_n_per_m:.0e} | {e[0]:.2f} / {e[1]:.2f} | {pp[0]:.2f} / {pp[1]:.2f} |")
        rig = VirtualRig.from_files(PLC / "appendix_c.awl", args.rig, platform="2dof")
        start_up(rig, 70)
        drive(rig, lambda t: (70, 70, 70), 1.5, record=False)
        t0 = rig.t_s
        tr = drive(rig, lambda t: (int(round(70 + 20 * math.sin(math.pi * (t - t0)))), 70, 70), 6.0)
        late = tr.t_s >= t0 + 1.0
        e = np.abs(tr.actual_m[late, 0] - tr.nominal_m[late, 0]).max() * 1e3
        cmd = np.array([70 + 20 * math.sin(math.pi * (t - t0)) for t in tr.t_s[late]]) * 1e-3
        ec = np.abs(tr.actual_m[late, 0] - cmd).max() * 1e3
        print(f"\n2-DOF front sine 0.5 Hz +-20 mm: max |actual - nominal| {e:.2f} mm, "
              f"max |actual - commanded stroke| {ec:.2f} mm, actual p-p {np.ptp(tr.actual_m[late, 0]) * 1e3:.1f} mm")
        t0w = time.perf_counter()
        rig = VirtualRig.from_files(PLC / "three_axis.awl", args.rig)
        start_up(rig, 70, axes=(1, 2, 3))
        s0 = rig.t_s
        w0 = time.perf_counter()
        drive(rig, lambda t: (70, 70, 70), 5.0, record=False)
        print(f"\nfull loop (three_axis.awl) real-time factor {(rig.t_s - s0) / (time.perf_counter() - w0):.1f}x "
              f"(incl. set-up {time.perf_counter() - t0w:.2f} s wall)")


if __name__ == "__main__":
    main()
