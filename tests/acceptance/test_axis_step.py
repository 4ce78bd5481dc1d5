"""Step responses through the real Appendix C / three-axis program (seed Figs 3-9..3-11)."""
from __future__ import annotations

import pytest

from hil.axis.measure import drive, single_axis_program, start_up, step_figures
from hil.rig import VirtualRig

pytestmark = pytest.mark.hil

BAND_M = 1e-3          # Table 3-1 position tolerance
T_IN_S = (1.1, 1.7)    # seed: response 1.4 s, +-0.3 s


def _rig(repo, tmp_path, axis: int, **kw) -> VirtualRig:
    if axis == 1:
        return VirtualRig.from_files(repo / "fixtures/plc/appendix_c.awl", **kw)
    # Rear axes alone: the passive partner would be dragged through the reduced roll spring,
    # which the real rig did not do in chapter 3; so the single-axis steps run uncoupled.
    kw.setdefault("coupling", 0.0)
    prog = tmp_path / f"axis{axis}.awl"
    prog.write_text(single_axis_program((repo / "fixtures/plc/three_axis.awl").read_text(), axis))
    return VirtualRig.from_files(prog, **kw)


def step(rig: VirtualRig, axis: int, s_from: int, s_to: int):
    """Start up at s_from, settle 1 s, then frames at s_to for 4 s; figures of the step."""
    start_up(rig, s_from, axes=(axis,))
    drive(rig, lambda t: (s_from,) * 3, 1.0, record=False)
    t_step = rig.t_s
    tr = drive(rig, lambda t: (s_to,) * 3, 4.0)
    return step_figures(tr, axis, t_step, s_to * 1e-3, BAND_M), tr


@pytest.mark.parametrize("axis", [1, 2, 3])
def test_step_10_to_70(repo, tmp_path, axis):
    fig, _ = step(_rig(repo, tmp_path, axis), axis, 10, 70)
    assert T_IN_S[0] <= fig.time_in_band_s <= T_IN_S[1], fig
    assert -BAND_M <= fig.final_error_m < 0.0, fig          # stops short (seed -0.78..-0.84 mm)
    assert fig.max_tracking_error_m <= BAND_M, fig          # seed: transient inside 1 mm of nominal
    assert fig.overshoot_after_entry_m == 0.0, fig
    assert fig.oscillation_after_mc_m <= 2 * 1e-5, fig      # at most one encoder count either way


@pytest.mark.parametrize("axis", [1, 2, 3])
def test_step_70_to_10_settles(repo, tmp_path, axis):
    # The seed reports no reverse step; only settling inside the tolerance is asserted here.
    fig, _ = step(_rig(repo, tmp_path, axis), axis, 70, 10)
    assert abs(fig.final_error_m) <= BAND_M, fig
    assert fig.time_in_band_s <= 2.5, fig


@pytest.mark.parametrize("key,factor", [
    ("dead_volume", 0.7), ("dead_volume", 1.3),
    ("friction", 0.7),
    ("friction", 1.3)])
def test_step_robust(repo, tmp_path, key, factor):
    from hil.rig_config import load_rig_config
    base = load_rig_config(repo / "fixtures/rig.yaml").axes[0]
    if key == "friction":
        over = {k: base[k] * factor for k in ("friction_coulomb", "friction_static", "friction_viscous")}
    else:
        over = {"dead_volume": base["dead_volume"] * factor}
    fig, _ = step(_rig(repo, tmp_path, 1, axis_overrides=over), 1, 10, 70)
    assert T_IN_S[0] <= fig.time_in_band_s <= T_IN_S[1], fig
    assert -BAND_M <= fig.final_error_m < 0.0, fig
    assert fig.max_tracking_error_m <= BAND_M, fig
    assert fig.overshoot_after_entry_m == 0.0, fig
