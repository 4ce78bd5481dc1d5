"""The report of an ensemble run: ensemble.json, a histogram per failing measurement, index.html.

One page per ensemble (hil.acceptance.ensemble): the verdict's PASS share with its Wilson interval,
a table of every judged measurement (spread over the variants, PASS share, the varied parameters
that drive it), a histogram of each measurement that fails on some variant with its limits drawn,
and the worst variant's rig.yaml with the command that re-runs it alone.
"""
from __future__ import annotations

import html
import json
import re
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from hil.acceptance.ensemble import CONFIDENCE, VERDICT, EnsembleResult

#: at most this many histograms on the page (the failing measurements with the lowest PASS share)
MAX_HISTOGRAMS = 12


def _histogram(path: Path, name: str, values: np.ndarray, units: str, low, high) -> Path:
    fig = Figure(figsize=(4.8, 2.6), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    v = values[np.isfinite(values)]
    ax.hist(v, bins=max(5, min(30, v.size // 2 or 1)), color="#4477aa")
    for lim in (low, high):
        if lim is not None:
            ax.axvline(lim, color="#cc3311", lw=1.5)
    ax.set_xlabel(f"{name} [{units}]" if units else name)
    ax.set_ylabel("variants")
    fig.tight_layout()
    fig.savefig(path)
    return path


def write_ensemble_report(result: EnsembleResult, out: Path, worst_rig: Path | None = None,
                          rerun: str | None = None) -> list[Path]:
    """Write ensemble.json, the histograms (limits drawn) and index.html into ``out``; returns the files."""
    out.mkdir(parents=True, exist_ok=True)
    doc = result.to_json()
    files = [out / "ensemble.json"]
    files[0].write_text(json.dumps(doc, indent=1, allow_nan=True))
    rows = doc["measurements"]
    k, share, lo, hi = result.pass_share()
    parts = [f"<h1>Ensemble: {html.escape(Path(result.ensemble.path).name)}, {result.n} variants</h1>",
             f"<p><b>PASS on {k} of {result.n} variants ({100 * share:.0f} %; {100 * CONFIDENCE:.0f} % Wilson "
             f"interval {100 * lo:.0f}..{100 * hi:.0f} %)</b>; sampler {result.ensemble.sampler}, seed "
             f"{result.ensemble.seed}.</p>"]
    if worst_rig is not None:
        parts.append(f"<p>Worst variant: <a href='{html.escape(worst_rig.name)}'>{html.escape(worst_rig.name)}</a>"
                     + (f"; re-run it alone: <code>{html.escape(rerun)}</code>" if rerun else "") + "</p>")
    parts.append("<h2>Varied</h2><table border=1 cellpadding=3><tr><th>parameter</th><th>distribution</th>"
                 "<th>source</th></tr>")
    for p in doc["parameters"]:
        parts.append(f"<tr><td>{html.escape(p['label'])}</td><td>{p['kind']} {p['args']} {p['unit'] or ''}</td>"
                     f"<td>{html.escape(p['source'])}</td></tr>")
    parts.append("</table><h2>Measurements</h2><table border=1 cellpadding=3><tr><th>PASS %</th>"
                 "<th>measurement</th><th>min</th><th>p5</th><th>median</th><th>p95</th><th>max</th><th>units</th>"
                 "<th>driven by (Spearman rho, p &lt; 0.05)</th></tr>")
    shown = 0
    for r in rows:
        drv = ", ".join(f"{html.escape(n)} ({rho:+.2f})" for n, rho in r["drivers"])
        parts.append(f"<tr><td>{100 * r['pass_share']:.1f}</td><td>{html.escape(r['name'])}</td>"
                     + "".join(f"<td>{r[q]:.4g}</td>" for q in ("min", "p5", "median", "p95", "max"))
                     + f"<td>{html.escape(r['units'])}</td><td>{drv}</td></tr>")
    parts.append("</table><h2>Failing measurements over the variants</h2>")
    for r in rows:
        if r["pass_share"] >= 1.0 or r["name"] == VERDICT or shown >= MAX_HISTOGRAMS:
            continue
        png = out / f"hist_{re.sub(r'[^A-Za-z0-9_.-]', '_', r['name'])}.png"
        low, high = result.limits.get(r["name"], (None, None))
        files.append(_histogram(png, r["name"], result.values[r["name"]], r["units"], low, high))
        parts.append(f"<img src='{html.escape(png.name)}' alt='{html.escape(r['name'])}'>")
        shown += 1
    page = out / "index.html"
    page.write_text("<!doctype html><meta charset=utf-8><title>ensemble</title>"
                    "<body style='font-family:sans-serif'>" + "\n".join(parts) + "</body>")
    files.append(page)
    return files
