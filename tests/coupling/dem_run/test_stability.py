"""DEM hard cases below the command line: overlapping beads come apart without
an explosion, the containment check names a bead that left the drum, the stable step (the
refusal threshold of `lyodrum dem`) is where a bed really blows up, and a bead too fast for soft
contacts really passes the wall. The command-line outcomes: tests/cli/test_dem_hard_cases.py.
"""
import math

import numpy as np
import pytest

from coupling.dem_run.stability import (BeadLeftDrum, check_containment, stable_time_step,
                                    wall_impact_overlap)
from dem.effects import Effects
from dem.fill import fill_and_settle, place
from dem.params import MechParams
from dem.simulate import Simulation

R = 2.5e-3
SMALL = dict(bead_radius=R, dry_mass=63.5e-6, water_content=0.33, stiffness_scaling=1e-3,
             drum_radius=0.02, drum_length=0.02)
NO_GRAVITY = Effects(gravity=False, rolling_friction=False)
GRAVITY = Effects(gravity=True, rolling_friction=True)


def inside(sim):
    p = sim.params
    rho = np.hypot(sim.x[:, 0], sim.x[:, 1])
    return bool(np.isfinite(sim.x).all() and rho.max() < p.drum_radius - 0.5 * R
                and np.abs(sim.x[:, 2]).max() < 0.5 * p.drum_length - 0.5 * R)


# ---------------------------------------------------------------- overlapping beads
def test_two_overlapping_beads_come_apart_with_at_most_their_elastic_energy():
    """Placed 20 % of a radius into each other, at rest, no gravity: they separate along the
    line of centres with equal and opposite momenta, and (e = 0.5) with less kinetic energy
    than the Hertz energy stored in the overlap."""
    p = MechParams(**SMALL)
    sim = Simulation(p, NO_GRAVITY, place(p, [[-R + 0.1 * R, 0, 0], [R - 0.1 * R, 0, 0]]))
    e0 = sim.energy()
    assert e0["elastic"] > 0 and e0["kinetic"] == 0
    sim.run_for(0.002)
    e1 = sim.energy()
    assert e1["elastic"] == 0.0  # apart
    assert np.linalg.norm(sim.x[1] - sim.x[0]) > 2 * R
    assert 0.1 * e0["elastic"] < e1["kinetic"] < e0["elastic"]  # damped, not amplified
    momentum = (sim.beads.mass[:, None] * sim.v).sum(axis=0)
    assert np.abs(momentum).max() <= 1e-12 * sim.beads.mass[0] * np.abs(sim.v).max()
    assert sim.v[0, 0] < 0 < sim.v[1, 0] and np.abs(sim.v[:, 1:]).max() == 0.0
    assert inside(sim)


def test_a_crowded_overlapping_cluster_relaxes_without_exploding():
    """27 beads on a cubic grid at 0.9 diameters (every neighbour 10 % overlapped) in the
    middle of the drum, no gravity: the mechanical energy never grows, no bead gets faster than
    if the whole initial elastic energy went into it, every bead stays inside the drum."""
    p = MechParams(**SMALL)
    g = 0.9 * 2 * R * np.arange(-1, 2)
    x = np.array([[a, b, c] for a in g for b in g for c in g])
    sim = Simulation(p, NO_GRAVITY, place(p, x))
    e0 = sim.energy()["total"]
    v_bound = math.sqrt(2 * e0 / p.bead_mass)
    for _ in range(50):
        sim.run_for(0.001)
        e = sim.energy()["total"]
        assert e <= e0 * (1 + 1e-9)
        assert np.linalg.norm(sim.v, axis=1).max() < v_bound
        assert inside(sim)
    assert sim.energy()["total"] < 0.5 * e0  # damped out mostly


# ---------------------------------------------------------------- a bead leaving the drum
def test_containment_passes_a_bed_touching_the_walls():
    p = MechParams(**SMALL)
    on_wall = [[0, -(p.drum_radius - R) - 0.01 * R, 0], [0, 0, 0.5 * p.drum_length - R + 0.01 * R]]
    check_containment(Simulation(p, NO_GRAVITY, place(p, on_wall)))


@pytest.mark.parametrize("x, words", [
    ([0.0, -0.0201, 0.0], ["bead 1 left the drum", "20.1 mm from the axis", "drum radius 20 mm"]),
    ([0.0, 0.0, 0.0102], ["bead 1 left the drum", "z = 10.2 mm", "half length 10 mm"]),
    ([np.nan, 0.0, 0.0], ["bead 1 has a non-finite position"]),
])
def test_containment_names_the_bead_that_left_and_when(x, words):
    p = MechParams(**SMALL)
    sim = Simulation(p, NO_GRAVITY, place(p, [[0, 0, 0], [0.005, 0, 0]]), step=7)
    sim.beads.x[1] = x
    with pytest.raises(BeadLeftDrum) as err:
        check_containment(sim)
    assert err.value.bead == 1 and err.value.time == pytest.approx(7 * sim.dt)
    for w in words:
        assert w in str(err.value)
    assert f"t = {7 * sim.dt:.6g} s" in str(err.value)


def test_a_bead_too_fast_for_soft_contacts_really_passes_the_wall():
    """Why `lyodrum dem` refuses it: at 2.5 kPa a bead at 5 m/s overlaps the wall by more
    than its radius by the Hertz estimate, and stepped at the automatic step its centre does
    leave the drum for a while (measured: 1.29 R_drum), unseen by a check at chunk ends."""
    p = MechParams(**{**SMALL, "stiffness_scaling": 1e-7, "drum_speed": 0.628})
    v = 5.0
    assert wall_impact_overlap(p, v) > R
    sim = Simulation(p, GRAVITY, place(p, [[0, 0, 0]], [[0, -v, 0]]))
    rho_max = 0.0
    for _ in range(300):
        sim.advance(1)
        rho_max = max(rho_max, float(np.hypot(*sim.x[0, :2])))
    assert rho_max > 1.1 * p.drum_radius
    # the same bead at the default stiffness: overlap a fraction of its radius, stays inside
    stiff = p.with_(stiffness_scaling=1e-3)
    assert wall_impact_overlap(stiff, v) < 0.5 * R
    sim = Simulation(stiff, GRAVITY, place(stiff, [[0, 0, 0]], [[0, -v, 0]]))
    for _ in range(200):
        sim.run_for(0.001)
        assert inside(sim)


def test_wall_impact_overlap_is_the_hertz_maximum():
    """delta_max = (15 m v^2 / (16 Y* sqrt(R)))^(2/5), written out again (Johnson §11.4)."""
    p = MechParams(**SMALL)
    v = 2.0
    Y = p.Y_eff_bead_wall
    assert wall_impact_overlap(p, v) == pytest.approx(
        (15 * p.bead_mass * v * v / (16 * Y * math.sqrt(R))) ** 0.4, rel=1e-12)
    # the undamped energy balance at the deepest point: 1/2 m v^2 = 8/15 Y* sqrt(R) delta^(5/2)
    d = wall_impact_overlap(p, v)
    assert 8 / 15 * Y * math.sqrt(R) * d ** 2.5 == pytest.approx(0.5 * p.bead_mass * v * v)


# ---------------------------------------------------------------- the stable step
def test_stable_step_is_five_automatic_steps_and_its_pieces():
    p = MechParams(**SMALL, drum_speed=0.628)
    s = stable_time_step(p)
    assert s["stable"] == min(s["rayleigh"], 0.5 * s["hertz"])
    assert s["auto"] == p.dt
    assert s["stable"] == pytest.approx(5 * s["auto"])  # both Rayleigh-limited here
    faster = stable_time_step(p, impact_speed=100.0)
    assert faster["hertz"] < s["hertz"] and faster["stable"] <= s["stable"]


def test_the_stable_step_settles_a_bed_and_twice_it_blows_up():
    """The refusal threshold's provenance: 30 beads in the 40 x 20 mm drum settle at the stable
    step (finite, inside, at rest), and blow up at twice it (the run reports non-finite
    positions)."""
    p = MechParams(**SMALL)
    stable = stable_time_step(p)["stable"]
    bed = fill_and_settle(p.with_(time_step=stable), GRAVITY, 30, seed=1)
    assert bed.settled
    sim = Simulation(p.with_(time_step=stable), GRAVITY, bed.beads, bed.contacts)
    assert inside(sim)
    with pytest.raises(FloatingPointError, match="non-finite"):
        fill_and_settle(p.with_(time_step=2 * stable), GRAVITY, 30, seed=1)


# ---------------------------------------------------------------- a 60 % filling, in stages
def test_staged_fill_is_reproducible_inside_and_without_deep_overlaps():
    from coupling.dem_run.staged_fill import staged_fill_and_settle

    p = MechParams(**SMALL)
    bed, stages = staged_fill_and_settle(p, GRAVITY, 138, seed=1)
    again, _ = staged_fill_and_settle(p, GRAVITY, 138, seed=1)
    assert stages > 1 and bed.settled and bed.beads.n == 138
    np.testing.assert_array_equal(bed.beads.x, again.beads.x)
    sim = Simulation(p, GRAVITY, bed.beads, bed.contacts)
    assert inside(sim)
    d = np.linalg.norm(sim.x[:, None] - sim.x[None], axis=2) + np.eye(138) * 1.0
    assert d.min() > 2 * R * (1 - 0.02)  # resting contacts only: overlaps below 2 % of d
    # the weight of the bed is carried: at rest it barely moves over 0.1 s (a bead or two
    # on top may still roll: settling stops on the mean kinetic energy, as dem.fill's)
    x0 = sim.x.copy()
    sim.run_for(0.1)
    moved = np.linalg.norm(sim.x - x0, axis=1)
    assert np.median(moved) < 0.01 * R and np.mean(moved) < 0.05 * R
