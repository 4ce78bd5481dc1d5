"""CLI subcommands of the cueing sender: `hil send`, `hil cue`, `hil fidelity`."""
from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

from plc_emulator.input_error import InputError
from hil.cueing.mode_help import MODE_HELP
from hil.telemetry.lap_names import GAME_HELP, GAME_NAMES, LAP_HELP

EXIT_PASS, EXIT_FAIL, EXIT_BAD_INPUT = 0, 1, 2


def _fail(msg: str) -> int:
    print(f"hil: error: {msg}", file=sys.stderr)
    return EXIT_BAD_INPUT


def cmd_send(args) -> int:
    """Stream a lap to a PLC (real or emulated) at 100 Hz."""
    from hil.cueing.sender import TargetRefused, check_target, parse_target, send
    from hil.cueing.source import FrameSource
    try:
        host, port = parse_target(args.plc)
        addr = check_target(host, args.allow_motion)
        source = FrameSource(args.lap, args.cueing)
    except TargetRefused as exc:
        return _fail(str(exc))
    except InputError as exc:
        return _fail(str(exc))
    stats = send(source, (addr, port))
    j = stats.jitter()
    print(f"sent {stats.frames} frames to {addr}:{port}; overruns {stats.overruns}, late frames dropped "
          f"{stats.dropped_late}; period jitter "
          f"p50 {j['p50_ms']:.3f} ms p99 {j['p99_ms']:.3f} ms max {j['max_ms']:.3f} ms"
          + (f"; interrupted ({stats.stop_signal or 'SIGINT'}), rig parked at 70 mm" if stats.interrupted else "")
          + (f" ({stats.interrupts_while_parking} further interrupts ignored until the park ended)"
             if stats.interrupts_while_parking else "")
          + f"; telemetry counts {source.stream.counts}")
    return EXIT_FAIL if stats.interrupted else EXIT_PASS


def cmd_capture(args) -> int:
    """Record a game's datagrams with their arrival times into a .hilcap."""
    import math

    from hil.telemetry.game_capture import SUFFIX, write_capture
    from hil.telemetry.games import GAMES, check_game, receive_game
    from hil.telemetry.stream import MAX_DURATION_S
    stats: dict = {}
    try:
        check_game(args.game)
        port = GAMES[args.game].port if args.port is None else args.port
        if not 1 <= port <= 65535:
            raise InputError(f"--port {port}: not 1..65535")
        if not (math.isfinite(args.seconds) and 0.0 < args.seconds <= MAX_DURATION_S):
            raise InputError(f"--seconds {args.seconds:g}: not a listening time (up to {MAX_DURATION_S:g} s)")
        out = Path(args.out)
        if out.suffix.lower() != SUFFIX:
            raise InputError(f"--out {out}: a capture is a {SUFFIX} file")
        if not out.parent.is_dir():
            raise InputError(f"--out {out}: no such directory {out.parent}")
        records = receive_game(args.game, port, args.seconds, f"the {args.game} capture", stats,
                               lambda text: print(f"capture {args.game}: {text}", flush=True))
        if not records:
            raise InputError(f"capture {args.game}: no datagram arrived on UDP port {port} in {args.seconds:g} s")
        write_capture(out, args.game, port, records)
    except (InputError, OSError) as exc:
        return _fail(str(exc))
    notes = (f"; {stats['oversize']} datagrams larger than any game's dropped" if stats["oversize"] else "") + \
        ("; stopped early: as many datagrams as a lap may have" if stats["full"] else "")
    print(f"capture {args.game}: {len(records)} datagrams in {records[-1][0]:.1f} s -> {out} (hil lap {out}){notes}")
    return 0


def cmd_cue(args) -> int:
    """Offline cueing of a lap into a CSV, one row per 10 ms."""
    import numpy as np

    from hil.cueing.shipped_modes import cueing_mode
    from hil.telemetry.laps import load_lap
    try:
        stream = load_lap(args.lap, game=args.game)
        res = cueing_mode(args.cueing).run(stream)
    except InputError as exc:
        return _fail(str(exc))
    out = Path(args.out)
    if res.result is not None:
        out_names = ["roll_x1000", "pitch_x1000", "heave_x1000", "actuator1_plus71", "actuator2_plus71",
                     "actuator3_plus71"]
        outputs = res.result
    else:
        n_legs = res.stroke_mm.shape[1]
        out_names = [f"platform_{n}" for n in res.pose_names] + [f"stroke{i + 1}_mm" for i in range(n_legs)]
        outputs = np.column_stack([res.pose, res.stroke_mm])
    try:
        with out.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["t_s", *res.input_names, *out_names])
            for t, i, o in zip(res.t_s, res.inputs.tolist(), outputs.tolist(), strict=True):
                w.writerow([f"{t:.2f}", *(_fmt(v) for v in i), *(_fmt(v) for v in o)])
    except OSError as exc:
        return _fail(f"{out}: cannot write: {exc.strerror}")
    print(f"{len(res.t_s)} rows -> {out} (mode {res.mode}; telemetry counts {stream.counts})")
    return EXIT_PASS


def _fmt(v) -> str:
    return str(v) if isinstance(v, int) else f"{v:.9g}"


def cmd_fidelity(args) -> int:
    """Vestibular fidelity comparison of platforms on a lap; report.json + PNGs."""
    from hil.acceptance.fidelity import evaluate, pair_cueing
    from hil.report.fidelity import write_report
    from hil.telemetry.laps import load_lap
    try:
        platforms, cueing = pair_cueing(args.platforms, args.cueing)
        stream = load_lap(args.lap)
        if args.bound and "6dof" in platforms:
            raise InputError("--bound: the physical limit is of the 3dof and 2dof platforms (give --platforms)")
        ev = evaluate(stream, platforms, {p: m for p, (_, m) in cueing.items()})
        if args.bound:
            from hil.acceptance.limit_scores import attach_limits
            try:
                lines = attach_limits(ev, stream)
            except ValueError as exc:        # the limit's own checks (its f_z model, the filters)
                raise InputError(f"--bound: {exc}") from None
            for line in lines:
                print(line, flush=True)
    except InputError as exc:
        return _fail(str(exc))
    meta = {"command": "fidelity", "lap": str(args.lap), "platforms": list(platforms),
            "cueing": {p: s for p, (s, _) in cueing.items()},
            "samples": len(stream), "sample_time_s": 0.01, "telemetry_counts": stream.counts}
    from hil.acceptance import render_table
    result = write_report(ev, meta, Path(args.report))
    print(render_table(result))
    print(f"report: {args.report}/index.html")
    return result.exit_code


def register(subparsers) -> None:
    """Add `send`, `cue` and `fidelity` to the `hil` command."""
    fmt = argparse.RawDescriptionHelpFormatter
    p = subparsers.add_parser("send", help="stream a lap as USO frames over UDP at 100 Hz",
                              formatter_class=fmt, description=(
                                  "Stream a lap to a PLC at 100 Hz on absolute monotonic deadlines. Starts "
                                  "and ends at the 70 mm zero point (ramps within Table 5-1); Ctrl-C parks "
                                  "the rig the same way. Non-loopback targets need --allow-motion.\n"
                                  "Exit: 0 sent, 1 interrupted, 2 bad input."))
    p.add_argument("lap", metavar="LAP", help=LAP_HELP)
    p.add_argument("--plc", "--to", dest="plc", required=True, metavar="HOST[:PORT]",
                   help="the PLC's frame address (port default 1024), as in hil bench and hil safe-status; "
                   "--to is the older spelling")
    p.add_argument("--cueing", default="appendix-d", metavar="MODE",
                   help=f"cueing mode (default appendix-d): {MODE_HELP}, e.g. the tuned.yaml of `hil tune`; "
                   "6dof drives six legs and cannot be sent")
    p.add_argument("--allow-motion", action="store_true", help="allow a non-loopback target (a real rig)")
    p.set_defaults(func=cmd_send)
    p = subparsers.add_parser("cue", help="offline cueing of a lap into a CSV (one row per 10 ms)",
                              formatter_class=fmt, description=(
                                  "Columns: t_s, the six inputs as the mode received them, then outputs. "
                                  "appendix-d: roll x1000, pitch x1000, heave x1000, actuators 1..3 + 71 "
                                  "(the plugin's six results). Other modes: pose, then strokes (mm, +71).\n"
                                  "Exit: 0 written, 2 bad input."))
    p.add_argument("lap", metavar="LAP", help=LAP_HELP)
    p.add_argument("--cueing", required=True, metavar="MODE",
                   help=MODE_HELP)
    p.add_argument("--out", required=True, metavar="FILE.csv", help="output CSV")
    p.add_argument("--game", default=None, metavar="NAME", help=GAME_HELP)
    p.set_defaults(func=cmd_cue)
    p = subparsers.add_parser("capture", help="record a game's telemetry datagrams (UDP, loopback) into a .hilcap",
                              formatter_class=fmt, description=(
                                  "Listen on 127.0.0.1:PORT for SECONDS and write every datagram with its arrival "
                                  "time to FILE (the .hilcap container, hil/telemetry/game_capture.py); hil lap "
                                  "FILE and hil cue FILE replay it exactly. Assetto Corsa (--game ac) sends only to "
                                  "a client that asks: the bench asks the game at 127.0.0.1:PORT (its handshake) "
                                  "from a port of its own.\n"
                                  "Exit: 0 written, 2 bad input (no datagram, a port in use)."))
    p.add_argument("--game", required=True, metavar="NAME", help=f"the game ({', '.join(GAME_NAMES)})")
    p.add_argument("--port", type=int, default=None, metavar="N",
                   help="UDP port (default: the game's; for ac the game's own port, 9996)")
    p.add_argument("--seconds", type=float, default=60.0, metavar="S", help="how long to listen (default 60)")
    p.add_argument("--out", required=True, metavar="FILE.hilcap", help="the capture to write")
    p.set_defaults(func=cmd_capture)
    p = subparsers.add_parser("fidelity", help="vestibular fidelity of 3dof / 6dof / 2dof on a lap",
                              formatter_class=fmt, description=(
                                  "Sensed vehicle vs sensed simulator (canal + otolith models, seed 4.1) per "
                                  "channel: RMSE, correlation, the lag of the best cross-correlation, false cues; "
                                  "per platform W (sensed RMSE in perception-threshold units), eta and the score "
                                  "`hil tune` minimises (hil.perception.fidelity.headline); Table 5-1 maxima per "
                                  "actuator. Writes report.json and one PNG per channel.\n"
                                  "Exit: 0 PASS, 1 FAIL (a Table 5-1 limit broken, or a false-cue share over its "
                                  "budget of 0.05), 2 bad input."))
    p.add_argument("lap", metavar="LAP", help=LAP_HELP)
    p.add_argument("--platforms", default=None, metavar="P[,P...]",
                   help="comma list of 3dof, 6dof, 2dof (default: the platforms the --cueing modes cue, "
                        "else 3dof,6dof,2dof)")
    p.add_argument("--cueing", default=None, metavar="MODE[,MODE...]",
                   help=f"cueing mode per platform, in --platforms order, or one for all: {MODE_HELP}; "
                        "each must cue its platform (default: each platform's own classical mode)")
    p.add_argument("--report", default="report/fidelity", metavar="DIR", help="output directory")
    p.add_argument("--bound", action="store_true",
                   help="also the physical limit of 3dof / 2dof on this lap (hil/cueing/physical_limit.py: the "
                        "whole-lap optimum and a lower bound of W) and each mode's eta, the share of the removable "
                        "sensed error it removes; minutes on a long lap (DR2 3-DOF about 5 min)")
    p.set_defaults(func=cmd_fidelity)
