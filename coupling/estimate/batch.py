"""The batch's drying end as an extreme value (docs/model.md §6, docs/outputs.md §2).

A batch of ``N`` beads is dry when its slowest bead is. Two routes estimate that time from the
per-bead times of ``R`` replicates of ``M`` beads each:

* ``M == N`` (each replicate simulates one batch): the replicate's value is the maximum of its
  beads' times, ``t_max,r = max_i t_i``.
* ``M > N`` (an enlarged ensemble resolves the per-bead distribution ``F``): the replicate's
  value is the expected maximum of ``N`` independent draws from its empirical distribution,

      E[max] = ∫ t d(F(t)^N) = sum_k t_(k) [(k/M)^N - ((k-1)/M)^N]

  over the sorted times ``t_(1) <= ... <= t_(M)``. It takes the beads as independent, which
  they are not quite (a batch shares its bed).

A bead that never reached its limit (``NaN``) leaves the replicate's value undefined: the end is
not reached within the run (``None``, with the count of wet beads). The estimate is the mean over
replicates with a 95 % Student-t confidence interval ``mean ± t_{0.975, R-1} s / sqrt(R)``; with
one replicate there is no interval (``None``).
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd
from scipy import stats

METHOD_MAX = "max over each simulated batch"
METHOD_EXPECTED_MAX = (
    "expected maximum of N draws from the per-bead distribution, beads taken as independent"
)
CONFIDENCE = 0.95


def expected_maximum(times_s: np.ndarray, n: int) -> float:
    """Expected maximum of ``n`` i.i.d. draws from the empirical distribution of ``times_s``.

    ``E[max] = sum_k t_(k) [(k/M)^n - ((k-1)/M)^n]`` (docs/model.md §6); ``n = 1`` gives the mean.
    ``NaN`` in ``times_s`` (a bead never dry) gives ``NaN``.
    """
    t = np.sort(np.asarray(times_s, dtype=float))
    M = t.size
    if M == 0 or n < 1:
        raise ValueError("expected_maximum needs at least one time and n >= 1")
    if np.isnan(t).any():
        return math.nan
    k = np.arange(M + 1, dtype=float) / M
    weights = np.diff(k**n)  # telescopes to 1
    return float(np.dot(t, weights))


def mean_confidence_interval(values: np.ndarray, confidence: float = CONFIDENCE):
    """Mean, its standard error and the Student-t interval ``mean ± t_{(1+c)/2, R-1} s/sqrt(R)``.

    Returns ``(mean, sem, (low, high))``; ``sem`` and the interval are ``None`` for one value.
    """
    v = np.asarray(values, dtype=float)
    mean = float(v.mean())
    if v.size < 2:
        return mean, None, None
    sem = float(v.std(ddof=1) / math.sqrt(v.size))
    half = float(stats.t.ppf(0.5 + confidence / 2.0, v.size - 1)) * sem
    return mean, sem, (mean - half, mean + half)


def _replicate_groups(beads: pd.DataFrame, column: str):
    if "replicate" in beads:
        for r, g in beads.groupby("replicate", sort=True):
            yield int(r), np.asarray(g[column], dtype=float)
    else:
        yield 0, np.asarray(beads[column], dtype=float)


def batch_end(beads: pd.DataFrame, batch_size: int, column: str = "drying_time_s") -> dict:
    """The batch's end time from per-bead times (docs/model.md §6), with its 95 % interval.

    Parameters
    ----------
    beads
        Per-bead table: ``column`` (time [s], ``NaN`` when never reached) and, with several
        replicates, ``replicate``.
    batch_size
        ``N`` = ``beads.count``, the beads of one batch.
    column
        ``"drying_time_s"`` for the drying end, ``"primary_time_s"`` for the primary drying end.

    Returns
    -------
    dict
        ``estimate_s`` (mean over replicates, ``None`` if any replicate is not complete),
        ``ci_s`` (``[low, high]``, ``None`` with one replicate or no estimate), ``sem_s``,
        ``per_replicate_s`` (``None`` entries for incomplete replicates), ``method``,
        ``replicates``, ``beads_per_replicate``, ``batch_beads``, ``wet_beads`` (beads never
        reached, all replicates), ``wet_replicates``, and ``note`` (why something is ``None``,
        else ``None``).

    Raises
    ------
    ValueError
        If a replicate holds fewer beads than a batch, or replicates differ in size.
    """
    N = int(batch_size)
    groups = list(_replicate_groups(beads, column))
    sizes = {g.size for _, g in groups}
    if len(sizes) != 1:
        raise ValueError(f"replicates differ in size: {sorted(sizes)}")
    M = sizes.pop()
    if M < N:
        raise ValueError(f"a replicate of {M} beads cannot represent a batch of {N}")
    method = METHOD_MAX if M == N else METHOD_EXPECTED_MAX
    per: list[float | None] = []
    wet = 0
    for _, g in groups:
        n_wet = int(np.isnan(g).sum())
        wet += n_wet
        if n_wet:
            per.append(None)
        else:
            per.append(float(g.max()) if M == N else expected_maximum(g, N))
    wet_reps = sum(p is None for p in per)
    out = {"estimate_s": None, "ci_s": None, "sem_s": None, "per_replicate_s": per,
           "method": method, "replicates": len(groups), "beads_per_replicate": M,
           "batch_beads": N, "wet_beads": wet, "wet_replicates": wet_reps, "note": None}
    if wet_reps:
        out["note"] = (f"not reached within the run: {wet} of {M * len(groups)} beads "
                       f"(in {wet_reps} of {len(groups)} replicates) never reached it")
        return out
    mean, sem, ci = mean_confidence_interval(np.array(per))
    out["estimate_s"], out["sem_s"] = mean, sem
    out["ci_s"] = None if ci is None else [ci[0], ci[1]]
    if ci is None:
        out["note"] = "one replicate: no confidence interval"
    return out


def drying_time_quantiles(beads: pd.DataFrame, column: str = "drying_time_s") -> dict:
    """``p50, p90, p99, max`` of the per-bead times over all simulated beads [s].

    A bead never dry counts as ``+inf``; the quantile is numpy's default ("linear", Hyndman
    and Fan type 7: position ``h = (n-1) p`` between order statistics ``x_(floor h)`` and
    ``x_(ceil h)``), and ``None`` when it involves a bead still wet (so ``max`` is ``None`` as
    soon as one bead is wet).
    """
    x = np.asarray(beads[column], dtype=float)
    x = np.sort(np.where(np.isnan(x), np.inf, x))
    out: dict[str, float | None] = {}
    for name, p in (("p50", 0.5), ("p90", 0.9), ("p99", 0.99), ("max", 1.0)):
        if x.size == 0:
            out[name] = None
            continue
        h = (x.size - 1) * p
        lo, hi = int(math.floor(h)), int(math.ceil(h))
        frac = h - lo
        if not np.isfinite(x[lo]) or (frac > 0.0 and not np.isfinite(x[hi])):
            out[name] = None
        else:
            out[name] = float(x[lo] + frac * (x[hi] - x[lo])) if frac > 0.0 else float(x[lo])
    return out
