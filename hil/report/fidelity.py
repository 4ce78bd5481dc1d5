"""The report of `hil fidelity`: report.json (the bench schema), index.html with one chart per sensed channel."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from hil.acceptance.fidelity import measurements
from hil.perception.fidelity import CHANNELS, THRESHOLDS
from hil.report.writer import write_report as write_bench_report
from hil.telemetry.stream import DT_S


def write_report(ev: dict, meta: dict, out_dir: Path):
    """report.json (the bench schema) and index.html with one chart per channel in out_dir; returns the verdict."""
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
