"""Robustness of the platform controller (issue 9): one design, many plants, the whole loop.

The design is computed once from the nominal rig config and load case (``driver``); each cell then
changes the *plant* only (the simulated body, seals, chambers, supply or wire) and runs, through
sender frames, the wire, three_axis.awl and the controller, (a) the DR2 lap with the ``3dof``
cueing and (b) +-10 mm antiphase roll steps of the rear pair every 2 s. A cell passes when nothing
faults or freezes and neither run shows the rear pair's antiphase instability (issue 8 criterion,
hil.acceptance.antiphase). The linear check of the design on the cell's body
(hil.control.platform_design.check_closed_loop, spectral radius < 1) is printed beside it.

``python -m hil.studies.robustness [LAP] [--duration S] [--cells a,b] [--speed]`` prints the
matrix as a markdown table and the worst cell; ``--speed`` also times the lap with both controls.
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import dataclass, field

import numpy as np

from plc_emulator.station import Station

from hil.control.platform_design import PlatformDesign, check_closed_loop, design, leg_model
from hil.bench.lockstep import FRAME_S, RunFaults, run_lockstep, strokes_frame
from hil.cueing.frame import load_layout
from hil.plant.platform_body import LoadCase
from hil.rig.virtual_rig import DEFAULT_RIG, VirtualRig
from hil.rig.config import RigConfig, load_rig_config
from hil.bench.wire import WireFaults
from hil.acceptance.antiphase import antiphase
from hil.acceptance.lap_run import run_lap
from hil.acceptance.step import THREE_AXIS
from hil.studies.tool import tool_main

BASE_LOAD = "driver"
#: +-10 mm antiphase roll steps of the rear pair, a new one every 2 s (hil.studies.rear_pair "steps")
ROLL_STEP_MM, ROLL_HOLD_S, ROLL_STEPS = 10, 2.0, 8
ROLL_MAX_ERROR_MM = 2.0
SRC_ROLL_STEPS = "README decision 'roll steps': +-10 mm antiphase steps of the rear pair, max error < 2 mm"
FRICTION_KEYS = ("friction_coulomb", "friction_static", "friction_viscous")


@dataclass(frozen=True)
class Cell:
    """One plant variation: SI axis overrides (factors or values) and/or another body, or wire faults."""

    name: str
    axis_factors: dict = field(default_factory=dict)     # key -> factor on the nominal value
    axis_values: dict = field(default_factory=dict)      # key -> SI value
    roll_inertia: float | None = None                    # kg m^2 about the CG
    mass_factor: float = 1.0                             # on the body mass (inertias and CG kept)
    wire: WireFaults = WireFaults()


def cells(capacity: bool = False) -> list[Cell]:
    """The matrix: roll inertia 4..40 kg m^2 (empty 8 and driver 14.5 inside), the legs' moving
    mass (rig.yaml ``moving_mass``) -40 %..+100 %, body mass -40 %/+10 %, friction and dead volume
    +-30 %, supply 3.25 and 3.5 bar (3.0, the nominal, is the nominal cell), 5 % frame loss with 3 ms
    jitter. ``capacity`` adds body mass x1.25:
    the low rear leg of a 10 mm roll then needs 851 N to hold still, of its 842 N push range (90 % at
    3 bar), and
    the +-10 mm roll steps cannot be made: a limit of the actuators, not of the control."""
    out = [Cell("nominal")]
    out += [Cell(f"roll inertia {i:g} kg m^2", roll_inertia=i) for i in (4.0, 8.0, 25.0, 40.0)]
    out += [Cell(f"leg moving mass x{f:g}", axis_factors={"moving_mass": f}) for f in (0.6, 2.0)]
    out += [Cell(f"body mass x{f:g}", mass_factor=f) for f in (0.6, 1.1)]
    out += [Cell(f"friction x{f:g}", axis_factors={k: f for k in FRICTION_KEYS}) for f in (0.7, 1.3)]
    out += [Cell(f"dead volume x{f:g}", axis_factors={"dead_volume": f}) for f in (0.7, 1.3)]
    out += [Cell(f"supply {b:g} bar", axis_values={"supply_pressure": b * 1e5}) for b in (3.25, 3.5)]
    out += [Cell("5 % frame loss, 3 ms jitter", wire=WireFaults(loss=0.05, jitter_s=0.003, seed=9))]
    if capacity:
        out.append(Cell("body mass x1.25", mass_factor=1.25))
    return out


def plant(cfg: RigConfig, cell: Cell) -> tuple[RigConfig, LoadCase]:
    """(config, load case) of the cell's plant: each axis's value times the factor (a per-axis
    spread keeps its ratios), or the given SI value."""
    pc = cfg.with_axis(**cell.axis_values)
    # the factors change the plant only: the CMAX's computed gains (designed_*, used while homing)
    # stay those of the nominal rig, as the one platform design does, which is what a robustness
    # run asks (an ensemble, hil.rig.variation, recomputes them instead: an identification run)
    for a in pc.axes:
        for k, f in cell.axis_factors.items():
            a[k] = a[k] * f
    base = cfg.load_case(BASE_LOAD)
    load = base if cell.roll_inertia is None else base.with_roll_inertia(cell.roll_inertia)
    if cell.mass_factor != 1.0:
        load = LoadCase(f"{load.name} (mass x{cell.mass_factor:g})", load.mass_kg * cell.mass_factor,
                        load.inertia_roll_kg_m2, load.inertia_pitch_kg_m2, load.cg_m)
    return pc, load


def roll_step_frames(layout, amplitude_mm: int = ROLL_STEP_MM, hold_s: float = ROLL_HOLD_S,
                     n_steps: int = ROLL_STEPS) -> list:
    """Frames every 10 ms: the front at 70 mm, the rear pair at 70 -+ amplitude, swapping every hold_s."""
    frames = []
    per = int(round(hold_s / FRAME_S))
    for k in range(per * n_steps):
        s = -amplitude_mm if (k // per) % 2 == 0 else amplitude_mm
        frames.append(strokes_frame(layout, k * FRAME_S, (70, 70 + s, 70 - s), "lap"))
    return frames


def run_roll_steps(cfg: RigConfig, load, control, faults: RunFaults = RunFaults(), n_steps: int = ROLL_STEPS) -> dict:
    """The antiphase roll steps through the whole loop; figures against the controller's nominal [mm]."""
    layout = load_layout()
    rig = VirtualRig(Station.from_file(THREE_AXIS), cfg, "3dof", load, control=control)
    run = run_lockstep(rig, roll_step_frames(layout, n_steps=n_steps), faults, layout, settle_s=1.0)
    rec = run.recording
    sel = rec.t >= run.lap_start_s + ROLL_HOLD_S      # from the first step (the first hold is the pre-roll pose)
    e = {k: rec[f"a{k}.actual_mm"][sel] - rec[f"a{k}.nominal_mm"][sel] for k in (1, 2, 3)}
    ap = antiphase(rec.t[sel], e[2], e[3], rec["a2.nominal_mm"][sel], rec["a3.nominal_mm"][sel])
    faults_seen = sorted({f for f in (ax.fault for ax in rig.axes) if f})
    fault_events = int(sum(np.count_nonzero(np.diff((rec[f"a{k}.fault_code"] > 0).astype(int)) > 0)
                           for k in (1, 2, 3)))
    return {"max_error_mm": float(max(np.abs(e[k]).max() for k in (1, 2, 3))),
            "antiphase_max_mm": float(np.max(np.abs(0.5 * (e[2] - e[3])))),
            "unstable": bool(ap.unstable), "faults": faults_seen, "fault_events": fault_events}


def run_cell(cell: Cell, lap: str, duration_s: float | None, ctl: PlatformDesign, cfg: RigConfig) -> dict:
    """Lap and roll steps of one cell with the nominal design ``ctl``; a dict of figures."""
    from hil.plant.platform import Platform
    pc, load = plant(cfg, cell)
    faults = RunFaults(wire=cell.wire)
    row: dict = {"cell": cell.name}
    row["linear_rho"] = check_closed_loop(ctl, leg_model(pc, load, Platform.from_config(pc.platform, "3dof")),
                                          pc.axes[0]["spool_lag"], pc.axes[0]["observer_bandwidth"])
    _, res = run_lap(lap, "3dof", "3dof", pc, faults=faults, load=load, duration_s=duration_s, progress=False,
                     control=ctl)
    v = {m.name: m for m in res.measurements}
    row["lap_outcome"] = res.outcome
    row["lap_unstable"] = bool(v["rear.antiphase_unstable"].value)
    row["lap_faults"] = int(sum(v[f"a{k}.fault_events"].value for k in (1, 2, 3)))
    row["lap_frozen_s"] = float(v["frozen_s"].value)
    for key, name in (("cmd_p95_mm", "cmd_tracking_p95_mm"), ("cmd_rms_mm", "cmd_tracking_rms_mm"),
                      ("cmd_max_mm", "cmd_tracking_max_mm"), ("cmd_lag_s", "cmd_lag_s")):
        row[key] = max(v[f"a{k}.{name}"].value for k in (1, 2, 3))
    row["roll_rms_deg"] = v["roll.error_rms_deg"].value
    row["roll_gain"] = v["roll.gain"].value
    row["lap_fails"] = [m.name for m in res.measurements if m.outcome == "FAIL"]
    steps = run_roll_steps(pc, load, ctl, faults)
    row.update({f"steps_{k}": x for k, x in steps.items()})
    row["ok"] = (not row["lap_unstable"] and row["lap_faults"] == 0 and row["lap_frozen_s"] == 0.0
                 and not steps["unstable"] and not steps["faults"] and steps["fault_events"] == 0)
    return row


def nominal_design(cfg: RigConfig) -> PlatformDesign:
    """The design every cell runs: the nominal config and the ``driver`` load case."""
    from hil.plant.platform import Platform
    return design(cfg, cfg.load_case(BASE_LOAD), Platform.from_config(cfg.platform, "3dof"))


def speed(lap: str, rig_yaml=DEFAULT_RIG, duration_s: float | None = None, repeats: int = 3) -> dict:
    """Lock-step real-time factor of the lap with each control (wall time of run_lap, numba warm):
    the runs alternate (the machine's load drifts), best and median of ``repeats`` each."""
    for control in ("cmax", "platform"):     # compile / load numba's cache first
        run_lap(lap, "3dof", "3dof", rig_yaml, duration_s=5.0, progress=False, control=control)
    factors: dict[str, list[float]] = {"cmax": [], "platform": []}
    for rep in range(repeats):
        for control in (("cmax", "platform") if rep % 2 == 0 else ("platform", "cmax")):
            t0 = time.perf_counter()
            run, _ = run_lap(lap, "3dof", "3dof", rig_yaml, duration_s=duration_s, progress=False, control=control)
            factors[control].append((run.recording.t[-1] - run.recording.t[0]) / (time.perf_counter() - t0))
    best = {k: max(v) for k, v in factors.items()}
    median = {k: float(np.median(v)) for k, v in factors.items()}
    return {"best": best, "median": median, "ratio_best": best["platform"] / best["cmax"],
            "ratio_median": median["platform"] / median["cmax"]}


def _fmt(row: dict) -> str:
    f = lambda x: "nan" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.2f}"  # noqa: E731
    return (f"| {row['cell']} | {row['linear_rho']:.4f} | {f(row['cmd_lag_s'])} | {f(row['cmd_rms_mm'])} | "
            f"{f(row['cmd_p95_mm'])} | {f(row['cmd_max_mm'])} | {f(row['roll_gain'])} | {f(row['roll_rms_deg'])} | "
            f"{'yes' if row['lap_unstable'] else 'no'} | {row['lap_faults']} | {f(row['steps_max_error_mm'])} | "
            f"{f(row['steps_antiphase_max_mm'])} | {'yes' if row['steps_unstable'] else 'no'} | "
            f"{', '.join(row['steps_faults']) or '-'} | {'ok' if row['ok'] else 'FAIL'} |")


HEADER = ("| cell | linear rho | lap lag [s] | lap RMS [mm] | lap p95 [mm] | lap max [mm] | roll gain | "
          "roll RMS [deg] | lap unstable | lap faults | roll steps max error [mm] | antiphase max [mm] | "
          "steps unstable | steps faults | verdict |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")


def worst(rows: list[dict]) -> dict:
    """The cell with the largest lap tracking maximum (a failed cell first)."""
    return max(rows, key=lambda r: (not r["ok"], r["cmd_max_mm"], r["steps_max_error_mm"]))


@tool_main
def main(argv=None) -> int:
    """Print the robustness matrix (markdown) and the worst cell; exit 1 if a cell fails."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("lap", nargs="?", default="default", help="lap (default: the DR2 capture, else synthetic)")
    ap.add_argument("--rig", default=str(DEFAULT_RIG), help="rig YAML")
    ap.add_argument("--duration", type=float, default=None, help="use only the first S seconds of the lap")
    ap.add_argument("--cells", default=None, help="comma list of cell names (default: all)")
    ap.add_argument("--speed", action="store_true", help="also time the lap with each control")
    args = ap.parse_args(argv)
    cfg = load_rig_config(args.rig)
    chosen = cells(capacity=bool(args.cells))
    if args.cells:
        names = [c.strip() for c in args.cells.split(",")]
        unknown = [n for n in names if n not in {c.name for c in chosen}]
        if unknown:
            print(f"robustness: error: --cells: no cell {unknown[0]!r} (have: {', '.join(c.name for c in chosen)})",
                  file=sys.stderr)
            raise SystemExit(2)
        chosen = [c for c in chosen if c.name in names]
    ctl = nominal_design(cfg)
    print(f"design: {ctl.summary()}")
    print(HEADER)
    rows = []
    for cell in chosen:
        row = run_cell(cell, args.lap, args.duration, ctl, cfg)
        rows.append(row)
        print(_fmt(row), flush=True)
    w = worst(rows)
    print(f"\nworst cell: {w['cell']} (lap max {w['cmd_max_mm']:.2f} mm, p95 {w['cmd_p95_mm']:.2f} mm, roll steps max "
          f"{w['steps_max_error_mm']:.2f} mm; {'ok' if w['ok'] else 'FAIL'}); lap FAILs there: "
          f"{', '.join(w['lap_fails']) or 'none'}")
    if args.speed:
        s = speed(args.lap, args.rig, args.duration)
        print(f"speed (best of 3, alternating): cmax {s['best']['cmax']:.1f}x, platform {s['best']['platform']:.1f}x "
              f"real time, ratio {s['ratio_best']:.2f} (medians {s['median']['cmax']:.1f}x / "
              f"{s['median']['platform']:.1f}x, ratio {s['ratio_median']:.2f})")
    return 0 if all(r["ok"] for r in rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())
