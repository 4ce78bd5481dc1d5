"""Does any setting of the decentralised CMAX make the rear pair stable with a driver while keeping the steps?

Seed 6.2: "efforts to adjust the control parameters" did not make the rear pair work together. On
a real CMAX those parameters are what the user enters (the load mass, the supply, the fitting
position) and the gain factors on the controller the CMAX computes from them
(hil.control.cmax_design). This study sweeps the entered load mass, the gain factor and the
damping factor (the same on all three axes) and, for each setting, runs

* the linear rear-pair test (hil.studies.rear_pair): a 1 mm antiphase step of the rear pair with
  frictionless rear seals, with the driver and on the empty rig: the growth rate of the antiphase
  error [1/s] (> 0: the loop and the body are unstable; ``nosettle``: the rig did not stand still
  at 70 mm before the step, e.g. a leg that hums);
* the seed's chapter-3 steps (10 -> 70 mm, each axis, empty platform, positioning jobs): the
  verdict of each (P/F);
* the 3-DOF synthetic lap with the driver (three_axis.awl, the decentralised law): its verdict,
  its faults (a position-control timeout freezes the platform: the rest of the lap says nothing),
  whether the lap's rear-pair criterion fired, and the worst axis's p95 tracking of the frame's
  stroke after its lag.

``python -m hil.studies.cmax_entries`` prints the markdown table of the README ("Adjusting the
CMAX"); ``--workers`` runs settings in parallel processes.
"""
from __future__ import annotations

import argparse
import itertools
import os
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from hil.acceptance.lap_run import run_lap
from hil.acceptance.step import run_step
from hil.rig.config import cmax_si, load_rig_config
from hil.rig.virtual_rig import DEFAULT_RIG
from hil.studies.rear_pair import linear_rear_test
from hil.studies.tool import tool_main

LAP = "synthetic"


def _rate(cfg, load) -> str:
    r = linear_rear_test(cfg, load)
    return "nosettle" if r is None else f"{r.antiphase.rate_per_s:+.2f}"


def evaluate(rig_yaml: str, entries: dict[str, float]) -> dict:
    """One setting (``entries``: CMAX entries as {key: value in rig.yaml units}) -> its row."""
    over = cmax_si(entries)
    cfg = load_rig_config(rig_yaml).with_axis(**over)
    row = {"entries": entries, "gains": cfg.cmax_summary()[0],
           "driver_rate": _rate(cfg, cfg.load_case("driver")), "empty_rate": _rate(cfg, cfg.load_case("empty"))}
    steps = ""
    for axis in (1, 2, 3):
        try:
            steps += run_step(axis, 10, 70, cfg, load="empty")[1].outcome[0]
        except Exception as exc:      # noqa: BLE001 - a start-up that fails is this setting's result
            steps += "X" if "StartupError" in type(exc).__name__ else "?"
    row["steps"] = steps
    try:
        _, lap = run_lap(LAP, None, "3dof", cfg, load="driver", progress=False, control="cmax")
        v = {m.name: m.value for m in lap.measurements}
        faults = sum(int(v[f"a{k}.fault_events"]) for k in (1, 2, 3))
        frozen = v.get("frozen_s", 0.0) or 0.0
        row["lap"] = lap.outcome + (f" ({faults} fault{'s' * (faults != 1)}, frozen {frozen:.0f} s)" if faults else "")
        row["lap_rear_unstable"] = bool(v.get("rear.antiphase_unstable"))
        row["lap_cmd_p95_mm"] = max(v[f"a{k}.cmd_tracking_p95_mm"] for k in (1, 2, 3))
    except Exception as exc:          # noqa: BLE001
        row["lap"], row["lap_rear_unstable"], row["lap_cmd_p95_mm"] = type(exc).__name__, None, np.nan
    return row


def _cells(text: str) -> list[float]:
    return [float(v) for v in text.split(",") if v.strip()]


def _line(r: dict) -> str:
    e, g = r["entries"], r["gains"]
    rear = "-" if r["lap_rear_unstable"] is None else ("yes" if r["lap_rear_unstable"] else "no")
    # a frozen lap's figures are of a platform that stopped receiving setpoints: not shown
    p95 = "-" if "fault" in r["lap"] or r["lap_rear_unstable"] is None else f"{r['lap_cmd_p95_mm']:.1f}"
    return (f"| {e['load_mass']:g} | {e['gain_factor']:g} | {e['damping_factor']:g} | {g['gain_position']:.1f} / "
            f"{g['gain_velocity']:.2f} / {g['gain_acceleration']:.3f} | {r['driver_rate']} | {r['empty_rate']} | "
            f"{r['steps']} | {r['lap']} | {rear} | {p95} |")


def answer(rows: list[dict]) -> str:
    """The seed's question, answered from the rows."""
    ok = [r for r in rows if r["steps"] == "PPP" and not r["driver_rate"].startswith(("+", "n"))]
    if not ok:
        return ("No setting swept keeps the three chapter-3 steps and makes the rear pair's antiphase mode with "
                "the driver decay.")
    return "Settings that keep the steps and make the driver's antiphase mode decay: " + "; ".join(
        f"mass {r['entries']['load_mass']:g} kg, gain {r['entries']['gain_factor']:g} %, damping "
        f"{r['entries']['damping_factor']:g} % (rate {r['driver_rate']}/s, lap {r['lap']})" for r in ok)


@tool_main
def main(argv=None) -> None:
    """Print the sweep as a markdown table, then the answer."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rig", default=str(DEFAULT_RIG), help="rig YAML")
    ap.add_argument("--masses", default="25,52,80", help="entered load masses [kg] (comma list; Table 3-1: 25; the "
                    "driver case's share per leg: about 52)")
    ap.add_argument("--gains", default="70,100,200", help="gain factors [%%] (comma list)")
    ap.add_argument("--dampings", default="70,100,140,200", help="damping factors [%%] (comma list)")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="parallel processes (default: cores)")
    args = ap.parse_args(argv)
    settings = [{"load_mass": m, "gain_factor": g, "damping_factor": d}
                for m, g, d in itertools.product(_cells(args.masses), _cells(args.gains), _cells(args.dampings))]
    for s in settings:       # bad input before any run
        load_rig_config(args.rig).with_axis(**cmax_si(s))
    print("| load_mass [kg] | gain factor [%] | damping factor [%] | computed Kp / Kv / Ka | rear antiphase "
          "growth, driver [1/s] | same, empty [1/s] | steps 10->70 axes 1,2,3 | 3-DOF driver lap | lap's rear "
          "criterion | lap worst cmd p95 [mm] |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    with ProcessPoolExecutor(max(1, args.workers)) as pool:
        rows = list(pool.map(evaluate, [args.rig] * len(settings), settings))
    for r in rows:
        print(_line(r), flush=True)
    print()
    print(answer(rows))


if __name__ == "__main__":
    main()
