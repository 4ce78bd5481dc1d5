"""The tuning report in DIR: tuned.yaml (what `--cueing` takes), summary.json, report.md, index.html
and pareto.png; and the same summary on the terminal.

The chosen trial is the feasible one with the best training score (hil.tuning.front). Its
configuration is written with every number exact, read back with the loader `--cueing` uses, and
scored again on the training laps, so the figure reported for tuned.yaml is the one `hil lap
--cueing DIR/tuned.yaml` measures (`cueing.fidelity_score`). The validation laps are scored for
the start configuration, the chosen trial and every trial on the Pareto front; the scores are
kept in the study (user attributes), so a report written again does not evaluate them again.
"""
from __future__ import annotations

import html
import json
import math
import re
from pathlib import Path

from hil.perception.fidelity import METRIC_CHANNELS
from hil.cueing.config import load_config
from hil.tuning.washout_params import params_of, with_params, yaml_text
from hil.tuning.front import chosen_trial, feasible, feasible_trials, pareto_front
from hil.tuning.lap_bounds import lap_bounds
from hil.tuning.objective import evaluate_config

TUNED_YAML = "tuned.yaml"
SUMMARY = "summary.json"
#: most Pareto-front trials whose validation score the report computes
MAX_FRONT_VALIDATED = 20


def _brief(ev: dict) -> dict:
    """An evaluation without the per-channel details."""
    return {"score": ev["score"], "workspace": ev["workspace"], "violation_samples": ev["violation_samples"],
            "false_cues_over": ev.get("false_cues_over", 0.0),
            "laps": {k: {"score": v["score"], "w": v.get("w"), "w_rest": v.get("w_rest"), "w_bound": v.get("w_bound"),
                         "eta": v.get("eta"),
                         "false_cue_share": v.get("false_cue_share"), "workspace": v["workspace"],
                         "violation_samples": v["violation_samples"], "violations": v["violations"]}
                     for k, v in ev["laps"].items()}}


def _laps(laps) -> list[dict]:
    return [x.to_dict() for x in laps]


def _cached(study, key: str, compute) -> dict:
    """A study user attribute, computed and stored the first time."""
    if key not in study.user_attrs:
        study.set_user_attr(key, compute())
    return study.user_attrs[key]


def build_report(spec, study, out: Path) -> dict:
    """Evaluate what the report needs, write DIR's files; returns the summary (summary.json)."""
    from optuna.trial import TrialState
    out = Path(out)
    base = spec.start_config
    bounds = lap_bounds(spec, out)

    def scored(cfg, which: str) -> dict:
        return evaluate_config(cfg, spec.platform, _laps(getattr(spec, which)), spec.false_cue_budget,
                               None if bounds is None else bounds[which])
    start = {"params": params_of(base, [n for n, _, _ in spec.parameters])}
    start["training"] = _cached(study, "start:training", lambda: _brief(scored(base, "training")))
    start["validation"] = _cached(study, "start:validation", lambda: _brief(scored(base, "validation")))
    trials = study.get_trials(deepcopy=False)
    states = {s: sum(1 for t in trials if t.state == s) for s in (TrialState.COMPLETE, TrialState.FAIL)}
    ok = feasible_trials(study)
    front = pareto_front(study)
    best = chosen_trial(study)

    def validation(t) -> dict:
        cfg = with_params(base, t.params)
        return _cached(study, f"validation:{t.number}", lambda: _brief(scored(cfg, "validation")))

    summary = {
        "study": spec.name, "file": str(spec.path), "file_sha256": spec.sha256, "platform": spec.platform,
        "start_cueing": spec.cueing, "parameters": [list(p) for p in spec.parameters],
        "training_laps": _laps(spec.training), "validation_laps": _laps(spec.validation),
        "trials": {"budget": spec.trials, "complete": states[TrialState.COMPLETE], "feasible": len(ok),
                   "failed": sum(1 for t in trials
                                 if t.state == TrialState.FAIL and not t.user_attrs.get("interrupted")),
                   "interrupted": sum(1 for t in trials if t.user_attrs.get("interrupted"))},
        "score": {"channels": list(METRIC_CHANNELS[spec.platform]), "false_cue_budget": spec.false_cue_budget,
                  "against": spec.against, "w_bound": bounds},
        "start": start, "chosen": None,
        "pareto": [{"number": t.number, "score": t.values[0], "workspace": t.values[1],
                    "validation_score": validation(t)["score"] if i < MAX_FRONT_VALIDATED else None,
                    "params": t.params} for i, t in enumerate(front)],
        "failures": [{"number": t.number, "error": t.user_attrs.get("error")} for t in trials
                     if t.state == TrialState.FAIL and not t.user_attrs.get("interrupted")][:20],
    }
    if best is not None:
        cfg = with_params(base, best.params)
        path = out / TUNED_YAML
        path.write_text(yaml_text(spec.platform, _header(spec, best, start), cfg, exact=True,
                                  note=f"tuned by hil tune {spec.path.name} (study {spec.name}, trial #{best.number})"))
        again = scored(load_config(path), "training")
        summary["chosen"] = {"number": best.number, "params": best.params,
                             "training": {"score": best.values[0], "workspace": best.values[1],
                                          "violation_samples": best.user_attrs.get("violation_samples"),
                                          "laps": best.user_attrs.get("training", {})},
                             "validation": validation(best), "yaml": str(path), "yaml_training": _brief(again)}
    (out / SUMMARY).write_text(json.dumps(summary, indent=1, default=_jsonable) + "\n")
    _plot(study, front, best, start, out / "pareto.png")
    (out / "report.md").write_text(render_markdown(summary))
    (out / "index.html").write_text(_html(summary))
    return summary


def _jsonable(x):
    return float(x) if hasattr(x, "__float__") else str(x)


def _header(spec, best, start) -> list[str]:
    return [f"Tuned by `hil tune {spec.path.name}` (Optuna study {spec.name!r}, trial #{best.number} of {spec.trials},"
            f" sampler seed {spec.seed}),",
            f"starting from {spec.cueing}: training fidelity score {best.values[0]:.6f} (start "
            f"{start['training']['score']:.6f}), workspace used {best.values[1]:.4f} of the 10..130 mm window.",
            "Fidelity score: 1 - eta against "
            + ("a platform at rest, W^2 / W_rest^2" if spec.against == "rest" else "the physical limit's lower bound")
            + " (hil.perception.fidelity.headline; "
            "0 perfect, 1 no better than rest); hard constraints and the false-cue budget met on every training lap.",
            "Training laps: " + ", ".join(x.label for x in spec.training) + "; validation laps: "
            + ", ".join(x.label for x in spec.validation) + "."]


def _fmt(x, spec: str = ".4f") -> str:
    return "-" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, spec)


def _code(text) -> str:
    """``text`` as one Markdown code span whatever it holds: on one line, fenced by more backticks
    than it contains in a row (a study name or path is the user's text, not Markdown)."""
    text = " ".join(str(text).split())
    run = max((len(r) for r in re.findall(r"`+", text)), default=0)
    fence = "`" * (run + 1)
    pad = " " if text.startswith("`") or text.endswith("`") or not text else ""
    return f"{fence}{pad}{text}{pad}{fence}"


def worse_on_validation(s: dict) -> bool:
    """True when the chosen trial scores worse on the validation laps than the start (the score is
    lower-is-better)."""
    ch = s["chosen"]
    if ch is None:
        return False
    a, b = ch["validation"]["score"], s["start"]["validation"]["score"]
    return a is not None and b is not None and a > b


def _bounds(b) -> str:
    """The laps' lower bounds as a reader writes them."""
    if not isinstance(b, dict):
        return "-"
    return "; ".join(f"{which} " + ", ".join(f"{k} {v:.4f}" for k, v in laps.items()) for which, laps in b.items())


def render_markdown(s: dict) -> str:
    """report.md: the start and chosen configurations' scores, the Pareto front, the parameters."""
    st, ch = s["start"], s["chosen"]
    lines = [f"# Tuning {_code(s['study'])} ({s['platform']})", "",
             f"File {_code(s['file'])}; start configuration {_code(s['start_cueing'])}; "
             f"trials: {s['trials']['complete']} complete ({s['trials']['feasible']} feasible), "
             f"{s['trials']['failed']} failed, "
             f"{s['trials']['interrupted']} interrupted, budget {s['trials']['budget']}.", "",
             "Fidelity score (lower is better; 0 perfect, 1 no better than a platform at rest): "
             + ("1 - eta against rest, W^2 / W_rest^2" if s["score"].get("against", "rest") == "rest" else
                "1 - eta against the physical limit's lower bound, (W^2 - W_bound^2) / (W_rest^2 - W_bound^2) "
                f"(W_bound per lap: {_bounds(s['score'].get('w_bound'))})")
             + ", W the sensed RMSE in perception-threshold units over the channels "
             f"{', '.join(s['score']['channels'])} (hil.perception.fidelity.headline, what `hil fidelity`, `hil lap` "
             "and the mpc comparison report); a constraint with the hard ones: the false-cue share at most "
             f"{s['score']['false_cue_budget']:g} on every lap.", "",
             "| | training score | validation score | workspace used | violating samples (training / validation) |",
             "|---|---|---|---|---|",
             f"| start | {_fmt(st['training']['score'])} | {_fmt(st['validation']['score'])} | "
             f"{_fmt(st['training']['workspace'], '.3f')} | {st['training']['violation_samples']} / "
             f"{st['validation']['violation_samples']} |"]
    if ch is not None:
        lines += [f"| chosen: trial #{ch['number']} | {_fmt(ch['training']['score'])} | "
                  f"{_fmt(ch['validation']['score'])} | {_fmt(ch['training']['workspace'], '.3f')} | "
                  f"{ch['training']['violation_samples']} / {ch['validation']['violation_samples']} |",
                  f"| `{Path(ch['yaml']).name}` read back | {_fmt(ch['yaml_training']['score'])} | | "
                  f"{_fmt(ch['yaml_training']['workspace'], '.3f')} | {ch['yaml_training']['violation_samples']} |"]
        if worse_on_validation(s):
            lines += ["", f"**Worse on the validation laps than the start** ({_fmt(ch['validation']['score'])} "
                      f"against {_fmt(st['validation']['score'])}): the tuned configuration does not carry over "
                      "to laps it was not tuned on; widen the training laps or narrow the parameter box."]
    else:
        lines += ["", "**No feasible trial**: no configuration met every hard constraint; nothing written."]
    lines += ["", "Per lap (training score of the start / chosen):", ""]
    for label, v in st["training"]["laps"].items():
        c = ch["training"]["laps"].get(label, {}) if ch else {}
        lines.append(f"- {label}: {_fmt(v['score'])} / {_fmt(c.get('score'))}")
    for label, v in st["validation"]["laps"].items():
        c = ch["validation"]["laps"].get(label, {}) if ch else {}
        lines.append(f"- {label} (validation): {_fmt(v['score'])} / {_fmt(c.get('score'))}")
    lines += ["", "## Pareto front: training score against workspace used (feasible trials)", "",
              "![Pareto front](pareto.png)", "", "| trial | training score | workspace used | validation score |",
              "|---|---|---|---|"]
    lines += [f"| #{p['number']} | {_fmt(p['score'])} | {_fmt(p['workspace'], '.3f')} | {_fmt(p['validation_score'])} |"
              for p in s["pareto"]]
    if ch is not None:
        lines += ["", f"## Parameters of trial #{ch['number']} (start in brackets)", ""]
        lines += [f"- `{n}`: {ch['params'][n]:.6g} ({st['params'][n]:.6g}; range {lo:g}..{hi:g})"
                  for n, lo, hi in s["parameters"]]
    if s["failures"]:
        lines += ["", "## Failed trials", ""] + [f"- #{f['number']}: {f['error']}" for f in s["failures"]]
    return "\n".join(lines) + "\n"


def render_terminal(s: dict, out: Path) -> str:
    """The few lines printed when the tuning ends."""
    st, ch = s["start"], s["chosen"]
    lines = [f"tune {s['study']}: {s['trials']['complete']} trials complete ({s['trials']['feasible']} feasible), "
             f"{s['trials']['failed']} failed, {s['trials']['interrupted']} interrupted",
             f"  start  {s['start_cueing']}: training {_fmt(st['training']['score'])}, validation "
             f"{_fmt(st['validation']['score'])}, workspace {_fmt(st['training']['workspace'], '.3f')}, "
             f"{st['training']['violation_samples']} violating samples"]
    if ch is None:
        lines.append("  no feasible trial: nothing written")
    else:
        lines.append(f"  chosen trial #{ch['number']}: training {_fmt(ch['training']['score'])}, validation "
                     f"{_fmt(ch['validation']['score'])}, workspace {_fmt(ch['training']['workspace'], '.3f')}, "
                     f"0 violating samples (validation {ch['validation']['violation_samples']})")
        lines.append("  Pareto front (score / workspace): "
                     + ", ".join(f"#{p['number']} {p['score']:.4f}/{p['workspace']:.3f}" for p in s["pareto"][:8])
                     + (" ..." if len(s["pareto"]) > 8 else ""))
        if worse_on_validation(s):
            lines.append(f"  WARNING: worse on the validation laps than the start ({_fmt(ch['validation']['score'])} "
                         f"against {_fmt(st['validation']['score'])}): it does not carry over")
        lines.append(f"  tuned configuration: {ch['yaml']} (hil lap LAP --cueing {ch['yaml']})")
    lines.append(f"  report: {out / 'index.html'}")
    return "\n".join(lines)


def _plot(study, front, best, start, path: Path) -> None:
    """pareto.png: every complete trial, feasible or not, the front, the start and the chosen trial."""
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.figure import Figure
    from optuna.trial import TrialState
    done = [t for t in study.get_trials(deepcopy=False) if t.state == TrialState.COMPLETE]
    fig = Figure(figsize=(7, 4.5))
    ax = fig.add_subplot()
    ok = [t for t in done if feasible(t)]
    bad = [t for t in done if not feasible(t)]
    if bad:
        ax.scatter([t.values[1] for t in bad], [t.values[0] for t in bad], marker="x", color="0.6",
                   label="infeasible (a hard constraint broken)")
    if ok:
        ax.scatter([t.values[1] for t in ok], [t.values[0] for t in ok], color="tab:blue", s=14, label="feasible")
    if front:
        ax.step([t.values[1] for t in sorted(front, key=lambda t: t.values[1])],
                [t.values[0] for t in sorted(front, key=lambda t: t.values[1])], where="post", color="tab:blue",
                label="Pareto front")
    st = start["training"]
    ax.scatter([st["workspace"]], [st["score"]], color="tab:red", marker="s", label="start")
    if best is not None:
        ax.scatter([best.values[1]], [best.values[0]], color="tab:green", marker="*", s=160,
                   label=f"chosen (trial #{best.number})")
    ax.set_xlabel("workspace used [fraction of the 10..130 mm window]")
    ax.set_ylabel("training fidelity score [1] (0 perfect, 1 at rest)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def _inline(text: str) -> str:
    """One line of report.md's Markdown as HTML: escaped, `code` spans and **bold** marked up (the
    only inline markup report.md writes)."""
    pieces = re.split(r"(`+)(.+?)\1", text)      # plain, fence, code, plain, fence, code, ...
    html_parts = []
    for k in range(0, len(pieces), 3):
        plain = html.escape(pieces[k])
        html_parts.append(re.sub(r"\*\*(.+?)\*\*", r"<strong>\1</strong>", plain))
        if k + 2 < len(pieces):
            html_parts.append(f"<code>{html.escape(pieces[k + 2].strip())}</code>")
    return "".join(html_parts)


def _html(s: dict) -> str:
    """index.html: report.md's content as a plain offline page."""
    body = []
    for line in render_markdown(s).splitlines():
        if line.startswith("# "):
            body.append(f"<h1>{_inline(line[2:])}</h1>")
        elif line.startswith("## "):
            body.append(f"<h2>{_inline(line[3:])}</h2>")
        elif line.startswith("!["):
            body.append('<img src="pareto.png" alt="Pareto front">')
        elif line.startswith("|---"):
            continue
        elif line.startswith("|"):
            cells = [_inline(c.strip()) for c in line.strip("|").split("|")]
            body.append("<tr>" + "".join(f"<td>{c}</td>" for c in cells) + "</tr>")
        elif line.startswith("- "):
            body.append(f"<li>{_inline(line[2:])}</li>")
        elif line:
            body.append(f"<p>{_inline(line)}</p>")
    text, out, in_table = "\n".join(body), [], False
    for line in text.splitlines():        # consecutive rows make one table
        row = line.startswith("<tr>")
        if row and not in_table:
            out.append("<table border=1 cellspacing=0 cellpadding=3>")
        if not row and in_table:
            out.append("</table>")
        in_table = row
        out.append(line)
    if in_table:
        out.append("</table>")
    return ("<!doctype html><html><head><meta charset=utf-8><title>hil tune " + html.escape(s["study"])
            + "</title></head><body>\n" + "\n".join(out) + "\n</body></html>\n")
