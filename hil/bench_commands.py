"""CLI subcommands of the bench: `hil rig`, `hil step-test`, `hil lap`, `hil bench` (exit 0 PASS, 1 FAIL, 2 input)."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

EXIT_PASS, EXIT_FAIL, EXIT_BAD_INPUT = 0, 1, 2
REPO = Path(__file__).resolve().parent.parent
PROGRAMS = {"2dof": REPO / "fixtures" / "plc" / "appendix_c.awl", "3dof": REPO / "fixtures" / "plc" / "three_axis.awl"}
DEFAULT_CUEING = {"2dof": "2dof", "3dof": "appendix-d"}
LAP_HELP = ("'synthetic' (the project's generated lap), a Codemasters capture (.f32le or .npz, e.g. "
            "../shared/telemetry/dr2_noorinbee/raw/dr2_r5turbo_noorinbee_final.npz) or a CSV in physical units")


def _fail(msg: str) -> int:
    print(f"hil: error: {msg}", file=sys.stderr)
    return EXIT_BAD_INPUT


def positive(text: str) -> float:
    """argparse type: a duration > 0 s."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not v > 0:
        raise argparse.ArgumentTypeError(f"{v:g} must be > 0")
    return v


def input_errors() -> tuple:
    """The exceptions that mean bad input (a program, a config, telemetry): exit 2, one line."""
    from plc_emulator.receive_config import ConfigError
    from plc_emulator.stl import StlError

    from .cueing.errors import CueingError
    from .rig_config import RigConfigError
    return (StlError, ConfigError, CueingError, RigConfigError, ValueError, OSError)


def _startup_failed(exc) -> int:
    print(f"hil: FAIL: {exc}", file=sys.stderr)
    return EXIT_FAIL


def add_fault_options(p: argparse.ArgumentParser, wire: bool = True, sender: bool = True) -> None:
    """Fault-injection options shared by `hil lap` and `hil rig` (a stall needs a sender: lap only)."""
    g = p.add_argument_group("fault injection (times in s from the first lap frame; for hil rig from start)")
    if wire:
        g.add_argument("--loss", type=float, default=0.0, metavar="P", help="datagram loss probability 0..1")
        g.add_argument("--duplicate", type=float, default=0.0, metavar="P", help="duplication probability 0..1")
        g.add_argument("--reorder", type=float, default=0.0, metavar="P",
                       help="probability a datagram is held back 15 ms and overtaken")
        g.add_argument("--delay-ms", type=float, default=0.0, help="fixed extra latency [ms]")
        g.add_argument("--jitter-ms", type=float, default=0.0, help="uniform random extra latency 0..N [ms]")
        g.add_argument("--seed", type=int, default=0, help="seed of the fault generator (runs are repeatable)")
    if sender:
        g.add_argument("--stall-at", type=float, default=None, metavar="S", help="sender stall starts at S s")
        g.add_argument("--stall-ms", type=float, default=0.0, help="length of the sender stall [ms]")
    g.add_argument("--supply-drop-at", type=float, default=None, metavar="S", help="supply pressure drops at S s")
    g.add_argument("--supply-bar", type=float, default=2.0, help="supply pressure after the drop [bar gauge]")
    g.add_argument("--encoder-fault-at", type=float, default=None, metavar="S", help="encoder fails at S s")
    g.add_argument("--encoder-axis", type=int, default=1, choices=(1, 2, 3), help="axis whose encoder fails")


def add_load_option(p: argparse.ArgumentParser, default: str) -> None:
    """--load CASE: the platform's mass-property case from rig.yaml `load_cases`."""
    p.add_argument("--load", default=default, metavar="CASE",
                   help=f"load case from the rig YAML's load_cases (empty: no driver, as in the seed 3.2 step "
                   f"tests; driver: with a driver, as in the 6.2/6.3 live tests; default {default})")


def faults_from(args):
    """RunFaults from parsed fault options; ValueError names the bad option."""
    from .bench import RunFaults
    from .wire import WireFaults
    wire = WireFaults(loss=args.loss, duplicate=args.duplicate, reorder=args.reorder, delay_s=args.delay_ms / 1e3,
                      jitter_s=args.jitter_ms / 1e3, seed=args.seed) if hasattr(args, "loss") else WireFaults()
    stall_at, stall_ms = getattr(args, "stall_at", None), getattr(args, "stall_ms", 0.0)
    if stall_at is not None and not 20.0 <= stall_ms <= 60_000:
        raise ValueError(f"--stall-ms {stall_ms:g} must be within 20..60000 ms (two frame periods or more)")
    if not 0.0 <= args.supply_bar <= 10.0:
        raise ValueError(f"--supply-bar {args.supply_bar} must be within 0..10 bar")
    return RunFaults(wire, stall_at, stall_ms, args.supply_drop_at, args.supply_bar,
                     args.encoder_fault_at, args.encoder_axis)


def _acceptance(run_fn, kind: str, report_dir) -> int:
    """Run one acceptance (``run_fn() -> (BenchRun, TestResult)``), write its report, print the verdict.

    Bad input exits 2 with one line; a rig that never starts up is a FAIL (1) without a report.
    """
    from .bench import StartupError
    from .report import write_report
    try:
        run, result = run_fn()
    except StartupError as exc:
        return _startup_failed(exc)
    except input_errors() as exc:
        return _fail(str(exc))
    files = write_report(result, run.recording, Path(report_dir), kind=kind, save_recording=True)
    return _print_result(result, files)


def _print_result(result, files) -> int:
    from .acceptance import render_table
    print(render_table(result))
    for line in result.metadata.get("findings", []):
        print(f"finding: {line}")
    print(f"report: {files.html}")
    return result.exit_code


# --- hil step-test ---------------------------------------------------------------------------
def cmd_step_test(args) -> int:
    """Step-response acceptance of one axis through frames, the PLC program and the axis."""
    from .acceptance.step import run_step
    if not (0 <= args.from_mm <= 255 and 0 <= args.to_mm <= 255) or args.from_mm == args.to_mm:
        return _fail(f"--from {args.from_mm} / --to {args.to_mm}: two different strokes 0..255 mm are needed")
    return _acceptance(lambda: run_step(args.axis, args.from_mm, args.to_mm, args.rig, load=args.load),
                       "step", args.report)


# --- hil lap ---------------------------------------------------------------------------------
def run_lap(lap: str, cueing: str | None, platform: str, rig_yaml, program=None, faults=None,
            load: str = "driver", duration_s: float | None = None, progress: bool = True):
    """Run one lap on the virtual rig in lock-step and measure it; returns (BenchRun, TestResult)."""
    from .acceptance.faults import fault_findings
    from .acceptance.lap import lap_measurements
    from .bench import RunFaults, run_lockstep
    from .cueing.source import FrameSource
    from .cueing.telemetry import load_lap
    from .progress import ProgressBar
    from .rig import VirtualRig
    faults = faults or RunFaults()
    mode = cueing or DEFAULT_CUEING[platform]
    stream = load_lap(lap)
    if duration_s is not None:
        stream = head(stream, duration_s)
    source = FrameSource(stream, mode)
    rig = VirtualRig.from_files(program or PROGRAMS[platform], rig_yaml, platform=platform, load=load)
    frames = list(source)
    signals = vestibular_channels(stream, source.result)
    with ProgressBar(100, f"lap {Path(str(lap)).name} {mode}/{platform}", enabled=None if progress else False) as bar:
        run = run_lockstep(rig, frames, faults, source.layout, progress=lambda f: bar.update(int(100 * f)),
                           lap_signals=signals)
    run.metadata.update(lap=str(lap), cueing=mode, platform=platform, program=str(program or PROGRAMS[platform]),
                        load_case=rig.load.name, telemetry_counts=dict(stream.counts))
    result = lap_measurements(run, f"live lap {Path(str(lap)).name} ({mode}, {platform})", fault_findings(run, faults))
    if platform == "3dof" and "rear.antiphase_growing" in {m.name for m in result.measurements}:
        if result["rear.antiphase_growing"].value:
            v = {m.name[5:]: m.value for m in result.measurements if m.name.startswith("rear.")}
            t0 = v["antiphase_growth_start_s"]
            result.metadata["findings"].append(
                f"rear-pair instability (seed 6.2): the antiphase tracking error (e2 - e3)/2 of actuators 2 and 3 "
                f"grows from {v['antiphase_growth_from_mm']:.1f} mm peak-to-peak at {t0:.0f} s (lap time) to "
                f"{v['antiphase_growth_to_mm']:.1f} mm at {t0 + v['antiphase_growth_duration_s']:.0f} s "
                f"(x{v['antiphase_growth']:.0f} in 1 s windows); largest {v['antiphase_p2p_max_mm']:.1f} mm, "
                f"dominant frequency {v['antiphase_freq_hz']:.2f} Hz")
    return run, result


def vestibular_channels(stream, result) -> dict:
    """Sensed vehicle and sensed simulator motion (seed Tables 4-1, 4-2) per 10 ms lap sample."""
    from .cueing.fidelity import CHANNELS, simulator_motion, vehicle_motion
    from .cueing.vestibular import Vestibular
    vest = Vestibular(0.01)
    f_v, w_v = vehicle_motion(stream)
    f_s, w_s = simulator_motion(result)
    veh = np.column_stack([vest.sense_force(f_v), vest.sense_rotation(w_v)])
    sim = np.column_stack([vest.sense_force(f_s), vest.sense_rotation(w_s)])
    out = {}
    for i, (c, units) in enumerate(CHANNELS):
        out[f"vest.vehicle_{c}"] = (units, veh[:, i])
        out[f"vest.sim_{c}"] = (units, sim[:, i])
    return out


def head(stream, seconds: float):
    """The first ``seconds`` of a telemetry stream (a shorter lap)."""
    import dataclasses
    n = max(1, int(round(seconds / 0.01)))
    cut = {f.name: getattr(stream, f.name)[:n] for f in dataclasses.fields(stream)
           if f.name in ("t_s", "f_mps2", "angles_rad", "rates_radps", "raw") and getattr(stream, f.name) is not None}
    return dataclasses.replace(stream, **cut)


def cmd_lap(args) -> int:
    """Live-lap acceptance on the virtual rig."""
    return _acceptance(lambda: run_lap(args.lap, args.cueing, args.platform, args.rig, args.program,
                                       faults_from(args), args.load, args.duration), "lap", args.report)


def register(sub) -> None:
    """Add rig, step-test, lap and bench to the `hil` subcommands."""
    from .rig import DEFAULT_RIG
    p = sub.add_parser("step-test", help="step-response acceptance of one axis (lock-step)",
                       description="Frames carrying a step (10 -> 70 mm by default) go through the PLC program "
                       "to one simulated axis; measured against seed Fig 3-9..3-11 and Table 3-1.")
    p.add_argument("--axis", type=int, default=1, choices=(1, 2, 3))
    p.add_argument("--from", dest="from_mm", type=int, default=10, help="start stroke [mm] (default 10)")
    p.add_argument("--to", dest="to_mm", type=int, default=70, help="target stroke [mm] (default 70)")
    p.add_argument("--rig", default=str(DEFAULT_RIG), help="rig YAML")
    add_load_option(p, "empty")
    p.add_argument("--report", default="build/hil/step", help="report directory (default build/hil/step)")
    p.set_defaults(func=cmd_step_test)

    p = sub.add_parser("lap", help="live-lap acceptance on the virtual rig (lock-step)",
                       description="Replay a whole lap through a cueing mode, the PLC program, three simulated "
                       "axes and the platform, faster than real time; writes report.json, plots and index.html.")
    p.add_argument("lap", help=LAP_HELP)
    p.add_argument("--cueing", default=None, help="appendix-d, 3dof or 2dof (default: 2dof for --platform 2dof, "
                   "appendix-d for 3dof)")
    p.add_argument("--platform", default="2dof", choices=("2dof", "3dof"),
                   help="2dof: front actuator only, rear held (the as-built Appendix C); 3dof: all three")
    p.add_argument("--program", default=None, help="PLC program (default: appendix_c.awl for 2dof, "
                   "three_axis.awl for 3dof)")
    p.add_argument("--rig", default=str(DEFAULT_RIG), help="rig YAML")
    add_load_option(p, "driver")
    p.add_argument("--duration", type=positive, default=None, help="use only the first S seconds of the lap")
    p.add_argument("--report", default="build/hil/lap", help="report directory (default build/hil/lap)")
    add_fault_options(p)
    p.set_defaults(func=cmd_lap)

    from .bench_realtime import register_realtime
    register_realtime(sub)
