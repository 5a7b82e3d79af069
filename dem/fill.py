"""Initial beds: random non-overlapping insertion and settling, or explicit placement.

`fill_and_settle` inserts the beads at random, without overlap, anywhere in the drum (as the
LIGGGHTS anchor's `insert/pack` into the drum volume), then lets them fall and settle with the
drum *at rest* until the mean kinetic energy per bead (translation + rotation) is below
`ke_tol * m g R` (default 1e-4: speeds of ~2 mm/s for 5 mm beads), after at least `t_min`
and at most `t_max` simulated seconds. The settled state (positions, velocities, contact
histories) is what the run starts from at t = 0, when the drum starts to turn. Heat transfer
is not part of this (docs/outputs.md §1: the DEM fills and settles before t = 0).

`place` is the explicit `[[beads.at]]` placement: t = 0 is the placement itself.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from dem.effects import Effects
from dem.params import MechParams
from dem.state import BeadState, ContactState

CELL_CAPACITY = 8  # spheres of diameter d whose centres lie in one cube of side d: at most 8


@njit(cache=True)
def _insert_sized(radius, R_drum, half_L, gap, seed, max_attempts, capacity, skip_after):
    """Random sequential insertion of spheres of the given radii, in the given order (largest
    first fills best: a small bead finds room among large ones, not the reverse), each centre
    at least R_i + gap inside the cylinder R_drum and the caps at +-half_L, and at least
    R_i + R_j + gap from every other. Cells of side 2 R_max + gap hold at most `capacity`
    centres. A bead that fails `skip_after` attempts in a row is left out and the next one
    tried (0: never; the insertion then stops at the first bead that does not fit). Returns
    (x, ok): ok[k] when bead k was placed, at x[k]."""
    np.random.seed(seed)
    n = radius.shape[0]
    r_max = radius.max()
    d = 2.0 * r_max + gap
    nx = max(1, int(math.ceil(2.0 * R_drum / d)))
    nz = max(1, int(math.ceil(2.0 * half_L / d)))
    occ = -np.ones((nx, nx, nz, capacity), np.int64)
    x = np.zeros((n, 3))
    ok_out = np.zeros(n, np.bool_)
    placed = 0  # the bead being tried
    attempts = 0
    failed = 0
    while placed < n and attempts < max_attempts:
        attempts += 1
        if skip_after > 0 and failed >= skip_after:
            placed += 1
            failed = 0
            continue
        R = radius[placed]
        R_in = R_drum - R - gap
        h_z = max(half_L - R - gap, 1e-300)
        px = (2.0 * np.random.random() - 1.0) * R_in
        py = (2.0 * np.random.random() - 1.0) * R_in
        if px * px + py * py >= R_in * R_in:
            continue
        failed += 1
        pz = (2.0 * np.random.random() - 1.0) * h_z
        cx = min(int((px + R_drum) / d), nx - 1)
        cy = min(int((py + R_drum) / d), nx - 1)
        cz = min(int((pz + half_L) / d), nz - 1)
        ok = True
        for a in range(max(cx - 1, 0), min(cx + 2, nx)):
            for b in range(max(cy - 1, 0), min(cy + 2, nx)):
                for c in range(max(cz - 1, 0), min(cz + 2, nz)):
                    for s in range(capacity):
                        j = occ[a, b, c, s]
                        if j < 0:
                            break
                        dx = px - x[j, 0]
                        dy = py - x[j, 1]
                        dz = pz - x[j, 2]
                        cut = R + radius[j] + gap
                        if dx * dx + dy * dy + dz * dz < cut * cut:
                            ok = False
        if not ok:
            continue
        for s in range(capacity):
            if occ[cx, cy, cz, s] < 0:
                occ[cx, cy, cz, s] = placed
                break
        x[placed, 0] = px
        x[placed, 1] = py
        x[placed, 2] = pz
        ok_out[placed] = True
        placed += 1
        failed = 0
    return x, ok_out


def random_positions_sized(params: MechParams, radius, seed: int, *,
                           max_attempts: int | None = None) -> np.ndarray:
    """Non-overlapping centres (N, 3) [m] of beads of the given radii (N,), uniform in the
    drum, inserted largest first (`_insert_sized`) with a gap of 0.1 R_min from each other and
    from the walls; row i is bead i. Raises ValueError if they do not fit."""
    radius = np.asarray(radius, np.float64)
    n = radius.shape[0]
    order = np.argsort(-radius, kind="stable")
    x, ok = insert_sized(params, radius[order], seed, max_attempts)
    if not ok.all():
        raise ValueError(f"only {int(ok.sum())} of {n} beads fit by random insertion into the "
                         "drum")
    out = np.empty((n, 3))
    out[order] = x
    return out


def insert_sized(params: MechParams, sizes, seed: int, max_attempts: int | None = None,
                 skip_after: int = 0):
    """(x, ok): `_insert_sized` of radii `sizes` in the order given (largest first fills
    best), gap 0.1 of the smallest from each other and the walls; ok[k] when bead k was placed
    at x[k]. `skip_after` > 0 (a partial fill, `coupling.dem_run.staged_fill`): a bead that
    fails so many attempts in a row is left out and the next one tried."""
    sizes = np.ascontiguousarray(sizes, dtype=np.float64)
    n = sizes.shape[0]
    r_min, r_max = float(sizes.min()), float(sizes.max())
    gap = 0.1 * r_min
    if params.drum_radius - r_max - gap <= 0.0 or 0.5 * params.drum_length - r_max - gap < 0.0:
        raise ValueError("the drum is too small for one bead")
    # centres at least s = 2 r_min + gap apart in a cube of side 2 r_max + gap: cut into
    # sub-cubes of diagonal below s, each holds at most one (8 for equal beads, as CELL_CAPACITY)
    capacity = int(math.ceil(math.sqrt(3.0) * (2.0 * r_max + gap) / (2.0 * r_min + gap))) ** 3
    max_attempts = 1000 * n + 10000 if max_attempts is None else max_attempts
    return _insert_sized(sizes, params.drum_radius, 0.5 * params.drum_length, gap,
                         int(seed) % (2 ** 32), max_attempts, capacity, int(skip_after))


def insert_equal(params: MechParams, n: int, gap: float, seed: int,
                 max_attempts: int | None = None) -> tuple[np.ndarray, int]:
    """`_insert_sized` of n beads of the scene's radius, `gap` [m] apart and from the walls:
    (x, placed), the first `placed` rows of x the beads that fit (the insertion goes on with
    the same bead until `max_attempts`, default 1000 n + 10^4)."""
    max_attempts = 1000 * n + 10000 if max_attempts is None else max_attempts
    x, ok = _insert_sized(np.full(n, float(params.bead_radius)), params.drum_radius,
                          0.5 * params.drum_length, gap, int(seed) % (2 ** 32), max_attempts,
                          CELL_CAPACITY, 0)
    return x, int(ok.sum())


def random_positions(params: MechParams, n: int, seed: int, *, gap: float | None = None,
                     max_attempts: int | None = None) -> np.ndarray:
    """n non-overlapping bead centres (N, 3) [m], uniform in the drum (at least `gap`, default
    0.1 R, from each other and from the walls). Raises ValueError if they do not fit."""
    R = params.bead_radius
    gap = 0.1 * R if gap is None else gap
    if params.drum_radius - R - gap <= 0.0 or 0.5 * params.drum_length - R - gap < 0.0:
        raise ValueError("the drum is too small for one bead")
    x, placed = insert_equal(params, n, gap, seed, max_attempts)
    if placed < n:
        raise ValueError(f"only {placed} of {n} beads fit by random insertion into the drum")
    return x


def place(params: MechParams, positions, velocities=None, omegas=None, *,
          radius=None, mass=None) -> BeadState:
    """Explicit placement: beads of the scene's radius and mass m_d (1 + X) at `positions`
    (N, 3) [m] with `velocities` [m/s] and spins `omegas` [rad/s] (default 0); `radius` and
    `mass` (N,) give each bead its own (a polydisperse bed)."""
    return BeadState.create(positions, velocities, omegas,
                            radius=params.bead_radius if radius is None else radius,
                            mass=params.bead_mass if mass is None else mass)


@dataclass(frozen=True)
class SettledBed:
    """Result of `fill_and_settle`. `settled` is False if t_max came first."""

    beads: BeadState
    contacts: ContactState
    settle_time: float  # simulated settling time [s]
    ke_per_bead: float  # final mean kinetic energy per bead [J]
    ke_threshold: float  # ke_tol m g R [J]
    settled: bool
    steps: int


def fill_and_settle(params: MechParams, effects: Effects, n: int, seed: int, *,
                    ke_tol: float = 1e-4, t_min: float = 0.1, t_max: float = 5.0,
                    check_every: float = 0.01, radius=None, mass=None) -> SettledBed:
    """Random insertion (seeded) and settling in the drum at rest (module docstring).

    `radius` and `mass` (n,): each bead's own (a polydisperse bed, inserted largest first by
    `random_positions_sized`); None: all of the params' bead. Without gravity (effects.gravity
    off) there is nothing to settle: the inserted beads are returned at rest."""
    from dem.simulate import Simulation

    if radius is None:
        x = random_positions(params, n, seed)
    else:
        x = random_positions_sized(params, radius, seed)
    still = params.with_(drum_speed=0.0)
    sim = Simulation(still, effects, place(still, x, radius=radius, mass=mass))
    threshold = ke_tol * params.bead_mass * params.gravity * params.bead_radius
    if not effects.gravity:
        return SettledBed(sim.beads, sim.contacts, 0.0, 0.0, threshold, True, 0)
    every = max(1, int(round(check_every / sim.dt)))
    ke = math.inf
    while sim.time < t_max:
        sim.advance(every)
        e = sim.energy()
        ke = (e["kinetic"] + e["rotational"]) / n
        if sim.time >= t_min and ke < threshold:
            break
    return SettledBed(sim.beads, sim.contacts, sim.time, ke, threshold, ke < threshold, sim.step)
