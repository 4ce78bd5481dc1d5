"""Rear-pair coupling (seed 6.2) and the partial 2-DOF rig (seed 6.3), through the PLC programs."""
from __future__ import annotations

import math

import numpy as np
import pytest

from hil.axis.measure import drive, oscillation_m, single_axis_program, start_up
from hil.rig import VirtualRig

pytestmark = pytest.mark.hil

TOL_M = 1e-3   # Table 3-1 position tolerance


def _sine(t0: float, centre: int = 70, amp: int = 20, f_hz: float = 0.5):
    return lambda t: int(round(centre + amp * math.sin(2 * math.pi * f_hz * (t - t0))))


def _rear_step(repo, coupling):
    """Both rear axes 10 -> 70 mm together through three_axis.awl; trace and rig."""
    rig = VirtualRig.from_files(repo / "fixtures/plc/three_axis.awl", coupling=coupling)
    start_up(rig, 10, axes=(1, 2, 3))
    drive(rig, lambda t: (10, 10, 10), 1.0, record=False)
    t0 = rig.t_s
    tr = drive(rig, lambda t: (10, 70, 70), 5.0)
    return tr, rig, t0


def test_rear_pair_fights_under_default_coupling(repo):
    tr, rig, t0 = _rear_step(repo, None)
    faults = [rig.axes[i].fault for i in (1, 2)]
    late = tr.t_s >= t0 + 2.5
    err = np.abs(tr.actual_m[late, 1:] - 0.070).max()
    # seed 6.2: the rear loops fail when moving together -> timeout fault or error > tolerance
    assert "position_timeout" in faults or err > TOL_M, (faults, err)


def test_rear_pair_without_coupling_is_stable(repo):
    tr, rig, t0 = _rear_step(repo, 0.0)
    assert [rig.axes[i].fault for i in (1, 2)] == [None, None]
    late = tr.t_s >= t0 + 2.5
    assert np.abs(tr.actual_m[late, 1:] - 0.070).max() <= TOL_M
    for axis in (2, 3):
        assert oscillation_m(tr, axis, t0 + 2.5) <= 2e-5


def test_rear_sine_together_coupled_vs_uncoupled(repo):
    out = {}
    for k in (None, 0.0):
        rig = VirtualRig.from_files(repo / "fixtures/plc/three_axis.awl", coupling=k)
        start_up(rig, 70, axes=(1, 2, 3))
        drive(rig, lambda t: (70, 70, 70), 1.0, record=False)
        s = _sine(rig.t_s)
        tr = drive(rig, lambda t, s=s: (70, s(t), s(t)), 6.0)
        late = tr.t_s >= tr.t_s[0] + 2.0
        out[k] = np.abs(tr.actual_m[late, 1:] - tr.nominal_m[late, 1:]).max()
    assert out[0.0] <= 2e-3, out
    assert out[None] >= 2.0 * out[0.0], out


@pytest.mark.parametrize("axis", [2, 3])
def test_each_rear_axis_alone_is_stable(repo, tmp_path, axis):
    # chapter-3 bench condition: one axis under control, the structure coupling out of play
    prog = tmp_path / "alone.awl"
    prog.write_text(single_axis_program((repo / "fixtures/plc/three_axis.awl").read_text(), axis))
    rig = VirtualRig.from_files(prog, coupling=0.0)
    start_up(rig, 10, axes=(axis,))
    drive(rig, lambda t: (10, 10, 10), 1.0, record=False)
    t0 = rig.t_s
    tr = drive(rig, lambda t: (10, 70, 70), 4.0)
    assert rig.axes[axis - 1].fault is None
    assert abs(tr.actual_m[-1, axis - 1] - 0.070) <= TOL_M
    assert oscillation_m(tr, axis, t0 + 2.5) <= 2e-5


def test_partial_2dof_front_sine_tracks(repo):
    rig = VirtualRig.from_files(repo / "fixtures/plc/appendix_c.awl", platform="2dof")
    start_up(rig, 70)
    drive(rig, lambda t: (70, 70, 70), 1.5, record=False)
    s = _sine(rig.t_s)
    tr = drive(rig, lambda t: (s(t), 70, 70), 6.0)
    late = tr.t_s >= tr.t_s[0] + 1.0
    err = np.abs(tr.actual_m[late, 0] - tr.nominal_m[late, 0]).max()
    assert err <= 2e-3, err
    # the PT2 setpoint filter (0.17 s) passes |1/(1 + (w tau)^2)| = 0.78 of +-20 mm at 0.5 Hz
    w_tau = 2 * math.pi * 0.5 * 0.17
    assert np.ptp(tr.actual_m[late, 0]) >= 0.9 * 0.040 / (1 + w_tau ** 2)
    assert rig.state().piston_m[1] == rig.state().piston_m[2] == rig.platform.hold_stroke_m
