"""The tuning file (TUNE.yaml): read and validated, every error one line naming the file and the key.

A tuning file names the cueing configuration to start from (a classical washout, `2dof` or `3dof`,
or a mode YAML), the parameters to tune and their ranges, the training and the validation laps
(separate), the budget of trials and the sampler's seed (docs/tuning.md). Relative paths are
relative to the file.
"""
from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

from plc_emulator.input_error import FileKeyError, InputError
from plc_emulator.yaml_file import read_yaml, shown, shown_key, unknown_keys

from hil.campaign.spec import LAP_NAMES, _Reader
from hil.cueing.config import WashoutConfig, load_config
from hil.perception.fidelity import FALSE_CUE_BUDGET
from hil.tuning.budget import DEFAULT_TRIALS, MAX_TRIALS
from hil.tuning.washout_params import PARAMS, TUNABLE
from hil.telemetry.lap_names import named_here
from hil.telemetry.laps import load_lap
from hil.telemetry.manoeuvres import MANOEUVRES, PREFIX

KEYS = ("name", "description", "cueing", "platform", "parameters", "training", "validation", "trials", "batch",
        "seed", "startup_trials", "false_cue_budget", "against")
#: what a lap's score reads against (hil.perception.fidelity.headline): a platform at rest, or the
#: physical limit's lower bound (hil.cueing.physical_limit.lower_bound, computed once per lap and DIR)
AGAINST = ("rest", "bound")
#: the score's definition in the search key: a DIR tuned with an earlier score (the RMSE + correlation
#: mean before hil.perception.fidelity.headline) is refused, not mixed with this one
SCORE = "headline/1"
PLATFORMS = ("2dof", "3dof")
MAX_BATCH = 64
MAX_SEED = 2**31 - 1
DEFAULT_BATCH = 4
DEFAULT_SEED = 1
#: random trials before the sampler models the results (TPE's n_startup_trials); a choice for small budgets
DEFAULT_STARTUP = 8


class TuneError(FileKeyError):
    """A tuning-file problem; the message is one line naming the file and the key."""


class TuneFileError(TuneError):
    """A tuning file that cannot be read as YAML; the message is complete (file, line:column)."""


class _TuneReader(_Reader):
    """The campaign file's validation helpers, raising TuneError."""

    def error(self, key: str, message: str) -> TuneError:
        return TuneError(self.path, key, message)


@dataclass(frozen=True)
class LapSpec:
    """One lap of a set: its label, what `hil lap` takes as LAP, and --duration (None: whole lap)."""

    label: str
    lap: str
    duration_s: float | None = None
    weight: float = 1.0          # of the lap's score in the set's mean

    def argv(self) -> list[str]:
        """The LAP argument and options of `hil lap` that run this lap."""
        return [self.lap] + ([] if self.duration_s is None else ["--duration", repr(self.duration_s)])

    def to_dict(self) -> dict:
        """Plain data (for a worker task and the report); the weight only when it is not 1."""
        return {"label": self.label, "lap": self.lap, "duration_s": self.duration_s,
                **({} if self.weight == 1.0 else {"weight": self.weight})}


@dataclass(frozen=True)
class TuneSpec:
    """A validated tuning file."""

    path: Path
    name: str
    description: str
    cueing: str                 # the start configuration as `--cueing` takes it (mode name or YAML path)
    platform: str
    parameters: tuple           # ((name, low, high), ...)
    training: tuple             # LapSpec, ...
    validation: tuple
    trials: int
    batch: int
    seed: int
    startup_trials: int
    sha256: str
    false_cue_budget: float = FALSE_CUE_BUDGET   # the false-cue share a trial may have on any lap
    against: str = "rest"                        # AGAINST: what eta, and so the score, is against

    @property
    def start_config(self) -> WashoutConfig:
        """The configuration the tuning starts from (its untuned parameters are kept)."""
        return load_config(self.cueing)

    def search_key(self) -> str:
        """What a study in DIR must have been started with to be continued: the start
        configuration, platform, parameter box and laps (budget, batch and seed may change)."""
        doc = {"cueing": self.cueing, "platform": self.platform, "parameters": [list(p) for p in self.parameters],
               "training": [x.to_dict() for x in self.training], "validation": [x.to_dict() for x in self.validation],
               "score": SCORE}
        if self.false_cue_budget != FALSE_CUE_BUDGET:
            doc["false_cue_budget"] = self.false_cue_budget
        if self.against != "rest":
            doc["against"] = self.against
        return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()[:16]


def load_tune(path: str | Path) -> TuneSpec:
    """Read and validate a tuning file; TuneError names the file and the key."""
    path = Path(path)
    r = _TuneReader(path)
    doc = read_yaml(path, TuneFileError)
    if not isinstance(doc, dict):
        raise r.error("<file>", f"must be a mapping of tuning keys, got {shown(doc)}")
    unknown = unknown_keys(doc, KEYS)
    if unknown:
        raise r.error(shown_key(unknown[0]), f"unknown key (allowed: {', '.join(KEYS)})")
    name = r.string("name", doc.get("name", path.stem))
    description = doc.get("description", "")
    if not isinstance(description, str):
        raise r.error("description", f"must be a string, got {shown(description)}")
    cueing, cfg = _cueing(r, doc)
    platform = r.string("platform", doc.get("platform", cfg.platform), PLATFORMS)
    if platform != cfg.platform:
        raise r.error("platform", f"the start configuration {cueing!r} is for platform {cfg.platform}, not {platform}")
    parameters = _parameters(r, doc, platform)
    training = _laps(r, doc, "training")
    validation = _laps(r, doc, "validation")
    for i, v in enumerate(validation):
        for j, t in enumerate(training):
            if (v.lap, v.duration_s) == (t.lap, t.duration_s):
                raise r.error(f"validation[{i}]", f"is training[{j}] too: the validation laps must be separate")
    trials = r.integer("trials", doc.get("trials", DEFAULT_TRIALS), 1, MAX_TRIALS)
    batch = r.integer("batch", doc.get("batch", DEFAULT_BATCH), 1, MAX_BATCH)
    seed = r.integer("seed", doc.get("seed", DEFAULT_SEED), 0, MAX_SEED)
    startup = r.integer("startup_trials", doc.get("startup_trials", DEFAULT_STARTUP), 0, MAX_TRIALS)
    budget = r.number("false_cue_budget", doc.get("false_cue_budget", FALSE_CUE_BUDGET), 0.0, 1.0)
    against = r.string("against", doc.get("against", "rest"), AGAINST)
    raw = path.read_bytes()
    return TuneSpec(path, name, description, cueing, platform, parameters, tuple(training), tuple(validation),
                    trials, batch, seed, startup, hashlib.sha256(raw).hexdigest(), budget, against)


def _cueing(r: _TuneReader, doc: dict) -> tuple[str, WashoutConfig]:
    """The start configuration: `2dof`, `3dof` or a classical-washout YAML (relative to the file)."""
    v = doc.get("cueing")
    if v is None:
        raise r.error("cueing", "missing: the configuration to start from (2dof, 3dof or a mode YAML)")
    r.string("cueing", v)
    run_as = str(r.file("cueing", v)) if v.lower().endswith((".yaml", ".yml")) else v
    try:
        cfg = load_config(run_as)
    except InputError as exc:
        raise r.error("cueing", str(exc)) from None
    if not isinstance(cfg, WashoutConfig) or cfg.platform not in PLATFORMS:
        raise r.error("cueing", f"{v!r} is not a classical washout of the 2dof or 3dof platform (only those are "
                      "tuned: appendix-d has no parameters, mpc is tuned by its weights)")
    return run_as, cfg


def _parameters(r: _TuneReader, doc: dict, platform: str) -> tuple:
    """{name: [low, high] or null (the default range)}; default: the box of hil.tuning.washout_params.PARAMS."""
    v = doc.get("parameters")
    if v is None:
        return tuple((n, lo, hi) for n, lo, hi in PARAMS[platform])
    v = r.mapping("parameters", v)
    if not v:
        raise r.error("parameters", "must name at least one parameter")
    default = {n: (lo, hi) for n, lo, hi in PARAMS[platform]}
    out = []
    for name, rng in v.items():
        key = f"parameters.{shown_key(name)}"
        if name not in TUNABLE:
            raise r.error(key, f"not a tunable parameter (allowed: {', '.join(TUNABLE)})")
        if platform == "2dof" and name in ("scale_fy", "limit_fy", "scale_wx"):
            raise r.error(key, "the 2-DOF platform has no sway or roll: nothing to tune")
        if rng is None:
            lo, hi = default.get(name, TUNABLE[name])
        else:
            if not isinstance(rng, list) or len(rng) != 2:
                raise r.error(key, f"must be [low, high] or null (default {list(TUNABLE[name])}), got {shown(rng)}")
            lo = r.number(f"{key}[0]", rng[0], 0.0, 100.0)
            hi = r.number(f"{key}[1]", rng[1], 0.0, 100.0)
            if not lo < hi:
                raise r.error(key, f"low must be below high, got {shown(rng)}")
        out.append((name, float(lo), float(hi)))
    return tuple(out)


def _laps(r: _TuneReader, doc: dict, key: str) -> list[LapSpec]:
    """A list of laps: 'synthetic', 'dr2', 'dr2-default', 'default', 'manoeuvre:NAME', a file, or {lap,
    duration, name, weight}."""
    if key not in doc:
        raise r.error(key, f"missing: the {key} laps (synthetic, dr2, manoeuvre:NAME, files)")
    out, labels = [], {}
    for i, item in enumerate(r.items(doc, key, [])):
        k = f"{key}[{i}]"
        entry = {"lap": item} if not isinstance(item, dict) else item
        bad = unknown_keys(entry, ("lap", "duration", "name", "weight"))
        if bad:
            raise r.error(f"{k}.{shown_key(bad[0])}", "unknown key (allowed: lap, duration, name, weight)")
        lap = r.string(f"{k}.lap" if isinstance(item, dict) else k, entry.get("lap"))
        lap, missing = named_here(lap)
        if missing:
            raise r.error(k, missing)
        if lap.startswith(PREFIX):
            if lap[len(PREFIX):] not in MANOEUVRES:
                raise r.error(k, f"no manoeuvre {shown(lap)} (have: {', '.join(PREFIX + m for m in MANOEUVRES)})")
            run_as = lap
        elif lap in LAP_NAMES:
            run_as = lap
        elif lap.startswith("udp"):
            raise r.error(k, "a live UDP source cannot be a tuning lap: record it to a file first")
        else:
            run_as = str(r.file(k, lap))
            try:   # read now: a file that is not telemetry is refused before the study, not trial by trial
                load_lap(run_as)
            except InputError as exc:
                raise r.error(k, f"not a lap: {exc}") from None
        d = None
        if entry.get("duration") is not None:
            d = r.number(f"{k}.duration", entry["duration"], 0.0, 1e6, lo_open=True)
        label = entry.get("name")
        if label is None:
            label = (lap if run_as == lap else Path(lap).stem) + (f" {d:g}s" if d is not None else "")
        label = r.string(f"{k}.name", label)
        if label in labels:
            raise r.error(k, f"labelled {label!r} like {key}[{labels[label]}]: give one a different name")
        labels[label] = i
        weight = r.number(f"{k}.weight", entry.get("weight", 1.0), 0.0, 1e3, lo_open=True)
        out.append(LapSpec(label, run_as, d, float(weight)))
    return out
