"""Contact statistics per size class of a polydisperse bed, and its radial segregation
(docs/model.md §11).

Classes (`class_bounds`): a table's sizes are its classes; a normal or lognormal batch is cut
into `QUANTILE_CLASSES` classes of equal bead numbers at the drawn batch's quantiles (fewer when
the batch is small, so that each class keeps at least `MIN_CLASS_BEADS` beads). A class's
statistics are those of the whole bed (`coupling.statistics.calibration`) restricted to its
beads: their wall episodes and gaps, wall-contact fraction, mean wall radius and exposure
variance rate, and their bead-bead contacts (each contact counted once for each of its beads
in the class: the coordination number of a class is its beads' contacts per bead), with
batch-means errors over the same sub-windows. "Small" beads for the segregation index are the
classes whose cumulative number fraction does not pass one half (at least the smallest class).
"""
from __future__ import annotations

import math

import numpy as np

from coupling.statistics.episodes import (MAX_PAIR_RADIUS_SAMPLES, batch_se, force_percentiles,
                                          mean_or_nan, pair_lifetimes, wall_statistics)
from reduced.statistics_record import PairStatistics, SizeClass, SizeClasses, class_index

#: quantile classes of a normal or lognormal batch (quartiles by number)
QUANTILE_CLASSES = 4
#: the fewest beads a quantile class keeps
MIN_CLASS_BEADS = 25


def class_bounds(distribution, diameters) -> tuple[np.ndarray, str]:
    """(interior class edges [m], rule) of a batch's drawn `diameters` (module docstring)."""
    d = np.sort(np.asarray(diameters, float))
    if distribution.kind == "table":
        sizes = np.sort(np.asarray(distribution.sizes, float))
        return 0.5 * (sizes[1:] + sizes[:-1]), "the table's sizes"
    n = max(1, min(QUANTILE_CLASSES, d.size // MIN_CLASS_BEADS))
    if n == 1 or d[0] == d[-1]:
        return np.zeros(0), "one class (too few beads or one size)"
    # edges halfway between the neighbours at each quantile: every bead on one side
    k = (np.arange(1, n) * d.size) // n
    return 0.5 * (d[k - 1] + d[k]), f"{n} quantile classes of equal bead numbers"


def small_classes(counts: np.ndarray) -> np.ndarray:
    """The classes counted as small for the segregation index (module docstring)."""
    cum = np.cumsum(counts) / max(1, counts.sum())
    small = cum <= 0.5 + 1e-12
    small[0] = True
    return small


def _pair_statistics(frame, a, F, life, n_class, n_frames, edges, errors, prefix):
    """PairStatistics of the contacts of a class's beads (`frame`, `a`, `F`: one entry per
    contact and class bead in it), batch-means errors into `errors`."""
    z = np.bincount(frame, minlength=n_frames) / max(1, n_class)
    per = {"coordination_number": [], "mean_a_m": []}
    for lo, hi in zip(edges[:-1], edges[1:]):
        m = (frame >= lo) & (frame < hi)
        per["coordination_number"].append(z[lo:hi].mean())
        per["mean_a_m"].append(mean_or_nan(a[m]))
    for k, v in per.items():
        errors[f"{prefix}.{k}"] = batch_se(v)
    thin = max(1, int(math.ceil(a.size / MAX_PAIR_RADIUS_SAMPLES)))
    return PairStatistics(coordination_number=float(z.mean()), mean_a_m=mean_or_nan(a),
                          a_m=a[::thin].copy(), lifetime_s=life,
                          force_percentiles_N=force_percentiles(F))


def size_classes(samples, a_wall, a_cap, a_pair, diameters, bounds, rule: str, *, dt: float,
                 nbridge: int, edges, caps: bool, core_series=None) -> SizeClasses:
    """The `SizeClasses` record of a calibration window (module docstring).

    Parameters
    ----------
    samples : the window's `dem.observers.ContactSamples`
    a_wall, a_cap : (n_frames, n_beads) Hertz radii on the cylinder and the caps [m]
    a_pair : (n_pairs,) radii of the sampled bead-bead contacts [m]
    diameters : (n_beads,) each bead's diameter [m]
    bounds, rule : `class_bounds`
    edges : frame edges of the batch-means sub-windows
    core_series : (n_frames,) the core's small-bead fraction per frame (`dem.segregation`)
    """
    from dem.segregation import CORE_FRACTION, segregation_index

    d = np.asarray(diameters, float)
    cls = class_index(bounds, d)
    n_cls = bounds.size + 1
    ci, cj = cls[samples.pair_i], cls[samples.pair_j]
    out = []
    for c in range(n_cls):
        mask = cls == c
        errors: dict[str, float] = {}
        wall, _ = wall_statistics(a_wall[:, mask], samples.wall_F[:, mask], dt, nbridge,
                                   edges, errors, "wall")
        cap = None
        if caps:
            cap, _ = wall_statistics(a_cap[:, mask], samples.cap_F[:, mask], dt, nbridge,
                                      edges, errors, "caps")
        on_i, on_j = ci == c, cj == c
        either = on_i | on_j
        life = pair_lifetimes(samples.pair_frame[either], samples.pair_i[either],
                              samples.pair_j[either], samples.n_beads, samples.n_frames, dt,
                              nbridge)[0]
        pairs = _pair_statistics(
            np.concatenate([samples.pair_frame[on_i], samples.pair_frame[on_j]]),
            np.concatenate([a_pair[on_i], a_pair[on_j]]),
            np.concatenate([samples.pair_F[on_i], samples.pair_F[on_j]]),
            life, int(mask.sum()), samples.n_frames, edges, errors, "pairs")
        dc = d[mask]
        out.append(SizeClass(float(dc.min()), float(dc.max()), float(dc.mean()),
                             int(mask.sum()), wall, cap, pairs, errors))
    counts = np.bincount(cls, minlength=n_cls)
    small = small_classes(counts)
    x_bed = float(small[cls].mean())
    seg = {"definition": "I = (x_core - x_bed) / (1 - x_bed): x the number fraction of small "
                         f"beads, the core the {CORE_FRACTION:g} of the beads nearest the "
                         "bed's centroid in the drum's cross-section; 0 mixed, 1 a core of "
                         "small beads only (docs/model.md §11)",
           "small_classes": [int(c) for c in np.flatnonzero(small)],
           "small_fraction_bed": x_bed, "core_fraction": CORE_FRACTION,
           "index": None, "index_se": None, "small_fraction_core": None}
    if core_series is not None and len(core_series):
        x_core = np.asarray(core_series, float)
        idx = segregation_index(x_core, x_bed)
        seg.update(index=float(np.mean(idx)), small_fraction_core=float(x_core.mean()),
                   index_se=batch_se([idx[lo:hi].mean() for lo, hi in
                                      zip(edges[:-1], edges[1:]) if hi > lo]))
    return SizeClasses(rule, np.asarray(bounds, float), tuple(out), seg)
