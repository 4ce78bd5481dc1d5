"""Ensemble files (hil.rig.variation): validated with one-line errors, sampled space-filling and seeded,
and each variant a rig.yaml the loader would accept, with the CMAX's gains recomputed."""
from __future__ import annotations

import textwrap

import numpy as np
import pytest

import hil_fixtures
from hil.rig.config import DESIGNED, load_rig_config
from hil.rig.variation import VariationError, load_ensemble

CFG = load_rig_config()


def _write(tmp_path, body: str):
    p = tmp_path / "e.yaml"
    p.write_text("schema: ensemble/1\n" + textwrap.dedent(body))
    return p


def test_the_shipped_plausible_ensemble_has_a_source_for_every_range_and_its_variants_load():
    ens = load_ensemble(hil_fixtures.path("ensembles", "plausible.yaml"), CFG)
    assert ens.variants >= 16 and all(p.source.strip() for p in ens.parameters)
    sample = ens.sample()
    assert sample.shape == (ens.variants, len(ens.parameters))
    for i, row in enumerate(sample):
        ens.rig(CFG, row, i)                      # every variant is a rig the loader accepts


def test_the_sample_fills_each_range_and_repeats_with_its_seed(tmp_path):
    e = load_ensemble(_write(tmp_path, """\
        variants: 20
        seed: 3
        vary:
          axis.supply_pressure: {uniform: [2.7, 3.3], unit: bar, source: s}
          axis.dead_volume: {scale: [0.7, 1.3], source: s}
        """), CFG)
    a, b = e.sample(), e.sample()
    assert np.array_equal(a, b)
    # a Latin hypercube: one value in each twentieth of each range
    assert sorted(np.floor((a[:, 0] - 2.7) / 0.6 * 20).astype(int)) == list(range(20))
    assert a[:, 1].min() >= 0.7 and a[:, 1].max() <= 1.3


def test_a_variant_sets_its_values_in_si_scales_each_axis_and_recomputes_the_gains(tmp_path):
    e = load_ensemble(_write(tmp_path, """\
        variants: 2
        vary:
          axis.supply_parameter: {values: [4.0], unit: bar, source: s}
          "axis.friction_coulomb,axis.friction_static": {scale: [1.5, 1.5], source: s}
        """), CFG)
    v = e.rig(CFG, e.sample()[0], 0)
    assert [a["supply_parameter"] for a in v.axes] == [4e5] * 3
    assert [a["friction_static"] for a in v.axes] == pytest.approx([1.5 * a["friction_static"] for a in CFG.axes])
    assert v.axes[0][DESIGNED + "gain_position"] != CFG.axes[0][DESIGNED + "gain_position"]
    assert CFG.axes[0]["supply_parameter"] == 3e5            # the base rig is not touched


def test_a_load_case_value_and_a_centre_of_gravity_coordinate(tmp_path):
    e = load_ensemble(_write(tmp_path, """\
        vary:
          load_cases.driver.mass: {values: [150.0], unit: kg, source: s}
          load_cases.driver.cg_height: {values: [0.5], unit: m, source: s}
        """), CFG)
    v = e.rig(CFG, e.sample()[0], 0)
    d = v.load_case("driver")
    assert d.mass_kg == 150.0 and d.cg_m[2] == 0.5 and d.cg_m[:2] == CFG.load_case("driver").cg_m[:2]
    assert CFG.load_case("driver").mass_kg == 155.0


@pytest.mark.parametrize("body, key, words", [
    ("vary: {}\n", "vary", "at least one"),
    ("variants: 0\nvary: {axis.deadband: {uniform: [3, 4], unit: '%', source: s}}\n", "variants", "1..100000"),
    ("sampler: grid\nvary: {axis.deadband: {uniform: [3, 4], unit: '%', source: s}}\n", "sampler", "lhs, sobol"),
    ("vary: {axis.bogus: {uniform: [1, 2], unit: mm, source: s}}\n", "vary.axis.bogus", "not a rig.yaml value"),
    ("vary: {axis.4.deadband: {uniform: [3, 4], unit: '%', source: s}}\n", "vary.axis.4.deadband", "not a rig"),
    ("vary: {load_cases.pilot.mass: {uniform: [1, 2], unit: kg, source: s}}\n", "vary.load_cases.pilot.mass",
     "load cases: driver, empty"),
    ("vary: {axis.deadband: {uniform: [3, 4], unit: mm, source: s}}\n", "vary.axis.deadband.unit", "must be '%'"),
    ("vary: {axis.deadband: {uniform: [4, 3], unit: '%', source: s}}\n", "vary.axis.deadband.uniform", "above"),
    ("vary: {axis.deadband: {uniform: [3, 4], unit: '%'}}\n", "vary.axis.deadband.source", "missing"),
    ("vary: {axis.deadband: {uniform: [3, 4], normal: [3, 1], unit: '%', source: s}}\n", "vary.axis.deadband",
     "exactly one"),
    ("vary: {axis.deadband: {scale: [0, 2], source: s}}\n", "vary.axis.deadband.scale", "> 0"),
    ("vary: {'axis.deadband,axis.stroke': {uniform: [3, 4], unit: '%', source: s}}\n",
     "vary.axis.deadband,axis.stroke", "different units"),
    ("vary: {axis.deadband: {normal: [3, x], unit: '%', source: s}}\n", "vary.axis.deadband.normal", "numbers"),
    ("vary: {axis.deadband: {normal: [4, 0], unit: '%', source: s}}\n", "vary.axis.deadband.normal", "must be > 0"),
])
def test_a_bad_ensemble_is_one_line_naming_file_and_key(tmp_path, body, key, words):
    p = _write(tmp_path, body)
    with pytest.raises(VariationError) as e:
        load_ensemble(p, CFG)
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith(f"{p}: key {key!r}: ") and words in msg, msg


def test_a_sampled_value_rig_yaml_would_refuse_names_the_variant_and_key(tmp_path):
    e = load_ensemble(_write(tmp_path, "vary: {axis.deadband: {normal: [4.5, 50], unit: '%', source: s}}\n"
                             "variants: 64\n"), CFG)
    sample = e.sample()
    bad = int(np.argmax((sample[:, 0] < 0) | (sample[:, 0] > 20)))
    with pytest.raises(VariationError, match=rf"key 'axis.deadband': variant {bad}: .* outside \[0, 20\] %"):
        e.rig(CFG, sample[bad], bad)
    # a heavier CMAX entry than the cylinder holds is refused as the rig loader refuses it
    e = load_ensemble(_write(tmp_path, "vary: {axis.load_mass: {values: [120], unit: kg, source: s}}\n"), CFG)
    with pytest.raises(VariationError, match=r"variant 0: .*load_mass: 120 kg"):
        e.rig(CFG, e.sample()[0], 0)


def test_a_variant_written_out_as_rig_yaml_loads_as_that_variant(tmp_path):
    ens = load_ensemble(hil_fixtures.path("ensembles", "plausible.yaml"), CFG)
    row = ens.sample()[5]
    path = ens.write_rig(CFG, row, 5, tmp_path / "v5.yaml")
    back, variant = load_rig_config(path), ens.rig(CFG, row, 5)
    for a, b in zip(back.axes, variant.axes):
        assert a.keys() == b.keys()
        for k in a:
            assert a[k] == pytest.approx(b[k], rel=1e-12, abs=1e-15), k
    for name, case in variant.load_cases.items():
        got = back.load_case(name)
        assert got.mass_kg == pytest.approx(case.mass_kg) and got.cg_m == pytest.approx(case.cg_m)
        assert got.inertia_roll_kg_m2 == pytest.approx(case.inertia_roll_kg_m2)
    assert "variant 5" in path.read_text() and back.axes[0]["supply_pressure"] != CFG.axes[0]["supply_pressure"]
