"""Several runs side by side: their measurements by name, each run's value and its difference to the first.

The runs are report directories (each with a report.json); the comparison is a plain-text table
for the terminal (at most ``width`` columns: runs that do not fit are left to the HTML) and an
offline HTML page. Rows that FAIL in any run come first, then the rest in the first run's order.
"""
from __future__ import annotations

import html
import json
import math
import os
import shutil
import stat
from dataclasses import dataclass
from pathlib import Path

from hil.acceptance.measurement import FAIL, TestResult
from plc_emulator.input_error import InputError


class CompareError(InputError):
    """A report directory that cannot be compared; the message names it."""


@dataclass(frozen=True)
class Run:
    """One report: its directory, a short label and the verdict."""

    path: Path
    label: str
    result: TestResult


#: a report.json larger than this is not one the bench wrote (a whole DR2 lap's is about 60 kB)
MAX_REPORT_BYTES = 32 * 1024 * 1024


def _read_report_bytes(f: Path) -> bytes:
    """The bytes of report file ``f``: a regular file (never a FIFO or a device, which would block
    or never end) of at most MAX_REPORT_BYTES; OSError or CompareError otherwise."""
    fd = os.open(f, os.O_RDONLY | os.O_NONBLOCK)
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise CompareError(f"{f}: not a regular file")
        if st.st_size > MAX_REPORT_BYTES:
            raise CompareError(f"{f}: {st.st_size} bytes, larger than a report ({MAX_REPORT_BYTES} at most)")
        with os.fdopen(fd, "rb", closefd=False) as fh:
            data = fh.read(MAX_REPORT_BYTES + 1)
    finally:
        os.close(fd)
    if len(data) > MAX_REPORT_BYTES:
        raise CompareError(f"{f}: larger than a report ({MAX_REPORT_BYTES} bytes at most)")
    return data


def load_run(path: str | Path, index: int) -> Run:
    """The report in ``path`` (a directory with report.json, or the file itself)."""
    p = Path(path)
    f = p / "report.json" if p.is_dir() else p
    try:
        doc = json.loads(_read_report_bytes(f).decode("utf-8"))
        result = TestResult.from_dict(doc)
    except OSError as exc:
        raise CompareError(f"{f}: cannot read ({exc.strerror or exc})") from None
    except RecursionError:
        raise CompareError(f"{f}: not a bench report (nested too deep)") from None
    except (ValueError, KeyError, TypeError, AttributeError) as exc:
        raise CompareError(f"{f}: not a bench report ({' '.join(str(exc).split())[:120]})") from None
    return Run(f.parent, f"#{index + 1}", result)


def rows(runs: list[Run]) -> list[tuple[str, str, list]]:
    """(name, units, [Measurement or None per run]) for every measurement name; failures first."""
    names = list(dict.fromkeys(m.name for r in runs for m in r.result.measurements))   # linear, first seen first
    found = [{m.name: m for m in r.result.measurements} for r in runs]
    out = []
    for n in names:
        ms = [f.get(n) for f in found]
        units = next(m.units for m in ms if m is not None)
        out.append((n, units, ms))
    return sorted(out, key=lambda row: not any(m is not None and m.outcome == FAIL for m in row[2]))


def _num(v: float, signed: bool = False) -> str:
    """A value as a reader wants it: whole numbers in full (12430 frames, not 1.243e+04), others
    to 4 significant digits, fixed-point from 10,000 on."""
    sign = "+" if signed else ""
    if math.isfinite(v) and v == round(v) and abs(v) < 1e15:
        return f"{int(v):{sign}d}"
    if math.isfinite(v) and abs(v) >= 1e4:
        return f"{v:{sign}.1f}"
    return f"{v:{sign}.4g}"


def _cell(m, first) -> str:
    if m is None:
        return "-"
    text = _num(m.value) + ("!" if m.outcome == FAIL else "")
    if first is not None and m is not first and math.isfinite(m.value) and math.isfinite(first.value):
        d = m.value - first.value
        if abs(d) > 1e-9 * max(abs(m.value), abs(first.value)):
            shown = round(d) if abs(d) >= 1000 else float(f"{d:.3g}")   # 3 digits of a small change
            text += f" ({_num(shown, signed=True)})"
    return text


def _faults(r: Run) -> str:
    f = r.result.metadata.get("faults") or {}
    return " faults: " + ", ".join(f"{k}={v}" for k, v in f.items()) if f else ""


def render_table(runs: list[Run], width: int | None = None) -> str:
    """The comparison for a terminal (``width``: $COLUMNS or the terminal's, else 100): one column per
    run that fits, each as wide as its widest cell, two spaces between; '!' marks a FAIL."""
    width = width or shutil.get_terminal_size((100, 24)).columns
    table = rows(runs)
    name_w = min(max([len(n) for n, _, _ in table] + [11]), 34)
    cells = [[_cell(m, ms[0]) for m in ms] for _, _, ms in table]
    col_w = [max([len(r.label)] + [len(row[j]) for row in cells]) + 2 for j, r in enumerate(runs)]
    fit, used = 0, name_w + 2 + 6
    while fit < len(runs) and (fit == 0 or used + col_w[fit] <= width):
        used += col_w[fit]
        fit += 1
    lines = [f"{r.label}: {r.result.outcome}  {r.result.name}{_faults(r)}  ({r.path})" for r in runs]
    lines.append("MEASUREMENT".ljust(name_w) + "  " + "UNITS".ljust(6)
                 + "".join(r.label.rjust(col_w[j]) for j, r in enumerate(runs[:fit])))
    for (name, units, _ms), row in zip(table, cells, strict=True):
        lines.append(name[:name_w].ljust(name_w) + "  " + units[:6].ljust(6)
                     + "".join(c.rjust(col_w[j]) for j, c in enumerate(row[:fit])))
    if fit < len(runs):
        lines.append(f"({len(runs) - fit} more run(s) in the HTML comparison)")
    lines.append("'!' marks a FAIL; (+x) is the difference to run #1")
    return "\n".join(lines)


def render_html(runs: list[Run]) -> str:
    """The comparison as an offline page, with links to each run's report."""
    e = html.escape
    out = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8"><title>comparison of runs</title>',
           "<style>body{font-family:system-ui,sans-serif;margin:2em}table{border-collapse:collapse}"
           "th,td{border:1px solid #ccc;padding:.2em .5em}td.num{text-align:right;font-family:monospace}"
           ".FAIL{background:#fbd9d9}.PASS{background:#d7f5dd}</style></head><body>",
           "<h1>Comparison of runs</h1><ul>"]
    for r in runs:
        link = e(str((r.path / "index.html").resolve().as_uri()))
        out.append(f'<li>{e(r.label)}: <span class="{e(r.result.outcome)}">{e(r.result.outcome)}</span> '
                   f'<a href="{link}">{e(r.result.name)}</a>{e(_faults(r))} ({e(str(r.path))})</li>')
    out.append("</ul><table><thead><tr><th>measurement</th><th>units</th>"
               + "".join(f"<th>{e(r.label)}</th>" for r in runs) + "</tr></thead><tbody>")
    for name, units, ms in rows(runs):
        cells = "".join(f'<td class="num {e(m.outcome) if m else ""}">{e(_cell(m, ms[0]))}</td>' for m in ms)
        out.append(f"<tr><td>{e(name)}</td><td>{e(units)}</td>{cells}</tr>")
    out.append("</tbody></table><p>(+x) is the difference to run #1.</p></body></html>")
    return "\n".join(out) + "\n"


def compare(paths: list[str | Path], out_dir: str | Path) -> tuple[list[Run], Path]:
    """Load the runs and write ``out_dir/index.html``; returns the runs and the page."""
    if len(paths) < 2:
        raise CompareError("compare needs at least two report directories")
    runs = [load_run(p, i) for i, p in enumerate(paths)]
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
        page = out / "index.html"
        page.write_text(render_html(runs), encoding="utf-8")
    except OSError as exc:
        raise CompareError(f"{out}: cannot write the comparison ({exc.strerror or exc})") from None
    return runs, page
