"""The CMAX computes its gains from what a user enters (hil.control.cmax_design), as the real one does."""
from __future__ import annotations

import math

import pytest

from hil.control.cmax_design import (ENTRIES, GAINS, REFERENCE, REFERENCE_ENV, CmaxEntryError, designed_gains,
                                     operating_point)
from hil.plant.axis import param_row
from hil.plant import layout as L
from hil.rig.config import CMAX_ENTRIES, DESIGNED, RigConfigError, cmax_entries, load_rig_config
from plc_emulator.input_error import InputError

CFG = load_rig_config()
AXIS = CFG.axes[0]


def test_the_shipped_rig_is_the_reference_point_so_its_gains_are_rig_yaml_s():
    # the gains were fitted at Table 3-1's entries on this rig: the computation must give them back exactly
    assert {k: AXIS[k] for k in REFERENCE} == REFERENCE
    assert {k: CFG.environment[k] for k in REFERENCE_ENV} == REFERENCE_ENV
    for a in CFG.axes:
        for k in GAINS:
            assert a[DESIGNED + k] == a[k]


def test_the_p_row_takes_the_computed_gains_not_rig_yaml_s():
    a = CFG.with_axis(load_mass=52.0).axes[0]
    p = param_row(a, CFG.environment)
    assert p[L.P_KP] == a[DESIGNED + "gain_position"] != a["gain_position"]
    assert p[L.P_KA] == a[DESIGNED + "gain_acceleration"] != a["gain_acceleration"]


def test_a_heavier_entered_mass_slows_the_position_gain_and_raises_the_acceleration_gain():
    light, heavy = designed_gains(AXIS, CFG.environment), designed_gains(dict(AXIS, load_mass=52.0), CFG.environment)
    assert heavy["gain_position"] < light["gain_position"]
    assert heavy["gain_acceleration"] > light["gain_acceleration"]
    assert heavy["feedforward_acceleration"] > light["feedforward_acceleration"]
    # the pneumatic frequency falls about as 1 / sqrt(mass) (the stiffness moves a little with the
    # chamber pressures that carry the heavier load): within 10 % of sqrt(26.5 / 53.5)
    w_light, _ = operating_point(AXIS, CFG.environment)
    w_heavy, _ = operating_point(dict(AXIS, load_mass=52.0), CFG.environment)
    assert w_heavy / w_light == pytest.approx(math.sqrt(26.5 / 53.5), rel=0.10)


def test_a_higher_entered_supply_stiffens_the_axis_and_raises_the_position_gain():
    low, high = designed_gains(AXIS, CFG.environment), designed_gains(dict(AXIS, supply_parameter=6e5), CFG.environment)
    assert high["gain_position"] > low["gain_position"]
    assert high["gain_acceleration"] < low["gain_acceleration"]


def test_the_physical_supply_is_not_an_entry():
    # the regulator's actual pressure changes the plant, not the CMAX's computation
    assert designed_gains(dict(AXIS, supply_pressure=3.3e5), CFG.environment) == designed_gains(AXIS, CFG.environment)


@pytest.mark.parametrize("factor, scaled", [("gain_factor", {"gain_position"}),
                                            ("damping_factor", {"gain_velocity", "gain_acceleration"})])
def test_a_factor_scales_only_its_own_gains(factor, scaled):
    base = designed_gains(AXIS, CFG.environment)
    got = designed_gains(dict(AXIS, **{factor: 1.5}), CFG.environment)
    for k in GAINS:
        assert got[k] == pytest.approx(base[k] * (1.5 if k in scaled else 1.0), rel=1e-12)


def test_a_load_the_cylinder_cannot_hold_is_refused_naming_the_entry():
    with pytest.raises(CmaxEntryError, match=r"load_mass: 100 kg .* needs 996 N; the cylinder holds 935 N"):
        CFG.with_axis(load_mass=100.0)
    # a horizontal fitting carries no weight: the same mass computes
    assert CFG.with_axis(load_mass=100.0, fitting_angle=0.0).axes[0][DESIGNED + "gain_position"] > 0


def test_rig_yaml_with_a_mass_too_heavy_names_file_axis_and_entry(tmp_path):
    text = open(CFG.path).read().replace("load_mass: {value: 25.0,", "load_mass: {value: 120.0,", 1)
    bad = tmp_path / "rig.yaml"
    bad.write_text(text)
    with pytest.raises(RigConfigError, match=r"rig.yaml: axis 1: load_mass: 120 kg"):
        load_rig_config(bad)


def test_cmax_option_items_convert_to_si_and_bad_ones_name_the_item():
    assert cmax_entries(["load_mass=52", "gain_factor=150", "supply_parameter=4"]) == {
        "load_mass": 52.0, "gain_factor": 1.5, "supply_parameter": 4e5}
    assert set(CMAX_ENTRIES) == set(ENTRIES)
    for bad in ("mass=2", "load_mass", "load_mass=", "load_mass=x", "load_mass=inf", "supply_parameter=2.9",
                "gain_factor=5", "fitting_angle=0"):
        with pytest.raises(InputError, match=r"--cmax"):
            cmax_entries([bad])
