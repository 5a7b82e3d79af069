"""Filling a polydisperse drum (dem.fill): random insertion without overlaps, largest first, and
settling with each bead's own radius and mass."""
import numpy as np

from dem.effects import Effects
from dem.fill import fill_and_settle, random_positions_sized
from dem.params import MechParams


def bidisperse_params():
    # the paper's drum and material; a 3 mm / 5 mm pair of sizes (scenes/bidisperse.toml)
    return MechParams(bead_radius=2e-3, dry_mass=970 * 1.33 * 4 / 3 * np.pi * 2e-3 ** 3,
                      youngs_modulus=25e9, stiffness_scaling=1e-3, size_range=(1.5e-3, 2.5e-3))


def bidisperse_radii(n, seed=0):
    r = np.where(np.arange(n) % 2 == 0, 1.5e-3, 2.5e-3)
    np.random.default_rng(seed).shuffle(r)
    return r


def test_sized_insertion_does_not_overlap_and_stays_inside():
    """500 beads of 3 and 5 mm (the bidisperse scene's 250/250): every pair at least R_i + R_j
    apart, every bead its own radius inside the cylinder and the caps; reproducible."""
    p = bidisperse_params()
    r = bidisperse_radii(500)
    x = random_positions_sized(p, r, seed=1)
    d = np.linalg.norm(x[:, None] - x[None], axis=2) + np.eye(500)
    assert (d - (r[:, None] + r[None, :])).min() >= 0.0
    assert (np.hypot(x[:, 0], x[:, 1]) + r).max() <= p.drum_radius
    assert (np.abs(x[:, 2]) + r).max() <= p.drum_length / 2
    assert np.array_equal(x, random_positions_sized(p, r, seed=1))


def test_a_dense_bidisperse_insertion_fits_largest_first():
    """3200 beads, 28 % of the drum volume (the reach of one insertion of equal beads, 25-30 %)
    all placed without overlap: the large beads go in first, the small fill the gaps."""
    from scipy.spatial.distance import pdist

    p = bidisperse_params()
    r = bidisperse_radii(3200)
    volume = (4 / 3 * np.pi * r ** 3).sum() / (np.pi * p.drum_radius ** 2 * p.drum_length)
    assert volume > 0.28
    x = random_positions_sized(p, r, seed=2)
    assert (pdist(x) - pdist(r[:, None], lambda a, b: a[0] + b[0])).min() >= 0.0


def test_settled_bidisperse_bed_keeps_each_beads_radius_and_mass():
    p = bidisperse_params()
    r = bidisperse_radii(60)
    m = p.bead_mass_of(r)
    bed = fill_and_settle(p, Effects(gravity=True, rolling_friction=True), 60, 3,
                          radius=r, mass=m, t_max=2.0)
    assert bed.settled
    assert np.array_equal(bed.beads.radius, r) and np.array_equal(bed.beads.mass, m)
    assert np.allclose(bed.beads.inertia, 0.4 * m * r ** 2, rtol=1e-15)
    c = bed.contacts
    on = c.pair_delta > 0
    # resting contacts at the softened 25 MPa: overlaps a small fraction of the smaller bead
    assert (c.pair_delta[on] / np.minimum(r[c.pair_i[on]], r[c.pair_j[on]])).max() < 0.02
