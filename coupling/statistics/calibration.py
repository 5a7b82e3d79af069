"""DEM contact samples -> `ContactStatistics` (docs/model.md §2 and §6: geometry, not conductance).

Definitions (the same as the LIGGGHTS anchor's `analyze_stats.py`, so both codes compare like
for like):

- A bead touches a wall in a sample when its overlap is > 0, i.e. its elastic Hertz force
  `F_n > 0`. Its contact radius is `a = (3 F_n R* / (4 E*))^(1/3)` with the **real** moduli
  (`1/E* = (1-nu_b^2)/E_b + (1-nu_w^2)/E_w`), whatever stiffness the mechanics used;
  cylinder `R* = sqrt(R R')`, `R' = (1/R - 1/R_drum)^-1`; end caps `R* = R`; bead-bead
  `R* = R/2`, `1/E* = 2 (1-nu_b^2)/E_b`.
- **Bridging rule.** The raw flag flickers (a bead lying on the wall loses and regains contact
  from one sample to the next). Gaps of at most `bridging_s` (a whole number of samples) between
  two contacts of the same bead are closed; the anchor's last row (<= 0.1 s) is the default.
  An episode's radius is the time mean of the *raw* `a` over the bridged episode, bridged
  samples counting as `a = 0`, so that `sum(episode_s * episode_a_m)` is the raw `integral a dt`:
  bridging keeps `phi_w <a>`. `contact_fraction` and `mean_a_m` are measured on the raw signal.
- **Censoring.** Only complete episodes (started and ended inside the window) enter
  `episode_s`; gaps are those between two episodes of the same bead (always complete). Long
  episodes and gaps are therefore under-represented when the window is short; the counts of
  censored episodes are in the provenance.
- Bead-bead contact lifetimes: runs of one pair's presence, with the same bridging rule.
- The window's contacts themselves (`reduced.network.ContactNetwork`: runs with the same
  bridging rule, each with its mean `2a`, bridged samples as 0) are kept for the reduced
  model's replay of scaled runs: its last `MAX_NETWORK_BEAD_FRAMES / n_beads` frames when the
  window holds more (a bed of 10^4-10^5 beads), so that the file stays ~2.8 bytes per bead-frame
  x that (< 150 MB); every other statistic is of the whole window. The replay of such a network
  wraps after the shorter window (correlations beyond it are cut, as beyond any window), and
  the renewal model's gas-gap and radiation exposures come from fewer frames (more sampling
  noise, no bias). A network of fewer frames is what `provenance["network_frames"]` states.
- Sampling errors: batch means over `n_batches` contiguous sub-windows, SE = std / sqrt(B):
  the error of this run's time average. A bed that does not move (0 rpm) has SE 0, which
  says nothing about another fill of the same scene (another seed).
"""
from __future__ import annotations

import math

import numpy as np

from coupling.statistics.episodes import (MAX_PAIR_RADIUS_SAMPLES, batch_edges, batch_se,
                                          force_percentiles, mean_or_nan, pair_lifetimes,
                                          wall_statistics)
from dem.observers import ContactSamples
from reduced.network import network_from_radii
from reduced.statistics_record import ContactStatistics, PairStatistics

#: Default gap bridging [s]: the anchor table's last row.
DEFAULT_BRIDGING_S = 0.1
#: Batches of the batch-means sampling errors.
DEFAULT_BATCHES = 8
#: the most bead-frames the recorded network keeps (the paper bed's window: 2.7e6); measured
#: ~2.8 bytes each in the file (benchmarks/results/stats_file_size.json): <= ~140 MB
MAX_NETWORK_BEAD_FRAMES = 5e7


# ------------------------------------------------------------------ Hertz geometry (§2)
def effective_modulus(E1: float, nu1: float, E2: float, nu2: float) -> float:
    """`E* = 1 / ((1-nu1^2)/E1 + (1-nu2^2)/E2)` [Pa] (docs/model.md §2)."""
    return 1.0 / ((1.0 - nu1**2) / E1 + (1.0 - nu2**2) / E2)


def cylinder_effective_radius(R: float, R_drum: float) -> float:
    """`R* = sqrt(R R')`, `R' = (1/R - 1/R_drum)^-1`: a sphere inside a concave cylinder [m]."""
    R_around = 1.0 / (1.0 / R - 1.0 / R_drum)
    return math.sqrt(R * R_around)


def hertz_radius(F_n, R_eff: float, E_eff: float):
    """Hertz contact radius `a = (3 F_n R* / (4 E*))^(1/3)` [m]; `F_n` clipped at zero and
    widened to float64 (float32 samples would otherwise keep float32)."""
    return np.cbrt(3.0 * np.maximum(np.asarray(F_n, float), 0.0) * R_eff / (4.0 * E_eff))


def contact_statistics(samples: ContactSamples, *, R: float, R_drum: float, E_bead: float,
                       nu_bead: float, E_wall: float, nu_wall: float, caps: bool,
                       bridging_s: float = DEFAULT_BRIDGING_S, warmup_s: float = 0.0,
                       n_batches: int = DEFAULT_BATCHES, mechanics: dict | None = None,
                       provenance: dict | None = None, paths=None, radii=None,
                       classes=None) -> ContactStatistics:
    """Reduce contact samples to the record the reduced model reads (docs/model.md §6).

    Parameters
    ----------
    samples : the sampled contacts of the statistics window
    R, R_drum : bead and drum radius [m]
    E_bead, nu_bead, E_wall, nu_wall : the **real** moduli [Pa] and Poisson ratios
    caps : also reduce the end-cap episodes (needed when the caps are heated)
    bridging_s : gaps up to this long are bridged (rounded to whole samples)
    paths : the `dem.observers.PathSamples` of the same frames (the gas gap's and radiation's
        geometry, kept in the network), or None
    radii : (n_beads,) each bead's radius [m] of a polydisperse bed (its own R* in every
        contact); None: every bead has `R`
    classes : a polydisperse bed's (bounds, rule, core_series) (`coupling.statistics.by_size`):
        the statistics per size class and the segregation index are added; needs `radii`
    """
    dt = samples.dt
    nbridge = int(round(bridging_s / dt))
    edges = batch_edges(samples.n_frames, n_batches)
    errors: dict[str, float] = {}
    E_w = effective_modulus(E_bead, nu_bead, E_wall, nu_wall)
    if radii is None:
        R_cyl, R_cap, R_pair = cylinder_effective_radius(R, R_drum), R, 0.5 * R
    else:  # each contact its own R* (docs/model.md §2)
        r = np.asarray(radii, float)
        R_cyl, R_cap = np.sqrt(r / (1.0 / r - 1.0 / R_drum)), r
        ri, rj = r[samples.pair_i], r[samples.pair_j]
        R_pair = ri * rj / (ri + rj)
    a_wall = hertz_radius(samples.wall_F, R_cyl, E_w)
    wall, cens_wall = wall_statistics(a_wall, samples.wall_F, dt, nbridge, edges, errors, "wall")
    cap_stats, cens_caps = None, 0
    if caps:
        a_cap = hertz_radius(samples.cap_F, R_cap, E_w)
        cap_stats, cens_caps = wall_statistics(a_cap, samples.cap_F, dt, nbridge, edges, errors,
                                                "caps")
    # bead-bead
    E_p = effective_modulus(E_bead, nu_bead, E_bead, nu_bead)
    a_pair = hertz_radius(samples.pair_F, R_pair, E_p)
    n_per_frame = np.bincount(samples.pair_frame, minlength=samples.n_frames)
    coordination = 2.0 * n_per_frame / samples.n_beads
    life, life_start, cens_pairs = pair_lifetimes(samples.pair_frame, samples.pair_i,
                                                  samples.pair_j, samples.n_beads,
                                                  samples.n_frames, dt, nbridge)
    per = {"coordination_number": [], "mean_a_m": [], "force_mean_N": [], "lifetime_mean_s": []}
    for lo, hi in zip(edges[:-1], edges[1:]):
        m = (samples.pair_frame >= lo) & (samples.pair_frame < hi)
        per["coordination_number"].append(coordination[lo:hi].mean())
        per["mean_a_m"].append(mean_or_nan(a_pair[m]))
        per["force_mean_N"].append(mean_or_nan(samples.pair_F[m]))
        per["lifetime_mean_s"].append(mean_or_nan(life[(life_start >= lo) & (life_start < hi)]))
    for k, v in per.items():
        errors[f"pairs.{k}"] = batch_se(v)
    thin = max(1, int(math.ceil(a_pair.size / MAX_PAIR_RADIUS_SAMPLES)))
    pairs = PairStatistics(
        coordination_number=float(coordination.mean()), mean_a_m=mean_or_nan(a_pair),
        a_m=a_pair[::thin].copy(), lifetime_s=life, force_percentiles_N=force_percentiles(
            samples.pair_F))
    # a bed too large for the whole window: the network of its last frames (module docstring)
    lo = max(0, samples.n_frames - int(MAX_NETWORK_BEAD_FRAMES // samples.n_beads))
    pf, pi, pj, pa = samples.pair_frame, samples.pair_i, samples.pair_j, a_pair
    if lo:
        keep = pf >= lo
        pf, pi, pj, pa = pf[keep] - lo, pi[keep], pj[keep], pa[keep]
        paths = None if paths is None else paths.frames(lo, samples.n_frames)
    network = network_from_radii(
        a_wall[lo:], (a_cap if caps else np.zeros_like(a_wall))[lo:], pf, pi, pj, pa, dt,
        nbridge, paths=paths)
    by_size = None
    if classes is not None:
        from coupling.statistics.by_size import size_classes

        bounds, rule, core = classes
        by_size = size_classes(samples, a_wall, a_cap if caps else np.zeros_like(a_wall),
                               a_pair, 2.0 * np.asarray(radii, float), np.asarray(bounds, float),
                               rule, dt=dt, nbridge=nbridge, edges=edges, caps=caps,
                               core_series=core)
    prov = dict(provenance or {})
    if lo:
        prov["network_frames"] = {"kept": samples.n_frames - lo, "of": samples.n_frames,
                                  "rule": f"the window's last frames, at most "
                                          f"{MAX_NETWORK_BEAD_FRAMES:.3g} bead-frames"}
    prov.setdefault("method", "")
    prov["censored"] = {"wall_episodes": cens_wall, "cap_episodes": cens_caps,
                        "pair_contacts": cens_pairs}
    prov["bridging_rule"] = (f"gaps of <= {nbridge} samples ({nbridge * dt:.3g} s) bridged; "
                             "episode radius = raw time-mean over the bridged episode "
                             "(bridged samples count as a = 0); phi and mean_a on the raw signal")
    prov["batches"] = n_batches
    return ContactStatistics(
        wall=wall, caps=cap_stats, pairs=pairs, bridging_s=nbridge * dt,
        sampling_interval_s=dt, window_s=samples.window_s, warmup_s=warmup_s,
        mechanics=dict(mechanics or {}), provenance=prov, sampling_errors=errors,
        network=network, size_classes=by_size)


# ------------------------------------------------------------------ warm-up detection
def steady_state_start(series: np.ndarray, block: int, z: float = 2.5,
                       sub_batches: int = 4) -> int | None:
    """First frame of the statistically steady state, or None if it is not reached.

    The frames are cut into blocks of `block` frames. The steady state starts with the first
    block `b` whose mean, for every series (columns of `series`, e.g. the wall-contact fraction
    and the coordination number per frame), lies within the scatter of the later blocks' means:
    `|m_b - M| <= z s sqrt(1 + 1/n)`, with `M` the mean of the `n` later block means and `s` their
    scatter from successive differences, `s^2 = mean((m_{c+1} - m_c)^2) / 2` (von Neumann, blind
    to a slow trend; n >= 3; with fewer, the blocks' own batch-means error from `sub_batches`
    sub-batches). Judging a block by the scatter of the *later* blocks, not by its own spread,
    keeps a block that contains a trend from passing because the trend widens its own error
    bar; a slow drift fails because the later blocks' mean runs away from every early one.

    Parameters
    ----------
    series : (n_frames, k) per-frame statistics
    block : frames per block (at least `sub_batches`)
    z : agreement threshold in standard deviations
    """
    series = np.asarray(series, float)
    if series.ndim == 1:
        series = series[:, None]
    n_blocks = series.shape[0] // block
    if n_blocks < 2:
        return None
    blocks = series[: n_blocks * block].reshape(n_blocks, block, -1)
    m = blocks.mean(axis=1)
    sub = blocks[:, : (block // sub_batches) * sub_batches].reshape(
        n_blocks, sub_batches, -1, series.shape[1]).mean(axis=2)
    se = sub.std(axis=1, ddof=1) / math.sqrt(sub_batches)
    # a block of constant values has se 0: allow for the rounding of per-frame ratios
    floor = 1e-12 * max(float(np.abs(m).max()), 1.0)
    for b in range(n_blocks - 1):
        later = m[b + 1:]
        n = later.shape[0]
        if n >= 3:
            # von Neumann: the scatter of successive differences ignores a slow trend
            noise = np.sqrt(0.5 * np.mean(np.diff(later, axis=0) ** 2, axis=0))
            tol = z * noise * math.sqrt(1.0 + 1.0 / n)
        else:
            tol = z * np.sqrt(se[b] ** 2 + se[b + 1:].mean(axis=0) ** 2)
        if (np.abs(m[b] - later.mean(axis=0)) <= np.maximum(tol, floor)).all():
            return b * block
    return None
