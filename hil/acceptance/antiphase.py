"""The rear pair's antiphase instability: growth of the error that the commanded motion cannot explain.

Seed 6.2's signature is the rear pair oscillating against each other with growing amplitude. The
measure works on the antiphase tracking error (e2 - e3) / 2 and the antiphase commanded motion
(c2 - c3) / 2, each as raw detrended peak-to-peak in 1 s windows (``signals.oscillation_growth``:
nothing but a straight line is fitted). A window's error is *unexplained* when it exceeds twice
the commanded peak-to-peak of the same window: a delayed or attenuated copy of a motion differs
from it by at most twice its peak-to-peak, so more than that is not lag. The pair is **unstable**
when an unexplained window reaches 10 mm and at least doubles a window 3 s or more before it:
"its 1 s peak-to-peak at least doubles over 3 s or more and reaches at least 10 mm" (issue 8).
A forced loss of tracking (the command asks for more than the pistons can give) is explained by
the command and is not counted; window-to-window dips of a steady limit cycle do not matter.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import signals

WINDOW_S = 1.0
GROWTH_FACTOR, GROWTH_MIN_S, GROWTH_MIN_MM = 2.0, 3.0, 10.0
#: a delayed or attenuated copy of a motion differs from it by at most this times its peak-to-peak
LAG_BOUND = 2.0
#: the frequency is counted over this long from where the error reached 10 mm [s]
FREQ_SPAN_S = 10.0


@dataclass(frozen=True)
class Antiphase:
    """Per-window antiphase error and command [mm], and the verdict (times in s on the input's axis)."""

    window_t: np.ndarray
    error_p2p: np.ndarray
    command_p2p: np.ndarray
    unstable: bool
    from_s: float          # start of the window the growth is measured from (NaN if not unstable)
    from_mm: float
    reach_s: float         # start of the first unexplained window at or above 10 mm that doubles it
    reach_mm: float
    max_mm: float          # largest unexplained window p2p (0 if none)
    freq_hz: float         # frequency of the error over 10 s from reach_s (crossings with hysteresis)

    @property
    def rate_per_s(self) -> float:
        """Initial exponential rate [1/s] of the error p2p (least squares of log p2p over the first 5 windows)."""
        p = np.maximum(np.nan_to_num(self.error_p2p[:5], nan=1e-3), 1e-3)
        return float(np.polyfit(np.arange(p.size) * WINDOW_S, np.log(p), 1)[0]) if p.size > 1 else math.nan


def zero_crossing_frequency(t: np.ndarray, x: np.ndarray, smooth_s: float = 1.0) -> float:
    """Frequency [Hz] of x from its crossings of its centred moving mean (``smooth_s`` [s]), with
    hysteresis: a crossing counts once x has gone a quarter of its half range past the mean, so
    ripple does not count. NaN for fewer than four crossings (two periods) or too few samples."""
    ok = np.isfinite(x)
    t, x = t[ok], x[ok]
    if t.size < 8 or not t[-1] > t[0]:
        return math.nan
    dt = float(np.median(np.diff(t)))
    r = x - signals.moving_average(x, max(int(round(smooth_s / dt)), 1))
    h = 0.25 * 0.5 * float(np.ptp(r))
    if not h > 0:
        return math.nan
    state, times = 0, []
    for i in np.flatnonzero(np.abs(r) > h):
        sign = 1 if r[i] > 0 else -1
        if state and sign != state:
            times.append(t[i])
        state = sign
    # n crossings span n - 1 half periods between the first and the last
    return (len(times) - 1) / (2.0 * (times[-1] - times[0])) if len(times) >= 4 else math.nan


def antiphase(t, e2_mm, e3_mm, c2_mm, c3_mm) -> Antiphase:
    """The antiphase measure of a rear pair: errors e and commanded strokes c [mm] on time t [s]."""
    t = np.asarray(t, dtype=float)
    err = 0.5 * (np.asarray(e2_mm, dtype=float) - np.asarray(e3_mm, dtype=float))
    cmd = 0.5 * (np.asarray(c2_mm, dtype=float) - np.asarray(c3_mm, dtype=float))
    ge = signals.oscillation_growth(t, err, WINDOW_S)
    e, c, wt = ge.window_p2p, signals.oscillation_growth(t, cmd, WINDOW_S).window_p2p, ge.window_t
    unexplained = np.isfinite(e) & np.isfinite(c) & (e > LAG_BOUND * c)
    m = int(math.ceil(GROWTH_MIN_S / WINDOW_S - 1e-9))
    found = None
    for k in np.flatnonzero(unexplained & (np.nan_to_num(e) >= GROWTH_MIN_MM)):
        earlier = e[: k - m + 1] if k - m >= 0 else e[:0]
        if earlier.size and np.isfinite(earlier).any() and np.nanmin(earlier) * GROWTH_FACTOR <= e[k]:
            found = (int(np.nanargmin(earlier)), int(k))
            break
    max_mm = float(np.max(e[unexplained])) if unexplained.any() else 0.0
    if found is None:
        return Antiphase(wt, e, c, False, math.nan, math.nan, math.nan, math.nan, max_mm, math.nan)
    i, k = found
    sel = (t >= wt[k]) & (t < wt[k] + FREQ_SPAN_S)      # from where it reached 10 mm
    return Antiphase(wt, e, c, True, float(wt[i]), float(e[i]), float(wt[k]), float(e[k]), max_mm,
                     zero_crossing_frequency(t[sel], err[sel]))
