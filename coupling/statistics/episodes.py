"""The steps of the contact samples' reduction (`coupling.statistics.calibration`, whose module
docstring gives the definitions): runs and bridging, wall episodes and gaps, bead-bead contact
lifetimes, batch-means errors, the exposure variance rate, and one wall's `EpisodeStatistics`;
shared by the whole bed's statistics and those of each size class
(`coupling.statistics.by_size`)."""
from __future__ import annotations

import math

import numpy as np

from reduced.bead_blocks import by_bead_blocks
from reduced.statistics_record import EpisodeStatistics

#: At most this many bead-bead radius samples are stored (evenly thinned).
MAX_PAIR_RADIUS_SAMPLES = 20000


# ------------------------------------------------------------------ runs and episodes
def runs(flag: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Start and end (exclusive) indices of the runs of True in a 1-D boolean series."""
    d = np.diff(np.concatenate(([0], flag.astype(np.int8), [0])))
    return np.flatnonzero(d == 1), np.flatnonzero(d == -1)


def bridge(flag: np.ndarray, nmax: int) -> np.ndarray:
    """Close the gaps of at most `nmax` samples between two runs of True (1-D)."""
    out = flag.copy()
    if nmax <= 0:
        return out
    starts, ends = runs(flag)
    for e, s in zip(ends[:-1], starts[1:]):
        if s - e <= nmax:
            out[e:s] = True
    return out


def extract_episodes(a: np.ndarray, dt: float, nbridge: int) -> dict:
    """Episodes and gaps of every bead from its sampled contact radius.

    Parameters
    ----------
    a : (n_frames, n_beads) raw contact radius [m], 0 off contact
    dt : sampling interval [s]
    nbridge : gaps of at most this many samples are bridged

    Returns
    -------
    dict with ``episode_s``, ``episode_a_m`` (time mean of the raw `a` over each complete bridged
    episode), ``gap_s``, ``episode_start`` (frame of each episode's start), ``gap_start``,
    ``censored`` (episodes cut by the window).
    """
    T = a.shape[0]
    dur, mean_a, start, gap, gap_start = [], [], [], [], []
    censored = 0
    csum = np.vstack([np.zeros((1, a.shape[1])), np.cumsum(a, axis=0)])
    for i in range(a.shape[1]):
        f = bridge(a[:, i] > 0.0, nbridge)
        s, e = runs(f)
        for s0, e0 in zip(s, e):
            if s0 > 0 and e0 < T:
                dur.append((e0 - s0) * dt)
                mean_a.append((csum[e0, i] - csum[s0, i]) / (e0 - s0))
                start.append(s0)
            else:
                censored += 1
        for e0, s1 in zip(e[:-1], s[1:]):
            gap.append((s1 - e0) * dt)
            gap_start.append(e0)
    return {
        "episode_s": np.asarray(dur, float), "episode_a_m": np.asarray(mean_a, float),
        "episode_start": np.asarray(start, np.int64), "gap_s": np.asarray(gap, float),
        "gap_start": np.asarray(gap_start, np.int64), "censored": censored,
    }


def pair_lifetimes(frame, i, j, n_beads: int, n_frames: int, dt: float, nbridge: int):
    """Lifetimes [s] of complete bead-bead contacts and the frame each one started.

    A pair's contact is a run of frames where it is sampled in contact, gaps of at most
    `nbridge` frames bridged; runs touching the window's first or last frame are censored.
    Taken a block of beads at a time (`reduced.bead_blocks`): (lifetimes, starts, censored).
    """
    return by_bead_blocks(
        lambda i, j, f: _pair_lifetimes(f, i, j, n_beads, n_frames, dt, nbridge),
        i, j, frame, n_beads=n_beads)


def _pair_lifetimes(frame, i, j, n_beads: int, n_frames: int, dt: float, nbridge: int):
    key = np.minimum(i, j).astype(np.int64) * n_beads + np.maximum(i, j)
    order = np.lexsort((frame, key))
    k, f = key[order], np.asarray(frame, np.int64)[order]
    if k.size == 0:
        return np.zeros(0), np.zeros(0, np.int64), 0
    new = np.ones(k.size, bool)
    new[1:] = (k[1:] != k[:-1]) | (f[1:] - f[:-1] > nbridge + 1)
    first = np.flatnonzero(new)
    last = np.concatenate((first[1:] - 1, [k.size - 1]))
    f0, f1 = f[first], f[last]
    complete = (f0 > 0) & (f1 < n_frames - 1)
    return (f1 - f0 + 1)[complete] * dt, f0[complete], int((~complete).sum())


# ------------------------------------------------------------------ summaries
def force_percentiles(F: np.ndarray) -> dict[str, float]:
    """p10, p50, p90 and mean of per-contact normal forces [N] (NaN when none)."""
    F = np.asarray(F, float)
    if F.size == 0:
        return {"p10": math.nan, "p50": math.nan, "p90": math.nan, "mean": math.nan}
    p10, p50, p90 = np.percentile(F, [10, 50, 90])
    return {"p10": float(p10), "p50": float(p50), "p90": float(p90), "mean": float(F.mean())}


def batch_se(values: np.ndarray) -> float:
    """Standard error of the mean of batch means: std(ddof=1)/sqrt(B), NaN with < 2 finite."""
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    return float(v.std(ddof=1) / math.sqrt(v.size)) if v.size >= 2 else math.nan


def batch_edges(n_frames: int, n_batches: int) -> np.ndarray:
    """Frame indices cutting `n_frames` into `n_batches` contiguous sub-windows."""
    return np.linspace(0, n_frames, n_batches + 1).round().astype(int)


def mean_or_nan(x) -> float:
    x = np.asarray(x, float)
    return float(x.mean()) if x.size else math.nan


def exposure_variance_rate(a: np.ndarray, dt: float, lag_fraction: float = 1.0 / 3.0):
    """Var[int a dt over a lag] / lag across beads and start times [m^2 s], at the lag
    `lag_fraction` of the window (long enough that successive wall passes, whose lengths are
    anti-correlated in a rolling bed, average out). Returns (rate, lag_s); (None, None) when the
    window is too short."""
    n = a.shape[0]
    L = int(n * lag_fraction)
    if L < 2 or n - L < 2:
        return None, None
    C = np.vstack([np.zeros((1, a.shape[1])), np.cumsum(a, axis=0) * dt])
    inc = C[L:] - C[:-L]
    return float(inc.var() / (L * dt)), L * dt


def wall_statistics(a, F, dt, nbridge, edges, errors, name):
    """EpisodeStatistics of one wall kind plus its batch-means errors into `errors`."""
    touch = a > 0.0
    ep = extract_episodes(a, dt, nbridge)
    frac = float(touch.mean())
    mean_a = float(a[touch].mean()) if touch.any() else math.nan
    per = {"contact_fraction": [], "mean_a_m": [], "force_mean_N": [], "episode_mean_s": [],
           "gap_mean_s": []}
    for lo, hi in zip(edges[:-1], edges[1:]):
        t = touch[lo:hi]
        per["contact_fraction"].append(t.mean())
        per["mean_a_m"].append(a[lo:hi][t].mean() if t.any() else math.nan)
        per["force_mean_N"].append(F[lo:hi][t].astype(float).mean() if t.any() else math.nan)
        m = (ep["episode_start"] >= lo) & (ep["episode_start"] < hi)
        per["episode_mean_s"].append(mean_or_nan(ep["episode_s"][m]))
        g = (ep["gap_start"] >= lo) & (ep["gap_start"] < hi)
        per["gap_mean_s"].append(mean_or_nan(ep["gap_s"][g]))
    for k, v in per.items():
        errors[f"{name}.{k}"] = batch_se(v)
    v, lag = exposure_variance_rate(a, dt)
    stats = EpisodeStatistics(
        episode_s=ep["episode_s"], episode_a_m=ep["episode_a_m"], gap_s=ep["gap_s"],
        contact_fraction=frac, mean_a_m=mean_a, force_percentiles_N=force_percentiles(F[touch]),
        exposure_variance_rate=v, exposure_lag_s=lag)
    return stats, ep["censored"]
