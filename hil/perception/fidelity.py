"""The one fidelity measure: the vehicle's sensed motion against the simulator's, per channel (RMSE,
correlation, lag of the best cross-correlation, false cues) and as a headline (``headline``).

Sensed motion is the vestibular models' output (Tables 4-1, 4-2, bilinear at 10 ms), thresholded.
W = sqrt(mean over the platform's channels of (RMSE_c / threshold_c)^2), over the channels the
platform can move (3dof fx fy fz wx wy; 2dof fx fz wy); W6 is the same over all six channels.

The headline reads W against the limit: eta = (W_rest^2 - W^2) / (W_rest^2 - W_bound^2), the share
of the sensed error a platform at rest leaves that the mode removes, of what any mode could remove
(W_bound: hil.cueing.physical_limit's lower bound; without it, W_bound = 0 and eta says so:
``eta_against`` "rest"). The score a tuner minimises is 1 - eta (0: the limit reached, 1: no better
than rest). False cues are a judged budget beside it, not in W: the false-cue share, the time the
simulator's sensed cue points against the vehicle's summed over the platform's channels, over the
lap's time on those channels, at most FALSE_CUE_BUDGET.
`hil fidelity`, `hil lap`, `hil tune`, the mpc comparison and campaigns all score with ``headline``.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np

from hil.perception.vestibular import CANAL_THRESHOLD_RADPS, OTO_THRESHOLD_MPS2, Vestibular
from hil.telemetry.stream import DT_S, G_MPS2

CHANNELS = (("fx", "m/s^2"), ("fy", "m/s^2"), ("fz", "m/s^2"), ("wx", "rad/s"), ("wy", "rad/s"), ("wz", "rad/s"))
#: perception threshold of each channel (seed Tables 4-1, 4-2): a cue inside it is sensed as 0
THRESHOLDS = dict(zip((c for c, _ in CHANNELS), (*OTO_THRESHOLD_MPS2, *CANAL_THRESHOLD_RADPS)))
#: the channels each platform can move (no yaw; the partial 2-DOF has no roll)
METRIC_CHANNELS = {"3dof": ("fx", "fy", "fz", "wx", "wy"), "2dof": ("fx", "fz", "wy")}
ALL_CHANNELS = tuple(c for c, _ in CHANNELS)
#: the lag of the best cross-correlation is searched within +-LAG_SEARCH_S
LAG_SEARCH_S = 2.0
#: the false-cue share a mode may have (a chosen value, README "Reconstructions": wrong-way cues in at
#: most one in twenty moments, pooled over the platform's channels; on DR2 3-DOF the tuned classical
#: has 2.9 %, mpc held 7.3 %)
FALSE_CUE_BUDGET = 0.05


def sense(f_mps2: np.ndarray, omega_radps: np.ndarray) -> np.ndarray:
    """Sensed motion (N, 6), thresholded: otoliths on specific force (N,3), canals on angular velocity (N,3)."""
    vest = Vestibular(DT_S)
    return np.column_stack([vest.sense_force(f_mps2), vest.sense_rotation(omega_radps)])


def rmse(veh: np.ndarray, sim: np.ndarray) -> float:
    """The RMS of veh - sim."""
    return float(np.sqrt(np.mean((veh - sim) ** 2)))


def scores(veh: np.ndarray, sim: np.ndarray, veh_raw: np.ndarray) -> dict:
    """RMSE, correlation and false cues (sim sensed nonzero, sign opposite to the vehicle's) of one channel."""
    rmse_ = rmse(veh, sim)
    corr = float(np.corrcoef(veh, sim)[0, 1]) if np.std(veh) > 0 and np.std(sim) > 0 else 0.0
    false = (sim != 0.0) & (np.sign(sim) == -np.sign(veh_raw)) & (veh_raw != 0.0)
    episodes = int(np.count_nonzero(np.diff(false.astype(int)) == 1) + int(false[0])) if len(false) else 0
    return {"rmse": rmse_, "corr": corr, "lag_s": best_lag(veh, sim), "false_cues": episodes,
            "false_cue_s": float(false.sum() * DT_S), "sensed_s": float(np.count_nonzero(sim) * DT_S)}


def best_lag(veh: np.ndarray, sim: np.ndarray) -> float:
    """The lag [s] (+: the simulator behind the vehicle) within +-LAG_SEARCH_S (at most a quarter of
    the samples, so every overlap is three quarters of the lap) at which their correlation (each
    mean-removed, over the overlap) is largest; NaN where either is constant or where the largest
    is at the edge of the search (no peak within it)."""
    veh, sim = np.asarray(veh, float), np.asarray(sim, float)
    n = len(veh)
    m = min(int(round(LAG_SEARCH_S / DT_S)), n // 4)
    if m < 1 or np.ptp(veh) == 0 or np.ptp(sim) == 0:
        return float("nan")
    a, b = veh - veh.mean(), sim - sim.mean()
    size = 1 << int(np.ceil(np.log2(2 * n)))
    full = np.fft.irfft(np.conj(np.fft.rfft(a, size)) * np.fft.rfft(b, size), size)   # full[k] = sum a[i] b[i+k]
    lags = np.arange(-m, m + 1)
    cross = full[lags % size]
    ca, cb = np.concatenate([[0.0], np.cumsum(a * a)]), np.concatenate([[0.0], np.cumsum(b * b)])
    # the overlap of a[i] with b[i+k]: a[0:n-k], b[k:n] for k >= 0; a[-k:n], b[0:n+k] for k < 0
    ea = np.where(lags >= 0, ca[n - np.maximum(lags, 0)], ca[n] - ca[np.maximum(-lags, 0)])
    eb = np.where(lags >= 0, cb[n] - cb[np.maximum(lags, 0)], cb[n + np.minimum(lags, 0)])
    den = np.sqrt(ea * eb)
    corr = np.where(den > 0, cross / np.where(den > 0, den, 1.0), -np.inf)
    at = int(lags[int(np.argmax(corr))])
    return float("nan") if abs(at) == m else float(at * DT_S)


def weighted_rmse(channel_scores: dict, channels) -> float:
    """sqrt(mean over channels of (RMSE / perception threshold)^2): RMSE in threshold units."""
    return float(np.sqrt(np.mean([(channel_scores[c]["rmse"] / THRESHOLDS[c]) ** 2 for c in channels])))


def removed_share(w: float, w_rest: float, w_bound: float) -> float:
    """eta (issue 22 item 2): the share of the sensed error a platform at rest leaves that a mode
    removes, of what the physical limit says any mode could remove: (W_rest^2 - W^2) / (W_rest^2 -
    W_bound^2), W_bound the lower bound of hil.cueing.physical_limit (NaN when nothing is removable)."""
    room = w_rest ** 2 - w_bound ** 2
    return float((w_rest ** 2 - w ** 2) / room) if room > 1e-12 * max(w_rest ** 2, 1.0) else float("nan")


@lru_cache(maxsize=8)
def resting_sensed(n: int) -> np.ndarray:
    """Sensed motion (n, 6) of a platform that does not move: gravity alone on z (Tables 4-1, 4-2);
    the same for every lap of n samples, so kept (read-only) for the tuner's trials."""
    out = sense(np.tile([0.0, 0.0, G_MPS2], (n, 1)), np.zeros((n, 3)))
    out.setflags(write=False)
    return out


def against(h: dict, w_bound: float | None) -> dict:
    """``headline``'s ``h`` read against ``w_bound`` (None: a platform at rest): W_bound, eta, what it
    is against and the score, the rest of ``h`` as it is (W, the channels, the false cues)."""
    eta = removed_share(h["w"], h["w_rest"], 0.0 if w_bound is None else w_bound)
    return {**h, "w_bound": w_bound, "eta": eta, "score": 1.0 - eta,
            "eta_against": "rest" if w_bound is None else "bound" if np.isfinite(w_bound) else
            "bound (not converged: NaN)"}


def headline(veh: np.ndarray, sim: np.ndarray, platform: str, w_bound: float | None = None,
             budget: float = FALSE_CUE_BUDGET) -> dict:
    """The one fidelity measure of sensed simulator ``sim`` against sensed vehicle ``veh`` (N, 6) on
    ``platform`` (module docstring): ``channels`` (channel_scores), ``w``, ``w6``, ``w_rest``,
    ``w_bound`` (None: not known), ``eta`` and what it is against, ``score`` = 1 - eta (NaN where a
    resting platform matches the vehicle: nothing to cue), the false cues (episodes, share) and
    whether the share is within ``budget``."""
    ch = channel_scores(veh, sim)
    channels = METRIC_CHANNELS[platform]
    rest = resting_sensed(len(veh))
    index = {c: i for i, c in enumerate(ALL_CHANNELS)}
    w_rest = weighted_rmse({c: {"rmse": rmse(veh[:, index[c]], rest[:, index[c]])} for c in channels}, channels)
    lap_s = len(veh) * DT_S * len(channels)
    share = sum(ch[c]["false_cue_s"] for c in channels) / lap_s if lap_s > 0 else 0.0
    return against({"channels": ch, "w": weighted_rmse(ch, channels), "w6": weighted_rmse(ch, ALL_CHANNELS),
                    "w_rest": w_rest, "false_cues": int(sum(ch[c]["false_cues"] for c in channels)),
                    "false_cue_share": float(share), "false_cue_budget": budget,
                    "false_cues_within_budget": bool(share <= budget)}, w_bound)


def channel_scores(veh: np.ndarray, sim: np.ndarray) -> dict:
    """``scores`` of each of the six channels (CHANNELS order) of sensed vehicle and simulator motion (N, 6)."""
    return {c: scores(veh[:, i], sim[:, i], veh[:, i]) for i, c in enumerate(ALL_CHANNELS)}
