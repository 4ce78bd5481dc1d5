"""mpc against the classical washout: sensed-motion scores and hard-constraint checks, per lap and platform.

    python -m hil.studies.mpc_compare [--lap dr2|PATH|manoeuvre:NAME ...] [--platforms 3dof,2dof]
                                     [--reference held,preview,lap-aligned] [--earlier LAP] [--json FILE]

prints, for every case (lap x platform), one table: per channel RMSE / correlation / false-cue
episodes of `mpc` (each reference asked for), the tuned classical baseline
(fixtures/cueing/<platform>-tuned.yaml) and the shipped classical mode (fixtures/cueing/<platform>.yaml);
the weighted sensed-motion RMSE; the hard-constraint violations; for mpc the fallbacks and solve times.
`lap-aligned` is the shipped mpc-aligned mode (fixtures/cueing/mpc-aligned.yaml) with its earlier
drive (`--earlier`, default the file's dr2-default); the steps it aligned are counted, the rest held.

Scores are exactly `hil fidelity`'s (hil.perception.fidelity; each case by hil.acceptance.cueing_case).
The weighted sensed-motion RMSE is sqrt(mean over the platform's channels of
(RMSE_c / threshold_c)^2): each channel in units of its perception threshold (Tables 4-1, 4-2),
over the channels the platform can move (3dof fx fy fz wx wy; 2dof fx fz wy); `W6` is the same over
all six channels. The constraint checks are on the commanded strokes, with the measurements the
reports use (see `constraint_violations`).
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from hil.acceptance.cueing_case import baseline_modes, evaluate, mpc_mode, sensed
from hil.cueing.config import MPC_REFERENCES
from hil.perception.fidelity import CHANNELS, METRIC_CHANNELS
from hil.telemetry.laps import streams_by_name


def compare(streams: dict, platforms=("3dof", "2dof"), references=("held",), earlier: str | None = None) -> dict:
    """Every case: {lap: {platform: [Case, ...]}} (mpc per reference, tuned, shipped)."""
    out: dict = {}
    for lap, stream in streams.items():
        veh = sensed(stream)
        out[lap] = {}
        for plat in platforms:
            cases = [evaluate(stream, mpc_mode(plat, ref, earlier), plat, f"mpc ({ref})", veh) for ref in references]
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
    lines.append(f"{'score':10s}" + "".join(f"{c.headline['score']:>{w}.4f}" for c in cases))
    lines.append(f"{'false cue':10s}" + "".join(f"{c.headline['false_cue_share']:>{w}.3f}" for c in cases))
    lines.append(f"{'violations':10s}" + "".join(f"{sum(c.violations.values()):>{w}d}" for c in cases))
    for c in cases:
        bad = {k: v for k, v in c.violations.items() if v}
        if bad:
            lines.append(f"  {c.label}: {bad}")
        if c.timing:
            t = c.timing
            aligned = (f"aligned {c.counts['aligned_steps']} of {c.samples} steps (the rest held), "
                       if "aligned_steps" in c.counts else "")
            lines.append(f"  {c.label}: {aligned}fallbacks {c.counts.get('fallbacks', 0)}, "
                         f"clipped {c.counts.get('clipped', 0)}, "
                         f"over {t['budget_ms']:g} ms {t['over_budget']}; solve p50 {t['solve_ms_p50']:.3f} ms "
                         f"p99 {t['solve_ms_p99']:.3f} ms max {t['solve_ms_max']:.3f} ms; "
                         f"real-time factor {t.get('realtime_factor', float('nan')):.1f}")
    lines.append("  cells: RMSE / correlation / false-cue episodes (hil fidelity's scores); score: 1 - eta against "
                 "rest, `hil tune`'s; false cue: the false-cue share (budget "
                 f"{cases[0].headline['false_cue_budget']:g}) (hil.perception.fidelity.headline)")
    return "\n".join(lines)


def main(argv=None) -> int:
    """Print the comparison table of every case; optionally write it as JSON."""
    p = argparse.ArgumentParser(prog="python -m hil.studies.mpc_compare", description=__doc__.split("\n\n")[0])
    p.add_argument("--lap", action="append", default=None,
                   help="dr2, manoeuvres, manoeuvre:NAME or a LAP path (repeatable; default dr2 and manoeuvres)")
    p.add_argument("--platforms", default="3dof,2dof")
    p.add_argument("--reference", default="held", help="comma list of held, preview, lap-aligned")
    p.add_argument("--earlier", default=None, metavar="LAP",
                   help="lap-aligned: the earlier drive of the same stage (default mpc-aligned.yaml's dr2-default)")
    p.add_argument("--json", default=None, metavar="FILE")
    args = p.parse_args(argv)
    platforms = tuple(x for x in args.platforms.split(",") if x)
    refs = tuple(x for x in args.reference.split(",") if x)
    if any(x not in METRIC_CHANNELS for x in platforms) or any(r not in MPC_REFERENCES for r in refs):
        print(f"python -m hil.studies.mpc_compare: --platforms from 3dof,2dof; --reference from "
              f"{','.join(MPC_REFERENCES)}", file=sys.stderr)
        return 2
    result = compare(streams_by_name(args.lap or ["dr2", "manoeuvres"]), platforms, refs, args.earlier)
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
