"""index.html of a run, readable offline: the verdict and why, the charts beside the 3-D view, the tables.

The page opens on the verdict and the failed measurements, each linked to the chart that shows it
(zoomed to where it happens; hil.report.charts), then the interactive charts (hil.report.chart_page)
with the 3-D view (hil.report.view3d) beside them, the measurement and run tables, and static PNGs
by relative path where they were drawn (``--plots png``). The charts and the view share one time
through ``window.hilTime`` (``TIME_BUS_JS``): each publishes the time it shows and follows the other's.
"""
from __future__ import annotations

import html
import json
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Helvetica,Arial,sans-serif;margin:2em;color:#222}
h1{margin-bottom:.2em}.verdict{font-size:1.6em;font-weight:bold;padding:.2em .6em;border-radius:.3em;
display:inline-block}.PASS{background:#d7f5dd;color:#0b6623}.FAIL{background:#fbd9d9;color:#9b1111}
.INFO{background:#e6eefc;color:#1d3f8f}table{border-collapse:collapse;margin:1em 0;font-size:.92em}
th,td{border:1px solid #ccc;padding:.25em .6em;text-align:left}td.num{text-align:right;
font-family:ui-monospace,Menlo,Consolas,monospace}th{background:#f3f3f3}
figure{margin:1.5em 0}figcaption{font-size:.9em;color:#555}img{max-width:100%;border:1px solid #ddd}
.why{border-left:4px solid #9b1111;background:#fdf3f3;padding:.4em 1em;margin:1em 0}.why h2{margin:.2em 0 .4em}
.why ul{margin:.2em 0;padding-left:1.2em}.why li{margin:.15em 0}.why .src{color:#666;font-size:.85em}
.findings{background:#f7f7f7;padding:.4em 1em;margin:1em 0}
.hil-timeline{display:grid;grid-template-columns:minmax(0,1fr) minmax(360px,36%);gap:1.5em;align-items:start}
.hil-timeline .hil-plots{grid-column:1;grid-row:1;min-width:0}
@media (max-width:1100px){.hil-timeline{grid-template-columns:minmax(0,1fr)}.hil-timeline .hil-plots{grid-row:2}}
"""

#: the time the charts and the 3-D view share: each publishes what it shows, the others follow
TIME_BUS_JS = ("window.hilTime={subs:[],subscribe:function(from,fn){this.subs.push([from,fn]);},"
               "publish:function(t,from){this.subs.forEach(function(s){if(s[0]!==from)s[1](t);});}};")


def json_floats(a, digits: int) -> list:
    """A JSON-able list of an array's values rounded to ``digits``, None where not finite (strict JSON)."""
    a = np.round(np.asarray(a, dtype=np.float64), digits)
    return [float(v) if math.isfinite(v) else None for v in a.tolist()]


def script_json(data: Mapping) -> str:
    """JSON safe inside a <script> element (strict: no NaN; no '</' or '<!--' can end it)."""
    text = json.dumps(data, separators=(",", ":"), allow_nan=False)
    return text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")


def _num(v: Any) -> str:
    if v is None:
        return "–"
    if isinstance(v, float) and not math.isfinite(v):
        return html.escape(repr(v))
    if isinstance(v, (int, float)):
        return f"{v:.5g}"
    return html.escape(str(v))


def _meta_value(v: Any) -> str:
    if isinstance(v, Mapping):
        return ", ".join(f"{html.escape(str(k))}={_meta_value(x)}" for k, x in v.items())
    if isinstance(v, (list, tuple)):
        return ", ".join(_meta_value(x) for x in v)
    return _num(v)


def _why(doc: Mapping[str, Any], links: Mapping[str, Mapping]) -> list[str]:
    """The failed measurements, each with its limit and a link to the chart that shows it, and the findings."""
    e = html.escape
    out = []
    failed = [m for m in doc.get("measurements", []) if m.get("outcome") == "FAIL"]
    if failed:
        out.append(f'<section class="why" id="why"><h2>Why: {len(failed)} failed</h2><ul>')
        for m in failed:
            value = m.get("value") if m.get("value") is not None else m.get("value_repr", "nan")
            lo, hi = m.get("low"), m.get("high")
            units = "" if m.get("units") in (None, "", "1") else " " + e(str(m["units"]))
            if lo is not None and lo == hi:
                lim = f"{_num(lo)}{units}"
            else:
                lim = " and ".join(x for x in (f"at least {_num(lo)}{units}" if lo is not None else "",
                                               f"at most {_num(hi)}{units}" if hi is not None else "") if x)
            name = e(str(m.get("name", "")))
            link = links.get(str(m.get("name", "")))
            if link:
                name = (f'<a class="hil-fail-link" href="#chart-{e(link["chart"])}" data-chart="{e(link["chart"])}" '
                        f'data-t0="{link["t0"]:g}" data-t1="{link["t1"]:g}" '
                        f'title="the chart, zoomed to {link["t0"]:g} - {link["t1"]:g} s">{name}</a>')
            out.append(f"<li>{name} = {_num(value)}{units} (must be {lim or 'within its limits'})"
                       f' <span class="src">{e(str(m.get("source", "")))}</span></li>')
        out.append("</ul></section>")
    findings = (doc.get("metadata") or {}).get("findings") or []
    if findings:
        out.append('<div class="findings"><b>Findings</b><ul>' + "".join(f"<li>{e(str(f))}</li>" for f in findings)
                   + "</ul></div>")
    return out


def render_html(doc: Mapping[str, Any], plots: Sequence[tuple[str, str]], view: str = "", charts: str = "",
                links: Mapping[str, Mapping] | None = None) -> str:
    """The page for a report.json document ``doc``, with ``plots`` as (caption, relative PNG path).

    ``charts`` is the time charts' fragment (hil.report.chart_page) and ``links`` the failed
    measurements' chart links (name -> {chart, t0, t1}; hil.report.charts); ``view`` is the 3-D
    view's fragment (hil.report.view3d). Fragments are self-contained (inline CSS, JSON and script,
    no network); the charts and the view share a section, the view beside the charts.
    """
    e = html.escape
    outcome = str(doc.get("outcome", "FAIL"))
    title = f"{doc.get('name', 'run')} ({doc.get('kind', '')})"
    out = ["<!DOCTYPE html>", "<html lang=\"en\"><head><meta charset=\"utf-8\">",
           f"<title>{e(title)}: {e(outcome)}</title><style>{_CSS}</style>"]
    if view or charts:
        out.append(f"<script>{TIME_BUS_JS}</script>")
    out += ["</head><body>", f"<h1>{e(title)}</h1>", f"<p><span class=\"verdict {e(outcome)}\">{e(outcome)}</span>"]
    c = doc.get("counts") or {}
    out.append(f" &nbsp; {c.get('PASS', 0)} pass, {c.get('FAIL', 0)} fail, {c.get('INFO', 0)} info"
               " &nbsp; <a href=\"#measurements\">all measurements</a></p>")
    out += _why(doc, links or {})
    if view or charts:
        out.append("<h2>Charts and 3-D view</h2>" if charts else "<h2>3-D view</h2>")
        out.append("<div class=\"hil-timeline\"><div class=\"hil-plots\">")
        out.append(charts)
        out.append("</div>")
        out.append(view)
        out.append("</div>")
    out.append("<h2 id=\"measurements\">Measurements</h2><table><thead><tr><th>outcome</th><th>measurement</th>"
               "<th>value</th><th>units</th><th>low</th><th>high</th><th>limit source</th></tr>"
               "</thead><tbody>")
    # failures first, then the rest in their order
    for m in sorted(doc.get("measurements", []), key=lambda m: m.get("outcome") != "FAIL"):
        value = m.get("value") if m.get("value") is not None else m.get("value_repr", "nan")
        oc = e(str(m.get("outcome", "")))
        out.append(f"<tr><td class=\"{oc}\">{oc}</td><td>{e(str(m.get('name', '')))}</td>"
                   f"<td class=\"num\">{_num(value)}</td><td>{e(str(m.get('units', '')))}</td>"
                   f"<td class=\"num\">{_num(m.get('low'))}</td><td class=\"num\">{_num(m.get('high'))}</td>"
                   f"<td>{e(str(m.get('source', '')))}</td></tr>")
    out.append("</tbody></table>")
    meta = doc.get("metadata") or {}
    if meta:
        out.append("<h2>Run</h2><table><tbody>")
        for k, v in meta.items():
            out.append(f"<tr><th>{e(str(k))}</th><td>{_meta_value(v)}</td></tr>")
        out.append("</tbody></table>")
    if doc.get("recording"):
        rec = e(str(doc["recording"]))
        out.append(f"<p>Recording: <a href=\"{rec}\">{rec}</a> (numpy .npz, one array per channel)</p>")
    if plots:
        out.append("<h2>Plots (PNG)</h2>")
    for caption, rel in plots:
        out.append(f"<figure><a href=\"{e(rel)}\"><img src=\"{e(rel)}\" alt=\"{e(caption)}\"></a>"
                   f"<figcaption>{e(caption)}</figcaption></figure>")
    out.append("</body></html>")
    return "\n".join(out) + "\n"
