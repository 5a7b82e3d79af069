"""The compiled ensemble step of the reduced model on a replayed contact network (docs/model.md §6).

Each replicate's beads play the roles of the calibration window's beads
(`reduced.network.ContactNetwork`) in blocks of `n_rec` beads (the last block may be partial:
its roles are a random subset, and contacts with unplayed roles are absent). Every block runs
through the window from its own random frame; when it reaches the window's end it wraps to the
start and its beads take new roles at random. So within a window the contacts keep the DEM's
correlations — a buried bead stays buried and its neighbours are buried beads too — and beyond
the window they are cut (the bed's memory longer than the window is not known).

One step is one frame (`dt` = the sampling interval): 1. every bead exchanges heat with the wall
through `K = lam_iw s_i g` with the frame's geometry `g = 2a` (`bead.exchange_fixed`), plus, when
the scene asks for them, the gas gap to the cylinder (and a heated cap) at the frame's recorded
gap and the wall radiation of the frame's layer (`reduced.heat_paths`), all in one exchange as
in the thermal DEM; 2. every bead-bead contact of the frame by the two-body path map
(`bead.pair_exchange`), conductance from the states at the start of the step, then (gas) every
near pair of the frame through its gas gap; 3. first crossings, interpolated within the step.
Switched-off paths are constant-false branches numba removes: without gas and radiation the
kernel computes exactly the paper's contact paths.
"""
from __future__ import annotations

import math
from functools import lru_cache
from typing import NamedTuple

import numpy as np
from numba import njit, prange

from reduced import bead
from reduced import vapour as vapour_law
from reduced.gas_gap_table import ROW_CAP, ROW_CYLINDER
from reduced.bead import bead_inverse_effusivity, first_crossings
from reduced.compiled import compiled_variant
from reduced.product import track_icy_peak
from reduced.heat_paths import (LAYER_CAP, LAYER_CYLINDER, LAYER_FREE, PK_RAD_FREE, PK_RAD_WALL,
                                pair_gas, radiation_factor, scale_mean_free_path, wall_gas)
from reduced.kernel import (exchange_pair, exchange_pair_masses, freeze_coefficients, histogram,
                            row_stats)
from reduced.law import X_DES
from reduced.pressure import LAW_P, set_law, to_pressure
from reduced.rng import randint


class Frames(NamedTuple):
    """The replayed window (`reduced.network`) and where every block of beads is in it."""
    frame: np.ndarray  # (R, n_blocks) int64: each block's current frame
    role: np.ndarray  # (R, M) int64: the recorded bead each bead plays
    actor: np.ndarray  # (R, n_blocks, n_rec) int64: the bead playing each role, -1 none
    wall_g: np.ndarray  # (n_frames, n_rec) [m] 2a on the heated walls
    pptr: np.ndarray  # (n_frames + 1,) CSR of the bead-bead contacts per frame
    pi: np.ndarray
    pj: np.ndarray
    pg: np.ndarray  # [m] 2a of each contact
    # a polydisperse batch (`sized` variants; length 0 otherwise): each bead's dry mass over
    # the law's, and the recorded beads of each size class as CSR (`class_ptr`, `members`):
    # a bead takes roles of its own class only, so that it keeps its size through the wraps
    mass: np.ndarray = np.zeros(0)
    class_ptr: np.ndarray = np.zeros(0, np.int64)
    members: np.ndarray = np.zeros(0, np.int64)
    # each bead's and each recorded bead's log-diameter, and the exponent alpha: a bead
    # playing a recorded bead of another diameter (within its class) has its wall geometry
    # times (d_i / d_b)^alpha (`reduced.contacts.BeadSizes`)
    log_d: np.ndarray = np.zeros(0)
    log_d_rec: np.ndarray = np.zeros(0)
    alpha: float = 0.0


class ReplayPaths(NamedTuple):
    """The gas gap's and radiation's per-frame geometry (`reduced.heat_paths`)."""
    pk: np.ndarray  # packed constants (PK_*)
    G: np.ndarray  # gas-gap table (`reduced.gas_gap_table`)
    cyl_code: np.ndarray  # (n_frames, n_rec) uint8 gap code to the cylinder
    cap_code: np.ndarray  # the same to the nearer cap
    layer: np.ndarray  # (n_frames, n_rec) uint8 LAYER_* flags


class NearFrames(NamedTuple):
    """Near pairs (surfaces inside the gas cut-off) per frame, CSR."""
    ptr: np.ndarray
    i: np.ndarray
    j: np.ndarray
    w: np.ndarray  # weight (duty inside the cut-off)
    h: np.ndarray  # [m] mean surface gap


class ImpactFrames(NamedTuple):
    """Recorded impacts per frame, CSR: on the heated walls and between beads [m^2 s^(1/2)]."""
    wall_ptr: np.ndarray
    wall_bead: np.ndarray
    wall_g: np.ndarray
    pair_ptr: np.ndarray
    pair_i: np.ndarray
    pair_j: np.ndarray
    pair_g: np.ndarray


@njit(cache=True)
def assign_roles(s, r, k, n_rec, M, role, actor, scratch):
    """Give the beads of block k of replicate r new roles: a random permutation of the recorded
    beads (a random subset for a partial last block)."""
    lo = k * n_rec
    m = min(n_rec, M - lo)
    for b in range(n_rec):
        scratch[b] = b
    for a in range(n_rec - 1, 0, -1):  # Fisher-Yates
        c = randint(s, a + 1)
        tmp = scratch[a]
        scratch[a] = scratch[c]
        scratch[c] = tmp
    for b in range(n_rec):
        actor[r, k, b] = -1
    for q in range(m):
        role[r, lo + q] = scratch[q]
        actor[r, k, scratch[q]] = lo + q


@njit(cache=True)
def assign_roles_by_class(s, r, k, n_rec, M, role, actor, scratch, class_ptr, members):
    """`assign_roles` of a polydisperse batch: block position q is the batch's bead q, and it
    takes a role among the recorded beads of its own size class (a random permutation within
    each class), so every bead keeps its size. `members` lists each class's recorded beads,
    which are also the block positions of that class (the same drawn batch)."""
    lo = k * n_rec
    for b in range(n_rec):
        actor[r, k, b] = -1
    for c in range(class_ptr.shape[0] - 1):
        a0, a1 = class_ptr[c], class_ptr[c + 1]
        for a in range(a0, a1):
            scratch[a] = members[a]
        for a in range(a1 - 1, a0, -1):  # Fisher-Yates within the class
            b = a0 + randint(s, a - a0 + 1)
            tmp = scratch[a]
            scratch[a] = scratch[b]
            scratch[b] = tmp
        for a in range(a0, a1):
            i = lo + members[a]
            if i < M:
                role[r, i] = scratch[a]
                actor[r, k, scratch[a]] = i


@lru_cache(maxsize=None)
def make_replay(wall: bool, pairs: bool, drying: bool, gas: bool = False,
                radiation: bool = False, caps: bool = False, collisional: bool = False,
                vapour: bool = False, pressure: bool = False, sized: bool = False):
    """Compile the replay step for one combination of thermal effects (module docstring);
    `caps`: the end caps are heated (their gas gap and wall layer count); `collisional`: the
    frame's recorded impacts add their heat `geometry b / dt` (wall) and
    `geometry / (1/b_i + 1/b_j) / dt` (pairs), b the bead's effusivity; `pressure`: the
    pressure changes during the run (`run.law_steps`, `reduced.pressure`: the law and the gas
    gap's mean free path follow it); `sized`: a polydisperse batch (`Frames.mass`, the
    paper's paths), each bead a law bead through `K / s_i` with `s_i` times its heat, pairs by
    the two-mass path map, roles within its size class (`assign_roles_by_class`)."""
    WALL = wall
    PAIRS = pairs
    DRYING = drying
    GAS = gas
    RAD = radiation
    CAPS = caps
    COLL = collisional
    PATHS = gas or radiation or collisional
    VAPOUR = bool(vapour) and bool(drying)  # icy beads sublimate every step, even unheated
    PRESSURE = bool(pressure)
    SIZED = bool(sized)
    if SIZED and (PATHS or VAPOUR):
        raise ValueError("a polydisperse batch replays the paper's heat paths only")

    def replay(run, beads, rows, frames, paths, near, impacts):
        law, T_wall0, lam_wall, dt = run.law, run.T_wall, run.lam_wall, run.dt
        wall_steps, law_steps = run.wall_steps, run.law_steps
        t0, n_steps, out_every, limit, batch = (run.t0, run.n_steps, run.out_every, run.limit,
                                                run.batch)
        T, X, wall_heat = beads.T, beads.X, beads.wall_heat
        drying_time, primary_time, rng = beads.drying_time, beads.primary_time, beads.rng
        icy_peak, icy_peak_time = beads.icy_peak, beads.icy_peak_time
        heat_shift = beads.heat_shift
        out, hist_edges, hist = rows.out, rows.hist_edges, rows.hist
        frame, role, actor = frames.frame, frames.role, frames.actor
        wall_g, pptr, pi, pj, pg = frames.wall_g, frames.pptr, frames.pi, frames.pj, frames.pg
        mass, class_ptr, members = frames.mass, frames.class_ptr, frames.members
        log_d, log_d_rec, alpha = frames.log_d, frames.log_d_rec, frames.alpha
        pk0, G, cyl_code, cap_code, layer = (paths.pk, paths.G, paths.cyl_code, paths.cap_code,
                                             paths.layer)
        nptr, ni, nj, nw, nh = near.ptr, near.i, near.j, near.w, near.h
        iptr, ibead, ig = impacts.wall_ptr, impacts.wall_bead, impacts.wall_g
        qptr, qi, qj, qg = impacts.pair_ptr, impacts.pair_i, impacts.pair_j, impacts.pair_g
        R, M = T.shape
        n_blocks = frame.shape[1]
        n_frames, n_rec = wall_g.shape
        X_des = law[X_DES]
        for r in prange(R):
            s = rng[r]
            p = law.copy()  # this replicate's law: its sublimation temperature follows the pressure
            pk = pk0.copy()  # and the gas gap's mean free path
            if PRESSURE:
                set_law(p, law_steps[0])
            scratch = np.empty(n_rec, dtype=np.int64)
            x_start = np.empty(M)
            lam = np.empty(M)
            size = np.empty(M)
            kimp = np.zeros(M)
            row = 0
            for step in range(n_steps):
                t_start = t0 + step * dt
                T_wall = wall_steps[step] if wall_steps.shape[0] > 0 else T_wall0
                if PRESSURE:
                    if GAS:
                        scale_mean_free_path(pk0, pk, law_steps[step + 1, LAW_P])
                    if DRYING:
                        to_pressure(p, law_steps[step + 1], T[r], X[r], heat_shift[r])
                freeze_coefficients(p, X[r], x_start, lam, size)
                for k in range(n_blocks):
                    f = frame[r, k]
                    lo = k * n_rec
                    hi = min(M, lo + n_rec)
                    # 1. wall: every path in one exchange (an off path adds nothing, so the
                    # paper's paths alone compute what they did before the others existed)
                    if COLL:
                        for e in range(iptr[f], iptr[f + 1]):
                            i = actor[r, k, ibead[e]]
                            if i >= 0:
                                kimp[i] += ig[e]
                    if WALL or PATHS or VAPOUR:
                        for i in range(lo, hi):
                            b = role[r, i]
                            K = 0.0
                            if WALL:
                                g = wall_g[f, b]
                                if SIZED and g > 0.0:  # the role's contact at this bead's size
                                    g *= math.exp(alpha * (log_d[i] - log_d_rec[b]))
                                if g > 0.0:
                                    K += bead.harmonic_mean(lam[i], lam_wall) * size[i] * g
                            if GAS:
                                T_gas = 0.5 * (T[r, i] + T_wall)
                                K += wall_gas(G, pk, cyl_code[f, b], ROW_CYLINDER, T_gas)
                                if CAPS:
                                    K += wall_gas(G, pk, cap_code[f, b], ROW_CAP, T_gas)
                            if RAD:
                                fl = layer[f, b]
                                if (fl & LAYER_CYLINDER) != 0 or (CAPS and (fl & LAYER_CAP) != 0):
                                    K += pk[PK_RAD_WALL] * radiation_factor(T_wall, T[r, i])
                                elif (fl & LAYER_FREE) != 0:
                                    K += pk[PK_RAD_FREE] * radiation_factor(T_wall, T[r, i])
                            if COLL and kimp[i] > 0.0:
                                K += kimp[i] / (bead_inverse_effusivity(p, X[r, i], lam[i]) * dt)
                                kimp[i] = 0.0
                            if SIZED:  # a law bead through K / s_i, its heat s_i times
                                if K > 0.0:
                                    T[r, i], X[r, i], q = bead.exchange_with_wall(
                                        p, T[r, i], X[r, i], K / mass[i], T_wall, dt, DRYING)
                                    wall_heat[r, i] += mass[i] * q
                            elif K > 0.0 or VAPOUR:
                                T[r, i], X[r, i], q = vapour_law.exchange_with_wall(
                                    p, T[r, i], X[r, i], K, T_wall, dt, DRYING, VAPOUR)
                                wall_heat[r, i] += q
                    # 2. bead-bead contacts of the frame
                    if PAIRS and SIZED:
                        for e in range(pptr[f], pptr[f + 1]):
                            i = actor[r, k, pi[e]]
                            j = actor[r, k, pj[e]]
                            if i < 0 or j < 0:
                                continue
                            exchange_pair_masses(p, T[r], X[r], i, j, pg[e], lam, size, mass,
                                                 dt, DRYING)
                    elif PAIRS:
                        for e in range(pptr[f], pptr[f + 1]):
                            i = actor[r, k, pi[e]]
                            j = actor[r, k, pj[e]]
                            if i < 0 or j < 0:
                                continue
                            exchange_pair(p, T[r], X[r], i, j, pg[e], lam, size, dt, DRYING,
                                          VAPOUR)
                    if GAS:
                        for e in range(nptr[f], nptr[f + 1]):
                            i = actor[r, k, ni[e]]
                            j = actor[r, k, nj[e]]
                            if i < 0 or j < 0:
                                continue
                            K = nw[e] * pair_gas(G, pk, nh[e], 0.5 * (T[r, i] + T[r, j]))
                            T[r, i], X[r, i], T[r, j], X[r, j], _ = vapour_law.exchange_between(
                                p, T[r, i], X[r, i], T[r, j], X[r, j], K, dt, DRYING, VAPOUR)
                    if COLL:
                        for e in range(qptr[f], qptr[f + 1]):
                            i = actor[r, k, qi[e]]
                            j = actor[r, k, qj[e]]
                            if i < 0 or j < 0:
                                continue
                            K = qg[e] / ((bead_inverse_effusivity(p, X[r, i], lam[i])
                                          + bead_inverse_effusivity(p, X[r, j], lam[j])) * dt)
                            T[r, i], X[r, i], T[r, j], X[r, j], _ = vapour_law.exchange_between(
                                p, T[r, i], X[r, i], T[r, j], X[r, j], K, dt, DRYING, VAPOUR)
                    f += 1
                    if f >= n_frames:  # the window's end: wrap, new roles
                        f = 0
                        if SIZED:
                            assign_roles_by_class(s, r, k, n_rec, M, role, actor, scratch,
                                                  class_ptr, members)
                        else:
                            assign_roles(s, r, k, n_rec, M, role, actor, scratch)
                    frame[r, k] = f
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

    flags = [("w", wall), ("p", pairs), ("d", drying)]
    if PATHS:  # the paper's variants keep their names (and cache entries)
        flags += [("g", gas), ("r", radiation), ("c", caps), ("k", collisional)]
    if VAPOUR:
        flags += [("v", True)]
    if PRESSURE:
        flags += [("pr", True)]
    if SIZED:
        flags += [("sz", True)]
    return compiled_variant(replay, "replay", flags, parallel=True)


def initial_roles(n_rec: int, n_frames: int, R: int, M: int, rng_states,
                  classes: tuple | None = None) -> tuple:
    """Random start frames and roles of every block (drawn from each replicate's own stream, so
    a replicate's history does not depend on the thread count); `classes`: a polydisperse
    batch's (class_ptr, members), roles within each class (`assign_roles_by_class`)."""
    n_blocks = -(-M // n_rec)
    frame = np.zeros((R, n_blocks), dtype=np.int64)
    role = np.zeros((R, M), dtype=np.int64)
    actor = np.full((R, n_blocks, n_rec), -1, dtype=np.int64)
    if classes is None:
        _initial(n_rec, n_frames, R, M, rng_states, frame, role, actor)
    else:
        _initial_by_class(n_rec, n_frames, R, M, rng_states, frame, role, actor, *classes)
    return frame, role, actor


def class_members(bead_class: np.ndarray, n_classes: int) -> tuple[np.ndarray, np.ndarray]:
    """(class_ptr, members): the recorded beads of each class as CSR (ascending indices)."""
    members = np.argsort(bead_class, kind="stable").astype(np.int64)
    ptr = np.zeros(n_classes + 1, np.int64)
    ptr[1:] = np.cumsum(np.bincount(bead_class, minlength=n_classes))
    return ptr, members


@njit(cache=True)
def _initial_by_class(n_rec, n_frames, R, M, rng_states, frame, role, actor, class_ptr,
                      members):
    scratch = np.empty(n_rec, dtype=np.int64)
    for r in range(R):
        s = rng_states[r]
        for k in range(frame.shape[1]):
            frame[r, k] = randint(s, n_frames)
            assign_roles_by_class(s, r, k, n_rec, M, role, actor, scratch, class_ptr, members)


@njit(cache=True)
def _initial(n_rec, n_frames, R, M, rng_states, frame, role, actor):
    scratch = np.empty(n_rec, dtype=np.int64)
    for r in range(R):
        s = rng_states[r]
        for k in range(frame.shape[1]):
            frame[r, k] = randint(s, n_frames)
            assign_roles(s, r, k, n_rec, M, role, actor, scratch)
