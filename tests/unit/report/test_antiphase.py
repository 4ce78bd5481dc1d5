"""The rear-pair instability measure (hil.acceptance.antiphase) on signals built by hand.

e is the antiphase error (actual - nominal), n the antiphase nominal it is taken against [mm].
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from hil.acceptance.antiphase import antiphase, zero_crossing_frequency

DT = 0.002
T = np.arange(0.0, 20.0, DT)
ZERO = np.zeros_like(T)


def _ap(err_mm: np.ndarray, nominal_mm: np.ndarray, t: np.ndarray = T):
    """antiphase() of a pair whose antiphase halves are err_mm and nominal_mm (in-phase motion added)."""
    common = 5.0 * np.sin(2 * math.pi * 0.3 * t)      # in-phase motion must not count
    return antiphase(t, common + err_mm, common - err_mm, 70 + common + nominal_mm, 70 + common - nominal_mm)


def test_growing_oscillation_with_a_still_nominal_is_unstable():
    err = np.clip(0.25 * np.exp(T / 2.0), 0.0, 8.0) * np.sin(2 * math.pi * 1.2 * T)   # 0.5 -> 16 mm p2p
    r = _ap(err, ZERO)
    assert r.unstable and r.reach_mm >= 10.0 and r.reach_mm >= 2.0 * r.from_mm and r.reach_s - r.from_s >= 3.0
    # 2 A e^(t/2) first reaches 10 mm p2p at t = 2 ln(20) = 6.0 s (windows start on whole seconds)
    assert 5.0 <= r.reach_s <= 7.0, r.reach_s
    assert r.freq_hz == pytest.approx(1.2, abs=0.06)


def test_oscillations_that_do_not_grow_are_not_instabilities():
    late = np.clip(T - 5.0, 0.0, None)
    decaying = np.where(T >= 5.0, 10.0 * np.exp(-0.1 * late) * np.sin(2 * math.pi * 1.2 * late), 0.0)
    switched_on = np.where(T >= 5.0, 6.0 * np.sin(2 * math.pi * 1.2 * T), 0.0)
    for err in (decaying, switched_on, 6.0 * np.sin(2 * math.pi * 1.2 * T)):
        r = _ap(err, ZERO)
        assert not r.unstable, r.error_p2p
    # a whole-ish number of periods per window reads up to 2.34 A once the line is removed (docs/report.md)
    assert 11.5 <= _ap(6.0 * np.sin(2 * math.pi * 1.2 * T), ZERO).max_mm <= 2.34 * 6.0


def test_a_delayed_copy_of_a_moving_nominal_is_explained():
    """A stable actual that follows a large antiphase nominal 0.2 s late (ten times the lag measured on
    the laps): its error, up to 2 x 20 mm p2p, is never unexplained; with the nominal still it would be."""
    for f_hz in (0.2, 0.4, 1.0):
        nominal = 20.0 * np.sin(2 * math.pi * f_hz * T) * np.clip(T / 8.0, 0.0, 1.0)
        delayed = np.interp(T - 0.2, T, nominal, left=0.0)
        r = _ap(delayed - nominal, nominal)
        assert not r.unstable and not r.unexplained.any(), (f_hz, r.error_p2p, r.reference_range)
    assert _ap(delayed - nominal, ZERO).unstable


def test_quiet_or_empty_windows_end_a_stretch():
    err = np.clip(0.25 * np.exp(T / 2.0), 0.0, 8.0) * np.sin(2 * math.pi * 1.2 * T)
    gap = err.copy()
    gap[(T >= 3.0) & (T < 4.0)] = np.nan           # an empty window between the start and the growth
    r = _ap(gap, ZERO)
    assert r.unstable and r.from_s >= 4.0, r      # measured from after the gap only
    quiet = err.copy()
    quiet[(T >= 5.0) & (T < 6.0)] = 0.0            # it died at 5 s and came back at 10 mm: no doubling since
    assert _ap(err, ZERO).unstable and not _ap(quiet, ZERO).unstable


def test_zero_crossing_frequency_ignores_ripple():
    x = np.sin(2 * math.pi * 1.2 * T) + 0.15 * np.sin(2 * math.pi * 23.0 * T)
    assert zero_crossing_frequency(T, x) == pytest.approx(1.2, abs=0.05)
    slow = np.sin(2 * math.pi * 1.2 * T[:500])                       # 1 s: 1.2 periods, under two
    assert math.isnan(zero_crossing_frequency(T[:500], slow))


# --- the growth span at its edges: a doubling exactly GROWTH_MIN_S apart, and one a window short ---
def _stepped(p2p_mm):
    """An antiphase error whose window j (1 s from j s) is a 2 Hz cosine of peak-to-peak p2p_mm[j],
    even about the centre of the window's samples (the straight line fitted through it is flat);
    nominal still."""
    t = np.arange(0.0, float(len(p2p_mm)), DT)
    j = np.minimum((t + 1e-9).astype(int), len(p2p_mm) - 1)
    err = 0.5 * np.asarray(p2p_mm, dtype=float)[j] * np.cos(2 * math.pi * 2.0 * (t - j - 0.5 + DT / 2))
    flat = np.full_like(t, 70.0)
    return antiphase(t, err, -err, flat, flat)


def test_growth_counts_from_a_window_exactly_three_seconds_back():
    r = _stepped([6.0, 4.0, 6.0, 6.0, 11.0])     # 4 mm at 1 s more than doubled to 11 mm at 4 s: 3 s
    assert r.error_p2p == pytest.approx([6.0, 4.0, 6.0, 6.0, 11.0], rel=1e-3)
    assert r.unexplained.all()
    assert r.unstable and (r.from_s, r.reach_s) == (1.0, 4.0)
    assert r.from_mm == pytest.approx(4.0, rel=1e-3) and r.reach_mm == pytest.approx(11.0, rel=1e-3)


def test_growth_over_two_seconds_only_is_not_an_instability():
    # 4 mm at 2 s more than doubled to 11 mm at 4 s is 2 s; 3 s back (6 mm at 1 s, 0 s) it is not doubled
    r = _stepped([6.0, 6.0, 4.0, 6.0, 11.0])
    assert r.unexplained.all() and r.max_mm == pytest.approx(11.0, rel=1e-3)
    assert not r.unstable and math.isnan(r.from_s), (r.error_p2p, r.from_s)


def test_growth_counts_from_the_first_window():
    r = _stepped([4.0, 6.0, 6.0, 11.0])            # from window 0, 3 s before the last one
    assert r.unstable and (r.from_s, r.reach_s) == (0.0, 3.0)


def test_growth_counts_from_10_mm_and_not_below():
    # the README's "reaches 10 mm", pinned from both sides (the sampled cosines' p2p is 0.99992 of nominal)
    assert _stepped([4.0, 6.0, 6.0, 10.01]).unstable
    under = _stepped([4.0, 6.0, 6.0, 9.99])
    assert not under.unstable and under.max_mm == pytest.approx(9.99, rel=1e-3)


def test_the_frequency_is_taken_from_where_the_growth_reached_ten_millimetres():
    # found by make mutate: a frequency taken after the span instead of within it survived, since the
    # test signals kept one frequency; here the oscillation is 1.2 Hz for FREQ_SPAN_S after it reaches
    # 10 mm (about 6 s) and 3 Hz from 17 s on
    from hil.acceptance.antiphase import FREQ_SPAN_S
    t = np.arange(0.0, 30.0, DT)
    amp = np.clip(0.25 * np.exp(t / 2.0), 0.0, 8.0)
    phase = np.where(t < 17.0, 2 * math.pi * 1.2 * t, 2 * math.pi * 1.2 * 17.0 + 2 * math.pi * 3.0 * (t - 17.0))
    r = _ap(amp * np.sin(phase), np.zeros_like(t), t)
    assert r.unstable and r.reach_s + FREQ_SPAN_S <= 17.0
    assert r.freq_hz == pytest.approx(1.2, abs=0.06)


def test_a_window_of_a_millimetre_is_not_quiet():
    # found by make mutate: the quiet threshold (0.5 mm) could triple without a test noticing; a 1 mm
    # window must start a growth, a 0.4 mm one must not
    r = _stepped([1.0, 1.2, 1.2, 11.0])
    assert r.unstable and r.from_s == 0.0 and r.from_mm == pytest.approx(1.0, rel=1e-3)
    quiet = _stepped([0.4, 1.2, 1.2, 11.0])
    assert not quiet.unstable


# --- found by the full make mutate run ----------------------------------------------------------
def test_zero_crossing_frequency_is_about_the_signals_own_mean():
    """An oscillation about 50 mm (a stroke, not an error about zero) crosses its moving mean."""
    x = 50.0 + np.sin(2 * math.pi * 1.2 * T)
    assert zero_crossing_frequency(T, x) == pytest.approx(1.2, abs=0.05)


def test_zero_crossing_frequency_needs_a_clock_that_ends_after_it_starts():
    t = T[:2000].copy()
    t[-1] = t[0]                                      # the last time stamp back at the first
    assert math.isnan(zero_crossing_frequency(t, np.sin(2 * math.pi * 1.2 * t)))


def test_a_window_holds_its_samples_from_its_start_to_its_end_and_not_the_next():
    """Windows on jittered time: the sample at the window's end (0.99 s here, inside half a step of
    1 s) belongs to it, the next one (1.25 s) does not."""
    from hil.acceptance.antiphase import _windows
    t = np.array([0.0, 0.25, 0.5, 0.75, 0.99, 1.25, 1.5, 1.75, 2.0])
    ref = np.zeros_like(t)
    last_in = np.where(np.arange(t.size) == 4, 3.0, 0.0)     # a spike on the window's last sample
    first_out = np.where(np.arange(t.size) == 5, 3.0, 0.0)   # a spike on the next window's first
    assert _windows(t, last_in, ref, np.array([0.0]))[0][0] == 3.0
    assert _windows(t, first_out, ref, np.array([0.0]))[0][0] == 0.0


def test_the_frequency_comes_from_after_the_growth_reached_ten_millimetres_not_before():
    """3 Hz while it grows (until 5 s), 1.2 Hz from then on: the frequency is the later one."""
    t = np.arange(0.0, 25.0, DT)
    amp = np.clip(0.25 * np.exp(t / 2.0), 0.0, 8.0)
    phase = np.where(t < 5.0, 2 * math.pi * 3.0 * t, 2 * math.pi * 3.0 * 5.0 + 2 * math.pi * 1.2 * (t - 5.0))
    r = _ap(amp * np.sin(phase), np.zeros_like(t), t)
    assert r.unstable and r.reach_s >= 5.0
    assert r.freq_hz == pytest.approx(1.2, abs=0.06)


def test_the_crossing_frequency_needs_eight_samples():
    t = np.arange(8) * 0.1
    x = np.array([1.0, -1.0] * 4)
    assert math.isfinite(zero_crossing_frequency(t, x))          # 7 crossings in 0.7 s
    assert math.isnan(zero_crossing_frequency(t[:7], x[:7]))     # seven samples: too few
