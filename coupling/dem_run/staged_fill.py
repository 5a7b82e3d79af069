"""Filling a drum beyond what one random insertion reaches: insertion in stages.

Random sequential insertion without overlap (`dem.fill`) stops at about 25-30 % of the drum's
volume; a settled random bed is denser (~55-60 %), so a drum filled to, say, 60 % of its
volume by the settled bed (36 % by the beads themselves) cannot be inserted in one go. Here,
as a pour in batches: insert what fits, let it settle with the drum at rest, then insert more
beads at random in the empty space above the settled bed (every new centre more than a bead
diameter above the highest bead), settle again, and so on until all are in. A stage that adds
no bead means the drum is full: `DrumFull` says how many fit. Stage k uses the seed
`seed + 7919 k` (stage 0 is `dem.fill`'s own insertion with `seed`), so the bed is reproducible.

A size distribution pours the same way with each bead's own radius and mass
(`staged_fill_sized`, largest first; docs/model.md §11).

Settling follows `dem.fill.fill_and_settle` (same thresholds): each stage settles until the
mean kinetic energy per bead is below 1e-4 m g R, after at least 0.1 s and at most 5 s.
"""
from __future__ import annotations

import math

import numpy as np

from dem.fill import SettledBed, insert_equal, place

SEED_STRIDE = 7919
MAX_STAGES = 30
#: a size distribution's stage leaves out a bead after this many failed attempts in a row and
#: tries the next (smaller) one, so that small beads fill what large ones cannot
SKIP_AFTER = 2000


class DrumFull(ValueError):
    """Not all beads fit even in stages (`placed` of `requested`)."""

    def __init__(self, placed: int, requested: int, stages: int):
        self.placed, self.requested, self.stages = placed, requested, stages
        super().__init__(f"only {placed} of {requested} beads fit by random insertion in "
                         f"{stages} stages, each above the settled bed")


def insert_partial(params, n: int, seed: int, max_attempts: int | None = None) -> np.ndarray:
    """Up to n random non-overlapping centres (k, 3) in the drum, as `dem.fill.random_positions`
    (gap 0.1 R from each other and the walls) but returning those that fit instead of failing."""
    x, placed = insert_equal(params, n, 0.1 * params.bead_radius, seed, max_attempts)
    return x[:placed].copy()


def _settle(params, effects, x, ke_tol=1e-4, t_min=0.1, t_max=5.0, check_every=0.01, **sizes):
    from dem.simulate import Simulation

    still = params.with_(drum_speed=0.0)
    sim = Simulation(still, effects, place(still, x, **sizes))
    threshold = ke_tol * params.bead_mass * params.gravity * params.bead_radius
    every = max(1, int(round(check_every / sim.dt)))
    ke = math.inf
    while sim.time < t_max:
        sim.advance(every)
        e = sim.energy()
        ke = (e["kinetic"] + e["rotational"]) / sim.n
        if sim.time >= t_min and ke < threshold:
            break
    return sim, ke, threshold


def staged_fill_and_settle(params, effects, n: int, seed: int) -> tuple[SettledBed, int]:
    """n beads inserted in stages above the settled bed (module docstring), settled at rest.

    Returns (the settled bed, the number of stages). Raises DrumFull when a stage adds no bead.
    Needs gravity (without it nothing settles and one insertion is all there is)."""
    x = insert_partial(params, n, seed)
    if len(x) == 0:
        raise DrumFull(0, n, 1)
    R = params.bead_radius
    total_t, total_steps, stages = 0.0, 0, 1
    candidates = int(math.ceil(0.35 * params.drum_radius ** 2 * params.drum_length
                               / (4.0 / 3.0 * R ** 3))) + 1  # more than one insertion places
    while True:
        sim, ke, threshold = _settle(params, effects, x)
        total_t += sim.time
        total_steps += sim.step
        if len(x) == n:
            bed = SettledBed(sim.beads, sim.contacts, total_t, ke, threshold, ke < threshold,
                             total_steps)
            return bed, stages
        if stages >= MAX_STAGES:
            raise DrumFull(len(x), n, stages)
        x = sim.x.copy()
        top = float(x[:, 1].max())
        new = insert_partial(params, candidates, seed + SEED_STRIDE * stages,
                             max_attempts=200 * candidates)
        new = new[new[:, 1] > top + 2.1 * R][: n - len(x)]
        if len(new) == 0:
            raise DrumFull(len(x), n, stages)
        x = np.vstack([x, new])
        stages += 1


def staged_fill_sized(params, effects, radius, mass, seed: int) -> tuple[SettledBed, int]:
    """`staged_fill_and_settle` of beads of their own radii and masses (a size distribution).

    Stage 0 inserts, largest first, what fits of all beads anywhere in the drum; each later
    stage inserts the beads still out, largest first, in the empty drum and keeps those whose
    surface is more than 0.1 R_min above the settled bed's highest surface. Each stage settles
    with the beads in the order they went in; the poured bed is then settled once more with
    the beads in their own order (bead i of `radius`), from rest: the pour's contact histories
    are not carried over. Raises DrumFull when a stage adds no bead."""
    from dem.fill import insert_sized

    radius, mass = np.asarray(radius, np.float64), np.asarray(mass, np.float64)
    n = radius.size
    order = np.argsort(-radius, kind="stable")  # bead indices, largest first
    x, ok = insert_sized(params, radius[order], seed, skip_after=SKIP_AFTER)
    if not ok.any():
        raise DrumFull(0, n, 1)
    ids, x = order[ok], x[ok]
    gap = 0.1 * float(radius.min())
    drum_volume = math.pi * params.drum_radius ** 2 * params.drum_length
    total_t, total_steps, stages = 0.0, 0, 1
    while len(ids) < n:
        sim, _, _ = _settle(params, effects, x, radius=radius[ids], mass=mass[ids])
        total_t += sim.time
        total_steps += sim.step
        if stages >= MAX_STAGES:
            raise DrumFull(len(ids), n, stages)
        x = sim.x.copy()
        top = float(np.max(x[:, 1] + radius[ids]))
        out = order[~np.isin(order, ids)]  # still out, largest first
        # candidates: the beads still out, repeated to more than one insertion places (as
        # the one-size pour's), largest first; each bead takes its first place above the bed
        reps = int(math.ceil(0.35 * drum_volume / float(np.sum(4.0 / 3.0 * math.pi
                                                                * radius[out] ** 3))))
        cand = np.sort(np.tile(out, max(reps, 1)), kind="stable")
        cand = cand[np.argsort(-radius[cand], kind="stable")]
        new, ok = insert_sized(params, radius[cand], seed + SEED_STRIDE * stages,
                               skip_after=SKIP_AFTER)
        keep = ok & (new[:, 1] - radius[cand] > top + gap)
        first = np.zeros(cand.size, bool)
        first[np.unique(np.where(keep, cand, -1), return_index=True)[1]] = True
        keep &= first
        if not keep.any():
            raise DrumFull(len(ids), n, stages)
        ids = np.concatenate([ids, cand[keep]])
        x = np.vstack([x, new[keep]])
        stages += 1
    poured = np.empty((n, 3))
    poured[ids] = x
    sim, ke, threshold = _settle(params, effects, poured, radius=radius, mass=mass)
    bed = SettledBed(sim.beads, sim.contacts, total_t + sim.time, ke, threshold, ke < threshold,
                     total_steps + sim.step)
    return bed, stages

