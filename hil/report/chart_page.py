"""The report page's interactive time charts: uPlot (vendored) drawing hil.report.charts' data.

``render_charts(data)`` returns the HTML fragment: a toolbar, one <figure id="chart-ID"> per
chart, the data as JSON, the vendored uPlot (hil/report/vendor, inlined: no network, works from
file://) and the page's script. On every chart: drag to zoom the time axis, the wheel to zoom
about the pointer, shift + wheel (or a sideways wheel) to pan, a double click for the whole
recording; every chart shows the same time range and the same cursor, and the cursor is the
3-D view's time (both ways, through ``window.hilTime``, see hil.report.html). A failure link
(``a.hil-fail-link`` with ``data-chart``, ``data-t0``, ``data-t1``) scrolls to its chart and zooms
every chart to where the failure happens. ``window.hilCharts`` lets a test read and set the range.
"""
from __future__ import annotations

import html
from collections.abc import Mapping
from functools import cache
from importlib import resources

from hil.report.html import script_json

#: height of one chart's plotting area [CSS px]
CHART_HEIGHT_PX = 230


@cache
def vendored(name: str) -> str:
    """A vendored file's text (hil/report/vendor: uPlot, MIT; see its README for version and hashes)."""
    return (resources.files("hil.report") / "vendor" / name).read_text(encoding="utf-8")


def render_charts(data: Mapping) -> str:
    """The fragment for ``chart_data``'s ``data`` (module doc); '' without charts."""
    charts = data.get("charts") or []
    if not charts:
        return ""
    e = html.escape
    out = [f"<style>{vendored('uPlot.min.css')}{_CSS}</style>",
           '<section class="hil-charts" id="hil-charts" aria-label="time charts">',
           '<div class="hil-chart-tools" role="toolbar" aria-label="time range of every chart">'
           '<button type="button" id="hil-pan-left" title="earlier">&#9664;</button>'
           '<button type="button" id="hil-pan-right" title="later">&#9654;</button>'
           '<button type="button" id="hil-zoom-in" title="zoom in">+</button>'
           '<button type="button" id="hil-zoom-out" title="zoom out">&minus;</button>'
           '<button type="button" id="hil-zoom-all" title="the whole recording">whole run</button>'
           '<span class="hil-range" id="hil-range"></span>'
           '<span class="hil-hint">drag: zoom · wheel: zoom · shift+wheel: pan · double click: whole run</span></div>']
    for c in charts:
        out.append(f'<figure class="hil-chart" id="chart-{e(c["id"])}"><figcaption><b>{e(c["title"])}</b> '
                   f'{e(c["caption"])}</figcaption><div class="hil-chart-plot" data-chart="{e(c["id"])}"></div>'
                   "</figure>")
    out.append(f'<script type="application/json" id="hil-charts-data">{script_json(data)}</script>')
    out.append(f"<script>{vendored('uPlot.iife.min.js')}</script>")
    out.append(f"<script>{_JS.replace('CHART_HEIGHT_PX', str(CHART_HEIGHT_PX))}</script>")
    out.append("</section>")
    return "\n".join(out)


_CSS = """
.hil-charts{min-width:0}
.hil-chart{margin:0 0 1.2em 0}.hil-chart figcaption{font-size:.85em;color:#555;margin-bottom:.2em}
.hil-chart figcaption b{color:#222;font-size:1.05em;margin-right:.3em}
.hil-chart-plot{width:100%;min-height:40px}
.hil-chart-tools{position:sticky;top:0;z-index:2;background:#fff;padding:.3em 0;display:flex;gap:.4em;
align-items:center;flex-wrap:wrap;font-size:.9em}
.hil-chart-tools button{min-width:2.2em}.hil-range{font-family:ui-monospace,Menlo,Consolas,monospace}
.hil-hint{color:#777;font-size:.85em}
.hil-chart.hil-target{outline:2px solid #d62728;outline-offset:4px}
.uplot .u-legend{font-size:.8em;text-align:left}.uplot .u-title{font-size:1em}
"""

# The charts' script: ES2017, strict; reads the JSON above, draws with the vendored uPlot.
_JS = r"""
(function () {
"use strict";
const C = JSON.parse(document.getElementById("hil-charts-data").textContent);
const bus = window.hilTime;
const H = CHART_HEIGHT_PX;
const SHADE = {fault: "rgba(214,39,40,0.20)", frozen: "rgba(127,127,127,0.25)", unexplained: "rgba(255,127,14,0.16)",
               growth: "rgba(214,39,40,0.10)", unjudged: "rgba(0,0,0,0.05)", safe: "rgba(148,103,189,0.18)"};
const plots = [];
let T0 = Infinity, T1 = -Infinity, syncing = false, external = false;
const isTime = (c) => (c.x || "time") === "time";       // a frequency chart keeps its own axis
C.charts.forEach((c) => {
  if (isTime(c) && c.t.length) { T0 = Math.min(T0, c.t[0]); T1 = Math.max(T1, c.t[c.t.length - 1]); }
});

function rangeWith(lines) {
  return (u, min, max) => {
    let lo = min === null ? Infinity : min, hi = max === null ? -Infinity : max;
    lines.forEach((l) => { lo = Math.min(lo, l.y); hi = Math.max(hi, l.y); });
    if (!isFinite(lo) || !isFinite(hi)) { lo = -1; hi = 1; }
    if (!(hi > lo)) { lo -= 1; hi += 1; }
    const pad = 0.06 * (hi - lo);
    return [lo - pad, hi + pad];
  };
}
function drawSpans(u, c) {
  const ctx = u.ctx, b = u.bbox;
  ctx.save();
  c.spans.forEach((s) => {
    const x0 = u.valToPos(s[0], "x", true), x1 = Math.max(u.valToPos(s[1], "x", true), x0 + 1);
    const l = Math.max(x0, b.left), r = Math.min(x1, b.left + b.width);
    if (r <= l) return;
    ctx.fillStyle = SHADE[s[2]] || SHADE.unjudged;
    ctx.fillRect(l, b.top, r - l, b.height);
  });
  ctx.restore();
}
function drawLines(u, c) {
  const ctx = u.ctx, b = u.bbox, px = window.devicePixelRatio || 1, said = new Set();
  ctx.save();
  ctx.beginPath(); ctx.rect(b.left, b.top, b.width, b.height); ctx.clip();
  c.lines.forEach((l) => {
    const y = u.valToPos(l.y, "y", true);
    ctx.strokeStyle = "#333"; ctx.lineWidth = px; ctx.setLineDash([6 * px, 4 * px]);
    ctx.beginPath(); ctx.moveTo(b.left, y); ctx.lineTo(b.left + b.width, y); ctx.stroke();
    if (said.has(l.label)) return;
    said.add(l.label);
    ctx.setLineDash([]); ctx.fillStyle = "#333"; ctx.font = (11 * px) + "px system-ui, sans-serif";
    ctx.textAlign = "left"; ctx.textBaseline = "alphabetic";
    ctx.fillText(l.label, b.left + 4 * px, y - 14 * px < b.top ? y + 13 * px : y - 3 * px);
  });
  ctx.restore();
}
function fmt(s) {
  if (s.scale) return (u, v) => (v === null || v === undefined ? "–" :
      (v * s.scale).toPrecision(3) + " " + s.unit + " (" + Math.round(100 * v) + " %)");
  return (u, v) => (v === null || v === undefined ? "–" : v.toFixed(3));
}
function setAll(lo, hi) {
  const full = T1 - T0;
  let w = Math.min(Math.max(hi - lo, Math.min(0.05, full)), full);
  lo = Math.min(Math.max(lo, T0), T1 - w);
  plots.forEach((u) => u.setScale("x", {min: lo, max: lo + w}));
  showRange();
}
function range() {
  const u = plots[0];
  return u ? [u.scales.x.min, u.scales.x.max] : [T0, T1];
}
function showRange() {
  const r = range(), out = document.getElementById("hil-range");
  if (out && r[0] !== null && r[1] !== null) out.textContent = r[0].toFixed(2) + " – " + r[1].toFixed(2) + " s";
}
function syncX(src) {
  if (syncing) return;
  syncing = true;
  const min = src.scales.x.min, max = src.scales.x.max;
  plots.forEach((u) => {
    if (u !== src && (u.scales.x.min !== min || u.scales.x.max !== max)) u.setScale("x", {min, max});
  });
  syncing = false;
  showRange();
}
let hovered = null;          // the chart under the pointer: only it tells the 3-D view the time
function onCursor(u) {
  if (external || !bus || u !== hovered) return;
  const left = u.cursor.left;
  if (left === null || left === undefined || left < 0) return;
  bus.publish(u.posToVal(left, "x"), "charts");
}
function makeSpectrum(c, el) {
  const series = [{label: "f", value: (u, v) => (v === null || v === undefined ? "–" : v.toFixed(2) + " Hz")}];
  c.series.forEach((s) => series.push({label: s.label, stroke: s.colour, width: 1.25, points: {show: false},
                                       value: (u, v) => (v === null || v === undefined ? "–" : v.toExponential(2))}));
  new uPlot({width: Math.max(el.clientWidth, 300), height: H, series: series,
             scales: {x: {time: false}, y: {distr: 3}},
             axes: [{label: "frequency [Hz]", size: 40, labelSize: 18},
                    {label: c.y_label, size: 70, labelSize: 18,
                     values: (u, ticks) => ticks.map((v) => (v === null ? "" : v.toExponential(0)))}],
             hooks: {drawClear: [(u) => drawSpans(u, c)]}},
            [c.t].concat(c.series.map((s) => s.values)), el);
}
function make(c, el) {
  if (!isTime(c)) { makeSpectrum(c, el); return; }
  const series = [{label: "t", value: (u, v) => (v === null || v === undefined ? "–" : v.toFixed(3) + " s")}];
  c.series.forEach((s) => series.push({label: s.label, stroke: s.colour, width: 1.25, dash: s.dash,
                                       points: {show: false}, value: fmt(s)}));
  const opts = {
    width: Math.max(el.clientWidth, 300), height: H, series: series,
    scales: {x: {time: false}, y: {range: rangeWith(c.lines)}},
    axes: [{label: "time [s]", size: 40, labelSize: 18}, {label: c.y_label, size: 60, labelSize: 18}],
    cursor: {sync: {key: "hil-time", scales: ["x", null]}, drag: {x: true, y: false, setScale: true},
             bind: {dblclick: () => () => null}},
    hooks: {drawClear: [(u) => drawSpans(u, c)], draw: [(u) => drawLines(u, c)],
            setScale: [(u, key) => { if (key === "x") syncX(u); }], setCursor: [onCursor]},
  };
  const u = new uPlot(opts, [c.t].concat(c.series.map((s) => s.values)), el);
  u.hilId = c.id;
  u.over.addEventListener("mouseenter", () => { hovered = u; });
  u.over.addEventListener("mouseleave", () => { if (hovered === u) hovered = null; });
  u.over.addEventListener("dblclick", () => setAll(T0, T1));
  u.over.addEventListener("wheel", (e) => {
    e.preventDefault();
    const min = u.scales.x.min, max = u.scales.x.max, r = u.over.getBoundingClientRect();
    const sideways = Math.abs(e.deltaX) > Math.abs(e.deltaY);
    if (e.shiftKey || sideways) {
      const d = (sideways ? e.deltaX : e.deltaY) * (max - min) / 800;
      setAll(min + d, max + d);
    } else {
      const at = min + (max - min) * (e.clientX - r.left) / r.width, k = Math.exp(e.deltaY * 0.002);
      setAll(at - (at - min) * k, at + (max - at) * k);
    }
  }, {passive: false});
  plots.push(u);
}
document.querySelectorAll(".hil-chart-plot").forEach((el) => {
  const c = C.charts.find((x) => x.id === el.dataset.chart);
  if (c) make(c, el);
});
const btn = (id, f) => { const b = document.getElementById(id); if (b) b.addEventListener("click", f); };
btn("hil-pan-left", () => { const r = range(), w = r[1] - r[0]; setAll(r[0] - w / 2, r[1] - w / 2); });
btn("hil-pan-right", () => { const r = range(), w = r[1] - r[0]; setAll(r[0] + w / 2, r[1] + w / 2); });
btn("hil-zoom-in", () => { const r = range(), m = (r[0] + r[1]) / 2, w = r[1] - r[0]; setAll(m - w / 4, m + w / 4); });
btn("hil-zoom-out", () => { const r = range(), m = (r[0] + r[1]) / 2, w = r[1] - r[0]; setAll(m - w, m + w); });
btn("hil-zoom-all", () => setAll(T0, T1));
if (bus) bus.subscribe("charts", (t) => {
  external = true;
  plots.forEach((u) => {
    const x = u.valToPos(t, "x");
    if (x >= 0 && x <= u.over.clientWidth) u.setCursor({left: x, top: u.over.clientHeight / 2});
  });
  external = false;
});
function focusChart(id, t0, t1) {
  const fig = document.getElementById("chart-" + id);
  if (!fig) return false;
  document.querySelectorAll(".hil-chart.hil-target").forEach((f) => f.classList.remove("hil-target"));
  fig.classList.add("hil-target");
  setAll(t0, t1);
  fig.scrollIntoView({block: "center"});
  return true;
}
document.querySelectorAll("a.hil-fail-link").forEach((a) => a.addEventListener("click", (e) => {
  if (focusChart(a.dataset.chart, parseFloat(a.dataset.t0), parseFloat(a.dataset.t1))) e.preventDefault();
}));
let resizing = null;
window.addEventListener("resize", () => {
  clearTimeout(resizing);
  resizing = setTimeout(() => plots.forEach((u) => u.setSize({width: Math.max(u.root.parentNode.clientWidth, 300),
                                                              height: H})), 100);
});
setAll(T0, T1);              // every chart on the whole run, whatever its own data's first sample
const byId = (id) => plots.find((u) => u.hilId === id);
window.hilCharts = {ids: () => plots.map((u) => u.hilId), range: range, setRange: setAll, focus: focusChart,
                    full: () => [T0, T1], cursorTime: (id) => { const u = byId(id), x = u && u.cursor.left;
                      return x === null || x === undefined || x < 0 ? null : u.posToVal(x, "x"); }};
})();
"""
