"""Fidelity: sensed vehicle motion vs sensed simulator motion per platform, scores and report."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from hil import table_5_1 as T51
from hil.cueing.config import FIXTURES, MODES, MPC_DERIVED, AppendixDConfig
from hil.cueing.errors import CueingError
from hil.cueing.modes import CueingMode, motion_limits, refusal_fraction
from hil.cueing.telemetry import DT_S, Stream
from hil.cueing.stimulus import simulator_motion, vehicle_motion
from hil.cueing.vestibular import CANAL_THRESHOLD_RADPS, OTO_THRESHOLD_MPS2, Vestibular

CHANNELS = (("fx", "m/s^2"), ("fy", "m/s^2"), ("fz", "m/s^2"), ("wx", "rad/s"), ("wy", "rad/s"), ("wz", "rad/s"))
#: perception threshold of each channel (seed Tables 4-1, 4-2): a cue inside it is sensed as 0
THRESHOLDS = dict(zip((c for c, _ in CHANNELS), (*OTO_THRESHOLD_MPS2, *CANAL_THRESHOLD_RADPS)))
TABLE_5_1 = {"stroke_m": T51.POSITION_M, "velocity_mps": T51.VELOCITY_M_S, "acceleration_mps2": T51.ACCELERATION_M_S2}
UNITS = {"stroke_m": "m", "velocity_mps": "m/s", "acceleration_mps2": "m/s^2"}
PLATFORMS = ("3dof", "6dof", "2dof")


class FidelityArgumentError(CueingError):
    """A --platforms or --cueing list that does not pair one cueing mode with each platform."""


def shipped_modes() -> tuple[str, ...]:
    """Every mode name --cueing takes: the modes, the derived mpc-2dof, each fixtures/cueing/<name>.yaml."""
    files = sorted(p.stem for p in FIXTURES.glob("*.yaml"))
    return tuple(dict.fromkeys((*MODES, *MPC_DERIVED, *files)))


def cueing_mode(spec: str) -> CueingMode:
    """The mode named ``spec`` (a mode, ``mpc-2dof``, a shipped ``fixtures/cueing/<name>.yaml`` stem such as
    ``3dof-tuned``) or read from the mode YAML at path ``spec``."""
    if spec in MODES or spec in MPC_DERIVED:
        return CueingMode(spec)
    if spec in shipped_modes():
        return CueingMode(str(FIXTURES / f"{spec}.yaml"))
    if Path(spec).suffix.lower() not in (".yaml", ".yml"):
        raise FidelityArgumentError(f"--cueing: unknown mode {spec!r}: use one of {', '.join(shipped_modes())} "
                                    "or a mode YAML file")
    return CueingMode(spec)


def mode_platform(mode: CueingMode) -> str:
    """The platform a mode cues (appendix-d: the 3-DOF rig)."""
    return "3dof" if isinstance(mode.config, AppendixDConfig) else mode.config.platform


def pair_cueing(platforms: str | None, cueing: str | None) -> tuple[tuple[str, ...], dict[str, tuple[str, CueingMode]]]:
    """Platforms and {platform: (mode spec, mode)} from the comma lists of --platforms and --cueing.

    Without --cueing each platform gets its own classical mode (the mode named as the platform);
    with it, one mode per platform or one for all, each cueing that platform; without --platforms
    the platforms are the modes' own (with neither: 3dof, 6dof, 2dof).
    """
    specs = None if cueing is None else tuple(c.strip() for c in cueing.split(","))
    if specs is not None and (not all(specs)):
        raise FidelityArgumentError(f"--cueing: empty mode name in {cueing!r}")
    modes = None if specs is None else [(s, cueing_mode(s)) for s in dict.fromkeys(specs)]
    if platforms is None:
        plats = PLATFORMS if modes is None else tuple(mode_platform(m) for _, m in modes)
    else:
        plats = tuple(p.strip() for p in platforms.split(",") if p.strip())
    bad = [p for p in plats if p not in PLATFORMS]
    if bad or not plats:
        raise FidelityArgumentError(f"--platforms: unknown {', '.join(bad) or '(none)'}; "
                                    f"choose from {','.join(PLATFORMS)}")
    dup = sorted({p for p in plats if plats.count(p) > 1})
    if dup:
        raise FidelityArgumentError(f"--platforms: {', '.join(dup)} given more than once")
    if specs is None:
        return plats, {p: (p, CueingMode(p)) for p in plats}
    by_spec = dict(modes)
    if len(specs) not in (1, len(plats)):
        raise FidelityArgumentError(f"--cueing: {len(specs)} modes for {len(plats)} platforms ({','.join(plats)}): "
                                    "give one per platform, or one for all")
    chosen = specs * len(plats) if len(specs) == 1 else specs
    out = {}
    for p, s in zip(plats, chosen, strict=True):
        own = mode_platform(by_spec[s])
        if own != p:
            raise FidelityArgumentError(f"--cueing: mode {s!r} cues the {own} platform, not {p}")
        out[p] = (s, by_spec[s])
    return plats, out


def scores(veh: np.ndarray, sim: np.ndarray, veh_raw: np.ndarray) -> dict:
    """RMSE, correlation and false cues (sim sensed nonzero, sign opposite to the vehicle's) of one channel."""
    rmse = float(np.sqrt(np.mean((veh - sim) ** 2)))
    corr = float(np.corrcoef(veh, sim)[0, 1]) if np.std(veh) > 0 and np.std(sim) > 0 else 0.0
    false = (sim != 0.0) & (np.sign(sim) == -np.sign(veh_raw)) & (veh_raw != 0.0)
    episodes = int(np.count_nonzero(np.diff(false.astype(int)) == 1) + int(false[0])) if len(false) else 0
    return {"rmse": rmse, "corr": corr, "false_cues": episodes, "false_cue_s": float(false.sum() * DT_S),
            "sensed_s": float(np.count_nonzero(sim) * DT_S)}


def evaluate(stream: Stream, platforms=PLATFORMS, cueing: dict | None = None) -> dict:
    """Sensed vehicle vs simulator for each platform: channel scores, Table 5-1 maxima and traces.

    ``cueing`` maps a platform to the CueingMode (or mode name) that cues it; a platform it does not
    name gets its own classical mode (the mode named as the platform).
    """
    vest = Vestibular(DT_S)
    f_v, w_v = vehicle_motion(stream)
    sensed_v = np.column_stack([vest.sense_force(f_v), vest.sense_rotation(w_v)])
    out = {"vehicle": sensed_v, "platforms": {}}
    for name in platforms:
        mode = (cueing or {}).get(name, name)
        mode = mode if isinstance(mode, CueingMode) else CueingMode(mode)
        res = mode.run(stream)
        f_s, w_s = simulator_motion(res)
        sensed_s = np.column_stack([vest.sense_force(f_s), vest.sense_rotation(w_s)])
        ch = {c: scores(sensed_v[:, i], sensed_s[:, i], sensed_v[:, i]) for i, (c, _) in enumerate(CHANNELS)}
        out["platforms"][name] = {"mode": mode.name, "sensed": sensed_s, "scores": ch, "limits": motion_limits(res),
                                  "counts": res.counts,
                                  "refusal": None if res.frame_strokes is None else
                                  refusal_fraction(res.frame_strokes)}
    return out


def measurements(ev: dict, meta: dict | None = None):
    """The verdict: Table 5-1 maxima (limited) for rig platforms, fidelity scores (informational)."""
    from hil.acceptance.measurement import TestResult
    res = TestResult("vestibular fidelity", metadata=dict(meta or {}))
    src = (f"{T51.SOURCE}: actuator position {T51.POSITION_M:g} m, velocity {T51.VELOCITY_M_S:g} m/s, "
           f"acceleration {T51.ACCELERATION_M_S2:g} m/s^2")
    for name, p in ev["platforms"].items():
        if name != "6dof":
            for key, lim in TABLE_5_1.items():
                for i, v in enumerate(p["limits"][key]):
                    res.measure(f"{name}.actuator{i + 1}.max_{key}", float(v), UNITS[key], -lim, lim, src)
        for c, unit in CHANNELS:
            s = p["scores"][c]
            res.measure(f"{name}.{c}.rmse", s["rmse"], unit, informational=True)
            res.measure(f"{name}.{c}.corr", s["corr"], "1", informational=True)
            res.measure(f"{name}.{c}.false_cues", s["false_cues"], "count", informational=True)
            res.measure(f"{name}.{c}.sensed_s", s["sensed_s"], "s", informational=True,
                        description="time the simulator's cue is above the perception threshold (Tables 4-1, 4-2)")
    return res


def write_report(ev: dict, meta: dict, out_dir: Path):
    """report.json (the bench schema), index.html and one PNG per channel in out_dir; returns the verdict."""
    from hil.report.writer import write_report as write_bench_report
    res = measurements(ev, meta)
    t = DT_S * np.arange(len(ev["vehicle"]))
    cols = {"t_s": t}
    plots = []
    for i, (c, unit) in enumerate(CHANNELS):
        names = [f"vehicle.sensed_{c}"]
        cols[names[0]] = ev["vehicle"][:, i]
        for name, p in ev["platforms"].items():
            cols[f"{name}.sensed_{c}"] = p["sensed"][:, i]
            names.append(f"{name}.sensed_{c}")
        flat = [name for name, p in ev["platforms"].items() if not np.any(p["sensed"][:, i])]
        note = (f"; {', '.join(flat)}: below the {THRESHOLDS[c]:.3g} {unit} perception threshold throughout "
                "(sensed 0)" if flat else "")
        plots.append((f"sensed {c} [{unit}]: vehicle against each platform{note}", names, f"fidelity_{c}"))
    write_bench_report(res, cols, out_dir, kind="fidelity", extra_plots=plots)
    return res
