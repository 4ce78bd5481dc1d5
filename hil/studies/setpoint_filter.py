"""The setpoint filters: the seed's 1.4 s step against tracking the plugin's stroke on a lap.

The CMAX's PT2 setpoint filter of a positioning job (rig.yaml ``setpoint_filter_time``) is what
gives the seed's 1.4 s step with the actual inside 1 mm of the nominal (Figs 3-9..3-11); the steps
run as positioning jobs (the Configuration Tool's, seed 3.2). A lap streams CONT tracking updates,
which pass the tracking filter (``tracking_filter_time``); it delays the axis behind the stroke the
frame commanded (seed 6.3's nominal). ``python -m hil.studies.setpoint_filter LAP`` runs, for each
tracking filter time, the axis-1 step through Appendix C (load ``empty``) and the 2-DOF lap (load
``driver``), and prints one row each.
"""
from __future__ import annotations

import argparse

from hil.telemetry.laps import load_lap
from hil.rig.virtual_rig import DEFAULT_RIG
from hil.rig.config import load_rig_config
from hil.acceptance.lap_run import run_lap
from hil.acceptance.step import run_step
from hil.studies.tool import tool_main

FILTER_TIMES_S = (0.0, 0.02, 0.04, 0.05, 0.07, 0.10, 0.17)


def tradeoff_row(lap: str, tau_s: float, rig_yaml=DEFAULT_RIG) -> dict[str, float | str]:
    """Step and lap figures for one tracking-filter time constant tau_s [s]."""
    over = {"tracking_filter_time": tau_s}
    _, step = run_step(1, 10, 70, rig_yaml, load="empty", axis_overrides=over)
    _, lap_res = run_lap(lap, None, "2dof", rig_yaml, load="driver", progress=False, axis_overrides=over)
    s = {m.name: m.value for m in step.measurements}
    v = {m.name: m.value for m in lap_res.measurements}
    return {"tau_s": tau_s, "band_s": s["a1.time_in_band_s"], "overshoot_mm": s["a1.overshoot_after_entry_mm"],
            "step_track_mm": s["a1.tracking_max_mm"], "step": step.outcome, "lag_s": v["a1.cmd_lag_s"],
            "cmd_p95_mm": v["a1.cmd_tracking_p95_mm"], "nominal_p95_mm": v["a1.tracking_p95_mm"],
            "lap": lap_res.outcome + _failed(lap_res)}


def _failed(res) -> str:
    """' (name, ...)' of the failed measurements, '' if none."""
    names = [m.name for m in res.measurements if m.outcome == "FAIL"]
    return f" ({', '.join(names)})" if names else ""


@tool_main
def main(argv=None) -> None:
    """Print the trade-off table (markdown)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("lap", help="a lap (e.g. the DR2 .npz, or 'synthetic')")
    ap.add_argument("--rig", default=str(DEFAULT_RIG))
    ap.add_argument("--times", default=",".join(f"{t:g}" for t in FILTER_TIMES_S),
                    help="tracking filter times [s] (comma list; default %(default)s)")
    args = ap.parse_args(argv)
    try:
        times = [float(v) for v in args.times.split(",")]
    except ValueError:
        ap.error(f"--times {args.times!r}: a comma list of times in s")
    load_rig_config(args.rig)
    load_lap(args.lap)                          # bad input before any output
    print("| tracking PT2 [s] | step 10->70 (positioning job): into 1 mm band [s] | overshoot [mm] "
          "| max tracking [mm] | step | 2-DOF lap: lag behind the frame [s] | p95 after lag [mm] "
          "| p95 vs CMAX nominal [mm] | lap |")
    print("|---|---|---|---|---|---|---|---|---|")
    for tau in times:
        r = tradeoff_row(args.lap, tau, args.rig)
        print(f"| {tau:g} | {r['band_s']:.2f} | {r['overshoot_mm']:.2f} | {r['step_track_mm']:.2f} | {r['step']} | "
              f"{r['lag_s']:.2f} | {r['cmd_p95_mm']:.2f} | {r['nominal_p95_mm']:.2f} | {r['lap']} |", flush=True)


if __name__ == "__main__":
    main()
