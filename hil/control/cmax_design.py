"""The CMAX's controller computation: its gains from the parameters a user enters, times the user's factors.

A real CMAX computes its position controller from what is entered in the Festo Configuration Tool
(cylinder and valve type, load mass, supply pressure PNU 1141, fitting position; Table 3-1 gives
the seed's) and from what its identification run measures; the user then scales the result with
gain factors (100 % = as computed; the manual lists e.g. the position control filter factor,
PNU 1152, 10..1000 %). Festo publishes neither computation, so this one is a reconstruction:

* the axis is the classic linearised third-order pneumatic servo, x/u = K w^2 / (s (s^2 + w^2)),
  with ``w = sqrt(k / m)`` from the pneumatic stiffness ``k = n (p1 A1^2 / V1 + p2 A2^2 / V2)`` at
  mid-stroke and the entered mass m (load mass + the cylinder's moving mass), and the valve's
  velocity gain ``K = C p_s p_ref / (p1 A1)`` (ISO 6358 choked flow into the piston chamber);
  the chamber pressures at rest carry the entered load at the fitting angle with
  p1 + p2 = p_s + p_atm (a zero-lapped valve's null);
* the controller places the closed loop's poles in proportion to w (a fixed normalised pattern),
  which makes Kp ~ w / K, Kv ~ 1 / K, Ka ~ 1 / (K w), and the velocity and acceleration
  feedforward ~ 1 / K and 1 / (K w);
* the pattern is the one fitted constant: it is whatever reproduces the gains of rig.yaml, which
  were fitted (each to its own figure, rig.yaml sources) on the seed's rig with Table 3-1's
  entries (``REFERENCE``). At those entries the computation returns those gains exactly.

The gain factor multiplies the position gain, the damping factor the velocity and acceleration
gains (both 1.0 = the computed controller). Only what a user enters and what an identification
run can measure goes in (geometry, dead volume, valve conductance); the seals' friction does not.
"""
from __future__ import annotations

import functools
import math

from plc_emulator.input_error import InputError

#: the seed's rig with Table 3-1's CMAX entries (SI, as hil.rig.config converts fixtures/rig.yaml):
#: the point at which rig.yaml's gains were fitted. tests/unit/axis/test_cmax_design.py checks the
#: shipped rig.yaml still is this point.
REFERENCE = {
    "bore": 63.0 * 1e-3, "rod": 20.0 * 1e-3, "stroke": 250.0 * 1e-3, "dead_volume": 48.0 * 1e-6,
    "sonic_conductance": 2.75e-8, "polytropic_chamber": 1.2, "moving_mass": 1.5,
    "load_mass": 25.0, "supply_parameter": 3.0 * 1e5, "fitting_angle": 90.0,
}
#: the environment of the reference (standard atmosphere, g)
REFERENCE_ENV = {"p_atm": 1.013 * 1e5, "gravity": 9.81}
#: ISO 6358 reference pressure of the sonic conductance [Pa abs]
P_REF = 1e5
#: the rig.yaml gains the computation scales, and by which of the plant's figures
GAINS = ("gain_position", "gain_velocity", "gain_acceleration", "feedforward_velocity", "feedforward_acceleration")
#: what a user enters on the CMAX that `--cmax` may change (rig.yaml units). The fitting position is
#: entered too, but it is also how the cylinder is mounted (gravity on the piston): it stays rig.yaml's
ENTRIES = ("load_mass", "supply_parameter", "gain_factor", "damping_factor")


class CmaxEntryError(InputError):
    """CMAX entries the controller cannot be computed for (the entered load is more than the cylinder
    holds at the entered supply); the message names the entry."""


def operating_point(a: dict, env: dict) -> tuple[float, float]:
    """(w [rad/s], K [m/s per unit valve command]) of the linearised axis at mid-stroke, for the
    entries and geometry in ``a`` (SI) and the environment ``env``."""
    a1 = math.pi * a["bore"] ** 2 / 4.0
    a2 = a1 - math.pi * a["rod"] ** 2 / 4.0
    v1 = a1 * a["stroke"] / 2.0 + a["dead_volume"]
    v2 = a2 * a["stroke"] / 2.0 + a["dead_volume"]
    p_atm = env["p_atm"]
    p_s = p_atm + a["supply_parameter"]
    mass = a["load_mass"] + a["moving_mass"]
    weight = mass * env["gravity"] * math.sin(math.radians(a["fitting_angle"]))
    load = weight + p_atm * (a1 - a2)
    p1 = (load + (p_s + p_atm) * a2) / (a1 + a2)
    if not p_atm < p1 < p_s:
        # a standing load needs the piston side near supply, a hanging one the rod side
        holds = (p_s * a1 - p_atm * a2 - p_atm * (a1 - a2)) if weight >= 0 else (p_s - p_atm) * a2
        raise CmaxEntryError(
            f"load_mass: {a['load_mass']:g} kg (+ {a['moving_mass']:g} kg piston) at fitting_angle "
            f"{a['fitting_angle']:g} deg needs {weight:.0f} N; "
            f"the cylinder holds {holds:.0f} N at supply_parameter {a['supply_parameter'] / 1e5:g} bar")
    p2 = p_s + p_atm - p1
    k = a["polytropic_chamber"] * (p1 * a1 ** 2 / v1 + p2 * a2 ** 2 / v2)
    return math.sqrt(k / mass), a["sonic_conductance"] * p_s * P_REF / (p1 * a1)


@functools.lru_cache(maxsize=1)
def _reference_point() -> tuple[float, float]:
    """(w, K) of the reference (constant: computed once)."""
    return operating_point(REFERENCE, REFERENCE_ENV)


def designed_gains(a: dict, env: dict) -> dict[str, float]:
    """The five controller gains the CMAX computes for axis ``a`` (SI dict with rig.yaml's gains,
    the CMAX entries and the geometry), the user's factors applied."""
    w, k = operating_point(a, env)
    w0, k0 = _reference_point()
    position = (w / k) / (w0 / k0)
    velocity = (1.0 / k) / (1.0 / k0)
    acceleration = (1.0 / (k * w)) / (1.0 / (k0 * w0))
    g, d = a["gain_factor"], a["damping_factor"]
    return {
        "gain_position": a["gain_position"] * position * g,
        "gain_velocity": a["gain_velocity"] * velocity * d,
        "gain_acceleration": a["gain_acceleration"] * acceleration * d,
        "feedforward_velocity": a["feedforward_velocity"] * velocity,
        "feedforward_acceleration": a["feedforward_acceleration"] * acceleration,
    }
