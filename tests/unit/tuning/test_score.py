"""The one fidelity measure (hil.perception.fidelity.headline) that `hil tune` minimises, `hil lap`
and `hil fidelity` report and the mpc comparison prints: 0 when the simulator's sensed motion is the
vehicle's, 1 for a platform that does not move, eta against the physical limit's bound when known,
the lag of the best cross-correlation, and the false-cue budget."""
from __future__ import annotations

import numpy as np
import pytest

from hil.perception.fidelity import FALSE_CUE_BUDGET, METRIC_CHANNELS, best_lag, headline, resting_sensed
from hil.tuning.washout_params import params_of, with_params
from hil.cueing.config import load_config
from hil.telemetry.laps import load_lap
from hil.cueing.modes import CueingMode
from hil.acceptance.cueing_case import evaluate, rest_case, sensed
from hil.telemetry.stream import DT_S
from hil.tuning.objective import evaluate_config, workspace_used


@pytest.fixture(scope="module")
def braking():
    s = load_lap("manoeuvre:braking")
    return s, sensed(s)


def test_perfect_cueing_scores_0_and_a_resting_platform_1(braking):
    _, veh = braking
    for platform in ("2dof", "3dof"):
        assert headline(veh, veh, platform)["score"] == 0.0
        rest = headline(veh, resting_sensed(len(veh)), platform)
        assert rest["score"] == pytest.approx(1.0, abs=1e-12) and rest["w"] == rest["w_rest"]
        assert rest["eta_against"] == "rest" and rest["false_cues"] == 0


def test_the_resting_reference_is_what_a_resting_platform_senses(braking):
    # the rest reference of the score is the sensed motion of the strokes held at rest (mpc_compare)
    s, veh = braking
    for platform in ("2dof", "3dof"):
        assert headline(veh, veh, platform)["w_rest"] == pytest.approx(rest_case(s, platform, veh).weighted,
                                                                     abs=1e-12)


def test_the_score_is_1_minus_eta_and_the_bound_moves_it_as_its_formula_says(braking):
    s, veh = braking
    sim = sensed(s, CueingMode("mpc").run(s))
    h = headline(veh, sim, "3dof")
    assert 0.0 < h["score"] < 1.0 and h["score"] == pytest.approx(h["w"] ** 2 / h["w_rest"] ** 2, rel=1e-12)
    bound = 0.9 * h["w"]
    hb = headline(veh, sim, "3dof", w_bound=bound)
    assert hb["eta_against"] == "bound" and hb["w"] == h["w"]
    assert hb["eta"] == pytest.approx((h["w_rest"] ** 2 - h["w"] ** 2) / (h["w_rest"] ** 2 - bound ** 2), rel=1e-12)
    assert hb["eta"] > h["eta"]                                      # less is removable: a larger share of it
    flipped = resting_sensed(len(veh)) - 0.5 * (veh - resting_sensed(len(veh)))
    assert headline(veh, flipped, "2dof")["score"] > 1.0              # a wrong-way cue is worse than none


def test_the_lag_is_where_the_cross_correlation_peaks():
    rng = np.random.default_rng(4)
    x = np.convolve(rng.normal(size=4000), np.ones(25) / 25, mode="same")
    for k in (0, 9, -30, 70):
        assert best_lag(x, np.roll(x, k)) == pytest.approx(k * DT_S)        # +: the simulator behind
    assert np.isnan(best_lag(x, 0.0 * x)) and np.isnan(best_lag(x, 0.0 * x + 3.644))     # constant: no lag
    t = np.arange(4000)
    pulse = np.exp(-0.5 * ((t - 1000) / 40.0) ** 2)
    assert np.isnan(best_lag(pulse, np.roll(pulse, 400)))  # 4 s behind: beyond the +-2 s search, no peak in it
    assert best_lag(pulse, np.roll(pulse, 150)) == pytest.approx(1.5)
    short = x[:150]                                         # a short lap: overlaps of at least 3/4 of it
    assert best_lag(short, short + 0.01 * rng.normal(size=150)) == 0.0


def test_the_false_cue_share_is_judged_against_its_budget(braking):
    _, veh = braking
    wrong = resting_sensed(len(veh)).copy()
    moved = np.flatnonzero(veh[:, 0] != 0)
    wrong[moved, 0] = -veh[moved, 0]                                  # fx the wrong way wherever it is felt
    h = headline(veh, wrong, "2dof")
    share = len(moved) * DT_S / (len(veh) * DT_S * len(METRIC_CHANNELS["2dof"]))
    assert h["false_cue_share"] == pytest.approx(share) and h["false_cues"] >= 1
    assert h["false_cues_within_budget"] == (share <= FALSE_CUE_BUDGET)
    assert headline(veh, wrong, "2dof", budget=share / 2)["false_cues_within_budget"] is False
    assert headline(veh, wrong, "2dof", budget=share)["false_cues_within_budget"] is True


def test_nothing_to_cue_is_nan():
    s = load_lap("manoeuvre:slalom")         # lateral only: nothing the 2-DOF platform moves
    veh = sensed(s)
    assert np.isnan(headline(veh, veh, "2dof")["score"])


def test_hil_tune_hil_fidelity_and_the_mpc_comparison_score_a_run_alike(braking):
    """The tuner's per-lap W and score are `hil fidelity`'s (hil.acceptance.fidelity.evaluate) and the
    comparison's (hil.acceptance.cueing_case.evaluate) to 1e-9."""
    from hil.acceptance.fidelity import evaluate as fidelity_evaluate
    s, veh = braking
    cfg = load_config("3dof")          # the shipped one: the tuned 3-DOF sets fx aside, as rest on the braking step
    tuned = evaluate_config(cfg, "3dof", [{"label": "b", "lap": "manoeuvre:braking", "duration_s": None}])
    case = evaluate(s, CueingMode(cfg.name, cfg), "3dof", "tuned", veh)
    fid = fidelity_evaluate(s, ("3dof",), {"3dof": CueingMode(cfg.name, cfg)})["platforms"]["3dof"]["headline"]
    for h in (case.headline, fid):
        assert tuned["laps"]["b"]["w"] == pytest.approx(h["w"], abs=1e-9)
        assert tuned["laps"]["b"]["score"] == pytest.approx(h["score"], abs=1e-9)
        assert tuned["laps"]["b"]["false_cue_share"] == pytest.approx(h["false_cue_share"], abs=1e-12)
    assert 0.0 < case.headline["score"] < 1.0


def test_params_round_trip_and_workspace():
    base = load_config("3dof")
    names = ["scale_fx", "limit_fy", "scale_wx", "tilt_rate_fraction", "trans_zeta", "tilt_zeta", "prefilter_hz"]
    p = {"scale_fx": 0.21, "limit_fy": 0.7, "scale_wx": 0.05, "tilt_rate_fraction": 0.8, "trans_zeta": 1.3,
         "tilt_zeta": 0.9, "prefilter_hz": 2.5}
    cfg = with_params(base, p)
    assert params_of(cfg, names) == pytest.approx(p, rel=1e-12)
    assert cfg.scale_f[1:] == base.scale_f[1:] and cfg.trans_omega_n == base.trans_omega_n
    strokes = np.column_stack([np.linspace(40, 100, 50), np.full(50, 115.0), np.linspace(115, 55, 50)])
    assert workspace_used(strokes, "2dof") == pytest.approx(60 / 120)
    assert workspace_used(strokes, "3dof") == pytest.approx(60 / 120)


def test_hil_fidelity_judges_the_false_cue_share_against_its_budget(braking):
    from hil.acceptance.fidelity import evaluate as fidelity_evaluate, measurements
    s, _ = braking
    ev = fidelity_evaluate(s, ("2dof",), {"2dof": "mpc-2dof"})
    h = ev["platforms"]["2dof"]["headline"]
    assert 0.0 < h["false_cue_share"] <= FALSE_CUE_BUDGET
    share = {m.name: m for m in measurements(ev).measurements}["2dof.false_cue_share"]
    assert share.outcome == "PASS" and share.high == FALSE_CUE_BUDGET
    h["false_cue_budget"] = h["false_cue_share"] / 2                     # a budget the mode breaks
    res = measurements(ev)
    assert [m.name for m in res.failures] == ["2dof.false_cue_share"] and res.exit_code == 1


def test_the_set_score_is_the_mean_of_the_laps_scores_by_their_weights():
    laps = [{"label": "b", "lap": "manoeuvre:braking", "duration_s": None, "weight": 3.0},
            {"label": "u", "lap": "manoeuvre:bumps", "duration_s": None}]
    r = evaluate_config(load_config("2dof"), "2dof", laps)
    b, u = r["laps"]["b"]["score"], r["laps"]["u"]["score"]
    assert b != u and r["score"] == pytest.approx((3.0 * b + u) / 4.0, rel=1e-12)
