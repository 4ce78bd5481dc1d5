"""The tunable parameters of a classical washout (`hil tune`): their names and default ranges, a
configuration with them replaced and read back, and the tuned configuration written as a mode YAML."""
from __future__ import annotations

import json
import math

#: the default box of each platform: name, low, high; scale_f / scale_w are gains, limits m/s^2
PARAMS = {
    "3dof": (("scale_fx", 0.0, 0.4), ("scale_fy", 0.0, 0.4), ("scale_fz", 0.0, 0.4),
             ("limit_fx", 0.05, 2.0), ("limit_fy", 0.05, 2.0), ("limit_fz", 0.05, 2.0),
             ("scale_wx", 0.0, 0.2), ("scale_wy", 0.0, 0.2), ("tilt_omega_n", 0.3, 6.2),
             ("trans_omega_n", 0.5, 6.0), ("tilt_rate_fraction", 0.3, 1.0), ("prefilter_hz", 0.5, 5.0)),
    "2dof": (("scale_fx", 0.0, 0.4), ("scale_fz", 0.0, 0.4), ("limit_fx", 0.05, 2.0), ("limit_fz", 0.05, 2.0),
             ("scale_wy", 0.0, 0.2), ("tilt_omega_n", 0.3, 6.2), ("trans_omega_n", 0.5, 6.0),
             ("tilt_rate_fraction", 0.3, 1.0), ("prefilter_hz", 0.5, 5.0)),
}
SEED_TILT_RATE_DEGPS = (3.0, 3.6)


#: damping of the translational and tilt filters: tunable too (`hil tune`), not in PARAMS' box
DAMPING = (("trans_zeta", 0.5, 2.0), ("tilt_zeta", 0.5, 2.0))
#: every name with_params understands, and its default range (PARAMS' widest, then DAMPING)
TUNABLE = {n: (lo, hi) for box in (*PARAMS.values(), DAMPING) for n, lo, hi in box}


def with_params(base, p: dict) -> object:
    """``base`` (a WashoutConfig) with the named parameters of TUNABLE replaced (the others kept)."""
    sf, lf, sw = list(base.scale_f), list(base.limit_f_mps2), list(base.scale_w)
    for i, ax in enumerate("xyz"):
        sf[i] = p.get(f"scale_f{ax}", sf[i])
        lf[i] = p.get(f"limit_f{ax}", lf[i])
        sw[i] = p.get(f"scale_w{ax}", sw[i])
    kw = {}
    if "tilt_rate_fraction" in p:
        kw["tilt_rate_limit_radps"] = tuple(math.radians(p["tilt_rate_fraction"] * r) for r in SEED_TILT_RATE_DEGPS)
    for name, field_name in (("tilt_omega_n", "tilt_omega_n"), ("trans_omega_n", "trans_omega_n"),
                             ("prefilter_hz", "prefilter_hz"), ("trans_zeta", "trans_zeta"),
                             ("tilt_zeta", "tilt_zeta")):
        if name in p:
            kw[field_name] = p[name]
    return base.replace(scale_f=tuple(sf), limit_f_mps2=tuple(lf), scale_w=tuple(sw), **kw)


def params_of(cfg, names) -> dict:
    """The values of the named TUNABLE parameters in a WashoutConfig (the inverse of with_params;
    the tilt-rate fraction is the roll limit's fraction of the seed's 3 deg/s)."""
    out = {}
    for n in names:
        if n[:-1] in ("scale_f", "limit_f", "scale_w"):
            seq = {"scale_f": cfg.scale_f, "limit_f": cfg.limit_f_mps2, "scale_w": cfg.scale_w}[n[:-1]]
            out[n] = float(seq["xyz".index(n[-1])])
        elif n == "tilt_rate_fraction":
            out[n] = math.degrees(cfg.tilt_rate_limit_radps[0]) / SEED_TILT_RATE_DEGPS[0]
        else:
            out[n] = float(getattr(cfg, n))
    return out


def yaml_text(platform: str, header: list[str], cfg, note: str | None = None, exact: bool = False) -> str:
    """The tuned mode ``cfg`` (a WashoutConfig) as YAML (the shipped file's structure), with a comment
    header; ``exact`` writes every number so that it reads back as the same float (4 significant
    digits otherwise)."""
    deg = [math.degrees(r) for r in cfg.tilt_rate_limit_radps]
    lp = cfg.rot_lp_omega_b
    if exact:
        def g(v):
            return repr(float(v))
        rates = f"[{g(deg[0])}, {g(deg[1])}]"
        variant = json.dumps(f"{cfg.variant_note}; {note}" if note else cfg.variant_note)
    else:
        def g(v):
            return f"{v:.4g}"
        rates = f"[{round(deg[0], 4):g}, {round(deg[1], 4):g}]"
        variant = f'"{cfg.variant_note}; {note or "tuned by hil tune"}"'
    lines = [f"# {h}" for h in header] + [
        f"mode: {cfg.name if cfg is not None else platform}",
        f"platform: {cfg.platform}",
        f"variant: {variant}",
        f"sample_time_s: {cfg.sample_time_s:g}",
        f"prefilter_hz: {'null' if cfg.prefilter_hz is None else g(cfg.prefilter_hz)}",
        "scale:",
        f"  f: [{', '.join(g(v) for v in cfg.scale_f)}]",
        f"  w: [{', '.join(g(v) for v in cfg.scale_w)}]",
        f"limit_f_mps2: [{', '.join(g(v) for v in cfg.limit_f_mps2)}]",
        f"rates_source: {cfg.rates_source}",
        "translational:",
        f"  variant: {cfg.trans_variant}",
        f"  zeta: {g(cfg.trans_zeta) if exact else f'{cfg.trans_zeta:g}'}",
        f"  omega_n_radps: {g(cfg.trans_omega_n)}",
        f"  omega_b_radps: {g(cfg.trans_omega_b) if exact else f'{cfg.trans_omega_b:g}'}",
        "tilt:",
        f"  enabled: {str(cfg.tilt_enabled).lower()}",
        f"  zeta: {g(cfg.tilt_zeta) if exact else f'{cfg.tilt_zeta:g}'}",
        f"  omega_n_radps: {g(cfg.tilt_omega_n)}",
        f"  rate_limit_degps: {rates}",
        "rotational:",
        f"  hp_omega_n_radps: {g(cfg.rot_omega_n) if exact else f'{cfg.rot_omega_n:g}'}",
        f"  lp_omega_b_radps: {'null' if lp is None else (g(lp) if exact else f'{lp:g}')}",
        f"  rate_omega_c_radps: {g(cfg.rate_omega_c) if exact else f'{cfg.rate_omega_c:g}'}",
        f"  use_roll: {str(cfg.use_roll).lower()}",
        f"  use_yaw: {str(cfg.use_yaw).lower()}",
    ]
    return "\n".join(lines) + "\n"
