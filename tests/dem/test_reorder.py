"""The beads in spatial order (dem.reorder): an exact renumbering, the same physics, and a
sorted run reproducible bit for bit whatever its chunks, callbacks and checkpoints."""
import io

import numpy as np
import pytest

import dem.simulate
from dem.effects import Effects
from dem.fill import fill_and_settle
from dem.params import MechParams
from dem.reorder import inverse, renumber_pairs, spatial_order
from dem.simulate import Simulation

P = MechParams(bead_radius=2.5e-3, dry_mass=63.5e-6, water_content=0.33, youngs_modulus=25e9,
               stiffness_scaling=1e-3, drum_speed=0.6283185307179586)


def _pairs(n, rng, P_=300):
    i = rng.integers(0, n, 3 * P_)
    j = rng.integers(0, n, 3 * P_)
    keep = i < j
    key = np.unique(i[keep] * n + j[keep])[:P_]
    return key // n, key % n


def test_renumbering_a_list_keeps_it_sorted_flips_swapped_histories_and_round_trips_exactly():
    rng = np.random.default_rng(5)
    n = 80
    i, j = _pairs(n, rng)
    xi, F, d = rng.normal(size=(len(i), 3)), rng.random(len(i)), rng.random(len(i))
    order = rng.permutation(n).astype(np.int64)
    rank = inverse(order)
    a, b, xa, Fa, da = renumber_pairs(i, j, xi, F, d, rank)
    assert np.all(a < b)
    assert np.all(np.diff(a * n + b) > 0)  # sorted by (i, j), no duplicates
    # every pair is the old one under its new names, its history flipped when they swapped
    old = {(int(order[p]), int(order[q])) if order[p] < order[q] else (int(order[q]), int(order[p])):
           (s, order[p] > order[q]) for s, (p, q) in enumerate(zip(a, b))}
    assert len(old) == len(i)
    for k, (p, q) in enumerate(zip(i, j)):
        s, swapped = old[(int(p), int(q))]
        assert F[k] == Fa[s] and d[k] == da[s]
        assert np.array_equal(xa[s], -xi[k] if swapped else xi[k])
    back = renumber_pairs(a, b, xa, Fa, da, order)
    for got, want in zip(back, (i, j, xi, F, d)):
        assert np.array_equal(got, want)


def test_spatial_order_is_a_permutation_that_walks_the_cells_in_turn():
    rng = np.random.default_rng(6)
    x = rng.uniform(-0.05, 0.05, (500, 3))
    order = spatial_order(x, 0.01)
    assert np.array_equal(np.sort(order), np.arange(500))
    c = np.floor((x[order] - x.min(axis=0)) / 0.01).astype(int)
    dims = c.max(axis=0) + 1
    key = (c[:, 0] * dims[1] + c[:, 1]) * dims[2] + c[:, 2]
    assert np.all(np.diff(key) >= 0)


@pytest.fixture(scope="module")
def bed():
    return fill_and_settle(P, Effects(), 60, seed=2)


def test_a_sorted_run_is_the_same_physics_as_the_unsorted_one(bed):
    """Only the order of each bead's force sum differs: after 600 steps of a turning bed
    (rebuilds, live histories) the positions agree to rounding, and every reader sees the
    caller's bead order."""
    a = Simulation(P, Effects(), bed.beads, bed.contacts, sort=False)
    b = Simulation(P, Effects(), bed.beads, bed.contacts, sort=True)
    assert not np.array_equal(b._order, np.arange(60))  # the fill's numbering is not spatial
    a.advance(600)
    b.advance(600)
    assert a.contacts.builds > 2 and a.contacts.builds == b.contacts.builds
    assert np.abs(a.x - b.x).max() < 1e-12  # m: a bead moves ~1e-3 m in these steps
    assert np.abs(a.omega - b.omega).max() < 1e-6 * np.abs(a.omega).max()
    assert np.array_equal(a.contacts.pair_i, b.contacts.pair_i)
    assert np.array_equal(a.contacts.pair_j, b.contacts.pair_j)
    assert np.abs(a.contacts.pair_xi - b.contacts.pair_xi).max() < 1e-12


def test_a_sorted_run_does_not_depend_on_chunks_callbacks_or_a_checkpoint(bed, monkeypatch):
    """Re-sorts every 70 steps here: a run cut into chunks of 13 steps with a callback every
    45, and one stopped at step 320 (between two re-sorts), saved through an .npz and
    continued, are the run made in one go, bit for bit."""
    monkeypatch.setattr(dem.simulate, "SORT_PERIOD_STEPS", 70)
    a = Simulation(P, Effects(), bed.beads, bed.contacts, sort=True)
    a.advance(700)
    b = Simulation(P, Effects(), bed.beads, bed.contacts, sort=True, chunk=13)
    b.add_callback(lambda s: None, every=45)
    b.advance(320)
    buf = io.BytesIO()
    np.savez(buf, **b.get_state())
    buf.seek(0)
    c = Simulation.from_state(P, Effects(), dict(np.load(buf)), sort=True, chunk=13)
    assert np.array_equal(c._order, b._order)
    b.advance(380)
    c.advance(380)
    for sim in (b, c):
        for name in ("x", "v", "omega"):
            assert np.array_equal(getattr(a, name), getattr(sim, name))
        assert np.array_equal(a.contacts.pair_xi, sim.contacts.pair_xi)
        assert np.array_equal(a.contacts.wall_xi, sim.contacts.wall_xi)
    assert not np.array_equal(a._order, Simulation(P, Effects(), bed.beads, bed.contacts,
                                                   sort=True)._order)  # it did re-sort


def test_a_state_with_an_order_that_is_not_a_permutation_is_refused(bed):
    sim = Simulation(P, Effects(), bed.beads, bed.contacts, sort=True)
    state = sim.get_state()
    state["order"] = np.zeros(60, np.int64)
    with pytest.raises(ValueError, match="permutation"):
        Simulation.from_state(P, Effects(), state)
