"""Classical washout (seed 4.3, 5.2) for the 3dof, 2dof and 6dof modes, vectorised with lfilter.

Filters are designed in continuous time (filters.py) and discretised by the bilinear transform
at the configured sample time. Only two steps are not linear filters: the tilt rate limit
(a per-sample loop, a proper rate limiter against its own previous output as in Simulink) and
the T transform of eq 4.17 that needs the platform angles; it is solved by two passes (the
first with tilt angles only, the second with tilt + the first pass's rotational angles).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hil.cueing import filters as flt
from hil.cueing.config import WashoutConfig
from hil.cueing.kinematics import rotation_zyx
from hil.cueing.xsim import G_MPS2



@dataclass
class WashoutOutput:
    """Platform motion commands: position (N,3) m in frame A from neutral, angles (N,3) rad, and parts."""

    position_m: np.ndarray
    angles_rad: np.ndarray
    tilt_rad: np.ndarray
    rot_rad: np.ndarray
    f_scaled_mps2: np.ndarray
    omega_veh_radps: np.ndarray


def rate_limit(x: np.ndarray, limit_per_s: float, dt_s: float) -> np.ndarray:
    """Limit the slope of x to +-limit_per_s against the previous limited output (Simulink Rate Limiter)."""
    y = np.empty_like(x)
    step = limit_per_s * dt_s
    prev = float(x[0]) if len(x) else 0.0
    for k, v in enumerate(x.tolist()):
        d = v - prev
        prev = prev + (step if d > step else -step if d < -step else d)
        y[k] = prev
    return y


def euler_rate_to_body(angles_rad: np.ndarray, euler_rate: np.ndarray) -> np.ndarray:
    """Body angular velocity from Euler angles and their rates: omega = S phi_dot (eq 5.2), rad/s."""
    a, b = angles_rad[:, 0], angles_rad[:, 1]
    d0, d1, d2 = euler_rate[:, 0], euler_rate[:, 1], euler_rate[:, 2]
    return np.column_stack([d0 - d2 * np.sin(b),
                            d1 * np.cos(a) + d2 * np.sin(a) * np.cos(b),
                            -d1 * np.sin(a) + d2 * np.cos(a) * np.cos(b)])


def body_to_euler_rate(angles_rad: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """Euler-angle rates from body angular velocity: phi_dot = T omega (eq 4.17), rad/s."""
    a, b = angles_rad[:, 0], angles_rad[:, 1]
    w0, w1, w2 = omega[:, 0], omega[:, 1], omega[:, 2]
    return np.column_stack([w0 + w1 * np.sin(a) * np.tan(b) + w2 * np.cos(a) * np.tan(b),
                            w1 * np.cos(a) - w2 * np.sin(a),
                            (w1 * np.sin(a) + w2 * np.cos(a)) / np.cos(b)])


class ClassicalWashout:
    """The classical washout of one configuration; run() maps a telemetry Stream to platform commands."""

    def __init__(self, cfg: WashoutConfig):
        self.cfg = cfg
        dt = cfg.sample_time_s
        self.pre = flt.prefilter(cfg.prefilter_hz, dt) if cfg.prefilter_hz else None
        self.rate = flt.discretise(*flt.rate_from_angle(cfg.rate_omega_c), dt)
        self.tilt = flt.discretise(*flt.tilt_lp(cfg.tilt_zeta, cfg.tilt_omega_n), dt)
        self.rot = flt.discretise(*flt.rotational_chain(cfg.rot_omega_n, cfg.rot_lp_omega_b), dt)
        hp = flt.translational_hp(cfg.trans_variant, cfg.trans_zeta, cfg.trans_omega_n, cfg.trans_omega_b)
        self.trans = flt.discretise(*flt.times_double_integrator(*hp), dt)

    def run_arrays(self, f_mps2: np.ndarray, angles_rad: np.ndarray,
                   rates_radps: np.ndarray | None = None) -> WashoutOutput:
        """Washout of specific force (N,3) m/s^2, angles (N,3) rad, optional body rates (N,3) rad/s."""
        cfg, dt = self.cfg, self.cfg.sample_time_s
        f = np.asarray(f_mps2, float)
        ang = np.asarray(angles_rad, float)
        if self.pre is not None:
            f = flt.run_filter(*self.pre, f)
        gvec = np.array([0.0, 0.0, G_MPS2])
        lim = np.asarray(cfg.limit_f_mps2)
        f1 = gvec + np.clip((f - gvec) * np.asarray(cfg.scale_f), -lim, lim)
        if cfg.rates_source == "body" and rates_radps is not None:
            omega = np.asarray(rates_radps, float)
            if self.pre is not None:
                omega = flt.run_filter(*self.pre, omega)
        else:
            omega = euler_rate_to_body(ang, flt.run_filter(*self.rate, ang))
        w1 = omega * np.asarray(cfg.scale_w)
        # tilt coordination (eqs 4.13-4.15), rate limited to the canal thresholds
        tilt = np.zeros_like(f1)
        if cfg.tilt_enabled:
            fl = flt.run_filter(*self.tilt, f1[:, :2])
            tilt[:, 0] = rate_limit(fl[:, 1] / G_MPS2, cfg.tilt_rate_limit_radps[0], dt)
            tilt[:, 1] = rate_limit(-fl[:, 0] / G_MPS2, cfg.tilt_rate_limit_radps[1], dt)
        # rotational channel: T transform at the platform angles (two passes), HP + LP + integrate
        rot = np.zeros_like(w1)
        for _ in range(2):
            plat = tilt + rot
            phi_dot = body_to_euler_rate(plat, w1)
            rot = flt.run_filter(*self.rot, phi_dot)
        if not cfg.use_roll:
            rot[:, 0] = 0.0
            tilt[:, 0] = 0.0
        if not cfg.use_yaw:
            rot[:, 2] = 0.0
        angles = tilt + rot
        # translational channel (eqs 4.8-4.11): gravity removed in frame B, rotated to A, HP, 1/s^2
        a, b = angles[:, 0], angles[:, 1]
        g1 = np.column_stack([G_MPS2 * np.sin(b), -G_MPS2 * np.sin(a) * np.cos(b),
                              -G_MPS2 * np.cos(a) * np.cos(b)])
        r = rotation_zyx(a, b, angles[:, 2])
        a2 = np.einsum("nij,nj->ni", r, f1 + g1)
        pos = flt.run_filter(*self.trans, a2)
        if not cfg.use_surge_sway:
            pos[:, :2] = 0.0
        return WashoutOutput(pos, angles, tilt, rot, f1, omega)
