"""The physical limit's lower bound of each lap of a tuning (a tune file's ``against: bound``): W_bound
by hil.cueing.physical_limit.lower_bound (Clarabel), computed once per lap and kept in DIR/bounds.json,
so a resumed study and its report read the same figures instead of solving again (the DR2 lap's
3-DOF bound is one solve of about 25 s). A bound whose solve did not converge bounds nothing: the
tuning refuses to start, naming the lap."""
from __future__ import annotations

import json
import math
import time
from pathlib import Path

BOUNDS_FILE = "bounds.json"


def _key(spec, lap) -> str:
    """What a stored bound was computed for: the platform and the lap as run (label, file, its size and
    modification time, duration)."""
    try:
        st = Path(lap.lap).stat()
        stamp = [st.st_size, st.st_mtime_ns]
    except OSError:                       # a named lap (synthetic, manoeuvre:NAME) or the shared one
        stamp = None
    return json.dumps([spec.platform, lap.label, lap.lap, stamp, lap.duration_s])


def lap_bounds(spec, out: Path, say=None) -> dict | None:
    """{"training": {label: W_bound}, "validation": {label: W_bound}} of the laps when ``spec.against``
    is "bound" (None otherwise; per list, as a label is unique only within its list), read from
    DIR/bounds.json or solved now and added to it; ``say(line)`` reports each solve. ValueError names a
    lap whose bound did not converge."""
    if spec.against != "bound":
        return None
    from hil.cueing.physical_limit import lower_bound
    from hil.tuning.objective import lap_data
    path = Path(out) / BOUNDS_FILE
    try:
        stored = json.loads(path.read_text())
    except (OSError, ValueError):
        stored = {}
    stored = stored if isinstance(stored, dict) else {}
    bounds, changed = {"training": {}, "validation": {}}, False
    for which, lap in [("training", x) for x in spec.training] + [("validation", x) for x in spec.validation]:
        key = _key(spec, lap)
        if not isinstance(stored.get(key), dict) or not isinstance(stored[key].get("w_bound"), float):
            t0 = time.perf_counter()
            stream, _ = lap_data(lap.lap, lap.duration_s)
            w, _, stats = lower_bound(stream, spec.platform, solver="clarabel")
            if not math.isfinite(w):
                raise ValueError(f"lap {lap.label!r}: the lower bound's solve ended {stats['status']!r}, not "
                                 "converged: it bounds nothing (use against: rest)")
            stored[key] = {"w_bound": w, "status": stats["status"], "seconds": time.perf_counter() - t0}
            changed = True
            if say:
                say(f"lower bound of {lap.label} ({spec.platform}): W_bound {w:.4f} "
                    f"({stored[key]['seconds']:.1f} s, {stats['status']})")
        bounds[which][lap.label] = stored[key]["w_bound"]
    if changed:
        path.write_text(json.dumps(stored, indent=1) + "\n")
    return bounds
