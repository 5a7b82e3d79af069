"""Conservation laws: energy without damping and friction, momentum in bead-bead contacts."""

import numpy as np
import pytest

from dem.effects import Effects
from dem.fill import place, random_positions, random_positions_sized
from dem.params import MechParams
from dem.simulate import Simulation


def paper_bead(**kw):
    base = dict(bead_radius=2.5e-3, dry_mass=63.5e-6, water_content=0.33, youngs_modulus=25e9,
                stiffness_scaling=1e-3, restitution=1.0, friction=0.0, rolling_friction=0.0)
    base.update(kw)
    return MechParams(**base)


def count_collisions(sim, n_steps, every):
    """Advance, counting pair and wall contacts that start (sampled every `every` steps)."""
    started, prev = 0, set()
    for _ in range(n_steps // every):
        sim.advance(every)
        pc, wc = sim.pair_contacts(), sim.wall_contacts()
        now = {("p", int(i), int(j)) for i, j in zip(pc.i, pc.j)}
        now |= {("w", int(i), int(k)) for i, k in zip(wc.i, wc.kind)}
        started += len(now - prev)
        prev = now
    return started


def energy_drift(gravity, dt_factor):
    """Relative change of the total energy of 20 beads (E = 25 MPa, e = 1, mu = 0, random
    velocities ~0.5 m/s, still paper drum) over 0.8 s, and the number of collisions."""
    p = paper_bead()
    p = p.with_(time_step=p.dt * dt_factor)
    x = random_positions(p, 20, seed=3)
    v = np.random.default_rng(4).normal(0.0, 0.3, (20, 3))
    sim = Simulation(p, Effects(gravity=gravity, rolling_friction=False), place(p, x, v))
    e0 = sim.energy()["total"]
    ke0 = 0.5 * p.bead_mass * float(np.sum(v ** 2))
    every = int(round(20 / dt_factor))
    collisions = count_collisions(sim, int(round(0.8 / p.time_step)) // every * every, every)
    return (sim.energy()["total"] - e0) / ke0, collisions


@pytest.mark.parametrize("gravity", [False, True])
def test_energy_conserved_without_damping_and_friction(gravity):
    """No damping, no friction: after >= 100 collisions (bead-bead and bead-wall) the total
    mechanical energy (kinetic + rotational + elastic Hertz, + m g y with gravity) is the
    initial one within 0.1 % of the kinetic energy at a quarter of the automatic time step
    (0.05 Rayleigh time). At the automatic step itself (0.2 Rayleigh time, the anchor's; ~13
    steps per collision at 0.5 m/s) the drift is 0.17 % (no gravity, 150 collisions) and
    0.29 % (gravity, 250 collisions): velocity Verlet's error per undamped Hertz collision,
    which falls by more than 4 when dt falls by 4 (measured: by 13-60)."""
    drift_quarter, collisions = energy_drift(gravity, 0.25)
    drift_full, _ = energy_drift(gravity, 1.0)
    assert collisions >= 100
    assert abs(drift_quarter) < 1e-3
    assert abs(drift_quarter) < abs(drift_full) / 4.0


def test_momentum_conserved_in_oblique_spinning_bead_collision():
    """Two spinning beads collide obliquely with friction, damping and rolling friction
    (no gravity, away from the walls): the total linear momentum and the angular momentum
    about the origin, sum m x x v + I omega, are conserved to rounding."""
    p = paper_bead(restitution=0.5, friction=0.5, rolling_friction=0.05)
    R = p.bead_radius
    x = [[-1.2 * R, 0.3 * R, 0.0], [1.2 * R, -0.4 * R, 0.1 * R]]
    v = [[0.4, 0.05, 0.02], [-0.3, 0.0, -0.01]]
    w = [[10.0, -30.0, 50.0], [-20.0, 5.0, 0.0]]
    sim = Simulation(p, Effects(gravity=False, rolling_friction=True), place(p, x, v, w))

    def momenta(s):
        b = s.beads
        P = (b.mass[:, None] * b.v).sum(axis=0)
        L = (b.mass[:, None] * np.cross(b.x, b.v)).sum(axis=0) + (b.inertia[:, None] * b.omega).sum(axis=0)
        return P, L

    P0, L0 = momenta(sim)
    touched = 0
    for _ in range(2000):
        sim.advance(1)
        touched += len(sim.pair_contacts().i)
    P1, L1 = momenta(sim)
    assert touched > 5  # steps in contact: they did collide
    assert len(sim.wall_contacts().i) == 0
    assert np.all(np.abs(P1 - P0) < 1e-12 * np.abs(P0).max())
    assert np.all(np.abs(L1 - L0) < 1e-11 * np.abs(L0).max())
    assert sim.energy()["total"] < 0.5 * p.bead_mass * (0.4 ** 2 + 0.3 ** 2)  # dissipated


def polydisperse_energy_drift(gravity, dt_factor):
    """`energy_drift` of a polydisperse bed: 24 beads with diameters lognormal about 4 mm (sd
    1 mm, truncated to 2.5-6 mm), masses from their volumes at the paper bead's density."""
    rng = np.random.default_rng(11)
    d = np.exp(rng.normal(np.log(4e-3), 0.25, 200))
    radius = 0.5 * d[(d > 2.5e-3) & (d < 6e-3)][:24]
    p = paper_bead(size_range=(float(radius.min()), float(radius.max())))
    p = p.with_(time_step=p.dt * dt_factor)
    mass = p.bead_mass_of(radius)
    x = random_positions_sized(p, radius, seed=5)
    v = rng.normal(0.0, 0.3, (radius.size, 3))
    sim = Simulation(p, Effects(gravity=gravity, rolling_friction=False),
                     place(p, x, v, radius=radius, mass=mass))
    e0 = sim.energy()["total"]
    ke0 = 0.5 * float(mass @ np.sum(v ** 2, axis=1))
    every = int(round(20 / dt_factor))
    collisions = count_collisions(sim, int(round(0.8 / p.time_step)) // every * every, every)
    return (sim.energy()["total"] - e0) / ke0, collisions


@pytest.mark.parametrize("gravity", [False, True])
def test_energy_conserved_in_a_polydisperse_elastic_bed(gravity):
    """As `test_energy_conserved_without_damping_and_friction` with beads of 2.5-6 mm: every
    pair's R* and m* and each bead's own wall contact keep the ledger (kinetic + rotational +
    elastic Hertz of every contact with its own R*, + m_i g y_i) within 0.1 % of the kinetic
    energy at a quarter of the automatic step (which is the smallest bead's), and the error
    falls with the step as velocity Verlet's does."""
    drift_quarter, collisions = polydisperse_energy_drift(gravity, 0.25)
    drift_full, _ = polydisperse_energy_drift(gravity, 1.0)
    assert collisions >= 100
    assert abs(drift_quarter) < 1e-3
    assert abs(drift_quarter) < abs(drift_full) / 4.0
