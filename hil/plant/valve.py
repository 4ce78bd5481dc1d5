"""VPWP 5/3 proportional valve: ISO 6358 mass flow through a spool with overlap (deadband) and lag."""
from __future__ import annotations

import math

import numpy as np
from numba import njit

#: density of air at ISO 8778 reference conditions [kg/m3] and reference temperature [K]
RHO0_KG_M3 = 1.185
T0_K = 293.15


@njit(cache=True)
def iso6358_flow(p_up_pa, p_down_pa, c_m3_s_pa, b, lam, temp_k):
    """Mass flow [kg/s] from p_up to p_down (signed: negative if p_down > p_up), ISO 6358."""
    sign = 1.0
    if p_down_pa > p_up_pa:
        p_up_pa, p_down_pa = p_down_pa, p_up_pa
        sign = -1.0
    if p_up_pa <= 0.0:
        return 0.0
    r = p_down_pa / p_up_pa
    if r <= b:
        phi = 1.0
    elif r <= lam:
        z = (r - b) / (1.0 - b)
        phi = math.sqrt(1.0 - z * z)
    else:
        # laminar end: linear to zero at r = 1, continuous with the subsonic branch at r = lam
        z = (lam - b) / (1.0 - b)
        phi = math.sqrt(1.0 - z * z) * (1.0 - r) / (1.0 - lam)
    return sign * c_m3_s_pa * p_up_pa * RHO0_KG_M3 * math.sqrt(T0_K / temp_k) * phi


@njit(cache=True)
def spool_opening(spool, deadband):
    """Effective opening [0..1] of a spool position in [-1, 1] with symmetric overlap deadband."""
    a = abs(spool)
    if a <= deadband:
        return 0.0
    return min((a - deadband) / (1.0 - deadband), 1.0)


@njit(cache=True)
def chamber_flows(spool, p1, p2, ps, patm, c, b, lam, deadband, temp_k):
    """Mass flows [kg/s] into chamber 1 (head) and chamber 2 (rod) for a spool in [-1, 1]."""
    k = spool_opening(spool, deadband)
    if k == 0.0:
        return 0.0, 0.0
    ck = c * k
    if spool > 0.0:   # P -> 1, 2 -> R: extend
        return iso6358_flow(ps, p1, ck, b, lam, temp_k), -iso6358_flow(p2, patm, ck, b, lam, temp_k)
    return -iso6358_flow(p1, patm, ck, b, lam, temp_k), iso6358_flow(ps, p2, ck, b, lam, temp_k)


@njit(cache=True)
def supply_flow(spool, p1, p2, ps, c, b, lam, deadband, temp_k):
    """Mass flow [kg/s] drawn from the supply port P at this spool position: into chamber 1 when
    extending, chamber 2 when retracting, as :func:`chamber_flows` takes it; none while the spool is
    inside its overlap, and none back into the supply (a chamber above the supply pressure)."""
    k = spool_opening(spool, deadband)
    if k == 0.0:
        return 0.0
    return max(iso6358_flow(ps, p1 if spool > 0.0 else p2, c * k, b, lam, temp_k), 0.0)


@njit(cache=True)
def supply_flow_series(spool, p1, p2, ps, c, b, lam, deadband, temp_k):
    """:func:`supply_flow` of each sample of recorded spool and chamber pressures [Pa abs] (arrays)."""
    out = np.empty(spool.shape[0])
    for i in range(spool.shape[0]):
        out[i] = supply_flow(spool[i], p1[i], p2[i], ps, c, b, lam, deadband, temp_k)
    return out
