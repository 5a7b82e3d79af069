"""get_state / set_state: a continued run is the uninterrupted run, bit for bit."""
import io

import numpy as np

from dem.effects import Effects
from dem.fill import fill_and_settle
from dem.params import MechParams
from dem.simulate import Simulation

P = MechParams(bead_radius=2.5e-3, dry_mass=63.5e-6, water_content=0.33, youngs_modulus=25e9,
               stiffness_scaling=1e-3, drum_speed=0.6283185307179586)


def test_continuation_from_state_through_npz_is_bit_for_bit():
    """60 settled beads in the turning drum: 3000 steps at once vs 1300 steps, get_state,
    an .npz round trip, a new Simulation, 1700 steps (the Verlet list is rebuilt on both
    sides of the cut, histories are live)."""
    bed = fill_and_settle(P, Effects(), 60, seed=2)
    a = Simulation(P, Effects(), bed.beads, bed.contacts)
    b = Simulation(P, Effects(), bed.beads, bed.contacts)
    a.advance(3000)
    b.advance(1300)
    buf = io.BytesIO()
    np.savez(buf, **b.get_state())
    buf.seek(0)
    state = dict(np.load(buf))
    c = Simulation.from_state(P, Effects(), state)
    c.advance(1700)
    assert c.step == a.step and c.time == a.time
    assert a.contacts.builds > 2
    assert np.any(a.contacts.pair_xi != 0.0)
    for name in ("x", "v", "omega"):
        assert np.array_equal(getattr(a, name), getattr(c, name))
    assert np.array_equal(a.contacts.pair_xi, c.contacts.pair_xi)
    assert np.array_equal(a.contacts.wall_xi, c.contacts.wall_xi)


def test_set_state_rewinds_and_chunking_does_not_matter():
    bed = fill_and_settle(P, Effects(), 40, seed=3)
    a = Simulation(P, Effects(), bed.beads, bed.contacts, chunk=7)
    s0 = a.get_state()
    a.advance(500)
    x500 = a.x.copy()
    a.set_state(s0)
    assert a.step == 0
    a.chunk = 1000
    a.advance(500)
    assert np.array_equal(a.x, x500)


def test_callbacks_fire_on_multiples_of_every():
    bed = fill_and_settle(P, Effects(), 10, seed=4)
    sim = Simulation(P, Effects(), bed.beads, bed.contacts)
    seen = []
    sim.add_callback(lambda s: seen.append(s.step), every=30)
    sim.advance(100)
    sim.advance(50)
    assert seen == [30, 60, 90, 120, 150]


def test_contacts_views_agree_with_arrays():
    bed = fill_and_settle(P, Effects(), 80, seed=5)
    sim = Simulation(P, Effects(), bed.beads, bed.contacts)
    sim.advance(100)
    pc, wc = sim.pair_contacts(), sim.wall_contacts()
    assert len(pc.i) > 40 and np.all(pc.i < pc.j) and np.all(pc.F_n > 0) and np.all(pc.delta > 0)
    d = np.linalg.norm(sim.x[pc.i] - sim.x[pc.j], axis=1)
    assert np.allclose(pc.delta, 2 * P.bead_radius - d, rtol=1e-9, atol=1e-15)
    on_cyl = wc.kind == 0
    rho = np.hypot(sim.x[wc.i[on_cyl], 0], sim.x[wc.i[on_cyl], 1])
    assert np.allclose(wc.delta[on_cyl], rho + P.bead_radius - P.drum_radius, rtol=1e-9, atol=1e-15)
    # elastic Hertz force with the used modulus and the concave R*
    R_eff = P.bead_radius * np.sqrt(P.drum_radius / (P.drum_radius - P.bead_radius))
    assert np.allclose(wc.F_n[on_cyl], 4 / 3 * P.Y_eff_bead_wall * np.sqrt(R_eff) * wc.delta[on_cyl] ** 1.5)
