"""Each valve-cost measure on a hand-made signal with a known answer (issue 25)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from hil.acceptance.valve_cost import (
    overlap_crossings, power_above, reversals, rms_above, travel_strokes,
)
from hil.plant.valve import chamber_flows, supply_flow, supply_flow_series

FS = 500.0
T = np.arange(0.0, 20.0, 1.0 / FS)


def test_a_square_wave_reverses_twice_a_period_and_travels_its_swing():
    f = 3.0
    sq = 0.5 * np.sign(np.sin(2 * np.pi * f * T + 0.1))
    n_edges = int(np.count_nonzero(np.diff(sq)))
    assert reversals(sq) == n_edges - 1 and abs(n_edges / 20.0 - 2 * f) < 0.2
    assert overlap_crossings(sq, 0.05) == n_edges
    assert travel_strokes(sq) == pytest.approx(n_edges * 1.0 / 2.0)          # each edge moves 1.0 of 2


def test_a_sine_inside_the_overlap_crosses_nothing_and_small_swings_are_not_reversals():
    inside = 0.04 * np.sin(2 * np.pi * 5.0 * T)
    assert overlap_crossings(inside, 0.05) == 0
    assert reversals(inside) == 0                       # 0.08 peak to peak: under the 0.2 swing
    outside = 0.3 * np.sin(2 * np.pi * 2.0 * T)
    assert overlap_crossings(outside, 0.05) == pytest.approx(2 * 2.0 * 20.0, abs=1)
    assert reversals(outside) == pytest.approx(2 * 2.0 * 20.0, abs=1)
    assert travel_strokes(outside) == pytest.approx(4 * 0.3 * 2.0 * 20.0 / 2.0, rel=1e-3)


def test_spectral_share_and_high_pass_rms_of_known_tones():
    low, high = np.sin(2 * np.pi * 2.0 * T), 0.5 * np.sin(2 * np.pi * 30.0 * T)
    assert power_above(low + high, FS) == pytest.approx(0.25 / 1.25, abs=0.02)   # power 1/2 vs 1/8
    assert power_above(low, FS) < 0.01 and math.isnan(power_above(np.ones(100), FS))
    assert rms_above(low + high, FS, 8.0) == pytest.approx(0.5 / math.sqrt(2), rel=0.02)
    assert rms_above(low, FS, 8.0) < 0.01


def test_supply_flow_is_the_valve_models_flow_from_the_supply_port():
    args = (6e5, 0.005, 0.3, 0.5, 0.05, 293.15)       # ps, C, b, lam, deadband, T
    ps, c, b, lam, db, tk = args
    m1, _ = chamber_flows(0.6, 2e5, 3e5, ps, 1e5, c, b, lam, db, tk)
    _, m2 = chamber_flows(-0.6, 2e5, 3e5, ps, 1e5, c, b, lam, db, tk)
    assert supply_flow(0.6, 2e5, 3e5, *args) == m1 > 0 and supply_flow(-0.6, 2e5, 3e5, *args) == m2 > 0
    assert supply_flow(0.03, 2e5, 3e5, *args) == 0.0                    # inside the overlap: closed
    assert supply_flow(0.6, 7e5, 3e5, *args) == 0.0                     # no flow back into the supply
    sp = np.array([0.6, -0.6, 0.0])
    assert np.array_equal(supply_flow_series(sp, np.full(3, 2e5), np.full(3, 3e5), *args),
                          [m1, m2, 0.0])


def test_the_spectrum_looks_at_the_end_of_the_signal_as_at_its_middle():
    t = np.arange(0.0, 10.0, 1.0 / FS)                     # 5000 samples: not a whole number of segments
    x = np.where(t > 8.2, np.sin(2 * np.pi * 40.0 * t), 0.0)
    assert power_above(x, FS) > 0.9
    y = np.where((t > 4.0) & (t < 5.8), np.sin(2 * np.pi * 40.0 * t), 0.0)
    assert power_above(y, FS) > 0.9
