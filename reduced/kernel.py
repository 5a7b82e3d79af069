"""The compiled ensemble step of the reduced model (docs/model.md §1, §6).

`make_advance(wall, pairs, drying, coarse, record)` returns a kernel compiled for exactly that
combination: a switched-off path is a constant-false branch that numba removes. Contacts are drawn
whatever the thermal effects (common random numbers: two scenes that differ only in their physics
see the same contact history).

One step of length dt, per replicate (replicates run in parallel, each with its own random
stream; beads of a replicate are coupled through their pairs and so stay on one thread):
1. wall exposure `G = int 2a dt` over the step from each wall's renewal process: every episode
   walked exactly (`coarse = False`), or one gamma draw with the renewal-reward mean and variance
   when a step spans many cycles (`coarse = True`); the bead then exchanges heat with the wall
   through `K = lam_iw s_i G / dt` by the piecewise-exact path map (`bead.exchange_fixed`);
2. bead-bead pairs of each matching slot: pairs break with probability `1 - exp(-dt/lifetime)`,
   broken beads are re-paired at random, and each pair exchanges heat by the two-body path map
   (`bead.pair_exchange`), so pair heat cancels exactly;
3. first crossings of the water-content limit and of X_des (ice gone), interpolated in the step.
Output rows hold per-replicate sums for the time series and a water-content histogram.
"""
from __future__ import annotations

from functools import lru_cache
from typing import NamedTuple

import numpy as np
from numba import njit, prange

from reduced import bead
from reduced import vapour as vapour_law
from reduced.bead import bead_inverse_effusivity, first_crossings
from reduced.compiled import compiled_variant
from reduced.product import track_icy_peak
from reduced.heat_paths import (E_CONTACT, E_FREE, E_GAS, E_IMPACT, E_WALL_LAYER,
                                N_EXPOSURES, PK_RAD_FREE, PK_RAD_WALL, phi_at_pressure,
                                radiation_factor)
from reduced.law import M_D, X_DES
from reduced.pressure import LAW_P, set_law, to_pressure
from reduced.rng import gamma, randint, uniform


class Run(NamedTuple):
    """The numbers of one kernel call (simulated units)."""
    law: np.ndarray  # the packed bead law (`reduced.law`)
    T_wall: float  # [K]
    lam_wall: float  # [W/(m K)]
    dt: float  # [s] macro step
    t0: float  # [s] time at the call's first step
    n_steps: int
    out_every: int  # steps per output row
    limit: float  # water-content limit
    batch: int  # beads per batch (min/max columns)
    # [K] the wall temperature of each of the call's steps (a recipe's mean over the step,
    # coupling.scene.recipe); empty: T_wall throughout
    wall_steps: np.ndarray
    # (n_steps + 1, 3) the law before the first step and at each step's mean pressure
    # (`reduced.pressure.law_steps`); no rows: the pressure does not change
    law_steps: np.ndarray


class Beads(NamedTuple):
    """Every replicate's beads (R, M) and random streams, advanced in place."""
    T: np.ndarray
    X: np.ndarray
    wall_heat: np.ndarray  # [J] delivered by the wall
    drying_time: np.ndarray  # [s] first crossing of the limit, NaN before
    primary_time: np.ndarray  # [s] first crossing of X_des, NaN before
    rng: np.ndarray  # (R, ...) one stream per replicate (`reduced.rng`)
    icy_peak: np.ndarray  # [K] highest temperature while icy (`reduced.product`)
    icy_peak_time: np.ndarray  # [s] when
    heat_shift: np.ndarray  # [J/kg dry] the stored heat's reference moves (`reduced.pressure`)


class Rows(NamedTuple):
    """Output rows the call fills, one per `out_every` steps."""
    out: np.ndarray  # (R, n_rows, N_OUT)
    hist_edges: np.ndarray
    hist: np.ndarray  # (R, n_rows, n_bins)


class Walls(NamedTuple):
    """The renewal process of each wall (`reduced.contacts`): every bead's phase, the sampled
    episodes and gaps as CSR per wall, the rate and variance of the exposure, or a fixed K."""
    phase: np.ndarray  # (R, n_walls, M) int8: 1 on the wall
    remain: np.ndarray  # (R, n_walls, M) [s] left in the current episode or gap
    gcur: np.ndarray  # (R, n_walls, M) [m] 2a of the current episode
    ep_s: np.ndarray
    ep_g: np.ndarray
    ep_ptr: np.ndarray
    gap_s: np.ndarray
    gap_ptr: np.ndarray
    rate_g: np.ndarray  # (n_walls,) [m] mean 2a per second
    var_g: np.ndarray  # (n_walls,) its variance rate
    fixed_K: float  # [W/K] the constant model's conductance
    # a polydisperse batch (`sized` variants; length 0 otherwise): each bead's dry mass over
    # the law's and its size class, whose walls are `bead_class * n_walls + k` in the CSR
    mass: np.ndarray = np.zeros(0)
    bead_class: np.ndarray = np.zeros(0, np.int64)
    factor: np.ndarray = np.zeros(0)  # (d_i / d_class)^alpha (`BeadSizes.wall_factors`)


class Slots(NamedTuple):
    """Bead-bead matching slots: partners, their geometry, the samples drawn from."""
    partner: np.ndarray  # (R, n_slots, M) int64, -1 free
    pg: np.ndarray  # (R, n_slots, M) [m] 2a of the pair
    g_samples: np.ndarray
    p_break: float  # per step
    # a polydisperse batch (`sized` variants; length 0 otherwise): each bead's class weight
    # t_c (`reduced.contacts.BeadSizes.pair_weight`): a pair carries t_i t_j times its 2a
    weight: np.ndarray = np.zeros(0)


class Recording(NamedTuple):
    """Replicate 0's contact history (record variants; otherwise never written)."""
    g: np.ndarray  # (n_steps, M) wall K or 2a per step
    partner: np.ndarray  # (n_steps, n_slots, M)
    pg: np.ndarray


class WalkPaths(NamedTuple):
    """The heat paths beyond the paper on the renewal process (`reduced.heat_paths`)."""
    pk: np.ndarray  # packed constants (PK_*)
    phi_wall: np.ndarray  # (n_p, n_T) gas-gap factor at the wall per pressure and temperature
    phi_pair: np.ndarray
    mu: np.ndarray  # (N_EXPOSURES,) exposure rates
    sigma: np.ndarray  # (N_EXPOSURES, N_EXPOSURES) their covariance rates
    cumulative: np.ndarray  # (n_frames + 1, n_roles, N_EXPOSURES) recorded series
    frame_dt: float  # [s]
    srole: np.ndarray  # (R, M) the recorded bead each bead plays
    spos: np.ndarray  # (R, M) its position in that series [frames]
    gpartner: np.ndarray  # (R, n_gas_slots, M) near-pair partners
    gpg: np.ndarray  # their gas conductance without temperature factor
    g_gas_samples: np.ndarray
    p_break_gas: float
    zeta: float  # bead-bead impacts per slot


#: the fields of `WalkPaths` a run advances (part of the state a chunk is redone from)
WALK_STATE = ("srole", "spos", "gpartner", "gpg")


# columns of the per-replicate output row
O_T_SUM, O_T_SQ, O_T_MIN, O_T_MAX, O_X_SUM, O_X_SQ, O_X_MIN, O_X_MAX = range(8)
O_N_HEAT, O_N_SUB, O_N_DES, O_WALL_HEAT = 8, 9, 10, 11
N_OUT = 12


@njit(cache=True)
def row_stats(p, T, X, wall_heat, batch, out):
    """Fill one output row (`out`, length N_OUT) from one replicate's beads.

    Sums run over all beads; minima and maxima are taken within each batch of `batch` beads and
    summed over the batches (the caller divides by the number of batches), docs/outputs.md §8."""
    n = T.shape[0]
    out[:] = 0.0
    n_batches = max(1, n // batch)
    for b0 in range(n_batches):
        lo = b0 * batch
        hi = n if b0 == n_batches - 1 else lo + batch
        tmin = np.inf
        tmax = -np.inf
        xmin = np.inf
        xmax = -np.inf
        for i in range(lo, hi):
            tmin = min(tmin, T[i])
            tmax = max(tmax, T[i])
            xmin = min(xmin, X[i])
            xmax = max(xmax, X[i])
        out[O_T_MIN] += tmin
        out[O_T_MAX] += tmax
        out[O_X_MIN] += xmin
        out[O_X_MAX] += xmax
    for i in range(n):
        t = T[i]
        x = X[i]
        out[O_T_SUM] += t
        out[O_T_SQ] += t * t
        out[O_X_SUM] += x
        out[O_X_SQ] += x * x
        st = bead.stage(p, t, x)
        if st == bead.SUBLIMATION:
            out[O_N_SUB] += 1.0
        elif st == bead.DESORPTION:
            out[O_N_DES] += 1.0
        else:
            out[O_N_HEAT] += 1.0
        out[O_WALL_HEAT] += wall_heat[i]


@njit(cache=True)
def histogram(X, edges, counts):
    """Bead counts per water-content bin [e_k, e_k+1); outside values go to the end bins."""
    counts[:] = 0.0
    nb = edges.shape[0] - 1
    for i in range(X.shape[0]):
        k = np.searchsorted(edges, X[i], side="right") - 1
        if k < 0:
            k = 0
        elif k >= nb:
            k = nb - 1
        counts[k] += 1.0


@njit(cache=True)
def freeze_coefficients(p, X, x_start, lam, size):
    """Each bead's water content, conductivity and contact-size factor at a step's start: the
    coefficients are frozen over the step (as in the history and the reference solver)."""
    for i in range(X.shape[0]):
        x_start[i] = X[i]
        lam[i] = bead.conductivity(p, X[i])
        size[i] = bead.size_factor(p, X[i])


@njit(cache=True)
def exchange_pair(p, T, X, i, j, g, lam, size, dt, drying, vapour=False):
    """Beads i and j of one replicate (`T`, `X` its rows) through `K = lam_ij s_ij g` by the
    two-body path map (`bead.exchange_between`): heat cancels exactly. The conductance is from
    the states at the start of the step (`lam`, `size`), as the history (and the reference
    solver) defines it."""
    K = bead.harmonic_mean(lam[i], lam[j]) * 0.5 * (size[i] + size[j]) * g
    T[i], X[i], T[j], X[j], _ = vapour_law.exchange_between(p, T[i], X[i], T[j], X[j], K, dt,
                                                            drying, vapour)


@njit(cache=True)
def exchange_pair_masses(p, T, X, i, j, g, lam, size, mass, dt, drying):
    """`exchange_pair` of two beads of dry masses `mass[i]` and `mass[j]` times the law's
    (a polydisperse batch; `bead.exchange_between_masses`): heat cancels exactly."""
    K = bead.harmonic_mean(lam[i], lam[j]) * 0.5 * (size[i] + size[j]) * g
    m = p[M_D]
    T[i], X[i], T[j], X[j], _ = bead.exchange_between_masses(
        p, m * mass[i], m * mass[j], T[i], X[i], T[j], X[j], K, dt, drying)


@njit(cache=True)
def _draw_index(s, lo, hi):
    return lo + randint(s, hi - lo)


@njit(cache=True)
def wall_exposure_exact(s, k, i, dt, phase, remain, gcur, ep_s, ep_g, ep_ptr, gap_s, gap_ptr):
    """Walk bead i's renewal process of wall k through one step; returns int 2a dt [m s]."""
    return wall_exposure_exact_of(s, k, k, i, dt, phase, remain, gcur, ep_s, ep_g, ep_ptr,
                                  gap_s, gap_ptr)


@njit(cache=True)
def wall_exposure_exact_of(s, k, ks, i, dt, phase, remain, gcur, ep_s, ep_g, ep_ptr, gap_s,
                           gap_ptr):
    """`wall_exposure_exact` with the bead's state of wall k drawn from the samples of wall
    `ks` of the CSR (a size class's wall: `Walls.bead_class`)."""
    G = 0.0
    t = 0.0
    while t < dt:
        run = min(remain[k, i], dt - t)
        if phase[k, i] == 1:
            G += gcur[k, i] * run
        remain[k, i] -= run
        t += run
        if remain[k, i] <= 0.0:
            if phase[k, i] == 1:
                phase[k, i] = 0
                remain[k, i] = gap_s[_draw_index(s, gap_ptr[ks], gap_ptr[ks + 1])]
            else:
                phase[k, i] = 1
                j = _draw_index(s, ep_ptr[ks], ep_ptr[ks + 1])
                remain[k, i] = ep_s[j]
                gcur[k, i] = ep_g[j]
    return G


@njit(cache=True)
def wall_exposure_coarse(s, k, dt, rate_g, var_g):
    """Gamma draw of the exposure over a step spanning many cycles (renewal-reward CLT)."""
    mean = rate_g[k] * dt
    if var_g[k] <= 0.0:
        return mean
    return gamma(s, mean * mean / (var_g[k] * dt), var_g[k] / rate_g[k])


@njit(cache=True)
def paths_exposure_coarse(s, c, mu, sigma, dt):
    """One gamma draw of a step's combined wall exposure `c . E` [W s/K] with mean `c . mu dt`
    and variance `c' sigma c dt` (`reduced.heat_paths`: all paths in one draw keep their
    correlation)."""
    mean = 0.0
    var = 0.0
    for a in range(N_EXPOSURES):
        mean += c[a] * mu[a]
        for b in range(N_EXPOSURES):
            var += c[a] * sigma[a, b] * c[b]
    mean *= dt
    var *= dt
    if mean <= 0.0:
        return 0.0
    if var <= 0.0:
        return mean
    return gamma(s, mean * mean / var, var / mean)


@njit(cache=True)
def _cumulative_at(C, p, b, a):
    nf = C.shape[0] - 1
    q = int(p)
    if q >= nf:
        return C[nf, b, a]
    return C[q, b, a] + (p - q) * (C[q + 1, b, a] - C[q, b, a])


@njit(cache=True)
def paths_exposure_walk(s, c, C, role, pos, i, n):
    """Bead i's combined wall exposure `c . E` [W s/K] over `n` frames of its recorded series
    (`reduced.heat_paths`): differences of the cumulative sums `C`, a new recorded bead from
    frame 0 at the window's end."""
    nf = C.shape[0] - 1
    E = 0.0
    left = n
    while True:
        p0 = pos[i]
        end = p0 + left
        p1 = min(end, float(nf))
        b = role[i]
        for a in range(N_EXPOSURES):
            if c[a] != 0.0:
                E += c[a] * (_cumulative_at(C, p1, b, a) - _cumulative_at(C, p0, b, a))
        if end < nf:  # (a loop on `left > 0` could stall on rounding)
            pos[i] = end
            return E
        left = end - nf
        role[i] = randint(s, C.shape[1])
        pos[i] = 0.0


@njit(cache=True)
def repair_slot(s, partner, pg, g_samples, p_break, scratch):
    """Break pairs of one matching slot at random and re-pair the free beads at random."""
    n = partner.shape[0]
    for i in range(n):
        j = partner[i]
        if j > i and uniform(s) < p_break:
            partner[i] = -1
            partner[j] = -1
    nfree = 0
    for i in range(n):
        if partner[i] < 0:
            scratch[nfree] = i
            nfree += 1
    for a in range(nfree - 1, 0, -1):  # Fisher-Yates
        b = randint(s, a + 1)
        tmp = scratch[a]
        scratch[a] = scratch[b]
        scratch[b] = tmp
    for a in range(0, nfree - 1, 2):
        i = scratch[a]
        j = scratch[a + 1]
        partner[i] = j
        partner[j] = i
        g = g_samples[randint(s, g_samples.shape[0])]
        pg[i] = g
        pg[j] = g


@lru_cache(maxsize=None)
def make_advance(wall: bool, pairs: bool, drying: bool, coarse: bool, fixed_wall: bool,
                 record: bool, gas: bool = False, radiation: bool = False,
                 collisional: bool = False, vapour: bool = False, pressure: bool = False,
                 sized: bool = False):
    """Compile the ensemble step for one combination of effects and modes (module docstring).
    With `gas` or `radiation` the wall exposure is the combined one of `reduced.heat_paths`
    (its walk or its gamma draw) and `gas` adds the near-pair slots; `collisional` adds the
    wall impacts to that exposure and the bead-bead impacts to the contact slots; `pressure`:
    the pressure changes during the run (`run.law_steps`, `reduced.pressure`); `sized`: a
    polydisperse batch (`Walls.mass`, `Walls.bead_class`; the paper's paths, no vapour
    transport), each bead exchanging as a law bead through `K / s_i` with `s_i` times its heat,
    pairs by the two-mass path map (`reduced.contacts.BeadSizes`)."""
    WALL = wall
    PAIRS = pairs
    DRYING = drying
    COARSE = coarse
    FIXED = fixed_wall
    RECORD = record
    GAS = gas
    RAD = radiation
    COLL = collisional
    PATHS = gas or radiation or collisional
    VAPOUR = bool(vapour) and bool(drying)  # icy beads sublimate every step, even unheated
    PRESSURE = bool(pressure)
    SIZED = bool(sized)
    if SIZED and (PATHS or VAPOUR or record):
        raise ValueError("a polydisperse batch runs the paper's heat paths only")

    def advance(run, beads, rows, walls, slots, recording, paths):
        law, T_wall0, lam_wall, dt = run.law, run.T_wall, run.lam_wall, run.dt
        wall_steps, law_steps = run.wall_steps, run.law_steps
        t0, n_steps, out_every, limit, batch = (run.t0, run.n_steps, run.out_every, run.limit,
                                                run.batch)
        T, X, wall_heat = beads.T, beads.X, beads.wall_heat
        drying_time, primary_time, rng = beads.drying_time, beads.primary_time, beads.rng
        icy_peak, icy_peak_time = beads.icy_peak, beads.icy_peak_time
        heat_shift = beads.heat_shift
        out, hist_edges, hist = rows.out, rows.hist_edges, rows.hist
        phase, remain, gcur = walls.phase, walls.remain, walls.gcur
        ep_s, ep_g, ep_ptr = walls.ep_s, walls.ep_g, walls.ep_ptr
        gap_s, gap_ptr, rate_g, var_g = walls.gap_s, walls.gap_ptr, walls.rate_g, walls.var_g
        fixed_K = walls.fixed_K
        mass, bead_class, factor = walls.mass, walls.bead_class, walls.factor
        partner, pg, g_samples, p_break = slots.partner, slots.pg, slots.g_samples, slots.p_break
        weight = slots.weight
        rec_g, rec_partner, rec_pg = recording.g, recording.partner, recording.pg
        pk, phi_wall, phi_pair = paths.pk, paths.phi_wall, paths.phi_pair
        mu, sigma, C, frame_dt = paths.mu, paths.sigma, paths.cumulative, paths.frame_dt
        srole, spos = paths.srole, paths.spos
        gpartner, gpg = paths.gpartner, paths.gpg
        g_gas_samples, p_break_gas, zeta = paths.g_gas_samples, paths.p_break_gas, paths.zeta
        R, M = T.shape
        n_walls = phase.shape[1] if SIZED else rate_g.shape[0]
        n_slots = partner.shape[1]
        X_des = law[X_DES]
        for r in prange(R):
            s = rng[r]
            p = law.copy()  # this replicate's law: its sublimation temperature follows the pressure
            p_step = 0.0  # [Pa] the step's pressure (PRESSURE)
            if PRESSURE:
                set_law(p, law_steps[0])
            scratch = np.empty(M, dtype=np.int64)
            x_start = np.empty(M)
            lam = np.empty(M)  # bead conductivity and contact-size factor at the step's start:
            size = np.empty(M)  # the coefficients are frozen over a step (as in the history)
            c = np.zeros(N_EXPOSURES)
            row = 0
            for step in range(n_steps):
                t_start = t0 + step * dt
                T_wall = wall_steps[step] if wall_steps.shape[0] > 0 else T_wall0
                if PRESSURE:
                    p_step = law_steps[step + 1, LAW_P]
                    if DRYING:
                        to_pressure(p, law_steps[step + 1], T[r], X[r], heat_shift[r])
                freeze_coefficients(p, X[r], x_start, lam, size)
                # 1. wall
                for i in range(M):
                    if PATHS:
                        Ti = T[r, i]
                        c[E_CONTACT] = (bead.harmonic_mean(lam[i], lam_wall) * size[i]
                                        if WALL else 0.0)
                        c[E_GAS] = (phi_at_pressure(phi_wall, pk, 0.5 * (Ti + T_wall), p_step)
                                    if GAS else 0.0)
                        fr = radiation_factor(T_wall, Ti) if RAD else 0.0
                        c[E_WALL_LAYER] = pk[PK_RAD_WALL] * fr
                        c[E_FREE] = pk[PK_RAD_FREE] * fr
                        c[E_IMPACT] = (1.0 / bead_inverse_effusivity(p, X[r, i], lam[i])
                                       if COLL else 0.0)
                        if COARSE:
                            E = paths_exposure_coarse(s, c, mu, sigma, dt)
                        else:
                            E = paths_exposure_walk(s, c, C, srole[r], spos[r], i, dt / frame_dt)
                        K = E / dt
                        if K > 0.0 or VAPOUR:
                            T[r, i], X[r, i], q = vapour_law.exchange_with_wall(
                                p, Ti, X[r, i], K, T_wall, dt, DRYING, VAPOUR)
                            wall_heat[r, i] += q
                        continue
                    G = 0.0
                    for k in range(n_walls):
                        if SIZED:  # the bead's own class's wall k
                            ks = bead_class[i] * n_walls + k
                            if COARSE:
                                G += wall_exposure_coarse(s, ks, dt, rate_g, var_g)
                            else:
                                G += wall_exposure_exact_of(s, k, ks, i, dt, phase[r],
                                                            remain[r], gcur[r], ep_s, ep_g,
                                                            ep_ptr, gap_s, gap_ptr)
                        elif COARSE:
                            G += wall_exposure_coarse(s, k, dt, rate_g, var_g)
                        else:
                            G += wall_exposure_exact(s, k, i, dt, phase[r], remain[r], gcur[r],
                                                     ep_s, ep_g, ep_ptr, gap_s, gap_ptr)
                    if FIXED:
                        K = fixed_K
                    else:
                        K = bead.harmonic_mean(lam[i], lam_wall) * size[i] * G / dt
                    if RECORD:
                        rec_g[step, i] = K if FIXED else G / dt
                    if SIZED:  # a law bead through K / s_i, its heat s_i times
                        if WALL:
                            T[r, i], X[r, i], q = bead.exchange_with_wall(
                                p, T[r, i], X[r, i], K * factor[i] / mass[i], T_wall, dt,
                                DRYING)
                            wall_heat[r, i] += mass[i] * q
                    elif WALL or VAPOUR:
                        if not WALL:
                            K = 0.0
                        T[r, i], X[r, i], q = vapour_law.exchange_with_wall(
                            p, T[r, i], X[r, i], K, T_wall, dt, DRYING, VAPOUR)
                        wall_heat[r, i] += q
                # 2. bead-bead pairs
                for sl in range(n_slots):
                    repair_slot(s, partner[r, sl], pg[r, sl], g_samples, p_break, scratch)
                    if RECORD:
                        rec_partner[step, sl, :] = partner[r, sl]
                        rec_pg[step, sl, :] = pg[r, sl]
                    if PAIRS and SIZED:
                        for i in range(M):
                            j = partner[r, sl, i]
                            if j > i:
                                exchange_pair_masses(p, T[r], X[r], i, j,
                                                     pg[r, sl, i] * weight[i] * weight[j],
                                                     lam, size, mass, dt, DRYING)
                    elif PAIRS:
                        for i in range(M):
                            j = partner[r, sl, i]
                            if j > i:
                                exchange_pair(p, T[r], X[r], i, j, pg[r, sl, i], lam, size, dt,
                                              DRYING, VAPOUR)
                    if COLL:  # the bead-bead impacts' mean rate, per slot
                        for i in range(M):
                            j = partner[r, sl, i]
                            if j > i:
                                K = zeta / (bead_inverse_effusivity(p, X[r, i], lam[i])
                                            + bead_inverse_effusivity(p, X[r, j], lam[j]))
                                T[r, i], X[r, i], T[r, j], X[r, j], _ = vapour_law.exchange_between(
                                    p, T[r, i], X[r, i], T[r, j], X[r, j], K, dt, DRYING,
                                    VAPOUR)
                if GAS:  # near pairs: their own slots, conductance without bead conductivity
                    for sl in range(gpartner.shape[1]):
                        repair_slot(s, gpartner[r, sl], gpg[r, sl], g_gas_samples, p_break_gas,
                                    scratch)
                        for i in range(M):
                            j = gpartner[r, sl, i]
                            if j > i:
                                K = gpg[r, sl, i] * phi_at_pressure(
                                    phi_pair, pk, 0.5 * (T[r, i] + T[r, j]), p_step)
                                T[r, i], X[r, i], T[r, j], X[r, j], _ = vapour_law.exchange_between(
                                    p, T[r, i], X[r, i], T[r, j], X[r, j], K, dt, DRYING,
                                    VAPOUR)
                # 3. first crossings, interpolated within the step
                if DRYING:
                    first_crossings(x_start, X[r], limit, X_des, t_start, dt, drying_time[r],
                                    primary_time[r])
                    track_icy_peak(T[r], X[r], X_des, t_start + dt, icy_peak[r],
                                   icy_peak_time[r])
                if (step + 1) % out_every == 0:
                    row_stats(p, T[r], X[r], wall_heat[r], batch, out[r, row])
                    histogram(X[r], hist_edges, hist[r, row])
                    row += 1

    flags = list(zip(("w", "p", "d", "c", "f", "r"),
                     (wall, pairs, drying, coarse, fixed_wall, record)))
    if PATHS:  # the paper's variants keep their names (and cache entries)
        flags += [("g", gas), ("rad", radiation), ("k", collisional)]
    if VAPOUR:
        flags += [("v", True)]
    if PRESSURE:
        flags += [("pr", True)]
    if SIZED:
        flags += [("sz", True)]
    return compiled_variant(advance, "advance", flags, parallel=True)
