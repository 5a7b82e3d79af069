"""Beds and rolling: a settled bed stays at rest; rolling friction stops a rolling bead."""
import math

import numpy as np
import pytest

from dem.drum import concave_equivalent_radius
from dem.effects import Effects
from dem.fill import fill_and_settle, place
from dem.params import MechParams
from dem.simulate import Simulation

PAPER = dict(bead_radius=2.5e-3, dry_mass=63.5e-6, water_content=0.33, youngs_modulus=25e9,
             stiffness_scaling=1e-3, restitution=0.5, friction=0.5, rolling_friction=0.01)


def test_settled_bed_in_a_still_drum_stays_at_rest():
    """150 beads filled and settled in the still paper drum (E = 25 MPa, e = 0.5, mu = 0.5,
    mu_r = 0.01): over 0.5 s more the kinetic energy does not grow, no bead moves more than
    R/100, none is ever faster than 5 mm/s and at the end none faster than 0.1 mm/s
    (measured: 5.6 um, 2e-7 m/s). A spurious energy source in the contact law, e.g.
    a wrong sign of damping or a history that is not reset, makes beds creep or boil)."""
    p = MechParams(**PAPER)
    bed = fill_and_settle(p, Effects(), 150, seed=7)
    assert bed.settled
    sim = Simulation(p, Effects(), bed.beads, bed.contacts)
    x0 = sim.x.copy()
    ke0 = bed.ke_per_bead
    speeds = []
    for _ in range(25):
        sim.run_for(0.02)
        speeds.append(np.linalg.norm(sim.v, axis=1).max())
    e = sim.energy()
    ke1 = (e["kinetic"] + e["rotational"]) / sim.n
    assert ke1 <= ke0
    assert np.linalg.norm(sim.x - x0, axis=1).max() < p.bead_radius / 100
    assert max(speeds) < 5e-3
    assert speeds[-1] < 1e-4
    # the bed rests on the wall: every bead has a contact and the cylinder carries the weight
    wc = sim.wall_contacts()
    F_y = np.sum(wc.F_n[wc.kind == 0] * -sim.x[wc.i[wc.kind == 0], 1]
                 / np.hypot(sim.x[wc.i[wc.kind == 0], 0], sim.x[wc.i[wc.kind == 0], 1]))
    assert F_y == pytest.approx(sim.n * p.bead_mass * p.gravity, rel=0.02)


def rolling_bead(rolling_friction_on, mu_r, v0=0.05, duration=0.9):
    """One bead rolling without slip along +z on the bottom line of a still, 0.2 m long drum
    (which is straight along z), started at its equilibrium overlap. Returns times and v_z."""
    p = MechParams(**{**PAPER, "rolling_friction": mu_r}, drum_length=0.2)
    R = p.bead_radius
    R_eff = concave_equivalent_radius(R, p.drum_radius)
    delta_eq = (3 * p.bead_mass * p.gravity / (4 * p.Y_eff_bead_wall * math.sqrt(R_eff))) ** (2 / 3)
    y0 = -(p.drum_radius - R + delta_eq)
    # no slip at the contact point -(R - delta/2) n below the centre: omega_x = v / (R - delta/2)
    w0 = v0 / (R - 0.5 * delta_eq)
    sim = Simulation(p, Effects(gravity=True, rolling_friction=rolling_friction_on),
                     place(p, [[0.0, y0, -0.08]], [[0.0, 0.0, v0]], [[w0, 0.0, 0.0]]))
    t, vz = [], []
    for _ in range(int(duration / 0.005)):
        sim.run_for(0.005)
        t.append(sim.time)
        vz.append(sim.v[0, 2])
    return np.array(t), np.array(vz), sim


def test_rolling_friction_stops_a_rolling_bead_in_the_time_theory_gives():
    """CDT torque mu_r F_n R opposing the rolling, F_n = m g, rolling without slip:
    (m + I/R^2) dv/dt = -mu_r m g, i.e. dv/dt = -(5/7) mu_r g (I = 2/5 m R^2). From 0.05 m/s
    with mu_r = 0.01 the bead stops after t_s = 7 v0 / (5 mu_r g) = 0.714 s. Measured: the
    fitted deceleration within 1 % and the stop (first v_z <= 0) within 1 %."""
    mu_r, v0, g = 0.01, 0.05, 9.81
    t, vz, sim = rolling_bead(True, mu_r, v0)
    a_theory = 5.0 / 7.0 * mu_r * g
    moving = vz > 0.2 * v0
    slope = np.polyfit(t[moving], vz[moving], 1)[0]
    assert -slope == pytest.approx(a_theory, rel=1e-2)
    t_stop = t[np.argmax(vz <= 0.0)]
    assert vz.min() <= 0.0
    assert t_stop == pytest.approx(v0 / a_theory, rel=1e-2)
    assert abs(sim.v[0, 2]) < 2e-3  # and it stays (nearly) at rest


def test_rolling_bead_without_rolling_friction_keeps_rolling():
    """rolling_friction off: the same bead keeps its speed (within 0.1 % over 0.5 s)."""
    t, vz, _ = rolling_bead(False, 0.01, duration=0.5)
    assert np.all(np.abs(vz / 0.05 - 1.0) < 1e-3)


def contact_slip(sim):
    """Velocity of the bead's contact point minus the wall's there, bead 0 on the cylinder."""
    p = sim.params
    x, v, w = sim.x[0], sim.v[0], sim.omega[0]
    n = -np.array([x[0], x[1], 0.0]) / np.hypot(x[0], x[1])
    cr = p.bead_radius - 0.5 * sim.contacts.wall_delta[0, 0]
    u = p.drum_speed * np.cross([0.0, 0.0, 1.0], x - cr * n)  # the wall at the contact point
    return v + np.cross(w, -cr * n) - u, cr


def test_bead_in_a_turning_drum_rolls_with_the_wall():
    """One bead let go at the bottom of the drum turning counter-clockwise at 6 rpm (wall
    velocity +Omega R_drum along +x there; rolling friction off). Friction drags its contact
    point until it moves with the wall; from then on it rolls without slip, rocking about the
    bottom like a pendulum (undamped: nothing slips), so its spin averages Omega R_drum / c
    (c = R - delta/2), in the drum's own sense. Checks the sign and size of the wall velocity
    in the tangential force: the slip stays below 1e-3 of the wall speed, the mean spin over
    ~5 rocking periods (T = 2 pi sqrt(7 (R_drum - R) / (5 g)) = 0.57 s) is within 1 %
    (measured: slip 7e-7, spin 0.15 %)."""
    Omega = 2 * math.pi / 10
    p = MechParams(**{**PAPER, "rolling_friction": 0.0}, drum_speed=Omega)
    R = p.bead_radius
    R_eff = concave_equivalent_radius(R, p.drum_radius)
    delta_eq = (3 * p.bead_mass * p.gravity / (4 * p.Y_eff_bead_wall * math.sqrt(R_eff))) ** (2 / 3)
    sim = Simulation(p, Effects(rolling_friction=False),
                     place(p, [[0.0, -(p.drum_radius - R + delta_eq), 0.0]]))
    sim.run_for(0.3)
    spins, slips = [], []
    for _ in range(286):  # 2.86 s = 5 periods
        sim.run_for(0.01)
        slip, cr = contact_slip(sim)
        slips.append(np.linalg.norm(slip))
        spins.append(sim.omega[0, 2] * cr / (Omega * p.drum_radius))
    assert max(slips) < 1e-3 * Omega * p.drum_radius
    assert np.mean(spins) == pytest.approx(1.0, rel=1e-2)
    assert abs(sim.x[0, 0]) < 0.5 * R  # it stays near the bottom


def test_wall_rolling_torque_relative_to_the_turning_wall():
    """A bead resting in the turning drum at the drum's own spin Omega z (solid-body
    rotation at the contact) feels no CDT torque with the default convention; with
    LIGGGHTS' (omega_i alone) it feels mu_r F_el c against its spin."""
    Omega = 2 * math.pi / 10
    for relative, expected in ((True, 0.0), (False, 1.0)):
        p = MechParams(**PAPER, drum_speed=Omega, wall_rolling_relative=relative)
        R = p.bead_radius
        R_eff = concave_equivalent_radius(R, p.drum_radius)
        delta_eq = (3 * p.bead_mass * p.gravity / (4 * p.Y_eff_bead_wall * math.sqrt(R_eff))) ** (2 / 3)
        y0 = -(p.drum_radius - R + delta_eq)
        # the contact point moves with the wall: v = Omega z x x_i, omega = Omega z
        sim = Simulation(p, Effects(), place(p, [[0.0, y0, 0.0]], [[-Omega * y0, 0.0, 0.0]],
                                             [[0.0, 0.0, Omega]]))
        F_el = sim.contacts.wall_F_n[0, 0]
        cr = R - 0.5 * sim.contacts.wall_delta[0, 0]
        T_roll = -sim.beads.torque[0, 2]  # the tangential force is zero at set-up
        assert T_roll == pytest.approx(expected * p.rolling_friction * F_el * cr, abs=1e-15)


def test_faceted_cylinder_experiment_geometry():
    """cylinder_facets = 96 (the anchor mesh's count): a bead resting on a facet centre of
    the still drum is in flat Hertz contact (R* = R) with the plane at R_drum cos(pi/96)
    (59.968 mm, the anchor's facet-centre radius), and the facets turn with the drum."""
    n = 96
    p = MechParams(**PAPER, cylinder_facets=n)
    R, apothem = p.bead_radius, p.drum_radius * math.cos(math.pi / n)
    delta = 2e-6
    phi = (-24 + 0.5) * 2 * math.pi / n  # the facet centre just beside the bottom vertex
    r = apothem - R + delta
    sim = Simulation(p, Effects(gravity=False), place(p, [[r * math.cos(phi), r * math.sin(phi), 0.0]]))
    assert sim.contacts.wall_delta[0, 0] == pytest.approx(delta, rel=1e-6)
    assert sim.contacts.wall_F_n[0, 0] == pytest.approx(4 / 3 * p.Y_eff_bead_wall * math.sqrt(R) * delta ** 1.5, rel=1e-6)
    # the facets turn with the drum: hold the bead in place while half a facet passes
    turning = p.with_(drum_speed=2 * math.pi / n / (1000 * p.dt))  # half a facet in 500 steps
    sim = Simulation(turning, Effects(gravity=False), place(p, [[r * math.cos(phi), r * math.sin(phi), 0.0]]))
    sim.beads.v[:] = 0.0
    d0 = sim.contacts.wall_delta[0, 0]
    for _ in range(500):  # hold the bead still while the facets turn under it
        sim.advance(1)
        sim.beads.x[0] = [r * math.cos(phi), r * math.sin(phi), 0.0]
        sim.beads.v[:] = 0.0
    # after half a facet the vertex is under the bead: the facet plane is farther away
    expected = R - (apothem - r * math.cos(0.5 * 2 * math.pi / n))
    assert sim.contacts.wall_delta[0, 0] == pytest.approx(max(expected, 0.0), abs=1e-9)
    assert sim.contacts.wall_delta[0, 0] < d0
