"""Single impacts against closed-form contact mechanics (Hertz; Chung & Ooi 2011 tests 1-5).

Each impact is stepped one step at a time and observed after every step. Theory (Johnson,
Contact Mechanics §11.4), written out here independently of dem.contact.normal_hertz:

    delta_max = (15 m* v^2 / (16 Y* sqrt(R*)))^(2/5)
    t_c       = 2 (delta_max / v) * sqrt(pi) Gamma(7/5) / Gamma(9/10)
"""
import math

import numpy as np
import pytest

from dem.drum import concave_equivalent_radius
from dem.effects import Effects
from dem.fill import place
from dem.params import MechParams, effective_modulus
from dem.simulate import Simulation

NO_GRAVITY = Effects(gravity=False, rolling_friction=False)


def hertz_theory(m_eff, R_eff, Y_eff, v):
    d_max = (15.0 * m_eff * v * v / (16.0 * Y_eff * math.sqrt(R_eff))) ** 0.4
    t_c = 2.0 * d_max / v * math.sqrt(math.pi) * math.gamma(1.4) / math.gamma(0.9)
    return d_max, t_c


def observe_impact(sim, overlap, max_steps):
    """Step until the contact has opened again; return (duration, max overlap, steps)."""
    touching, n_touch, d_max = False, 0, 0.0
    for _ in range(max_steps):
        sim.advance(1)
        d = overlap(sim)
        if d > 0.0:
            touching = True
            n_touch += 1
            d_max = max(d_max, d)
        elif touching:
            return n_touch * sim.dt, d_max
    raise AssertionError("the contact did not end")


def wall_params(E, nu, rho, R, *, e=1.0, mu=0.0, E_wall=200e9, nu_wall=0.3, R_drum=0.06,
                L=0.04, cylinder_radius="concave", dt=None):
    m = rho * 4.0 / 3.0 * math.pi * R ** 3
    return MechParams(bead_radius=R, dry_mass=m, youngs_modulus=E, poisson_ratio=nu,
                      wall_youngs_modulus=E_wall, wall_poisson_ratio=nu_wall, restitution=e,
                      friction=mu, rolling_friction=0.0, drum_radius=R_drum, drum_length=L,
                      time_step=dt, cylinder_radius=cylinder_radius)


def time_step_for(p, m_eff, R_eff, Y_eff, v, per_contact=2000):
    return hertz_theory(m_eff, R_eff, Y_eff, v)[1] / per_contact


# ---- undamped normal impacts -----------------------------------------------------------------

@pytest.mark.parametrize("mode", ["concave", "bead"])
def test_normal_impact_on_cylinder_matches_hertz(mode):
    """Paper bead (5 mm, 84.5 mg, 25 GPa) on the steel drum wall at 1 m/s: duration and
    maximum overlap within 0.2 % of Hertz with the cylinder's R* (concave sqrt(R R') or R).
    The two radius models differ by 0.43 % in t_c, so the test tells them apart."""
    R, v = 2.5e-3, 1.0
    p = wall_params(25e9, 0.4, 84.5e-6 / (4 / 3 * math.pi * R ** 3), R, cylinder_radius=mode)
    R_eff = concave_equivalent_radius(R, p.drum_radius) if mode == "concave" else R
    Y = effective_modulus(25e9, 0.4, 200e9, 0.3)
    p = p.with_(time_step=time_step_for(p, p.bead_mass, R_eff, Y, v))
    y0 = -(p.drum_radius - R) + 2 * v * p.time_step  # touches after two steps
    sim = Simulation(p, NO_GRAVITY, place(p, [[0.0, y0, 0.0]], [[0.0, -v, 0.0]]))
    t_c, d_max = observe_impact(sim, lambda s: s.contacts.wall_delta[0, 0], 10000)
    d_th, t_th = hertz_theory(p.bead_mass, R_eff, Y, v)
    assert t_c == pytest.approx(t_th, rel=2e-3)
    assert d_max == pytest.approx(d_th, rel=2e-3)
    assert sim.v[0, 1] == pytest.approx(v, rel=1e-3)  # e = 1: full rebound


def test_normal_impact_on_flat_cap_chung_ooi_test2():
    """Chung & Ooi test 2 (sphere on a rigid plane): Al alloy, E = 70 GPa, nu = 0.3,
    rho = 2699 kg/m3, R = 0.1 m, v = 0.2 m/s, on an end cap made rigid (E_wall = 1e30)."""
    R, v = 0.1, 0.2
    p = wall_params(70e9, 0.3, 2699.0, R, E_wall=1e30, R_drum=1.0, L=1.0)
    Y = 70e9 / (1 - 0.3 ** 2)
    p = p.with_(time_step=time_step_for(p, p.bead_mass, R, Y, v))
    z0 = 0.5 * p.drum_length - R - 2 * v * p.time_step
    sim = Simulation(p, NO_GRAVITY, place(p, [[0.0, 0.0, z0]], [[0.0, 0.0, v]]))
    t_c, d_max = observe_impact(sim, lambda s: s.contacts.wall_delta[0, 1], 10000)
    d_th, t_th = hertz_theory(p.bead_mass, R, Y, v)
    assert t_c == pytest.approx(t_th, rel=2e-3)
    assert d_max == pytest.approx(d_th, rel=2e-3)
    assert sim.v[0, 2] == pytest.approx(-v, rel=1e-3)


def test_normal_impact_of_two_beads_chung_ooi_test1():
    """Chung & Ooi test 1 (glass): E = 48 GPa, nu = 0.2, rho = 2800, R = 0.01 m, +-10 m/s;
    m* = m/2, R* = R/2. Momentum is conserved to rounding."""
    R, v = 0.01, 10.0
    p = wall_params(48e9, 0.2, 2800.0, R, R_drum=0.2, L=0.1)
    Y = effective_modulus(48e9, 0.2, 48e9, 0.2)
    m = p.bead_mass
    p = p.with_(time_step=time_step_for(p, m / 2, R / 2, Y, 2 * v))
    gap = 2 * 2 * v * p.time_step
    x = [[-R - gap / 2, 0.0, 0.0], [R + gap / 2, 0.0, 0.0]]
    sim = Simulation(p, NO_GRAVITY, place(p, x, [[v, 0, 0], [-v, 0, 0]]))

    def pair_overlap(s):
        c = s.contacts
        return float(c.pair_delta.max()) if len(c.pair_delta) else 0.0

    t_c, d_max = observe_impact(sim, pair_overlap, 10000)
    d_th, t_th = hertz_theory(m / 2, R / 2, Y, 2 * v)
    assert t_c == pytest.approx(t_th, rel=2e-3)
    assert d_max == pytest.approx(d_th, rel=2e-3)
    assert sim.v[0, 0] == pytest.approx(-v, rel=1e-3)
    assert abs(sim.v[:, 0].sum()) < 1e-12 * v


# ---- damped normal impacts: restitution -----------------------------------------------------

def rebound(p, on_wall, v):
    """Ratio of rebound to impact normal speed, wall (cylinder) or two beads."""
    R = p.bead_radius
    if on_wall:
        y0 = -(p.drum_radius - R) + 2 * v * p.time_step
        sim = Simulation(p, NO_GRAVITY, place(p, [[0.0, y0, 0.0]], [[0.0, -v, 0.0]]))
        observe_impact(sim, lambda s: s.contacts.wall_delta[0, 0], 20000)
        return sim.v[0, 1] / v
    gap = 4 * v * p.time_step
    x = [[-R - gap / 2, 0.0, 0.0], [R + gap / 2, 0.0, 0.0]]
    sim = Simulation(p, NO_GRAVITY, place(p, x, [[v, 0, 0], [-v, 0, 0]]))
    observe_impact(sim, lambda s: float(s.contacts.pair_delta.max()), 20000)
    return -sim.v[0, 0] / v


@pytest.mark.parametrize("e", [0.2, 0.5, 0.9])
@pytest.mark.parametrize("on_wall", [True, False])
def test_restitution_equals_the_scene_value(e, on_wall):
    """Damped Hertz (beta = ln e / sqrt(ln^2 e + pi^2), not clipped): rebound / impact
    speed = e within 1 %, bead on the cylinder and bead on bead (paper bead, E = 25 MPa)."""
    R, v = 2.5e-3, 0.5
    p = wall_params(25e6, 0.4, 1291.0, R, e=e)
    Y = p.Y_eff_bead_wall if on_wall else p.Y_eff_bead_bead
    m_eff = p.bead_mass if on_wall else p.bead_mass / 2
    p = p.with_(time_step=time_step_for(p, m_eff, R, Y, v, per_contact=1000))
    assert rebound(p, on_wall, v) == pytest.approx(e, rel=1e-2)


# ---- oblique impacts (Chung & Ooi test 5, sliding regime) --------------------------------------

@pytest.mark.parametrize("psi", [8.0, 12.0])
def test_oblique_impact_gross_sliding(psi):
    """Chung & Ooi test 5 with its steel sphere (E = 208 GPa, nu = 0.3, rho = 7850) on a
    steel plane, V_n = 5 m/s, e = 1, mu = 0.3. With normalised incidence
    psi = V_t / (mu V_n) > 3.5 (1 + e) = 7 the contact slides throughout (the slip velocity
    of the contact point falls by 3.5 mu (1 + e) V_n during the impact), and the impulse
    balance gives V_t' = V_t - mu (1 + e) V_n and R omega' = -(m R^2/I) mu (1 + e) V_n
    (= -5 mu V_n for e = 1): normalised V_t'/(mu V_n) = psi - 2, R omega'/(mu V_n) = -5.
    R is taken as 1 mm (the paper's 10 um only rescales time). The torque's lever arm is
    R - delta/2 (LIGGGHTS), not the rigid-body R, so the spin must fall short of the impulse
    theory by a fraction between 0 and delta_max/(2R) (0.43 % here; measured 0.35 %)."""
    R, Vn, mu = 1e-3, 5.0, 0.3
    Vt = psi * mu * Vn
    p = wall_params(208e9, 0.3, 7850.0, R, mu=mu, E_wall=208e9, R_drum=0.05, L=0.05)
    p = p.with_(time_step=time_step_for(p, p.bead_mass, R, p.Y_eff_bead_wall, Vn))
    z0 = 0.5 * p.drum_length - R - 2 * Vn * p.time_step
    sim = Simulation(p, NO_GRAVITY, place(p, [[0.0, 0.0, z0]], [[Vt, 0.0, Vn]]))
    _, d_max = observe_impact(sim, lambda s: s.contacts.wall_delta[0, 1], 20000)
    assert sim.v[0, 2] == pytest.approx(-Vn, rel=1e-3)
    assert sim.v[0, 0] / (mu * Vn) == pytest.approx(psi - 2.0, rel=2e-3)
    # spin about y: the contact at +z with friction -x gives torque (R z) x (-F x) = -R F y
    spin_ratio = R * sim.omega[0, 1] / (mu * Vn) / -5.0
    assert 1.0 - d_max / (2 * R) <= spin_ratio < 1.0
    assert abs(sim.omega[0, 0]) < 1e-9 and abs(sim.omega[0, 2]) < 1e-9


# ---- unequal beads: R* = R1 R2 / (R1 + R2), m* = m1 m2 / (m1 + m2) -------------------------

def bidisperse_pair(e, v, R1=1.5e-3, R2=2.5e-3, rho=970.0 * 1.33, E=25e9, nu=0.4):
    """A 3 mm and a 5 mm bead (the paper's material at its real modulus) head-on at +-v, the
    step 1/2000 of the Hertz duration; returns (sim, m1, m2, R*, m*, Y*)."""
    m1, m2 = (rho * 4.0 / 3.0 * math.pi * R ** 3 for R in (R1, R2))
    p = wall_params(E, nu, rho, R2, e=e, R_drum=0.2, L=0.1)
    R_eff, m_eff = R1 * R2 / (R1 + R2), m1 * m2 / (m1 + m2)
    Y = effective_modulus(E, nu, E, nu)
    p = p.with_(time_step=time_step_for(p, m_eff, R_eff, Y, 2 * v), size_range=(R1, R2))
    gap = 4 * v * p.time_step
    x = [[-R1 - gap / 2, 0.0, 0.0], [R2 + gap / 2, 0.0, 0.0]]
    beads = place(p, x, [[v, 0, 0], [-v, 0, 0]], radius=[R1, R2], mass=[m1, m2])
    return Simulation(p, NO_GRAVITY, beads), m1, m2, R_eff, m_eff, Y


def test_bidisperse_head_on_impact_matches_hertz_with_the_pairs_effective_radius_and_mass():
    """3 mm on 5 mm at 2 x 0.5 m/s, undamped: duration and largest overlap within 0.2 % of
    Hertz with R* and m* of the pair (equal beads' R/2, m/2 would be 23 % and 13 % off), the
    elastic rebound of unequal masses v1' = ((m1 - m2) v1 + 2 m2 v2)/(m1 + m2), momentum to
    rounding."""
    v = 0.5
    sim, m1, m2, R_eff, m_eff, Y = bidisperse_pair(1.0, v)
    p0 = sim.v[:, 0] @ np.array([m1, m2])
    t_c, d_max = observe_impact(sim, lambda s: float(s.contacts.pair_delta.max()), 20000)
    d_th, t_th = hertz_theory(m_eff, R_eff, Y, 2 * v)
    assert t_c == pytest.approx(t_th, rel=2e-3)
    assert d_max == pytest.approx(d_th, rel=2e-3)
    assert sim.v[0, 0] == pytest.approx(((m1 - m2) * v - 2 * m2 * v) / (m1 + m2), rel=1e-3)
    assert sim.v[1, 0] == pytest.approx(((m2 - m1) * -v + 2 * m1 * v) / (m1 + m2), rel=1e-3)
    assert abs(sim.v[:, 0] @ np.array([m1, m2]) - p0) < 1e-12 * m2 * v


@pytest.mark.parametrize("e", [0.3, 0.7])
def test_bidisperse_restitution_is_the_scene_value(e):
    """The damping law with m* of the unequal pair gives the relative rebound speed e v."""
    v = 0.5
    sim, *_ = bidisperse_pair(e, v)
    observe_impact(sim, lambda s: float(s.contacts.pair_delta.max()), 40000)
    assert (sim.v[1, 0] - sim.v[0, 0]) / (2 * v) == pytest.approx(e, rel=3e-3)
