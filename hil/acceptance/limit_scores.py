"""`hil fidelity --bound`: each platform's physical limit on the lap (hil.cueing.physical_limit) beside
its mode's W, and the mode's eta, the share of the removable sensed error it removes
(hil.perception.fidelity.against: the mode's headline read against the bound); hil.acceptance.fidelity's
measurements report them."""
from __future__ import annotations

from hil.telemetry.stream import Stream


def attach_limits(ev: dict, stream: Stream, solver: str = "clarabel") -> list[str]:
    """Add to each platform of ``ev`` its physical limit on ``stream`` (hil.cueing.physical_limit) and
    the mode's eta against it (hil.perception.fidelity.against); the lines that say so."""
    from hil.acceptance.cueing_case import constraint_series
    from hil.cueing.physical_limit import limit
    from hil.perception.fidelity import against
    lines = []
    for name, p in ev["platforms"].items():
        lim = limit(stream, name, checks=constraint_series, solver=solver)
        h = p["headline"] = against(p["headline"], lim.w_bound)
        w, rest = h["w"], h["w_rest"]
        p["limit"] = {"w": w, "w_rest": rest, "w_optimum": lim.w_opt, "w_bound": lim.w_bound,
                      "eta": h["eta"], "seconds": lim.seconds, "bound_status": lim.solver["bound"]["status"]}
        lines.append(f"physical limit {name}: W {w:.3f} ({p['mode']}), at rest {rest:.3f}, whole-lap optimum "
                     f"{lim.w_opt:.3f}, lower bound {lim.w_bound:.3f}; eta {100 * p['limit']['eta']:.1f} % of the "
                     f"removable sensed error ({lim.seconds:.0f} s; the bound's solve {lim.solver['bound']['status']}"
                     f"{'' if lim.w_bound == lim.w_bound else ': not converged, no bound'})")
    return lines
