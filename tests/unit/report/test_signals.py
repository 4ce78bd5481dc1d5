"""Signal metrics against analytically known answers on synthetic signals."""
from __future__ import annotations

import math

import numpy as np
import pytest

from hil.acceptance import signals as s

DT = 1e-3


def test_tracking_error_of_sine_offset():
    # e = A sin(w t) over whole periods: RMS A/sqrt(2), max A, mean 0,
    # p95 of |A sin| with uniform phase: P(|sin| <= y) = (2/pi) asin(y) -> y = sin(0.95 pi / 2).
    t = np.arange(0, 10, DT)
    a = 0.8
    nominal = 70.0 + 5 * t
    actual = nominal + a * np.sin(2 * np.pi * 2.0 * t)
    st = s.tracking_error(actual, nominal)
    assert st.rms == pytest.approx(a / math.sqrt(2), rel=1e-4)
    assert st.max_abs == pytest.approx(a, rel=1e-5)
    assert st.mean == pytest.approx(0.0, abs=1e-9)
    assert st.p95_abs == pytest.approx(a * math.sin(0.95 * math.pi / 2), rel=1e-3)
    assert st.n == t.size


def test_tracking_error_ignores_nan_and_mask():
    actual = np.array([1.0, np.nan, 3.0, 10.0])
    nominal = np.zeros(4)
    st = s.tracking_error(actual, nominal, mask=[True, True, True, False])
    assert st.n == 2 and st.max_abs == 3.0 and st.rms == pytest.approx(math.sqrt(5.0))
    assert math.isnan(s.tracking_error([np.nan], [0.0]).rms)


def test_first_order_step_settles_at_tau_ln_100():
    tau = 0.3
    t = np.arange(0, 3, DT)
    x = 1 - np.exp(-t / tau)
    # 1 % band around 1: |x - 1| = exp(-t/tau) <= 0.01 -> t = tau ln 100; interpolation error << dt
    assert s.enter_and_stay_time(t, x, 1.0, 0.01) == pytest.approx(tau * math.log(100), abs=DT / 10)
    assert s.first_entry_time(t, x, 1.0, 0.05) == pytest.approx(tau * math.log(20), abs=DT / 10)
    assert s.overshoot_beyond_band(t, x, 1.0, 0.01) == 0.0
    assert s.peak_overshoot(x, 0.0, 1.0) == 0.0


def test_settling_nan_when_it_ends_outside():
    t = np.arange(0, 1, DT)
    assert math.isnan(s.enter_and_stay_time(t, np.zeros_like(t), 1.0, 0.01))
    assert s.enter_and_stay_time(t, np.ones_like(t), 1.0, 0.01) == 0.0


def test_underdamped_overshoot_beyond_band():
    # x = 1 - exp(-z w t)(cos wd t + z/sqrt(1-z^2) sin wd t); peak overshoot exp(-pi z/sqrt(1-z^2))
    z, wn = 0.3, 2 * np.pi
    wd = wn * math.sqrt(1 - z * z)
    t = np.arange(0, 10, DT)
    x = 1 - np.exp(-z * wn * t) * (np.cos(wd * t) + z / math.sqrt(1 - z * z) * np.sin(wd * t))
    mp = math.exp(-math.pi * z / math.sqrt(1 - z * z))
    assert s.peak_overshoot(x, 0.0, 1.0) == pytest.approx(mp, rel=1e-4)
    band = 0.05
    assert s.overshoot_beyond_band(t, x, 1.0, band) == pytest.approx(mp - band, rel=1e-3)
    # downward step mirrored gives the same overshoot
    assert s.peak_overshoot(-x, 0.0, -1.0) == pytest.approx(mp, rel=1e-4)


def test_band_with_array_target_tracks_nominal():
    t = np.arange(0, 2, DT)
    nominal = 10 + 60 * np.clip(t, 0, 1)
    actual = nominal + np.where(t < 0.5, 2.0, 0.5)
    assert s.enter_and_stay_time(t, actual, nominal, 1.0) == pytest.approx(0.5, abs=DT)


@pytest.mark.parametrize("f", [1.7, 4.0, 6.3])
def test_oscillation_amplitude_and_frequency_with_ramp(f):
    t = np.arange(0, 4, DT)
    amp = 0.6
    x = 3.0 + 2.5 * t + amp * np.sin(2 * np.pi * f * t + 0.4)
    o = s.oscillation(t, x)
    assert o.freq_hz == pytest.approx(f, rel=2e-3)
    assert o.amplitude == pytest.approx(amp, rel=5e-3)
    assert o.peak_to_peak == pytest.approx(2 * amp, rel=5e-3)
    assert o.rms == pytest.approx(amp / math.sqrt(2), rel=1e-2)


def test_derivatives_of_sine_exact_gains():
    # v amplitude = A w * D * G and a = A w^2 * D^2 * G^2 with gradient gain D = sin(w dt)/(w dt)
    # and N-point moving-average gain G = sin(N w dt / 2)/(N sin(w dt / 2)); checked away from ends.
    t = np.arange(0, 5, DT)
    amp, w = 0.05, 2 * np.pi * 1.5
    x = amp * np.sin(w * t)
    inner = slice(500, -500)
    v, a = s.derivatives(t, x)
    d = math.sin(w * DT) / (w * DT)
    assert np.max(np.abs(v[inner] - amp * w * d * np.cos(w * t[inner]))) < 1e-9
    assert np.max(np.abs(a[inner] + amp * w * w * d * d * np.sin(w * t[inner]))) < 1e-6
    n = 41
    vs, as_ = s.derivatives(t, x, smooth_s=n * DT)
    g = math.sin(n * w * DT / 2) / (n * math.sin(w * DT / 2))
    assert np.max(np.abs(vs[inner] - amp * w * d * g * np.cos(w * t[inner]))) < 1e-9
    assert np.max(np.abs(as_[inner] + amp * w * w * (d * g) ** 2 * np.sin(w * t[inner]))) < 1e-6


def test_derivatives_of_quantised_parabola():
    # x = a t^2 / 2 quantised to the 0.01 mm encoder: smoothing recovers a within 2 %.
    t = np.arange(0, 1, DT)
    acc = 2.0
    x = np.round(acc * t * t / 2 / 1e-5) * 1e-5
    _, a = s.derivatives(t, x, smooth_s=0.05)
    assert np.max(np.abs(a[100:-100] - acc)) < 0.04
    _, a_raw = s.derivatives(t, x)
    assert np.max(np.abs(a_raw[100:-100] - acc)) > 1.0  # why smoothing exists


def test_moving_average_is_exact_on_lines_including_ends():
    x = 3.0 * np.arange(50) - 7.0
    assert np.allclose(s.moving_average(x, 11), x)


def test_motion_peaks_table_5_1_sine():
    t = np.arange(0, 4, DT)
    amp, w = 0.08, 2.0  # 0.08 m, 0.16 m/s, 0.32 m/s^2 peaks
    p = s.motion_peaks(t, 0.07 + amp * np.sin(w * t), reference=0.07)
    assert p.position == pytest.approx(amp, rel=1e-5)
    assert p.velocity == pytest.approx(amp * w, rel=1e-4)
    assert p.acceleration == pytest.approx(amp * w * w, rel=1e-3)


def test_count_switches_and_bits():
    assert s.count_switches([0, 0, 1, 1, 0, 1]) == 3
    assert s.count_switches(np.array([True] * 5)) == 0
    with pytest.raises(ValueError, match="NaN"):
        s.count_switches([0.0, np.nan])
    spos = np.array([0b0000_0100, 0, 0b1000_0110])  # MC = bit 2, ACK = bit 1, REF = bit 7
    assert s.bit(spos, 2).tolist() == [True, False, True]
    assert s.bit(spos, 7).tolist() == [False, False, True]
    assert s.count_switches(s.bit(spos, 2)) == 2


def test_shape_errors():
    with pytest.raises(ValueError, match="samples"):
        s.enter_and_stay_time([0, 1], [0, 1, 2], 1.0, 0.1)
    with pytest.raises(ValueError, match="band"):
        s.enter_and_stay_time([0, 1], [0, 1], 1.0, -0.1)


# --- found by the full make mutate run ----------------------------------------------------------
def test_first_entry_at_the_first_sample_is_that_samples_time():
    t = np.array([5.0, 5.5, 6.0, 6.5])
    assert s.first_entry_time(t, [70.0, 80.0, 90.0, 70.0], 70.0, 1.0) == 5.0


def test_an_oscillation_at_the_nyquist_frequency_is_measured():
    """Alternating samples: the FFT's last bin, where the fit's sine column all but vanishes."""
    t = np.arange(64) * DT
    x = 3.0 * (-1.0) ** np.arange(64)
    osc = s.oscillation(t, x)
    assert osc.peak_to_peak == pytest.approx(6.0) and osc.freq_hz == pytest.approx(0.5 / DT, rel=0.02)


@pytest.mark.parametrize("amp", [1.0, 0.01])
@pytest.mark.parametrize("off_bins", [0.01, 0.025])
def test_the_frequency_is_refined_between_the_grid_points(amp, off_bins):
    """A sine off the fit's grid (its step is 0.05 of an FFT bin; 0.025 is half a step): the
    parabolic refinement brings the estimate within 0.005 of a bin, whatever the amplitude."""
    n, dt = 1000, DT
    df = 1.0 / (n * dt)
    f = (7.0 + off_bins) * df
    t = np.arange(n) * dt
    osc = s.oscillation(t, amp * np.sin(2 * math.pi * f * t))
    assert abs(osc.freq_hz - f) < 0.005 * df


def test_resampled_motion_ends_at_the_last_sample():
    t = np.array([0.0, 0.013, 0.021, 0.035, 0.04, 0.057, 0.06, 0.071, 0.08, 10.0])
    tt, x, v, a = s.motion_series(t, np.linspace(0.0, 1.0, t.size), resample_s=0.01)
    assert tt[0] == 0.0 and tt[-1] == pytest.approx(10.0) and tt.size == 1001


def test_the_oscillation_of_noise_never_fails_even_with_its_best_fit_at_the_grids_end():
    """Seeded white noise: some signals' best-fitting frequency is the last point of the fit's grid,
    where there is no neighbour to refine with (seeds 7, 114, 164, 171 of these)."""
    t = np.arange(64) * 0.01
    for seed in (7, 114, 164, 171, 0, 1):
        osc = s.oscillation(t, np.random.default_rng(seed).normal(size=64))
        assert math.isfinite(osc.freq_hz) and osc.peak_to_peak > 0, seed


def test_the_oscillation_window_ends_at_t_to():
    """2 Hz until 4 s, 7 Hz after: over [0, 4] s the frequency is 2 Hz."""
    t = np.arange(0.0, 8.0, DT)
    x = np.where(t <= 4.0, np.sin(2 * math.pi * 2.0 * t), np.sin(2 * math.pi * 7.0 * t))
    assert s.oscillation(t, x, t_to=4.0).freq_hz == pytest.approx(2.0, abs=0.05)
    assert s.oscillation(t, x, t_from=4.5).freq_hz == pytest.approx(7.0, abs=0.05)


def test_a_resampled_grid_ends_at_the_grid_point_nearest_the_last_sample():
    t = np.array([0.0, 3.0, 6.0, 10.15])
    assert s.motion_series(t, t, resample_s=0.25)[0][-1] == pytest.approx(10.25)   # 0.10 past, nearer
    t[-1] = 10.1
    assert s.motion_series(t, t, resample_s=0.25)[0][-1] == pytest.approx(10.0)    # 0.15 past 10.0
