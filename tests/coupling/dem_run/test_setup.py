"""The DEM's bed at t = 0 from a scene (coupling.dem_run.setup): each bead's own size and mass
for a size distribution, in placement and fill alike."""
import numpy as np
import pytest

from coupling.dem_run.setup import bead_sizes, initial_simulation, mechanics
from coupling.errors import InputError
from coupling.scene.load import load
from tests.common import ROOT

BIDISPERSE = ROOT / "scenes" / "bidisperse.toml"
PAPER = ROOT / "scenes" / "paper_drum.toml"
SMALL = ["drum.diameter=40 mm", "drum.length=20 mm", "effects.wall_conduction=false",
         "effects.bead_conduction=false", "effects.drying=false"]


def test_one_size_gives_the_params_bead_and_a_distribution_each_beads_own():
    assert bead_sizes(load(PAPER)) == {}
    sc = load(BIDISPERSE)
    sizes = bead_sizes(sc)
    assert np.array_equal(sizes["radius"], 0.5 * sc.beads.diameters())
    assert np.allclose(sizes["mass"], sc.beads.dry_masses() * 1.33, rtol=1e-15)


def test_placements_of_a_distribution_get_the_drawn_sizes_in_order():
    at = ('beads.at=[{ position = ["-8 mm", "-10 mm", "0 mm"] }, '
          '{ position = ["8 mm", "-10 mm", "0 mm"] }]')
    sc = load(BIDISPERSE, [*SMALL, "beads.count=2", at])
    params, eff = mechanics(sc)
    sim, info = initial_simulation(sc, params, eff)
    assert info["filling"] == "placement"
    assert np.array_equal(sim.beads.radius, 0.5 * sc.beads.diameters())
    assert np.allclose(sim.beads.inertia, 0.4 * sim.beads.mass * sim.beads.radius ** 2)


def test_a_bidisperse_bed_beyond_one_insertion_is_poured_in_stages():
    """227 beads of 3 and 5 mm are 36 % of the small drum's volume (the one-size pour's case of
    tests/cli/test_dem_hard_cases.py): one insertion, largest first, places part of them; the
    rest go in stages above the settled bed, small beads into what large ones leave, and the
    bed settles once more in the beads' own order: bead i has its drawn size and mass."""
    from scipy.spatial.distance import pdist

    sc = load(BIDISPERSE, [*SMALL, "beads.count=227"])
    params, eff = mechanics(sc)
    sim, info = initial_simulation(sc, params, eff)
    assert "stages" in info["filling"] and info["settled"]
    r = sim.beads.radius
    assert np.array_equal(r, 0.5 * sc.beads.diameters())
    assert np.allclose(sim.beads.mass, sc.beads.dry_masses() * 1.33, rtol=1e-15)
    overlap = pdist(r[:, None], lambda a, b: a[0] + b[0]) - pdist(sim.x)
    assert overlap.max() < 0.01 * r.min()  # resting contacts at 25 MPa, no interpenetration


def test_a_distribution_that_no_pour_holds_is_refused():
    """44 % of the drum's volume by beads: the pour stops with beads left out, exit 2."""
    sc = load(BIDISPERSE, [*SMALL, "beads.count=280"])
    params, eff = mechanics(sc)
    with pytest.raises(InputError) as info:
        initial_simulation(sc, params, eff)
    assert "beads.count" in info.value.keys and "in stages" in info.value.reason
