"""The rear-pair instability measure (hil.acceptance.antiphase) on signals built by hand."""
from __future__ import annotations

import math

import numpy as np
import pytest

from hil.acceptance.antiphase import antiphase, zero_crossing_frequency

DT = 0.002
T = np.arange(0.0, 12.0, DT)


def _pair(error_mm: np.ndarray, command_mm: np.ndarray):
    """e2, e3, c2, c3 whose antiphase halves are error_mm and command_mm (in-phase parts added)."""
    common = 5.0 * np.sin(2 * math.pi * 0.3 * T)      # in-phase motion must not count
    return common + error_mm, common - error_mm, 70 + common + command_mm, 70 + common - command_mm


def test_growing_oscillation_with_no_commanded_antiphase_is_unstable():
    amp = 0.25 * np.exp(T / 2.0)                        # 0.5 mm p2p -> 16 mm p2p by 7 s
    err = np.minimum(amp, 8.0) * np.sin(2 * math.pi * 1.2 * T)
    r = antiphase(T, *_pair(err, np.zeros_like(T)))
    assert r.unstable
    assert r.reach_mm >= 10.0 and r.reach_mm >= 2.0 * r.from_mm
    assert r.reach_s - r.from_s >= 3.0
    # 2 A e^(t/2) first reaches 10 mm p2p at t = 2 ln(20) = 6.0 s (window starts at whole seconds)
    assert 5.0 <= r.reach_s <= 7.0, r.reach_s
    assert r.freq_hz == pytest.approx(1.2, abs=0.06)


def test_steady_oscillation_does_not_grow():
    err = 6.0 * np.sin(2 * math.pi * 1.2 * T)           # 12 mm p2p from the start
    r = antiphase(T, *_pair(err, np.zeros_like(T)))
    # a whole-ish number of periods per window reads up to 2.34 A once the line is removed (docs/report.md)
    assert not r.unstable and 11.5 <= r.max_mm <= 2.34 * 6.0


def test_forced_loss_of_tracking_is_explained_by_the_command():
    """A stable tracker whose antiphase command ramps up: the error grows 0 -> 12 mm p2p, but never
    beyond twice the commanded antiphase motion of its window, so it is not an instability."""
    ramp = np.minimum(T / 8.0, 1.0)
    cmd = 10.0 * ramp * np.sin(2 * math.pi * 1.2 * T)
    err = 0.6 * cmd                                      # lag/attenuation-sized error
    r = antiphase(T, *_pair(err, cmd))
    assert not r.unstable and r.max_mm == 0.0
    r_free = antiphase(T, *_pair(err, np.zeros_like(T)))   # the same error with no command is unstable
    assert r_free.unstable


def test_nan_where_setpoints_were_not_live():
    amp = 0.25 * np.exp(T / 2.0)
    err = np.minimum(amp, 8.0) * np.sin(2 * math.pi * 1.2 * T)
    err[T > 9.0] = np.nan
    r = antiphase(T, *_pair(err, np.zeros_like(T)))
    assert r.unstable and np.isnan(r.error_p2p[-1])


def test_zero_crossing_frequency_ignores_ripple():
    x = np.sin(2 * math.pi * 1.2 * T) + 0.15 * np.sin(2 * math.pi * 23.0 * T)
    assert zero_crossing_frequency(T, x) == pytest.approx(1.2, abs=0.05)
    slow = np.sin(2 * math.pi * 1.2 * T[:500])                       # 1 s: 1.2 periods, under two
    assert math.isnan(zero_crossing_frequency(T[:500], slow))
