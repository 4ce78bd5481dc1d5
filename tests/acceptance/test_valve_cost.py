"""What each controller costs the valves, measured on every lap (issue 25 item 1): both laws report
the same figures, and the platform controller's rear valves work harder than the CMAX law's."""
from __future__ import annotations

import pytest

from hil.acceptance.lap_run import run_lap
from hil.rig.virtual_rig import DEFAULT_RIG

pytestmark = pytest.mark.hil

NAMES = ("spool_reversals_per_s", "overlap_crossings_per_s", "spool_travel_strokes_per_s", "spool_power_above_10hz",
         "supply_air_nl_min", "force_ripple_above_8hz_n")


@pytest.fixture(scope="module")
def both():
    return {control: run_lap("synthetic", "3dof", "3dof", DEFAULT_RIG, duration_s=20.0, control=control,
                             progress=False)[1] for control in ("cmax", "platform")}


def test_every_driven_axis_reports_the_valve_cost_under_both_controllers(both):
    for control, result in both.items():
        names = {m.name for m in result.measurements}
        for k in (1, 2, 3):
            assert {f"a{k}.{n}" for n in NAMES} <= names, (control, k)
        assert {"valve.supply_air_nl_min", "body.head_accel_above_8hz_m_s2"} <= names
        air = result["valve.supply_air_nl_min"].value
        assert air == pytest.approx(sum(result[f"a{k}.supply_air_nl_min"].value for k in (1, 2, 3)))
        assert all(result[f"a{k}.{n}"].outcome == "INFO" for k in (1, 2, 3) for n in NAMES)


def test_the_platform_controller_moves_its_rear_spools_more_than_the_cmax_law(both):
    cmax, plat = both["cmax"], both["platform"]
    for k in (2, 3):
        assert plat[f"a{k}.spool_travel_strokes_per_s"].value > 2 * cmax[f"a{k}.spool_travel_strokes_per_s"].value
        assert plat[f"a{k}.spool_power_above_10hz"].value > cmax[f"a{k}.spool_power_above_10hz"].value


def test_a_supply_fault_leaves_the_air_unestimated_and_the_rest_measured():
    from hil.bench.lockstep import RunFaults
    _, result = run_lap("synthetic", None, "2dof", DEFAULT_RIG, faults=RunFaults(supply_drop_at_s=2.0), duration_s=6.0,
                        progress=False)
    names = {m.name for m in result.measurements}
    assert "a1.spool_travel_strokes_per_s" in names
    assert "a1.supply_air_nl_min" not in names and "valve.supply_air_nl_min" not in names
