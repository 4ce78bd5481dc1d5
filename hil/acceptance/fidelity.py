"""`hil fidelity`: cueing modes run on one lap, each platform's sensed motion scored against the
vehicle's (hil.perception.fidelity.headline: W, eta, the score `hil tune` minimises), with Table 5-1
maxima and the false-cue budget as the verdict."""
from __future__ import annotations


from hil import table_5_1 as T51
from hil.cueing.modes import CueingMode, motion_limits, refusal_fraction
from hil.cueing.realised_pose import simulator_motion
from hil.cueing.shipped_modes import ModeArgumentError, cueing_mode, mode_platform
from hil.perception.fidelity import CHANNELS, LAG_SEARCH_S, METRIC_CHANNELS, channel_scores, headline, sense
from hil.perception.stimulus import vehicle_motion
from hil.telemetry.stream import Stream

TABLE_5_1 = {"stroke_m": T51.POSITION_M, "velocity_mps": T51.VELOCITY_M_S, "acceleration_mps2": T51.ACCELERATION_M_S2}
UNITS = {"stroke_m": "m", "velocity_mps": "m/s", "acceleration_mps2": "m/s^2"}
PLATFORMS = ("3dof", "6dof", "2dof")


def pair_cueing(platforms: str | None, cueing: str | None) -> tuple[tuple[str, ...], dict[str, tuple[str, CueingMode]]]:
    """Platforms and {platform: (mode spec, mode)} from the comma lists of --platforms and --cueing.

    Without --cueing each platform gets its own classical mode (the mode named as the platform);
    with it, one mode per platform or one for all, each cueing that platform; without --platforms
    the platforms are the modes' own (with neither: 3dof, 6dof, 2dof).
    """
    specs = None if cueing is None else tuple(c.strip() for c in cueing.split(","))
    if specs is not None and (not all(specs)):
        raise ModeArgumentError(f"--cueing: empty mode name in {cueing!r}")
    modes = None if specs is None else [(s, cueing_mode(s)) for s in dict.fromkeys(specs)]
    if platforms is None:
        plats = PLATFORMS if modes is None else tuple(mode_platform(m) for _, m in modes)
    else:
        plats = tuple(p.strip() for p in platforms.split(",") if p.strip())
    bad = [p for p in plats if p not in PLATFORMS]
    if bad or not plats:
        raise ModeArgumentError(f"--platforms: unknown {', '.join(bad) or '(none)'}; "
                                    f"choose from {','.join(PLATFORMS)}")
    dup = sorted({p for p in plats if plats.count(p) > 1})
    if dup:
        raise ModeArgumentError(f"--platforms: {', '.join(dup)} given more than once")
    if specs is None:
        return plats, {p: (p, CueingMode(p)) for p in plats}
    by_spec = dict(modes)
    if len(specs) not in (1, len(plats)):
        raise ModeArgumentError(f"--cueing: {len(specs)} modes for {len(plats)} platforms ({','.join(plats)}): "
                                    "give one per platform, or one for all")
    chosen = specs * len(plats) if len(specs) == 1 else specs
    out = {}
    for p, s in zip(plats, chosen, strict=True):
        own = mode_platform(by_spec[s])
        if own != p:
            raise ModeArgumentError(f"--cueing: mode {s!r} cues the {own} platform, not {p}")
        out[p] = (s, by_spec[s])
    return plats, out


def evaluate(stream: Stream, platforms=PLATFORMS, cueing: dict | None = None) -> dict:
    """Sensed vehicle vs simulator for each platform: channel scores, Table 5-1 maxima and traces.

    ``cueing`` maps a platform to the CueingMode (or mode name) that cues it; a platform it does not
    name gets its own classical mode (the mode named as the platform).
    """
    sensed_v = sense(*vehicle_motion(stream))
    out = {"vehicle": sensed_v, "platforms": {}}
    for name in platforms:
        mode = (cueing or {}).get(name, name)
        mode = mode if isinstance(mode, CueingMode) else CueingMode(mode)
        res = mode.run(stream)
        sensed_s = sense(*simulator_motion(res))
        h = headline(sensed_v, sensed_s, name) if name in METRIC_CHANNELS else None
        ch = channel_scores(sensed_v, sensed_s) if h is None else h.pop("channels")
        out["platforms"][name] = {"mode": mode.name, "sensed": sensed_s, "scores": ch, "headline": h,
                                  "limits": motion_limits(res),
                                  "counts": res.counts,
                                  "refusal": None if res.frame_strokes is None else
                                  refusal_fraction(res.frame_strokes)}
    return out


def measurements(ev: dict, meta: dict | None = None):
    """The verdict: Table 5-1 maxima (limited) for rig platforms and the false-cue share (limited by
    hil.perception.fidelity.FALSE_CUE_BUDGET); the other fidelity scores informational."""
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
            res.measure(f"{name}.{c}.lag_s", s["lag_s"], "s", informational=True,
                        description=f"lag of the best cross-correlation within +-{LAG_SEARCH_S:g} s (+: the "
                                    "simulator behind the vehicle; NaN: a channel without motion, or no peak "
                                    "inside the search)")
            res.measure(f"{name}.{c}.false_cues", s["false_cues"], "count", informational=True)
            res.measure(f"{name}.{c}.sensed_s", s["sensed_s"], "s", informational=True,
                        description="time the simulator's cue is above the perception threshold (Tables 4-1, 4-2)")
        if p.get("headline"):
            _headline(res, name, p["headline"], p.get("limit"))
    return res


def _headline(res, name: str, h: dict, lim: dict | None) -> None:
    """One platform's headline (hil.perception.fidelity.headline): W, W at rest, eta and the score
    against the bound when --bound gave one (else against rest), the false-cue share judged."""
    src = "hil.perception.fidelity.headline" + ("; hil/cueing/physical_limit.py (hil fidelity --bound)" if lim else "")
    res.measure(f"{name}.w", h["w"], "1", informational=True, source=src,
                description="W: sensed RMSE in perception-threshold units over the platform's channels")
    res.measure(f"{name}.w_rest", h["w_rest"], "1", informational=True, source=src,
                description="W of the platform at rest")
    if lim:
        res.measure(f"{name}.w_optimum", lim["w_optimum"], "1", informational=True, source=src,
                    description="W of the feasible whole-lap optimum")
        res.measure(f"{name}.w_bound", lim["w_bound"], "1", informational=True, source=src,
                    description="lower bound of W: no mode does better on the linearised rig")
    against = "W_bound the physical limit's lower bound" if h["eta_against"] == "bound" else \
        "W_bound = 0: no bound computed (--bound computes it)"
    res.measure(f"{name}.eta", h["eta"], "1", informational=True, source=src,
                description=f"share of the removable sensed error the mode removes: (W_rest^2 - W^2) / (W_rest^2 - "
                            f"W_bound^2), {against}")
    res.measure(f"{name}.fidelity_score", h["score"], "1", informational=True, source=src,
                description="1 - eta: the score `hil tune` minimises (0 the limit, 1 no better than rest)")
    res.measure(f"{name}.false_cue_share", h["false_cue_share"], "1", 0.0, h["false_cue_budget"],
                "hil.perception.fidelity.FALSE_CUE_BUDGET (a chosen value, README 'Reconstructions')",
                description="time of wrong-way sensed cues, summed over the platform's channels, over the lap's "
                            "time on them")
