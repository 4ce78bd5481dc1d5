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
    """Advance all axes and the platform body one physics sub-step dt [s].

    Rows are indexed in place (``P[i, X]``), not taken as views (``p = P[i]``): each view costs an atomic
    reference count up and down in numba's runtime, which profiles showed as half the compiled lap's
    time; the arithmetic is the same, so the results are too, bit for bit."""
    acc = joint_forces(S, B, BP)
    n = P.shape[0]
    for i in range(n):
        if P[i, P_CLAMPED] != 0.0:
            S[i, S_V] = 0.0
            S[i, S_A] = 0.0
            continue
        tau = P[i, P_TAU_SPOOL]
        # spool: first-order lag towards the command (exact discretisation)
        if tau > 0.0:
            if P[i, P_SPOOL_DT] != dt or P[i, P_SPOOL_TAU] != tau:     # the same factor, computed once per (dt, tau)
                P[i, P_SPOOL_K] = 1.0 - math.exp(-dt / tau)
                P[i, P_SPOOL_DT] = dt
                P[i, P_SPOOL_TAU] = tau
            S[i, S_SPOOL] += P[i, P_SPOOL_K] * (S[i, S_CMD] - S[i, S_SPOOL])
        else:
            S[i, S_SPOOL] = S[i, S_CMD]
        x = S[i, S_X]
        v = S[i, S_V]
        p1 = S[i, S_P1]
        p2 = S[i, S_P2]
        m1, m2 = chamber_flows(S[i, S_SPOOL], p1, p2, P[i, P_PS], P[i, P_PATM], P[i, P_C], P[i, P_B], P[i, P_LAM],
                               P[i, P_DB], P[i, P_T])
        dp1, dp2 = chamber_pressure_rates(x, v, p1, p2, m1, m2, P[i, P_A1], P[i, P_A2], P[i, P_L], P[i, P_V01],
                                          P[i, P_V02], P[i, P_AIN], P[i, P_AOUT], P[i, P_APOLY], P[i, P_T])
        S[i, S_P1] = max(p1 + dp1 * dt, 1000.0)
        S[i, S_P2] = max(p2 + dp2 * dt, 1000.0)
        f_p = p1 * P[i, P_A1] - p2 * P[i, P_A2] - P[i, P_PATM] * (P[i, P_A1] - P[i, P_A2])
        f_ext = f_p - P[i, P_M] * P[i, P_G] + stop_force(x, v, P[i, P_L], P[i, P_KSTOP], P[i, P_CSTOP]) + S[i, S_FC]
        v_new, stuck, a = friction_step(v, f_ext, P[i, P_M], dt, P[i, P_FC], P[i, P_FS], P[i, P_FV], P[i, P_VS],
                                        P[i, P_VSTICK])
        S[i, S_V] = v_new
        S[i, S_STUCK] = stuck
        S[i, S_A] = a
        S[i, S_X] = x + v_new * dt
    body_step(B, acc, dt)


@njit(cache=True)
def physics_only(P, S, B, BP, n_sub, dt_sub):
    """Advance only the physics n_sub sub-steps (valve commands as they are); for benchmarks."""
    for _k in range(n_sub):
        physics_substep(P, S, B, BP, dt_sub)
