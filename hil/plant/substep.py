"""The physics sub-step of the three axes and the platform body (numba, fixed step, deterministic).

Each sub-step: the joint forces between pistons and body from the present state
(hil.plant.platform_body: small-angle joints, stiffness and damping along the legs), then each piston
and the body advance by semi-implicit Euler (velocity first, then position) under those forces.
The valve commands (S_CMD) are inputs: the control laws that set them live in hil.control.
"""
from __future__ import annotations

import math

from numba import njit

from hil.plant.cylinder import chamber_pressure_rates, friction_step, stop_force
from hil.plant.layout import (
    P_A1, P_A2, P_AIN, P_AOUT,
    P_APOLY, P_B, P_C, P_CLAMPED, P_CSTOP, P_DB, P_FC, P_FS, P_FV, P_G, P_KSTOP, P_L, P_LAM, P_M, P_PATM,
    P_PS, P_SPOOL_DT, P_SPOOL_K, P_SPOOL_TAU, P_T, P_TAU_SPOOL, P_V01, P_V02, P_VS,
    P_VSTICK, S_A, S_CMD, S_FC, S_P1, S_P2, S_SPOOL, S_STUCK, S_V, S_X,
)
from hil.plant.valve import chamber_flows
from hil.plant.platform_body import B_Q, B_QD, BP_C, BP_J, BP_K, BP_MGH, BP_MINV, BP_QG


@njit(cache=True)
def joint_forces(S, B, BP):
    """Set each piston's joint force S_FC [N]; return the body's generalised acceleration (3,)."""
    k, c = BP[BP_K], BP[BP_C]
    q0, q1, q2 = B[B_Q], B[B_Q + 1], B[B_Q + 2]
    w0, w1, w2 = B[B_QD], B[B_QD + 1], B[B_QD + 2]
    mgh = BP[BP_MGH]
    g0, g1, g2 = BP[BP_QG], BP[BP_QG + 1] + mgh * q1, BP[BP_QG + 2] + mgh * q2
    for i in range(S.shape[0]):
        j0, j1, j2 = BP[BP_J + 3 * i], BP[BP_J + 3 * i + 1], BP[BP_J + 3 * i + 2]
        d = j0 * q0 + j1 * q1 + j2 * q2
        dd = j0 * w0 + j1 * w1 + j2 * w2
        f = -k * (S[i, S_X] - d) - c * (S[i, S_V] - dd)
        S[i, S_FC] = f
        g0 -= j0 * f
        g1 -= j1 * f
        g2 -= j2 * f
    m = BP_MINV
    return (BP[m] * g0 + BP[m + 1] * g1 + BP[m + 2] * g2,
            BP[m + 3] * g0 + BP[m + 4] * g1 + BP[m + 5] * g2,
            BP[m + 6] * g0 + BP[m + 7] * g1 + BP[m + 8] * g2)


@njit(cache=True)
def body_step(B, acc, dt):
    """Advance the body state one sub-step dt [s] under generalised acceleration acc."""
    for k in range(3):
        B[B_QD + k] += acc[k] * dt
        B[B_Q + k] += B[B_QD + k] * dt


@njit(cache=True)
def physics_substep(P, S, B, BP, dt):
    """Advance all axes and the platform body one physics sub-step dt [s]."""
    acc = joint_forces(S, B, BP)
    n = P.shape[0]
    for i in range(n):
        p = P[i]
        s = S[i]
        if p[P_CLAMPED] != 0.0:
            s[S_V] = 0.0
            s[S_A] = 0.0
            continue
        tau = p[P_TAU_SPOOL]
        # spool: first-order lag towards the command (exact discretisation)
        if tau > 0.0:
            if p[P_SPOOL_DT] != dt or p[P_SPOOL_TAU] != tau:     # the same factor, computed once per (dt, tau)
                p[P_SPOOL_K] = 1.0 - math.exp(-dt / tau)
                p[P_SPOOL_DT] = dt
                p[P_SPOOL_TAU] = tau
            s[S_SPOOL] += p[P_SPOOL_K] * (s[S_CMD] - s[S_SPOOL])
        else:
            s[S_SPOOL] = s[S_CMD]
        x = s[S_X]
        v = s[S_V]
        p1 = s[S_P1]
        p2 = s[S_P2]
        m1, m2 = chamber_flows(s[S_SPOOL], p1, p2, p[P_PS], p[P_PATM], p[P_C], p[P_B], p[P_LAM],
                               p[P_DB], p[P_T])
        dp1, dp2 = chamber_pressure_rates(x, v, p1, p2, m1, m2, p[P_A1], p[P_A2], p[P_L], p[P_V01],
                                          p[P_V02], p[P_AIN], p[P_AOUT], p[P_APOLY], p[P_T])
        s[S_P1] = max(p1 + dp1 * dt, 1000.0)
        s[S_P2] = max(p2 + dp2 * dt, 1000.0)
        f_p = p1 * p[P_A1] - p2 * p[P_A2] - p[P_PATM] * (p[P_A1] - p[P_A2])
        f_ext = f_p - p[P_M] * p[P_G] + stop_force(x, v, p[P_L], p[P_KSTOP], p[P_CSTOP]) + s[S_FC]
        v_new, stuck, a = friction_step(v, f_ext, p[P_M], dt, p[P_FC], p[P_FS], p[P_FV], p[P_VS],
                                        p[P_VSTICK])
        s[S_V] = v_new
        s[S_STUCK] = stuck
        s[S_A] = a
        s[S_X] = x + v_new * dt
    body_step(B, acc, dt)


@njit(cache=True)
def physics_only(P, S, B, BP, n_sub, dt_sub):
    """Advance only the physics n_sub sub-steps (valve commands as they are); for benchmarks."""
    for _k in range(n_sub):
        physics_substep(P, S, B, BP, dt_sub)
