"""Detrended window peak-to-peak and its growth against closed-form residuals and envelopes."""
from __future__ import annotations

import math

import numpy as np
import pytest

from hil.acceptance import signals as s

DT = 1e-3


def _ls_residual_p2p(amp, f_hz, t0, t_end, tt, phase=0.0):
    """Closed form: p2p over the samples tt of A sin(wt+phase) minus its continuous least-squares line.

    The line is fitted over [t0 - dt/2, t_end - dt/2] (each sample stands for dt), using
    mean = (1/T) int x dt and slope = (12/T^3) int (t - tc) x dt with the antiderivatives
    int sin = -cos/w and int (t - tc) sin = -(t - tc) cos/w + sin/w^2. The sampled least-squares line
    the code fits differs from this by the midpoint rule's O(dt^2) error, (w dt)^2/24 <= 6e-5 at 6 Hz.
    """
    w = 2 * math.pi * f_hz
    a, b = t0 - DT / 2, t_end - DT / 2
    tc, span = (a + b) / 2, b - a

    def anti_x(t):
        return -np.cos(w * t + phase) / w

    def anti_tx(t):
        return -(t - tc) * np.cos(w * t + phase) / w + np.sin(w * t + phase) / w**2

    mean = amp * (anti_x(b) - anti_x(a)) / span
    slope = amp * (anti_tx(b) - anti_tx(a)) * 12 / span**3
    return float(np.ptp(amp * np.sin(w * tt + phase) - (mean + slope * (tt - tc))))


@pytest.mark.parametrize("f_hz", [0.1, 0.5, 1.0, 2.0, 6.0])
def test_steady_sine_reports_the_true_detrended_range(f_hz):
    amp = 2.0
    t = np.arange(0, 10, DT)
    og = s.oscillation_growth(t, amp * np.sin(2 * np.pi * f_hz * t), window_s=1.0)
    assert og.window_t.tolist() == pytest.approx(list(range(10)))
    for k, p in enumerate(og.window_p2p):
        tt = t[k * 1000:(k + 1) * 1000]
        assert p == pytest.approx(_ls_residual_p2p(amp, f_hz, k, k + 1.0, tt), abs=5e-5 * amp)
    if f_hz == 0.1:
        # a 1 s window holds 1/10 period, nearly a straight line: the residual is the curvature,
        # A w^2 T^2 / 8 = 0.099 A at the crest (1 % for the cubic term), far below 2A
        assert og.max_p2p <= amp * (2 * math.pi * f_hz) ** 2 / 8 * 1.01
    elif f_hz == 0.5:
        assert og.max_p2p <= amp  # half a period: the arch sin(pi t) on [0, 1) rises by at most A
    else:
        # whole periods: the least-squares line of sin over n periods has slope -12 A / (w T^2), so the
        # residual sin + 12/(wT^2) (t - T/2) is between 0.95 (n = 1, end points) and 1.17 times 2A
        assert 0.95 * 2 * amp <= og.max_p2p <= 1.17 * 2 * amp


def test_whole_period_inflation_closed_form():
    # 2 Hz in 1 s (n = 2 periods): the least-squares slope is -12A/(wT^2) = -0.955 A/s, so the residual
    # is r = A sin(wt) + b (t - T/2), b = 0.955 A/s. Its last crest: w cos(wt) = -b -> wt = 5 pi/2 + d,
    # sin d = b/w; r = A cos d + b (0.625 + d/w - 0.5) = 1.1223 A; odd about T/2, so p2p = 2.2445 A
    # (12 % more than 2A: removing the line of a whole-period sine adds a ramp)
    w = 4 * math.pi
    b = 12 / w
    d = math.asin(b / w)
    crest = math.cos(d) + b * (0.125 + d / w)
    t = np.arange(0, 2, DT)
    og = s.oscillation_growth(t, np.sin(w * t))
    assert og.window_p2p == pytest.approx([2 * crest] * 2, rel=1e-4)  # sampled vs continuous line


def test_ramp_plus_slow_sine_is_not_inflated():
    # the collinear case: 20 mm/s ramp plus a 5 mm, 0.08 Hz sine. The line fit removes the ramp exactly,
    # so each window's p2p is that of the sine's own detrended residual: at most its curvature,
    # A w^2 T^2 / 8 = 5 * (0.503)^2 / 8 = 0.158 mm (the cubic term is zero where the curvature peaks).
    amp, f = 5.0, 0.08
    w = 2 * math.pi * f
    t = np.arange(0, 20, DT)
    x = 70.0 + 20.0 * t + amp * np.sin(w * t)
    og = s.oscillation_growth(t, x, window_s=1.0)
    for k, p in enumerate(og.window_p2p):
        sel = slice(k * 1000, (k + 1) * 1000)
        tt, xx = t[sel], x[sel]
        direct = np.ptp(xx - np.polyval(np.polyfit(tt - tt.mean(), xx, 1), tt - tt.mean()))
        assert p <= direct * (1 + 1e-9) + 1e-12
        assert p == pytest.approx(_ls_residual_p2p(amp, f, k, k + 1.0, tt), abs=1e-6)
    assert og.max_p2p <= amp * w * w / 8 * 1.001
    assert og.max_p2p >= amp * w * w / 8 * 0.95  # window 3..4 s holds the crest (|sin| = 0.98 at 3.5 s)
    assert og.max_p2p < 0.05 * 2 * amp  # nothing near the 10 mm of 2A is invented


def test_growing_sine_is_detected():
    # A(t) = 1 mm exp(t / 2 s), 2 Hz: window k is exactly exp(k/2) times window 0 (same phase every
    # whole second), so each ratio is exp(0.5) and the growth over windows 0..7 is exp(7/2).
    t = np.arange(0, 8, DT)
    x = np.exp(t / 2.0) * np.sin(4 * np.pi * t)
    og = s.oscillation_growth(t, x)
    assert np.isnan(og.ratio[0])
    assert og.ratio[1:] == pytest.approx([math.exp(0.5)] * 7, rel=1e-9)
    assert og.growth_t_start == 0.0 and og.growth_duration_s == pytest.approx(7.0)
    assert og.growth == pytest.approx(math.exp(og.growth_duration_s / 2.0), rel=1e-9)
    # window 7 spans envelope 33..55 mm: its p2p is at least 2 * 33 * 0.95
    assert og.growth_p2p_end >= 2 * math.exp(3.5) * 0.95 > 10.0
    assert og.growth_p2p_end == og.max_p2p and og.growth_p2p_start == og.window_p2p[0]
    assert s.is_growing(og, factor=2.0, min_duration_s=3.0, min_p2p=10.0)
    # 1000 times smaller: the same growth, but it never reaches 10 mm (p2p <= 2 * 0.055 * 1.17)
    small = s.oscillation_growth(t, x / 1000.0)
    assert small.growth == pytest.approx(og.growth, rel=1e-9)
    assert not s.is_growing(small, 2.0, 3.0, 10.0)


def test_steady_and_decaying_sines_are_not_growing():
    t = np.arange(0, 20, DT)
    steady = s.oscillation_growth(t, 20.0 * np.sin(4 * np.pi * t))
    assert steady.growth == pytest.approx(1.0, abs=1e-9)
    assert steady.ratio[1:] == pytest.approx([1.0] * 19, abs=1e-9)
    assert not s.is_growing(steady, 2.0, 3.0, 10.0)
    decay = s.oscillation_growth(t, 50.0 * np.exp(-t / 2.0) * np.sin(4 * np.pi * t))
    assert decay.ratio[1:] == pytest.approx([math.exp(-0.5)] * 19, rel=1e-9)
    # every window falls by 39 % > 10 %: each run is one window, nothing grows
    assert decay.growth == 1.0 and decay.growth_duration_s == 0.0
    assert not s.is_growing(decay, 2.0, 3.0, 1e-9)


def _stepped(amps_mm):
    """2 Hz sine whose amplitude is constant within each 1 s window: window p2p ratios = amplitude ratios."""
    t = np.arange(0, len(amps_mm), DT)
    return t, np.repeat(amps_mm, 1000) * np.sin(4 * np.pi * t)


def test_short_episode_needs_its_duration():
    # 8, 4, 2 decay (each -50 %), then 1 -> 1.8 -> 3.3 over 2 s, then a drop: growth 3.3 in 2 s
    t, x = _stepped([8.0, 4.0, 2.0, 1.0, 1.8, 3.3, 0.5, 0.5])
    og = s.oscillation_growth(t, 5.0 * x)
    assert og.growth == pytest.approx(3.3, rel=1e-9)
    assert og.growth_t_start == 3.0 and og.growth_duration_s == 2.0
    assert not s.is_growing(og, factor=2.0, min_duration_s=3.0, min_p2p=10.0)
    assert s.is_growing(og, factor=2.0, min_duration_s=2.0, min_p2p=10.0)
    assert not s.is_growing(og, factor=3.5, min_duration_s=2.0, min_p2p=10.0)


def test_a_small_dip_does_not_end_a_growth_episode():
    # 1.5 -> 1.43 is a 4.7 % dip (within 10 %): one run, 3.3 over 4 s; a 20 % dip (1.5 -> 1.2) splits
    # it into runs 1 -> 1.5 and 1.2 -> 2.2 -> 3.3 (2.75 over 2 s)
    t, x = _stepped([1.0, 1.5, 1.43, 2.2, 3.3])
    og = s.oscillation_growth(t, 5.0 * x)
    assert og.growth == pytest.approx(3.3, rel=1e-9) and og.growth_duration_s == 4.0
    assert s.is_growing(og, 2.0, 3.0, 10.0)
    t, x = _stepped([1.0, 1.5, 1.2, 2.2, 3.3])
    og = s.oscillation_growth(t, 5.0 * x)
    assert og.growth == pytest.approx(3.3 / 1.2, rel=1e-9) and og.growth_duration_s == 2.0
    assert og.growth_t_start == 2.0
    assert not s.is_growing(og, 2.0, 3.0, 10.0)


def test_zero_window_breaks_the_ratio():
    t, x = _stepped([0.0, 0.0, 1.0, 2.0])
    og = s.oscillation_growth(t, x)
    assert og.window_p2p[:2].tolist() == [0.0, 0.0]
    assert np.isnan(og.ratio[:3]).all() and og.ratio[3] == pytest.approx(2.0, rel=1e-9)
    assert og.growth == pytest.approx(2.0, rel=1e-9) and og.growth_t_start == 2.0


def test_bad_arguments():
    t = np.arange(0, 2, DT)
    for w in (0.0, -1.0):     # a negative window too (found by make mutate: only 0 was tried)
        with pytest.raises(ValueError, match="window_s"):
            s.oscillation_growth(t, t, window_s=w)
    with pytest.raises(ValueError, match="max_drop"):
        s.oscillation_growth(t, t, max_drop=1.0)
    with pytest.raises(ValueError, match="increase"):
        s.oscillation_growth(t[::-1], t)


def test_a_signal_shorter_than_a_window_is_one_window():
    # found by make mutate: the count's floor of one window was pinned by no test
    t = np.arange(0, 0.5, DT)
    og = s.oscillation_growth(t, np.sin(2 * math.pi * 4.0 * t), window_s=1.0)
    assert og.window_p2p.size == 1 and 2.0 <= og.window_p2p[0] < 2.5   # the detrended 2 periods


def test_a_non_finite_status_names_its_sample():
    with pytest.raises(ValueError, match="at sample 3"):
        s.bit([1.0, 2.0, 3.0, float("nan"), 4.0], 0)
