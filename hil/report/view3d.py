"""The report's animated 3-D view of the platform: base, three legs and platform, driven by the recording.

``view3d_fragment(recording, metadata)`` returns the HTML fragment that
``render_html(doc, plots, view=...)`` puts beside the charts ('' when there is nothing to show): a
wireframe drawn on a Canvas 2-D context by a small hand-written perspective projection (no
library, no network, works from file://), a time slider with play/pause and speed, a switch
between the actual pose, the commanded pose and both, an exaggeration of strokes and angles
(x1, x5, x10 about the neutral pose, said on the canvas; the readout stays true), a camera that
can follow the platform, and FAULT (red) and frozen (grey) intervals marked on the slider track.
Its time is the charts' cursor both ways (``window.hilTime``, hil.report.html).
``view_data(...)`` builds the JSON embedded in the page (tested on its own).

Geometry (seed 2.3.1; fixtures/rig.yaml ``platform``): base joints A_i on the floor (z = 0),
platform joints B_i in the platform frame, the platform frame at ``neutral_height`` when every
stroke is at the reference zero point (70 mm, seed 6.2, Fig 6-14). A pose (heave about that
point, roll about x, pitch about y) puts joint i at p + R_y(pitch) R_x(roll) B_i with
p = (0, 0, neutral_height + heave); leg i is drawn from A_i to there (barrel and rod). Strokes
give a pose with the small-angle model of hil.plant.platform_body: s_i - 70 mm = heave + y_i roll - x_i pitch.

Per frame the page has two poses:

* actual: the simulated platform body (``body.heave_mm``, from the lower stops, ``body.roll_rad``,
  ``body.pitch_rad``) where recorded, else the pose of the actual strokes ``a{k}.actual_mm``;
* commanded: the pose of the strokes the sender commanded, ``a{k}.stroke_cmd_mm`` (else the CMAX
  nominal ``a{k}.nominal_mm``). A held axis (``hil.report.channels.is_held``: not in ``driven_axes``, e.g.
  the rear pair of the 2-DOF rig) is commanded nothing: it stays at its held stroke (the median of
  its actual position) and is drawn grey and labelled "held".

Frames: at most ``MAX_FRAMES`` at ``FRAME_RATE_HZ`` (fewer per second on long recordings); each shows
the first recorded sample at or after its time; its FAULT flags say whether the axis had FAULT
(SCON bit 3) anywhere until the next frame. The FAULT intervals on the slider are taken from the
whole recording (as in the tracking plots), the frozen ones from ``metadata['frozen']``.
"""
from __future__ import annotations

import html
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from hil.report.channels import channel, fault_mask, fault_spans, frozen_spans, is_held
from hil.report.html import json_floats, script_json
from hil.stroke_window import STROKE_REF_MM

#: the most frames embedded in the page (the brief's ~2,000: about 150 kB of JSON)
MAX_FRAMES = 2000
#: frames per second of recording time while that stays under MAX_FRAMES
FRAME_RATE_HZ = 20.0
#: seed 2.3.1 geometry (fixtures/rig.yaml ``platform``), m: base joints A1..A3 (frame A), platform
#: joints B1..B3 (frame B), and the height of frame B over frame A with every stroke at STROKE_REF_MM
SEED_GEOMETRY = {
    "base_joints_m": [[0.6, 0.0, 0.0], [-0.6, 0.25, 0.0], [-0.6, -0.25, 0.0]],
    "platform_joints_m": [[0.5, 0.0, 0.0], [-0.5, 0.15, 0.0], [-0.5, -0.15, 0.0]],
    "neutral_height_m": 0.74,
}
#: the legs of the platform (actuator numbers)
LEGS = (1, 2, 3)
#: the exaggerations offered for strokes and angles (about the neutral pose)
EXAGGERATION = (1, 5, 10)


def frame_indices(t: np.ndarray, max_frames: int = MAX_FRAMES, rate_hz: float = FRAME_RATE_HZ) -> np.ndarray:
    """Sample indices of the frames: uniform in time from t[0], ``rate_hz`` or slower to stay within
    ``max_frames``; each the first sample at or after its frame time (within 1 ns)."""
    t = np.asarray(t, dtype=np.float64)
    if t.size == 0:
        return np.zeros(0, dtype=np.int64)
    span = float(t[-1] - t[0])
    dt = max(1.0 / rate_hz, span / max(max_frames - 1, 1))
    n = min(int(math.floor(span / dt + 1e-9)) + 1, max_frames)
    idx = np.searchsorted(t, t[0] + dt * np.arange(n) - 1e-9, side="left")    # 1 ns: float round-off
    return np.unique(np.clip(idx, 0, t.size - 1))


def pose_from_strokes(strokes_mm: np.ndarray, platform_joints_m, ref_mm: float = STROKE_REF_MM) -> np.ndarray:
    """(n, 3) heave [mm about ``ref_mm``], roll, pitch [rad] from (n, 3) strokes [mm] (small angles:
    s_i - ref = heave + y_i roll - x_i pitch over the platform joints); NaN where a stroke is."""
    b = np.asarray(platform_joints_m, dtype=np.float64)
    jac = np.column_stack([np.ones(3), b[:, 1] * 1e3, -b[:, 0] * 1e3])    # mm per (mm, rad, rad)
    dz = np.asarray(strokes_mm, dtype=np.float64) - ref_mm
    return np.linalg.solve(jac, dz.T).T


def view_data(recording, metadata: Mapping | None = None, time_channel: str = "t_s", *, geometry: Mapping | None = None,
              max_frames: int = MAX_FRAMES, rate_hz: float = FRAME_RATE_HZ) -> dict[str, Any] | None:
    """The view's data (JSON-able; format ``hil-view3d/1``), or None if the recording has no
    ``a{k}.actual_mm`` of the three legs or no samples."""

    meta = metadata or {}
    if recording is None or time_channel not in recording:
        return None
    legs_recorded = [k for k in LEGS if f"a{k}.actual_mm" in recording]
    t = channel(recording, time_channel)
    if not legs_recorded or t.size == 0:
        return None
    geo = dict(SEED_GEOMETRY, **(geometry or {}))
    idx = frame_indices(t, max_frames, rate_hz)
    n = idx.size
    held = [k not in legs_recorded or is_held(recording, k, meta) for k in LEGS]
    actual = np.full((n, 3), STROKE_REF_MM)
    commanded = np.full((n, 3), STROKE_REF_MM)
    hold_mm: list[float | None] = []
    cmd_sources = set()
    fault = np.zeros(n, dtype=np.int64)
    fault_marks: list[list] = []
    frozen: list[list] = []
    starts = idx
    for j, k in enumerate(LEGS):
        a = channel(recording, f"a{k}.actual_mm")
        if a is None:
            hold_mm.append(STROKE_REF_MM)
            continue
        actual[:, j] = a[idx]
        if held[j]:
            fin = a[np.isfinite(a)]
            at = float(np.median(fin)) if fin.size else STROKE_REF_MM
            hold_mm.append(round(at, 2))
            commanded[:, j] = at
        else:
            hold_mm.append(None)
            for name in (f"a{k}.stroke_cmd_mm", f"a{k}.nominal_mm"):
                c = channel(recording, name)
                if c is not None:
                    commanded[:, j] = c[idx]
                    cmd_sources.add(name.split(".", 1)[1])
                    break
            else:
                commanded[:, j] = np.nan
        f = fault_mask(recording, k)
        if f is not None and f.any():
            fault |= np.logical_or.reduceat(f, starts).astype(np.int64) << (k - 1)
            fault_marks += [[k, round(a0, 3), round(b0, 3)] for a0, b0 in fault_spans(recording, k, t, f)]
        frozen += [[k, round(a0, 3), round(b0, 3)] for a0, b0 in frozen_spans(meta, k)]
    # the actual pose: the platform body where it was recorded, else the actual strokes
    body = [channel(recording, f"body.{c}") for c in ("heave_mm", "roll_rad", "pitch_rad")]
    if all(c is not None for c in body):
        pose_act = np.column_stack([body[0][idx] - STROKE_REF_MM, body[1][idx], body[2][idx]])
        act_source = "simulated platform body (body.heave_mm, body.roll_rad, body.pitch_rad)"
    else:
        pose_act = pose_from_strokes(actual, geo["platform_joints_m"])
        act_source = "actual strokes (a{k}.actual_mm)"
    driven = [j for j in range(3) if not held[j]]
    has_cmd = bool(driven) and not np.isnan(commanded[:, driven]).all()
    lap_start = meta.get("lap_start_s")

    def pose(p: np.ndarray, strokes: np.ndarray, source: str) -> dict:
        return {"heave_mm": json_floats(p[:, 0], 2), "roll_rad": json_floats(p[:, 1], 5),
                "pitch_rad": json_floats(p[:, 2], 5), "strokes_mm": [json_floats(strokes[:, j], 2) for j in range(3)],
                "source": source}

    return {
        "format": "hil-view3d/1",
        "t": json_floats(t[idx], 3),
        "t_end": round(float(t[-1]), 3),
        "lap_start_s": float(lap_start) if isinstance(lap_start, (int, float)) and math.isfinite(lap_start)
        else None,
        "legs": list(LEGS),
        "recorded": [k in legs_recorded for k in LEGS],
        "held": held,
        "hold_mm": hold_mm,
        "geometry": {"base_m": [list(map(float, r)) for r in geo["base_joints_m"]],
                     "platform_m": [list(map(float, r)) for r in geo["platform_joints_m"]],
                     "neutral_height_m": float(geo["neutral_height_m"]), "ref_mm": STROKE_REF_MM},
        "poses": {
            "actual": pose(pose_act, actual, act_source),
            "commanded": pose(pose_from_strokes(commanded, geo["platform_joints_m"]), commanded,
                              "commanded strokes (a{k}." + "/".join(sorted(cmd_sources)) + ")") if has_cmd
            else None,
        },
        "fault": fault.tolist(),
        "fault_spans": fault_marks,
        "frozen_spans": frozen,
        "exaggeration": list(EXAGGERATION),
    }


def view3d_fragment(recording, metadata: Mapping | None = None, time_channel: str = "t_s", **kw) -> str:
    """The page's 3-D view (HTML with inline CSS, JSON and JavaScript), or '' with nothing to show."""
    data = view_data(recording, metadata, time_channel, **kw)
    return render_view3d(data) if data is not None else ""


def render_view3d(data: Mapping) -> str:
    """The fragment for ``view_data``'s ``data``: an <aside id="v3d"> (see the module doc)."""
    n = len(data["t"])
    has_cmd = data["poses"].get("commanded") is not None
    dis = "" if has_cmd else " disabled"
    held = [str(k) for k, h, r in zip(data["legs"], data["held"], data["recorded"]) if h and r]
    note = (f" Legs {', '.join(held)} are held, not driven: drawn grey." if held else "")
    return "\n".join([
        f"<style>{_CSS}</style>",
        '<aside class="v3d" id="v3d" aria-label="3-D view of the platform">',
        "<h3>3-D view of the platform</h3>",
        "<noscript><p>The 3-D view needs JavaScript.</p></noscript>",
        '<canvas id="v3d-canvas" role="img" aria-label="base, three legs and platform at the slider time">'
        "</canvas>",
        '<div class="v3d-controls">',
        '<button type="button" id="v3d-play" aria-label="play">&#9654; play</button>',
        '<label>speed <select id="v3d-speed">' + "".join(
            f'<option value="{v}"{" selected" if v == "1" else ""}>{v}&times;</option>'
            for v in ("0.25", "0.5", "1", "2", "4")) + "</select></label>",
        '<span class="v3d-modes">pose: '
        '<label><input type="radio" name="v3d-mode" id="v3d-mode-actual" value="actual" checked> actual</label> '
        f'<label><input type="radio" name="v3d-mode" id="v3d-mode-commanded" value="commanded"{dis}> commanded</label> '
        f'<label><input type="radio" name="v3d-mode" id="v3d-mode-both" value="both"{dis}> both</label></span>',
        '<label>exaggerate <select id="v3d-exag" aria-label="exaggeration of strokes and angles">' + "".join(
            f'<option value="{g}">&times;{g}</option>' for g in data.get("exaggeration", EXAGGERATION))
        + "</select></label>",
        '<label><input type="checkbox" id="v3d-follow"> camera follows</label>',
        "</div>",
        '<div class="v3d-timeline"><div class="v3d-track" id="v3d-track"></div>'
        f'<input type="range" id="v3d-slider" min="0" max="{max(n - 1, 0)}" step="1" value="0" '
        'aria-label="time"></div>',
        '<div class="v3d-time" id="v3d-time"></div>',
        '<div class="v3d-readout" id="v3d-readout"></div>',
        '<p class="v3d-legend"><span class="sw act"></span> actual <span class="sw cmd"></span> commanded '
        '<span class="sw fault"></span> FAULT (SCON bit 3) <span class="sw frozen"></span> frozen '
        '<span class="sw held"></span> held. Drag to turn, wheel to zoom, double-click to reset. '
        f"{html.escape(note)} The slider moves the charts' cursor; the charts' cursor moves the view.</p>",
        f'<script type="application/json" id="v3d-data">{script_json(data)}</script>',
        f"<script>{_JS}</script>",
        "</aside>",
    ])


_CSS = """
.v3d{grid-column:2;grid-row:1;position:sticky;top:0;background:#fff;padding:.4em 0;max-height:100vh;overflow:auto}
@media (max-width:1100px){.v3d{grid-column:1;grid-row:1;position:static;max-height:none}}
.v3d h3{margin:.2em 0 .4em}
#v3d-canvas{display:block;width:100%;aspect-ratio:16/11;border:1px solid #ddd;background:#fbfbfb;cursor:grab;
touch-action:none}
.v3d-controls{display:flex;flex-wrap:wrap;gap:.4em 1em;align-items:center;margin:.5em 0;font-size:.9em}
.v3d-controls button{min-width:5.5em}
.v3d-timeline{position:relative;height:22px;margin:.3em 0}
.v3d-track{position:absolute;left:7px;right:7px;top:5px;height:12px;background:#e6e6e6;border-radius:2px}
.v3d-mark{position:absolute;height:6px;min-width:2px}
.v3d-mark.frozen{top:6px;background:#8c8c8c}
.v3d-mark.fault{top:0;background:#d62728}
.v3d-mark.lap{top:-4px;height:20px;width:0;min-width:0;border-left:1px dashed #333}
#v3d-slider{position:absolute;left:0;right:0;top:0;width:100%;height:22px;margin:0;background:transparent;
-webkit-appearance:none;appearance:none}
#v3d-slider::-webkit-slider-runnable-track{height:22px;background:transparent}
#v3d-slider::-webkit-slider-thumb{-webkit-appearance:none;width:14px;height:22px;border-radius:3px;
background:rgba(20,20,20,.8)}
#v3d-slider::-moz-range-track{height:22px;background:transparent}
#v3d-slider::-moz-range-thumb{width:14px;height:22px;border:0;border-radius:3px;background:rgba(20,20,20,.8)}
.v3d-time{font-family:ui-monospace,Menlo,Consolas,monospace;font-size:.9em}
.v3d-readout{font-size:.85em;color:#333;min-height:4.2em;font-family:ui-monospace,Menlo,Consolas,monospace}
.v3d-readout .bad{color:#b00;font-weight:bold}
.v3d-legend{font-size:.8em;color:#555}
.v3d-legend .sw{display:inline-block;width:1.4em;height:.7em;vertical-align:middle;margin-left:.4em}
.sw.act{background:#1f77b4}.sw.cmd{border:2px dashed #2ca02c;height:.4em;width:1.1em}.sw.fault{background:#d62728}
.sw.frozen{background:#8c8c8c}.sw.held{background:repeating-linear-gradient(90deg,#999 0 4px,transparent 4px 7px)}
"""

# The page's script: no library, ES2017, strict mode; reads the JSON above, draws on the canvas.
_JS = r"""
(function () {
"use strict";
const D = JSON.parse(document.getElementById("v3d-data").textContent);
const cv = document.getElementById("v3d-canvas"), ctx = cv.getContext("2d");
const slider = document.getElementById("v3d-slider"), playBtn = document.getElementById("v3d-play");
const speedSel = document.getElementById("v3d-speed"), timeOut = document.getElementById("v3d-time");
const readout = document.getElementById("v3d-readout"), track = document.getElementById("v3d-track");
const N = D.t.length, T0 = D.t[0], T1 = D.t[N - 1], G = D.geometry;
const BG = "#fbfbfb", BARREL_M = 0.42;
const HOME = {az: -0.95, el: 0.33, dist: 3.1};
const cam = Object.assign({target: [0, 0, 0.42]}, HOME);
let frame = 0, mode = "actual", playing = false, tPlay = T0, lastTs = null, EX = 1, follow = false;
const bus = window.hilTime;
const exagSel = document.getElementById("v3d-exag"), followBox = document.getElementById("v3d-follow");

// --- vectors and the camera -----------------------------------------------------------------
const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
const mul = (a, s) => [a[0] * s, a[1] * s, a[2] * s];
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const norm = (a) => mul(a, 1 / Math.hypot(a[0], a[1], a[2]));
let B = null, F = 1, CX = 0, CY = 0;
function setCamera() {
  const ce = Math.cos(cam.el), se = Math.sin(cam.el), ca = Math.cos(cam.az), sa = Math.sin(cam.az);
  const eye = add(cam.target, [cam.dist * ce * ca, cam.dist * ce * sa, cam.dist * se]);
  const f = norm(sub(cam.target, eye)), r = norm(cross(f, [0, 0, 1])), u = cross(r, f);
  B = {eye: eye, f: f, r: r, u: u};
  F = 1.4 * Math.min(cv.width, 1.45 * cv.height);
  CX = cv.width * 0.47; CY = cv.height * 0.5;
}
function proj(p) {
  const v = sub(p, B.eye), z = Math.max(dot(v, B.f), 1e-3);
  return [CX + F * dot(v, B.r) / z, CY - F * dot(v, B.u) / z];
}

// --- the pose of frame i: platform joints in frame A ---------------------------------------
function poseAt(which, i) {
  const P = D.poses[which];
  if (!P) return null;
  const h = P.heave_mm[i], r = P.roll_rad[i], p = P.pitch_rad[i];
  if (h === null || r === null || p === null) return null;
  const hx = EX * h, rx = EX * r, px = EX * p;         // drawn exaggerated about the neutral pose
  const cr = Math.cos(rx), sr = Math.sin(rx), cp = Math.cos(px), sp = Math.sin(px);
  const z0 = G.neutral_height_m + hx / 1000;
  const place = (b) => {            // R_y(pitch) R_x(roll) b + (0, 0, z0)
    const y1 = b[1] * cr - b[2] * sr, z1 = b[1] * sr + b[2] * cr;
    return [b[0] * cp + z1 * sp, y1, -b[0] * sp + z1 * cp + z0];
  };
  return {joints: G.platform_m.map(place), place: place, heave: h, roll: r, pitch: p, z0: z0,
          strokes: P.strokes_mm.map((s) => s[i])};
}

function frozenAt(k, t) {
  return D.frozen_spans.some((s) => s[0] === k && t >= s[1] && t <= s[2]);
}

// --- drawing -------------------------------------------------------------------------------
function seg(a, b, color, width, dash) {
  const p = proj(a), q = proj(b);
  ctx.strokeStyle = color; ctx.lineWidth = width; ctx.setLineDash(dash || []);
  ctx.beginPath(); ctx.moveTo(p[0], p[1]); ctx.lineTo(q[0], q[1]); ctx.stroke();
}
function poly(pts, fill, stroke, width, dash) {
  const q = pts.map(proj);
  ctx.beginPath(); ctx.moveTo(q[0][0], q[0][1]);
  for (let j = 1; j < q.length; j++) ctx.lineTo(q[j][0], q[j][1]);
  ctx.closePath();
  if (fill) { ctx.fillStyle = fill; ctx.fill(); }
  if (stroke) { ctx.strokeStyle = stroke; ctx.lineWidth = width; ctx.setLineDash(dash || []); ctx.stroke(); }
}
function dotAt(p, r, color) {
  const q = proj(p);
  ctx.fillStyle = color; ctx.beginPath(); ctx.arc(q[0], q[1], r, 0, 2 * Math.PI); ctx.fill();
}
function label(p, text, color, px) {
  const q = proj(p);
  ctx.font = px + "px system-ui, sans-serif"; ctx.fillStyle = color;
  ctx.fillText(text, q[0] + px * 0.5, q[1] - px * 0.4);
}

function drawGround(s) {
  for (let x = -1.0; x <= 1.0001; x += 0.2) seg([x, -0.6, 0], [x, 0.6, 0], "#e2e2e2", s);
  for (let y = -0.6; y <= 0.6001; y += 0.2) seg([-1.0, y, 0], [1.0, y, 0], "#e2e2e2", s);
  const o = [-0.9, 0.45, 0];
  seg(o, add(o, [0.2, 0, 0]), "#999", 1.5 * s); label(add(o, [0.2, 0, 0]), "x", "#888", 11 * s);
  seg(o, add(o, [0, 0.2, 0]), "#999", 1.5 * s); label(add(o, [0, 0.2, 0]), "y", "#888", 11 * s);
  seg(o, add(o, [0, 0, 0.2]), "#999", 1.5 * s); label(add(o, [0, 0, 0.2]), "z", "#888", 11 * s);
  poly(G.base_m, "rgba(120,120,120,0.25)", "#555", 2 * s);
  G.base_m.forEach((a) => dotAt(a, 4 * s, "#444"));
}

function drawLegs(pose, t, s, ghost) {
  G.base_m.forEach((a, j) => {
    const k = D.legs[j], p = pose.joints[j], d = sub(p, a), L = Math.hypot(d[0], d[1], d[2]);
    const m = add(a, mul(d, Math.min(BARREL_M, 0.85 * L) / L));
    const fault = !ghost && (D.fault[frame] >> (k - 1)) & 1, frozen = !ghost && frozenAt(k, t);
    const held = D.held[j];
    if (ghost) {
      seg(a, p, "#2ca02c", 2 * s, [6 * s, 4 * s]);
      return;
    }
    const barrel = fault ? "#d62728" : held ? "#a6a6a6" : frozen ? "#8c8c8c" : "#44546a";
    const rod = fault ? "#f08c8c" : held ? "#bdbdbd" : frozen ? "#b0b0b0" : "#8796ad";
    seg(a, m, barrel, 9 * s, held ? [5 * s, 3 * s] : null);
    seg(m, p, rod, 4 * s, held ? [5 * s, 3 * s] : null);
    dotAt(p, 4 * s, fault ? "#d62728" : "#333");
    const tags = [String(k)];
    if (!D.recorded[j]) tags.push("not recorded");
    else if (held) tags.push("held");
    if (fault) tags.push("FAULT");
    if (frozen) tags.push("frozen");
    label(p, tags.join(" "), fault ? "#b00000" : "#222", 12 * s);
  });
}

function drawPlatform(pose, fill, stroke, s, dash) {
  poly(pose.joints, fill, stroke, 2.5 * s, dash);
  const c = pose.place([0, 0, 0]), f = pose.place([0.3, 0, 0]);    // the front: +x, towards leg 1
  seg(c, f, stroke, 2 * s, dash);
  if (!dash) label(f, "front", stroke, 11 * s);
}

function draw() {
  ctx.setTransform(1, 0, 0, 1, 0, 0);
  ctx.fillStyle = BG; ctx.fillRect(0, 0, cv.width, cv.height);
  const act = poseAt("actual", frame), cmd = poseAt("commanded", frame);
  const main = mode === "commanded" ? cmd : act;
  cam.target = [0, 0, follow && main ? main.z0 - 0.32 : 0.42];
  setCamera();
  const s = Math.max(cv.width / 700, 0.6), t = D.t[frame];
  drawGround(s);
  if (main) {
    drawLegs(main, t, s, false);
    if (mode === "commanded") drawPlatform(main, "rgba(44,160,44,0.30)", "#2ca02c", s);
    else drawPlatform(main, "rgba(31,119,180,0.35)", "#1f77b4", s);
  }
  if (mode === "both" && cmd) {
    drawLegs(cmd, t, s, true);
    drawPlatform(cmd, null, "#2ca02c", s, [6 * s, 4 * s]);
  }
  ctx.setLineDash([]);
  if (EX !== 1) {
    ctx.font = "bold " + Math.round(13 * s) + "px system-ui, sans-serif"; ctx.fillStyle = "#b35900";
    ctx.fillText("strokes and angles ×" + EX + " (readout true)", 10 * s, 20 * s);
  }
  showText(act, cmd, t);
}

// --- text, slider track, plot cursors --------------------------------------------------------
const deg = (r) => (r * 180 / Math.PI).toFixed(2);
const sgn = (v, d) => (v >= 0 ? "+" : "") + v.toFixed(d);
const fmt = (v) => (v === null ? "–" : v.toFixed(2));
function showText(act, cmd, t) {
  const lap = D.lap_start_s === null ? "" : "  (lap " + (t - D.lap_start_s).toFixed(2) + " s)";
  timeOut.textContent = "t = " + t.toFixed(2) + " s" + lap + "  frame " + (frame + 1) + "/" + N;
  const lines = [];
  const one = (name, p, src) => p ? name + ": heave " + sgn(p.heave, 1) + " mm, roll " + deg(p.roll) +
      "°, pitch " + deg(p.pitch) + "°; strokes " + p.strokes.map(fmt).join(" / ") + " mm" : name + ": no pose";
  if (mode !== "commanded") lines.push(one("actual", act));
  if (mode !== "actual") lines.push(one("commanded", cmd));
  const faults = D.legs.filter((k) => (D.fault[frame] >> (k - 1)) & 1);
  const frozen = D.legs.filter((k) => frozenAt(k, t));
  const held = D.legs.filter((k, j) => D.held[j] && D.recorded[j]);
  const st = [];
  if (faults.length) st.push('<span class="bad">FAULT axis ' + faults.join(", ") + "</span>");
  if (frozen.length) st.push('<span class="bad">frozen axes ' + frozen.join(", ") + "</span>");
  if (held.length) st.push("held " + held.join(", "));
  readout.innerHTML = "";
  lines.forEach((l) => { const d = document.createElement("div"); d.textContent = l; readout.appendChild(d); });
  const d = document.createElement("div"); d.innerHTML = st.length ? st.join(" · ") : "all legs live";
  readout.appendChild(d);
}

const frac = (t) => (T1 > T0 ? Math.min(Math.max((t - T0) / (T1 - T0), 0), 1) : 0);
function mark(cls, a, b, title) {
  const m = document.createElement("span");
  m.className = "v3d-mark " + cls; m.title = title;
  m.style.left = (100 * frac(a)) + "%";
  if (b !== null) m.style.width = (100 * (frac(b) - frac(a))) + "%";
  track.appendChild(m);
}
D.frozen_spans.forEach((s) => mark("frozen", s[1], s[2], "frozen axis " + s[0] + ": " + s[1] + "–" + s[2] + " s"));
D.fault_spans.forEach((s) => mark("fault", s[1], s[2], "FAULT axis " + s[0] + ": " + s[1] + "–" + s[2] + " s"));
if (D.lap_start_s !== null && D.lap_start_s > T0 && D.lap_start_s < T1) mark("lap", D.lap_start_s, null, "lap start");

// --- time: slider, play/pause --------------------------------------------------------------
function indexAt(t) {            // the last frame at or before t
  let lo = 0, hi = N - 1;
  while (lo < hi) { const mid = (lo + hi + 1) >> 1; if (D.t[mid] <= t) lo = mid; else hi = mid - 1; }
  return lo;
}
function setFrame(i, quiet) {        // quiet: the time came from the charts, do not send it back
  frame = Math.min(Math.max(i | 0, 0), N - 1);
  slider.value = String(frame);
  draw();
  if (bus && !quiet) bus.publish(D.t[frame], "view");
}
if (bus) bus.subscribe("view", (t) => { if (!playing) { setFrame(indexAt(t), true); tPlay = D.t[frame]; } });
function setPlaying(on) {
  playing = on;
  playBtn.innerHTML = on ? "&#10074;&#10074; pause" : "&#9654; play";
  playBtn.setAttribute("aria-label", on ? "pause" : "play");
  if (on) {
    if (frame >= N - 1) setFrame(0);
    tPlay = D.t[frame]; lastTs = null;
    requestAnimationFrame(tick);
  }
}
function tick(ts) {
  if (!playing) return;
  if (lastTs !== null) tPlay += (ts - lastTs) / 1000 * parseFloat(speedSel.value);
  lastTs = ts;
  if (tPlay >= T1) { setFrame(N - 1); setPlaying(false); return; }
  const i = indexAt(tPlay);
  if (i !== frame) setFrame(i);
  requestAnimationFrame(tick);
}
slider.addEventListener("input", () => { setFrame(parseInt(slider.value, 10)); tPlay = D.t[frame]; });
playBtn.addEventListener("click", () => setPlaying(!playing));
exagSel.addEventListener("change", () => { EX = parseFloat(exagSel.value) || 1; draw(); });
followBox.addEventListener("change", () => { follow = followBox.checked; draw(); });
document.querySelectorAll('input[name="v3d-mode"]').forEach((r) => r.addEventListener("change", () => {
  if (r.checked) { mode = r.value; draw(); }
}));

// --- orbit and zoom ------------------------------------------------------------------------
let drag = null;
cv.addEventListener("pointerdown", (e) => { drag = [e.clientX, e.clientY]; cv.setPointerCapture(e.pointerId); });
cv.addEventListener("pointermove", (e) => {
  if (!drag) return;
  cam.az -= (e.clientX - drag[0]) * 0.01;
  cam.el = Math.min(Math.max(cam.el + (e.clientY - drag[1]) * 0.01, -0.15), 1.5);
  drag = [e.clientX, e.clientY]; draw();
});
const endDrag = () => { drag = null; };
cv.addEventListener("pointerup", endDrag); cv.addEventListener("pointercancel", endDrag);
cv.addEventListener("wheel", (e) => {
  e.preventDefault();
  cam.dist = Math.min(Math.max(cam.dist * Math.exp(e.deltaY * 0.001), 1.2), 9); draw();
}, {passive: false});
cv.addEventListener("dblclick", () => { Object.assign(cam, HOME); draw(); });

function resize() {
  const dpr = window.devicePixelRatio || 1;
  const w = Math.max(Math.round(cv.clientWidth * dpr), 200), h = Math.max(Math.round(cv.clientHeight * dpr), 140);
  if (cv.width !== w || cv.height !== h) { cv.width = w; cv.height = h; }
  draw();
}
window.addEventListener("resize", resize);
resize();
window.hilView3d = {frames: N, frame: () => frame, mode: () => mode, setFrame: setFrame, time: () => D.t[frame],
                    exaggeration: () => EX};
})();
"""
