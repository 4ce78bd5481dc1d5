"""The seed verdicts on the one-at-a-time corners of the plausible rig (issue 19, item 4).

Each corner changes one reconstructed or fitted value of fixtures/rig.yaml to an end of its
plausible range (README, "Reconstructions" and "The platform as a body"); every other value stays
as committed. On each corner:

- the three-axis start-up (three_axis.awl: homing, then the 11 mm start-up setpoint with motion
  complete) succeeds, with the `empty` and the `driver` load case;
- the 10 -> 70 mm step of each axis PASSes every step decision with the platform attached and
  empty (seed 3.2, Figs 3-9..3-11: band time 1.4 +- 0.3 s, stops short inside 1 mm, tracks its
  nominal inside 1 mm, no overshoot, still after MC), on the axis and `empty` corners.

The driver's corners check the start-up only: the seed's steps were run without a driver.

Two corners fail on physics and are marked so (strict xfail): a single rear leg stepping alone
rolls the body about the other two joints, and at the top of the empty rig's roll-inertia range
(I_xx 25 kg m^2: 342 kg seen at the leg, against 153 kg for the committed case) or of its centre
of gravity height (0.45 m: 272 kg and m g h 331 N m/rad against 184) the decentralised CMAX loop,
parameterised for Table 3-1's 25 kg, lags its nominal by about 2 mm in the acceleration and leads
it by 1.5 mm in the deceleration: the seed 6.2 mechanism (a modal mass several times the tuned
one), not a model artefact (README, fragility notes).

The first three tests are the knife-edges an outside review found on main a796b53: a supply of
3.1 bar and an empty platform of 65 kg made the three-axis start-up fault (position timeout), the
65 kg rig failed the axis-1 tracking (1.30 mm), and 2 N of breakaway friction moved axis 1's final
error by 0.28 mm. Runs on the compiled loop: about 10 s here with its caches warm (a fresh compiled-loop
cache adds its code generation: about 55 s in all).
"""
from __future__ import annotations

import dataclasses

import pytest

from hil.acceptance.step import THREE_AXIS, run_step
from hil.bench.lockstep import start_up
from hil.rig.config import designed, load_rig_config
from hil.rig.virtual_rig import VirtualRig

pytestmark = pytest.mark.hil

FRICTION = ("friction_coulomb", "friction_static", "friction_viscous")


def _axes(cfg, scale=None, value=None):
    """A copy of the rig with axis values scaled (every axis, its own value) or set [SI]."""
    out = cfg.with_axis()
    for i, a in enumerate(out.axes):
        for k, f in (scale or {}).items():
            a[k] *= f
        a.update(value or {})
        out.axes[i] = designed(a, cfg.environment)     # the CMAX computes its gains on the changed axis
    return out


def _load(case, mass=None, roll=None, pitch=None, cg_x=None, height=None):
    """A copy of a load case with one value changed [kg, kg m^2, m]."""
    x, y, h = case.cg_m
    return dataclasses.replace(
        case, name=f"{case.name} (corner)", mass_kg=case.mass_kg if mass is None else mass,
        inertia_roll_kg_m2=case.inertia_roll_kg_m2 if roll is None else roll,
        inertia_pitch_kg_m2=case.inertia_pitch_kg_m2 if pitch is None else pitch,
        cg_m=(x if cg_x is None else cg_x, y, h if height is None else height))


#: corner name -> (what changes on the axes, what changes on the load cases); the ranges are the
#: README's: supply 3 bar +-10 % (a regulator), seal friction and dead volume +-30 %, valve
#: overlap 3 % (REFERENCE 6) .. 5.5 % (fitted 4.5 % + 1 point), each load-case value over the range
#: rig.yaml and the README give for it (empty 55..100 kg, I_xx 4..25, I_yy 6..30 kg m^2, CG x
#: -0.25..+0.1 m, height 0.15..0.45 m; driver aboard 60..110 kg, so 135..185 kg in all,
#: I_xx 10..35, I_yy 12..45 kg m^2, height 0.30..0.55 m)
AXIS_CORNERS = {
    "supply 2.7 bar": dict(value={"supply_pressure": 2.7e5}),
    "supply 3.3 bar": dict(value={"supply_pressure": 3.3e5}),
    "friction x0.7": dict(scale={k: 0.7 for k in FRICTION}),
    "friction x1.3": dict(scale={k: 1.3 for k in FRICTION}),
    "dead volume x0.7": dict(scale={"dead_volume": 0.7}),
    "dead volume x1.3": dict(scale={"dead_volume": 1.3}),
    "overlap 3 %": dict(value={"deadband": 0.03}),
    "overlap 5.5 %": dict(value={"deadband": 0.055}),
}
EMPTY_CORNERS = {
    "empty 55 kg": dict(mass=55.0), "empty 100 kg": dict(mass=100.0),
    "empty I_xx 4": dict(roll=4.0), "empty I_xx 25": dict(roll=25.0),
    "empty I_yy 6": dict(pitch=6.0), "empty I_yy 30": dict(pitch=30.0),
    "empty CG x -0.25": dict(cg_x=-0.25), "empty CG x +0.1": dict(cg_x=0.10),
    "empty CG height 0.15": dict(height=0.15), "empty CG height 0.45": dict(height=0.45),
}
DRIVER_CORNERS = {
    "driver 135 kg": dict(mass=135.0), "driver 185 kg": dict(mass=185.0),
    "driver I_xx 10": dict(roll=10.0), "driver I_xx 35": dict(roll=35.0),
    "driver I_yy 12": dict(pitch=12.0), "driver I_yy 45": dict(pitch=45.0),
    "driver CG height 0.30": dict(height=0.30), "driver CG height 0.55": dict(height=0.55),
}
PHYSICS = ("a single rear leg alone rolls a heavy body (the seed 6.2 mechanism: modal mass at the leg "
           "several times the 25 kg the CMAX was parameterised with): about 2 mm off its nominal")
#: (corner, axis) whose step fails on physics, not on a model artefact (module docstring)
PHYSICS_FAILS = {("empty I_xx 25", 2), ("empty I_xx 25", 3), ("empty CG height 0.45", 2),
                 ("empty CG height 0.45", 3)}


@pytest.fixture
def rig_cfg(repo):
    return load_rig_config(repo / "fixtures/rig.yaml")


def _corner(cfg, name):
    """(rig config, empty load case, driver load case) of a corner."""
    empty, driver = cfg.load_case("empty"), cfg.load_case("driver")
    if name in AXIS_CORNERS:
        return _axes(cfg, **AXIS_CORNERS[name]), empty, driver
    if name in EMPTY_CORNERS:
        return cfg, _load(empty, **EMPTY_CORNERS[name]), driver
    if name in DRIVER_CORNERS:
        return cfg, empty, _load(driver, **DRIVER_CORNERS[name])
    return cfg, empty, driver


def _starts_up(cfg, load) -> str:
    """'' when three_axis.awl brings all three axes up (REF, ACK, MC), else the error."""
    rig = VirtualRig.from_files(THREE_AXIS, cfg, load=load)
    try:
        start_up(rig)
    except RuntimeError as exc:
        return str(exc)
    return "" if all(a.fault is None for a in rig.axes) else f"faults {[a.fault for a in rig.axes]}"


def _step(cfg, load, axis):
    """The 10 -> 70 mm step of one axis: (outcome, {measurement: value}, failed names)."""
    _, res = run_step(axis, 10, 70, rig_yaml=cfg, load=load)
    values = {m.name.split(".", 1)[1]: m.value for m in res.measurements if m.name.startswith(f"a{axis}.")}
    return res.outcome, values, [m.name for m in res.failures]


# --- the review's knife-edges (main a796b53) -------------------------------------------------------

def test_supply_3_1_bar_starts_up_and_steps(rig_cfg):
    """Was: all three axes faulted with the position timeout during start-up. Cause: the timeout was
    counted from the end of the trapezoid while the setpoint filter's tail still ran (PNU 1153 counts
    from the end of the setpoint generation), and the start-up approach rang at 15..25 Hz with the
    250 rad/s observer, so a slightly slower decay missed the remaining ~0.4 s."""
    cfg = _axes(rig_cfg, value={"supply_pressure": 3.1e5})
    assert _starts_up(cfg, cfg.load_case("empty")) == ""
    for axis in (1, 2, 3):
        outcome, v, failed = _step(cfg, cfg.load_case("empty"), axis)
        assert outcome == "PASS", (axis, failed, v)


def test_empty_platform_of_65_kg_starts_up_and_axis_1_tracks(rig_cfg):
    """Was: the three-axis start-up faulted and axis 1 tracked 1.30 mm off its nominal (limit 1 mm):
    the lighter front leg's loop oscillated at ~20 Hz (the valve swinging -0.68..+0.96)."""
    load = _load(rig_cfg.load_case("empty"), mass=65.0)
    assert _starts_up(rig_cfg, load) == ""
    outcome, v, failed = _step(rig_cfg, load, 1)
    assert outcome == "PASS" and v["tracking_max_mm"] <= 1.0, (failed, v)


def test_axis_1_final_error_holds_over_2_n_of_breakaway_friction(rig_cfg):
    """Was -0.47 / -0.75 / -0.67 mm at 64 / 66 / 68 N (0.28 mm apart). Now within 0.15 mm of each
    other (the stop-short remains a stick-slip outcome: further out, at 71 N, it lands at -0.24 mm)."""
    finals = []
    for fs in (64.0, 66.0, 68.0):
        cfg = rig_cfg.with_axis()
        cfg.axes[0]["friction_static"] = fs
        outcome, v, failed = _step(cfg, cfg.load_case("empty"), 1)
        assert outcome == "PASS", (fs, failed, v)
        finals.append(v["final_error_mm"])
    assert max(finals) - min(finals) <= 0.15, finals


# --- the one-at-a-time corners -------------------------------------------------------------------

@pytest.mark.parametrize("name", ["nominal", *AXIS_CORNERS, *EMPTY_CORNERS, *DRIVER_CORNERS])
def test_three_axis_start_up(rig_cfg, name):
    cfg, empty, driver = _corner(rig_cfg, name)
    if name not in DRIVER_CORNERS:
        assert _starts_up(cfg, empty) == "", "empty"
    if name not in EMPTY_CORNERS:
        assert _starts_up(cfg, driver) == "", "driver"


STEP_CASES = [pytest.param(name, axis, id=f"{name}-a{axis}",
                           marks=[pytest.mark.xfail(strict=True, reason=PHYSICS)] if (name, axis) in PHYSICS_FAILS
                           else [])
              for name in ["nominal", *AXIS_CORNERS, *EMPTY_CORNERS] for axis in (1, 2, 3)]


@pytest.mark.parametrize("name,axis", STEP_CASES)
def test_step_10_to_70_passes_with_the_platform_attached(rig_cfg, name, axis):
    cfg, empty, _ = _corner(rig_cfg, name)
    outcome, v, failed = _step(cfg, empty, axis)
    assert outcome == "PASS", (failed, v)
