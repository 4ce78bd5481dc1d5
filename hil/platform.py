"""The 3-DOF platform: seed 2.3.1 geometry, pose from strokes, and the rear-pair coupling.

Actuator 1 is the front leg (B1 at x = +0.5 m), 2 and 3 the rear pair (B2, B3 at x = -0.5 m,
y = +-0.15 m). With universal joints the platform is over-constrained (seed 2.4.1, mobility 0):
a roll of the rear pair (stroke2 != stroke3) needs the joints and the structure to deform. The
structure is reduced to ONE named parameter, ``rear_coupling_stiffness`` [N/m], an equivalent
linear spring on stroke2 - stroke3 (0 = ideal spherical joints, no coupling), with a small
structural damping ratio. The strain-free difference is not zero: misaligned joint axes make it
grow with the extension, misalignment * (stroke2 + stroke3) / 2, zero on the lower stops where
both axes home, so two independent position loops commanded to the same stroke fight.
The load each leg carries is the Table 3-1 mass (25 kg).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

PLATFORMS = ("3dof", "2dof")


@dataclass(frozen=True)
class Platform:
    """Geometry and coupling of the platform; ``kind`` '3dof' or '2dof' (rear pair held)."""

    kind: str
    platform_joints_m: np.ndarray      # (3, 3) B1..B3 in frame B [m]
    base_joints_m: np.ndarray          # (3, 3) A1..A3 in frame A [m]
    neutral_height_m: float
    coupling_n_per_m: float
    damping_ratio: float
    hold_stroke_m: float
    misalignment: float = 0.0         # strain-free stroke2 - stroke3 per metre of mean extension [-]

    @classmethod
    def from_config(cls, plat: dict, kind: str = "3dof", coupling_n_per_m: float | None = None) -> Platform:
        """Build from the validated rig-config platform section; coupling overrides the YAML."""
        if kind not in PLATFORMS:
            raise ValueError(f"platform must be one of {PLATFORMS}, got {kind!r}")
        k = plat["rear_coupling_stiffness"] if coupling_n_per_m is None else float(coupling_n_per_m)
        if k < 0.0 or not math.isfinite(k):
            raise ValueError(f"coupling stiffness must be finite and >= 0 N/m, got {k}")
        return cls(kind, np.array(plat["platform_joints"]), np.array(plat["base_joints"]),
                   plat["neutral_height"], k, plat["rear_coupling_damping_ratio"], plat["hold_stroke_2dof"],
                   plat["rear_misalignment"])

    def coupling_damping(self, mass_kg: float) -> float:
        """Damping [N s/m] of the rear coupling for piston masses mass_kg (relative mode m/2)."""
        return 2.0 * self.damping_ratio * math.sqrt(self.coupling_n_per_m * mass_kg / 2.0)

    @property
    def clamped(self) -> tuple[bool, bool, bool]:
        """Which actuators are held (not simulated): the rear pair on the partial 2-DOF rig."""
        return (False, True, True) if self.kind == "2dof" else (False, False, False)

    def pose(self, strokes_m: np.ndarray, reference_m: float = 0.070) -> tuple[float, float, float]:
        """Small-angle pose (heave [m], roll [rad], pitch [rad]) from strokes [m] about reference_m.

        Least squares on dz_i = heave + y_i roll - x_i pitch over the three platform joints.
        """
        b = self.platform_joints_m
        a = np.column_stack([np.ones(3), b[:, 1], -b[:, 0]])
        dz = np.asarray(strokes_m, dtype=float) - reference_m
        heave, roll, pitch = np.linalg.lstsq(a, dz, rcond=None)[0]
        return float(heave), float(roll), float(pitch)
