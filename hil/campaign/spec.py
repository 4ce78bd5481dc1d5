"""The campaign file: read, validated (one-line errors naming the key) and expanded into cells.

A campaign names the axes of a matrix (docs/campaign.md); every combination is one *cell*, one
run of `hil lap`, `hil step-test` or `hil fidelity`. A cell's id is a hash of its parameters as
the file writes them, so the same file gives the same ids on every start and a resumed campaign
finds the cells it has already run. Relative paths in the file are relative to the file.
"""
from __future__ import annotations

import argparse
import hashlib
import itertools
import json
import math
import re
import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

from plc_emulator.input_error import FileKeyError, InputError
from plc_emulator.yaml_file import MAX_BYTES, integer_in, read_yaml, real, shown, shown_key, unknown_keys
import hil_fixtures
from hil.telemetry.lap_names import NAMED_LAPS

KINDS = ("lap", "step", "fidelity")
#: the command each kind runs
COMMANDS = {"lap": "lap", "step": "step-test", "fidelity": "fidelity"}
COMMON_KEYS = ("name", "description", "kind", "key_measurements")
#: the keys each kind uses, besides COMMON_KEYS
KIND_KEYS = {
    "lap": ("laps", "duration", "platforms", "cueing", "loads", "controllers", "faults", "repeats", "seed", "rig",
            "program", "cmax", "plots", "ensemble", "report"),
    "step": ("steps", "loads", "controllers", "repeats", "rig", "cmax", "plots", "ensemble", "report"),
    "fidelity": ("laps", "platforms", "repeats", "bound"),
}
ALL_KEYS = tuple(dict.fromkeys(COMMON_KEYS + tuple(k for keys in KIND_KEYS.values() for k in keys)))
LAP_NAMES = ("synthetic", "default", *NAMED_LAPS)
LAP_PLATFORMS = ("2dof", "3dof")
FIDELITY_PLATFORMS = ("3dof", "6dof", "2dof")
CONTROLLERS = ("cmax", "platform", "rig")
#: fault-set keys: the `hil lap` fault options (``--delay-ms`` is ``delay_ms``) and their ranges
FAULT_RANGES = {"loss": (0.0, 1.0), "duplicate": (0.0, 1.0), "reorder": (0.0, 1.0), "delay_ms": (0.0, 10_000.0),
                "jitter_ms": (0.0, 10_000.0), "stall_at": (0.0, math.inf), "stall_ms": (20.0, 60_000.0),
                "supply_drop_at": (0.0, math.inf), "supply_bar": (0.0, 10.0), "encoder_fault_at": (0.0, math.inf)}
FAULT_KEYS = (*FAULT_RANGES, "encoder_axis")
MAX_REPEATS = 1000
MAX_SEED = 2**31 - 1
#: most cells a campaign may expand to: a choice, far more than two cores run in a day
MAX_CELLS = 10_000
_NAME = re.compile(r"^[A-Za-z0-9_.+-]{1,40}$")


class CampaignError(FileKeyError):
    """A campaign-file problem; the message is one line naming the file and the key."""


class CampaignFileError(CampaignError):
    """A campaign file that cannot be read as YAML; the message is complete (file, line:column)."""


@dataclass(frozen=True)
class Axis:
    """One axis of the matrix: its name and the label of each value, in file order."""

    name: str
    labels: tuple[str, ...]


@dataclass(frozen=True)
class Cell:
    """One run: its id, its parameters (what the id hashes), the label of its value on each axis
    and the `hil` command line that runs it (without ``--report``)."""

    id: str
    kind: str
    params: dict
    axes: dict
    argv: tuple[str, ...]
    #: cells with the same batch key run together in one task (hil.campaign.ensemble_cells): the
    #: variants of an ensemble that differ in nothing else; None: the cell runs alone
    batch: str | None = None

    def task(self) -> dict:
        """What a worker gets: plain data (picklable, no Path)."""
        return {"id": self.id, "kind": self.kind, "params": self.params, "argv": list(self.argv)}


@dataclass(frozen=True)
class Campaign:
    """A validated campaign: the matrix axes and its cells in matrix order (first axis slowest)."""

    path: Path
    name: str
    kind: str
    sha256: str
    axes: tuple[Axis, ...]
    cells: tuple[Cell, ...]
    key_measurements: tuple[str, ...] = ()
    description: str = ""
    by_id: dict = field(default_factory=dict, compare=False, repr=False)

    def __post_init__(self):
        self.by_id.update({c.id: c for c in self.cells})

    @property
    def varying(self) -> tuple[Axis, ...]:
        """The axes with more than one value (the others are the same for every cell)."""
        return tuple(a for a in self.axes if len(a.labels) > 1)


def cell_id(params: dict) -> str:
    """The stable id of a cell: 16 hex digits of the SHA-256 of its parameters as canonical JSON."""
    text = json.dumps(params, sort_keys=True, separators=(",", ":"), ensure_ascii=True, allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


class _Reader:
    """Validation helpers bound to one file (every error names it and the key)."""

    def __init__(self, path: Path):
        self.path = path
        self.base = path.parent

    def error(self, key: str, message: str) -> CampaignError:
        return CampaignError(self.path, key, message)

    def items(self, doc: dict, key: str, default: list) -> list:
        """A non-empty list (a scalar is a list of one); duplicates are refused."""
        v = doc.get(key, default)
        if v is None:
            v = default
        if not isinstance(v, list):
            v = [v]
        if not v:
            raise self.error(key, "must list at least one value")
        for i, x in enumerate(v):
            for j in range(i):
                if x == v[j]:
                    raise self.error(f"{key}[{i}]", f"repeats {key}[{j}] ({shown(x)})")
        return v

    def string(self, key: str, v, choices: tuple | None = None) -> str:
        if not isinstance(v, str) or not v.strip() or not v.isprintable():
            allowed = f"one of {', '.join(choices)}" if choices else "a string"
            raise self.error(key, f"must be {allowed}, got {shown(v)}")
        if choices is not None and v not in choices:
            raise self.error(key, f"must be one of {', '.join(choices)}, got {shown(v)}")
        return v

    def number(self, key: str, v, lo: float, hi: float, lo_open: bool = False) -> float:
        x = real(v)
        ok = x is not None and (lo < x if lo_open else lo <= x) and x <= hi and math.isfinite(x)
        if not ok:
            low = f"> {lo:g}" if lo_open else f">= {lo:g}"
            rng = (f"{low} and <= {hi:g}" if lo_open else f"{lo:g}..{hi:g}") if hi < math.inf else low
            raise self.error(key, f"must be a number {rng}, got {shown(v)}")
        return x

    def integer(self, key: str, v, lo: int, hi: int) -> int:
        if not integer_in(v, lo, hi):
            raise self.error(key, f"must be an integer {lo}..{hi}, got {shown(v)}")
        return v

    def file(self, key: str, text: str) -> Path:
        """A path relative to the campaign file, which must exist."""
        p = Path(text).expanduser()
        p = p if p.is_absolute() else self.base / p
        if not p.is_file():
            raise self.error(key, f"no such file: {shown(str(p), 120)}")
        return p.resolve()

    def mapping(self, key: str, v) -> dict:
        if v is None:
            return {}
        if not isinstance(v, dict):
            raise self.error(key, f"must be a mapping, got {shown(v)}")
        return v


def load_campaign(path: str | Path) -> Campaign:
    """Read and validate a campaign file and expand its matrix; CampaignError names file and key."""
    path = Path(path)
    r = _Reader(path)
    doc = read_yaml(path, CampaignFileError)     # bounded: a huge file is refused unread
    raw = _read(path)
    if not isinstance(doc, dict):
        raise r.error("<file>", f"must be a mapping of campaign keys, got {shown(doc)}")
    unknown = unknown_keys(doc, ALL_KEYS)
    if unknown:
        raise r.error(shown_key(unknown[0]), f"unknown key (allowed: {', '.join(ALL_KEYS)})")
    kind = r.string("kind", doc.get("kind", "lap"), KINDS)
    allowed = COMMON_KEYS + KIND_KEYS[kind]
    for k in doc:
        if k not in allowed:
            raise r.error(k, f"not used by kind {kind!r} (`hil {COMMANDS[kind]}` has no such option; "
                          f"kind {kind} uses: {', '.join(KIND_KEYS[kind])})")
    name = r.string("name", doc.get("name", path.stem))
    description = doc.get("description", "")
    if not isinstance(description, str):
        raise r.error("description", f"must be a string, got {shown(description)}")
    keys = doc.get("key_measurements", [])
    keys = [keys] if isinstance(keys, str) else keys
    if not isinstance(keys, list):
        raise r.error("key_measurements", f"must be a list of measurement names, got {shown(keys)}")
    keys = tuple(r.string(f"key_measurements[{i}]", k) for i, k in enumerate(keys))
    axes, rows = {"lap": _lap_matrix, "step": _step_matrix, "fidelity": _fidelity_matrix}[kind](r, doc)
    n = math.prod(len(values) for _, values in axes)
    if n > MAX_CELLS:
        raise r.error(axes[0][0] if axes else "<file>", f"the matrix has {n} cells, more than the {MAX_CELLS} a "
                      "campaign may have")
    # what each cell's report keeps (`--plots`): not a parameter, so not in the cell's id
    plots = r.string("plots", doc.get("plots", "html"), ("html", "png", "none")) if "plots" in KIND_KEYS[kind] \
        else "html"
    # what each cell writes: its full report (report.json, recording.npz, index.html) or report.json alone
    keep = r.string("report", doc.get("report", "full"), ("full", "json")) if "report" in KIND_KEYS[kind] \
        else "full"
    extra = (("--plots", plots) if plots != "html" else ()) + (("--json-only",) if keep == "json" else ())
    cells = []
    for combo in itertools.product(*(values for _, values in axes)):
        cell = rows(combo)
        cells.append(dataclasses.replace(cell, argv=cell.argv + extra) if extra else cell)
    seen: dict[str, Cell] = {}
    for c in cells:
        if c.id in seen:     # only identical parameters collide; items() refuses those, so this is a bug
            raise RuntimeError(f"cells {seen[c.id].axes} and {c.axes} have the same parameters")
        seen[c.id] = c
    return Campaign(path, name, kind, hashlib.sha256(raw).hexdigest(),
                    tuple(Axis(a, tuple(label for label, _ in values)) for a, values in axes), tuple(cells), keys,
                    description)


def _read(path: Path) -> bytes:
    """The file's bytes for its hash, at most MAX_BYTES (read_yaml has refused a larger one)."""
    try:
        with path.open("rb") as f:
            return f.read(MAX_BYTES)
    except OSError as exc:
        raise CampaignFileError(f"{path}: cannot read: {exc.strerror or exc}") from None


# --- the axes of each kind: a list of (axis name, [(label, value)]) and a row builder -----------
def _repeats(r: _Reader, doc: dict, seeded: bool) -> list:
    n = r.integer("repeats", doc.get("repeats", 1), 1, MAX_REPEATS)
    seed = r.integer("seed", doc.get("seed", 0), 0, MAX_SEED - MAX_REPEATS) if seeded else None
    return [(f"#{i + 1}" + (f" seed {seed + i}" if seeded else ""), (i, None if seed is None else seed + i))
            for i in range(n)]


def _rig(r: _Reader, doc: dict) -> tuple[str | None, str]:
    """The rig as written (None: the shipped one) and its resolved path."""
    from hil.rig.virtual_rig import DEFAULT_RIG
    v = doc.get("rig")
    if v is None:
        return None, str(DEFAULT_RIG)
    return r.string("rig", v), str(r.file("rig", v))


def _rig_config(r: _Reader, rig_path: str):
    """The campaign's rig, loaded once for the axes that check against it (loads, cmax)."""
    from hil.rig.config import load_rig_config
    try:
        return load_rig_config(rig_path)
    except InputError as exc:
        raise r.error("rig", str(exc)) from None


def _loads(r: _Reader, doc: dict, rig, default: str) -> list:
    cases, rig_path = rig.load_cases, rig.path
    out = []
    for i, v in enumerate(r.items(doc, "loads", [default])):
        key = f"loads[{i}]"
        r.string(key, v)
        if v not in cases:
            raise r.error(key, f"no load case {shown(v)} in {rig_path} (have: {', '.join(sorted(cases))})")
        out.append((v, v))
    return out


def _controllers(r: _Reader, doc: dict) -> list:
    """cmax, platform, or rig (the rig YAML's control.mode, as `hil lap` without --control)."""
    values = [r.string(f"controllers[{i}]", v, CONTROLLERS) for i, v in enumerate(r.items(doc, "controllers", ["rig"]))]
    return [(v, None if v == "rig" else v) for v in values]


def _laps(r: _Reader, doc: dict, kind: str) -> list:
    from hil.telemetry.lap_names import named_here
    if "laps" not in doc:
        raise r.error("laps", f"missing: a {kind} campaign names its laps ({', '.join(LAP_NAMES)} or files)")
    default_d = None
    if doc.get("duration") is not None:
        default_d = r.number("duration", doc["duration"], 0.0, 1e6, lo_open=True)
    out, labels = [], {}
    for i, item in enumerate(r.items(doc, "laps", [])):
        key = f"laps[{i}]"
        entry = {"lap": item} if not isinstance(item, dict) else item
        bad = unknown_keys(entry, ("lap", "duration", "name") if kind == "lap" else ("lap", "name"))
        if bad:
            hint = " (hil fidelity uses the whole lap)" if bad[0] == "duration" else ""
            raise r.error(f"{key}.{shown_key(bad[0])}", f"unknown key (allowed: lap, "
                          f"{'duration, ' if kind == 'lap' else ''}name){hint}")
        lap = r.string(f"{key}.lap" if isinstance(item, dict) else key, entry.get("lap"))
        if lap.startswith("udp"):
            raise r.error(key, "a live UDP source cannot be a campaign lap: record it to a file first")
        lap, missing = named_here(lap)
        if missing:
            raise r.error(key, missing)
        run_as = lap if lap in LAP_NAMES else str(r.file(key, lap))
        d = default_d
        if entry.get("duration") is not None:
            d = r.number(f"{key}.duration", entry["duration"], 0.0, 1e6, lo_open=True)
        label = entry.get("name")
        if label is None:
            label = (lap if lap in LAP_NAMES else Path(lap).stem) + (f" {d:g}s" if d is not None else "")
        label = r.string(f"{key}.name", label)
        if label in labels:
            raise r.error(key, f"labelled {label!r} like laps[{labels[label]}]: give one a different name")
        labels[label] = i
        out.append((label, {"lap": lap, "run_as": run_as, "duration_s": d}))
    return out


def _lap_platforms(r: _Reader, doc: dict) -> list:
    values = [r.string(f"platforms[{i}]", v, LAP_PLATFORMS) for i, v in enumerate(r.items(doc, "platforms", ["2dof"]))]
    return [(v, v) for v in values]


def _cueing(r: _Reader, doc: dict, platforms: list) -> list:
    """The cueing axis: each mode resolved as every command resolves it, and paired with every
    platform of the campaign (a mode that cues another platform is refused here, not in a cell)."""
    from hil.cueing.config import AppendixDConfig
    from hil.cueing.shipped_modes import cueing_mode, mode_platform
    out = []
    for i, v in enumerate(r.items(doc, "cueing", [None])):
        key = f"cueing[{i}]"
        if v is None:
            out.append(("default", {"cueing": None, "run_as": None}))
            continue
        r.string(key, v)
        run_as = str(r.file(key, v)) if v.lower().endswith((".yaml", ".yml")) else v
        try:
            mode = cueing_mode(run_as)
        except InputError as exc:
            raise r.error(key, str(exc)) from None
        if not mode.sendable:
            raise r.error(key, f"{v!r} drives six legs: it is for `hil fidelity`, not a lap on the rig")
        own = mode_platform(mode)
        other = [p for _label, p in platforms if p != own and not isinstance(mode.config, AppendixDConfig)]
        if other:
            raise r.error(key, f"{v!r} cues the {own} platform, not {other[0]} (one of the campaign's platforms; "
                          "appendix-d, the as-built plugin, runs on either)")
        out.append((v, {"cueing": v, "run_as": run_as}))
    return out


def _named_sets(r: _Reader, doc: dict, section: str, default: str, what: str):
    """(name, key, body) of each named set of ``section`` (``faults``, ``cmax``): a non-empty
    mapping of valid names to mappings; ``default`` is the one set a file without the section has."""
    sets = r.mapping(section, doc.get(section, {default: {}}))
    if not sets:
        raise r.error(section, f"must name at least one {what} (e.g. {default}: {{}})")
    for name, body in sets.items():
        key = f"{section}.{shown_key(name)}"
        if not isinstance(name, str) or not _NAME.match(name):
            raise r.error(key, f"a {what}'s name is 1..40 letters, digits or _ . + -")
        yield name, key, r.mapping(key, body)


def _faults(r: _Reader, doc: dict) -> list:
    from hil.bench.commands import faults_from
    out = []
    for name, key, body in _named_sets(r, doc, "faults", "none", "fault set"):
        bad = unknown_keys(body, FAULT_KEYS)
        if bad:
            extra = " (the seed is the campaign's seed and repeats)" if bad[0] == "seed" else ""
            raise r.error(f"{key}.{shown_key(bad[0])}", f"unknown fault (allowed: {', '.join(FAULT_KEYS)}){extra}")
        values = {}
        for k, v in body.items():
            if k == "encoder_axis":
                values[k] = r.integer(f"{key}.{k}", v, 1, 3)
            else:
                lo, hi = FAULT_RANGES[k]
                values[k] = r.number(f"{key}.{k}", v, lo, hi)
        ns = argparse.Namespace(**{k: 0.0 for k in ("loss", "duplicate", "reorder", "delay_ms", "jitter_ms")},
                                **{k: None for k in ("stall_at", "stall_ms", "supply_drop_at", "supply_bar",
                                                     "encoder_fault_at", "encoder_axis")}, seed=0)
        vars(ns).update(values)
        try:
            faults_from(ns)       # the checks `hil lap` makes, e.g. a stall length needs a stall
        except InputError as exc:
            raise r.error(key, re.sub(r"--([a-z][a-z-]*)", lambda m: m.group(1).replace("-", "_"), str(exc))) \
                from None
        out.append((name, {"name": name, **values}))
    return out


def _cmax(r: _Reader, doc: dict, rig) -> list:
    """Named CMAX settings (`--cmax` entries, rig.yaml units): ``{as_built: {}, heavy: {load_mass: 52}}``."""
    from hil.rig.config import CMAX_ENTRIES, cmax_si
    out = []
    for name, key, body in _named_sets(r, doc, "cmax", "as_built", "CMAX setting"):
        bad = unknown_keys(body, tuple(CMAX_ENTRIES))
        if bad:
            raise r.error(f"{key}.{shown_key(bad[0])}", f"unknown CMAX entry (allowed: {', '.join(CMAX_ENTRIES)})")
        values = {}
        for k, v in body.items():
            unit, lo, hi = CMAX_ENTRIES[k]
            values[k] = r.number(f"{key}.{k}", v, lo, hi)
        try:
            rig.with_axis(**cmax_si(values))      # the CMAX computes its gains for them
        except InputError as exc:
            raise r.error(key, str(exc)) from None
        twin = next((n for n, v in out if v == values), None)
        if twin is not None:
            raise r.error(key, f"the same entries as cmax.{twin}: one cell each, give one of them other entries")
        out.append((name, values))
    return out


def _cmax_argv(values: dict) -> list[str]:
    return [arg for k, v in values.items() for arg in ("--cmax", f"{k}={v!r}")]


def _with_cmax(params: dict, values: dict) -> dict:
    """The cell's parameters with its CMAX entries; none (the rig as written) leaves them, and so the
    ids of campaigns written before the `cmax` axis, as they were."""
    return dict(params, cmax=values) if values else params


def _fault_argv(values: dict) -> list[str]:
    argv = []
    for k in FAULT_KEYS:
        if k in values:
            v = values[k]
            argv += [f"--{k.replace('_', '-')}", str(v) if isinstance(v, int) else repr(float(v))]
    return argv


def _variants(r: _Reader, doc: dict, rig) -> list:
    """[("variant", values)]: the ``ensemble`` axis, each variant of the ensemble file (a path relative
    to the campaign, or a shipped one by name: plausible) as (label, (file as written, path, its
    sha256, index)); [] without the key (the cells and their ids as before it)."""
    if doc.get("ensemble") is None:
        return []
    from hil.rig.variation import load_ensemble
    text = r.string("ensemble", doc["ensemble"])
    shipped = hil_fixtures.ensemble(text)
    path = shipped.resolve() if shipped.is_absolute() and shipped.is_file() else r.file("ensemble", text)
    try:
        ens = load_ensemble(path, rig)
    except InputError as exc:
        raise r.error("ensemble", str(exc)) from None
    digest = hashlib.sha256(_read(path)).hexdigest()[:16]
    return [("variant", [(f"v{i}", (text, str(path), digest, i)) for i in range(ens.variants)])]


def _variant_cell(cell: Cell, variant: list, batchable: bool) -> Cell:
    """``cell`` as the variant of ``variant`` ([] no ensemble, else [(label, (file as written, path,
    sha256, index))]): the variant in its parameters (so its id), ``--ensemble PATH --variant N`` on
    its command line, and, if ``batchable``, the batch key of the cells that differ only in it."""
    if not variant:
        return cell
    text, path, digest, index = variant[0][1]
    params = dict(cell.params, ensemble={"file": text, "sha256": digest, "variant": index})
    argv = cell.argv + ("--ensemble", path, "--variant", str(index))
    batch = cell_id(dict(params, ensemble={"file": text, "sha256": digest})) if batchable else None
    return dataclasses.replace(cell, id=cell_id(params), params=params, argv=argv, batch=batch)


def _lap_matrix(r: _Reader, doc: dict):
    laps = _laps(r, doc, "lap")
    platforms = _lap_platforms(r, doc)
    cueing = _cueing(r, doc, platforms)
    rig_text, rig_path = _rig(r, doc)
    program = None
    if doc.get("program") is not None:
        text = r.string("program", doc["program"])   # a file, or a shipped program by name (--program)
        shipped = hil_fixtures.program(text)
        program = (text, str(shipped.resolve() if shipped.is_absolute() and shipped.is_file()
                             else r.file("program", text)))
    rig = _rig_config(r, rig_path)
    axes = [("lap", laps), ("platform", platforms), ("cueing", cueing), ("load", _loads(r, doc, rig, "driver")),
            ("control", _controllers(r, doc)), ("cmax", _cmax(r, doc, rig)), ("faults", _faults(r, doc)),
            ("repeat", _repeats(r, doc, True))] + _variants(r, doc, rig)

    def row(combo) -> Cell:
        (lap_l, lap), (pl_l, platform), (cu_l, cue), (lo_l, load), (co_l, control), (cm_l, cmax), \
            (fa_l, faults), (re_l, (repeat, seed)), *variant = combo
        params = _with_cmax({"kind": "lap", "lap": lap["lap"], "duration_s": lap["duration_s"], "platform": platform,
                             "cueing": cue["cueing"], "load": load, "control": control, "faults": faults,
                             "repeat": repeat, "seed": seed, "rig": rig_text, "program": program and program[0]},
                            cmax)
        argv = ["lap", lap["run_as"], "--platform", platform, "--load", load, "--rig", rig_path]
        argv += ["--cueing", cue["run_as"]] if cue["run_as"] else []
        argv += ["--program", program[1]] if program else []
        argv += ["--control", control] if control else []
        argv += _cmax_argv(cmax)
        argv += ["--duration", repr(lap["duration_s"])] if lap["duration_s"] is not None else []
        argv += _fault_argv(faults) + ["--seed", str(seed)]
        labels = dict(zip((a for a, _ in axes), (lap_l, pl_l, cu_l, lo_l, co_l, cm_l, fa_l, re_l,
                                                 *(v for v, _ in variant))))
        # a fault-free lap of an ensemble variant runs in a batch with its fellow variants
        return _variant_cell(Cell(cell_id(params), "lap", params, labels, tuple(argv)), variant,
                             batchable=len(faults) == 1 and program is None)
    return axes, row


def _step_matrix(r: _Reader, doc: dict):
    from hil.stroke_window import STROKE_WINDOW_MM
    lo, hi = STROKE_WINDOW_MM
    steps = []
    for i, item in enumerate(r.items(doc, "steps", [{"axis": 1, "from": 10, "to": 70}])):
        key = f"steps[{i}]"
        item = r.mapping(key, item)
        bad = unknown_keys(item, ("axis", "from", "to"))
        if bad:
            raise r.error(f"{key}.{shown_key(bad[0])}", "unknown key (allowed: axis, from, to)")
        axis = r.integer(f"{key}.axis", item.get("axis", 1), 1, 3)
        s_from = r.integer(f"{key}.from", item.get("from", 10), lo, hi)
        s_to = r.integer(f"{key}.to", item.get("to", 70), lo, hi)
        if s_from == s_to:
            raise r.error(key, f"from {s_from} / to {s_to}: a step needs two different strokes")
        steps.append((f"axis {axis}: {s_from}->{s_to} mm", (axis, s_from, s_to)))
    labels = [s for s, _ in steps]
    for i, s in enumerate(labels):
        if labels.index(s) != i:
            raise r.error(f"steps[{i}]", f"repeats steps[{labels.index(s)}]")
    rig_text, rig_path = _rig(r, doc)
    rig = _rig_config(r, rig_path)
    axes = [("step", steps), ("load", _loads(r, doc, rig, "empty")), ("control", _controllers(r, doc)),
            ("cmax", _cmax(r, doc, rig)), ("repeat", _repeats(r, doc, False))] + _variants(r, doc, rig)

    def row(combo) -> Cell:
        (st_l, (axis, s_from, s_to)), (lo_l, load), (co_l, control), (cm_l, cmax), (re_l, (repeat, _)), \
            *variant = combo
        params = _with_cmax({"kind": "step", "axis": axis, "from_mm": s_from, "to_mm": s_to, "load": load,
                             "control": control, "repeat": repeat, "rig": rig_text}, cmax)
        argv = ["step-test", "--axis", str(axis), "--from", str(s_from), "--to", str(s_to), "--rig", rig_path,
                "--load", load] + (["--control", control] if control else []) + _cmax_argv(cmax)
        labels = dict(zip((a for a, _ in axes), (st_l, lo_l, co_l, cm_l, re_l, *(v for v, _ in variant))))
        return _variant_cell(Cell(cell_id(params), "step", params, labels, tuple(argv)), variant, batchable=False)
    return axes, row


def _fidelity_matrix(r: _Reader, doc: dict):
    laps = _laps(r, doc, "fidelity")
    platforms = []
    for i, v in enumerate(r.items(doc, "platforms", ["3dof,6dof,2dof"])):
        key = f"platforms[{i}]"
        names = v if isinstance(v, list) else (r.string(key, v).split(","))
        names = [n.strip() if isinstance(n, str) else n for n in names]
        if not names or any(n not in FIDELITY_PLATFORMS for n in names) or len(set(names)) != len(names):
            raise r.error(key, f"must be platforms from {', '.join(FIDELITY_PLATFORMS)} (a comma list as "
                          f"--platforms, each once), got {shown(v)}")
        platforms.append((",".join(names), ",".join(names)))
    bound = doc.get("bound", False)
    if not isinstance(bound, bool):
        raise r.error("bound", f"must be true or false (hil fidelity --bound: each platform's physical limit), "
                      f"got {shown(bound)}")
    if bound and any("6dof" in p.split(",") for p, _ in platforms):
        raise r.error("bound", "the physical limit is of the 3dof and 2dof platforms: leave 6dof out of platforms")
    axes = [("lap", laps), ("platforms", platforms), ("repeat", _repeats(r, doc, False))]

    def row(combo) -> Cell:
        (lap_l, lap), (pl_l, plats), (re_l, (repeat, _)) = combo
        params = {"kind": "fidelity", "lap": lap["lap"], "platforms": plats, "repeat": repeat,
                  **({"bound": True} if bound else {})}
        argv = ["fidelity", lap["run_as"], "--platforms", plats] + (["--bound"] if bound else [])
        labels = dict(zip((a for a, _ in axes), (lap_l, pl_l, re_l)))
        return Cell(cell_id(params), "fidelity", params, labels, tuple(argv))
    return axes, row
