"""Collisional conduction in the thermal DEM: the heat of a short impact with the real modulus,
whatever modulus the mechanics used (docs/model.md §5; docs/sources.md §1.3 and §2).

Sun & Chen (1988): an impact between bodies i and j at normal approach speed v_0 conducts

    H = C pi a_max^2 sqrt(t_c) / (1/b_i + 1/b_j)      [J/K]  (heat per kelvin of difference)

with C = 0.87 (valid for a contact Fourier number k t_c / (rho c a_max^2) << 1: ~1e-2 for the
paper's beads at 0.1 m/s), the effusivities b = sqrt(rho c k), and the Hertz impact's largest
contact radius and duration

    a_max = (15 m* R*^2 v_0^2 / (16 E*))^(1/5),   t_c = 2.8683 (m*^2 / (R* E*^2 v_0))^(1/5)

(the prefactor `dem.contact.normal_hertz.HERTZ_TC_PREFACTOR`, exact; 2.87 is its rounding).

(a form with R* in place of R*^2 is not a length; the form here
is Hertz's: a_max^2 = R* delta_max, delta_max = (15 m* v_0^2 / (16 E* sqrt(R*)))^(2/5).)

Softened modulus (docs/sources.md §2). An impact is velocity-controlled: at the same v_0 a
softened contact lasts longer (t_c ∝ E*^(-2/5)) and presses harder than the real one, and the
static Hertz conductance of its force with the real modulus over-counts the real impact's heat
by (E*_real / E*_soft)^(4/15) (~6x at 1000x softening). So H is evaluated with E*_real from the
impact speed, which the softened mechanics keep (the r^(3/5) correction in closed form), and it
replaces the static conductance of a contact in the update where the contact is new.

Impact speed from the state of a contact seen during its impact: elastic energy balance of the
Hertz contact, ``v_0^2 = v_n^2 + (16/15) E*_soft sqrt(R*) delta^(5/2) / m*`` (exact for an
undamped impact; damping makes it a lower bound once the impact has dissipated).

Sampling (operator splitting). A contact touching at an update that did not touch at the previous
one is new. An impact shorter than the update interval dt_th is seen with probability
t_c,soft / dt_th (t_c,soft its duration in the softened mechanics), a longer one exactly once, so
each detected impact delivers ``H max(1, dt_th / t_c,soft)``: unbiased over impact phases.
The wall is isothermal (as everywhere in this DEM): 1/b_wall = 0.
"""
from __future__ import annotations

import math

from numba import njit

from dem.contact.geometry import cylinder_radius, pair_radius
from dem.contact.normal_hertz import hertz_contact_time
from dem.thermal.conductance_hertz import hertz_conductance
from reduced import bead
from reduced.bead import bead_inverse_effusivity

#: Sun & Chen's constant
C_SUN_CHEN = 0.87


@njit(cache=True)
def impact_speed(v_n, delta, Y_soft, R_eff, m_eff):
    """v_0 [m/s] of a Hertz impact seen at overlap delta [m] and normal speed v_n [m/s]."""
    if delta <= 0.0:
        return abs(v_n)
    return math.sqrt(v_n * v_n + 16.0 / 15.0 * Y_soft * math.sqrt(R_eff) * delta ** 2.5 / m_eff)


@njit(cache=True)
def impact_duration(v0, m_eff, R_eff, Y):
    """Hertz impact duration t_c [s] (`dem.contact.normal_hertz.hertz_contact_time`)."""
    return hertz_contact_time(m_eff, R_eff, Y, v0)


@njit(cache=True)
def impact_radius(v0, m_eff, R_eff, Y):
    """Largest Hertz contact radius a_max = (15 m* R*^2 v_0^2 / (16 Y*))^(1/5) [m]."""
    return (15.0 * m_eff * R_eff * R_eff * v0 * v0 / (16.0 * Y)) ** 0.2


@njit(cache=True)
def impact_heat(v0, m_eff, R_eff, Y_real, inv_b_sum):
    """Sun & Chen's heat per kelvin of one impact, H [J/K]; inv_b_sum = 1/b_i + 1/b_j
    [m^2 K s^(1/2) / J] (module docstring)."""
    if v0 <= 0.0:
        return 0.0
    a = impact_radius(v0, m_eff, R_eff, Y_real)
    return C_SUN_CHEN * math.pi * a * a * math.sqrt(impact_duration(v0, m_eff, R_eff, Y_real)) \
        / inv_b_sum


@njit(cache=True)
def sampled_impact_conductance(v0, m_eff, R_eff, Y_real, Y_soft, inv_b_sum, dt):
    """The conductance [W/K] that delivers ``H max(1, dt / t_c,soft)`` over an interval dt."""
    if v0 <= 0.0 or dt <= 0.0:
        return 0.0
    t_soft = impact_duration(v0, m_eff, R_eff, Y_soft)
    return impact_heat(v0, m_eff, R_eff, Y_real, inv_b_sum) * max(1.0, dt / t_soft) / dt


@njit(cache=True)
def pair_impact_kinematics(x, v, mass, radius, i, j, Y_soft):
    """(v_0, m*, R*) of the touching pair (i, j): the impact speed from its state now."""
    d0 = x[i, 0] - x[j, 0]
    d1 = x[i, 1] - x[j, 1]
    d2 = x[i, 2] - x[j, 2]
    r = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    v_n = ((v[i, 0] - v[j, 0]) * d0 + (v[i, 1] - v[j, 1]) * d1 + (v[i, 2] - v[j, 2]) * d2) / r
    R_eff = pair_radius(radius[i], radius[j])
    m_eff = mass[i] * mass[j] / (mass[i] + mass[j])
    return impact_speed(v_n, radius[i] + radius[j] - r, Y_soft, R_eff, m_eff), m_eff, R_eff


@njit(cache=True)
def wall_impact_kinematics(x, v, mass, radius, i, kind, R_drum, half_L, Y_soft):
    """(v_0, R*) of bead i on the cylinder (kind 0; R* = sqrt(R R')) or the nearer end cap
    (kind 1; R* = R); the wall moves tangentially, so only the bead's normal speed counts."""
    R = radius[i]
    if kind == 0:
        rho = math.sqrt(x[i, 0] * x[i, 0] + x[i, 1] * x[i, 1])
        v_n = (v[i, 0] * x[i, 0] + v[i, 1] * x[i, 1]) / rho
        delta = rho + R - R_drum
        R_eff = cylinder_radius(R, R_drum)
    else:
        v_n = v[i, 2]
        delta = R - (half_L - abs(x[i, 2]))
        R_eff = R
    return impact_speed(v_n, delta, Y_soft, R_eff, mass[i]), R_eff


@njit(cache=True)
def pair_impact_conductance(law, X, lam, x, v, mass, radius, i, j, Y_real, Y_soft, dt):
    """`sampled_impact_conductance` of the touching pair (i, j) seen now [W/K]."""
    v0, m_eff, R_eff = pair_impact_kinematics(x, v, mass, radius, i, j, Y_soft)
    inv_b = (bead_inverse_effusivity(law, X[i], lam[i])
             + bead_inverse_effusivity(law, X[j], lam[j]))
    return sampled_impact_conductance(v0, m_eff, R_eff, Y_real, Y_soft, inv_b, dt)


@njit(cache=True)
def wall_impact_conductance(law, X, lam, x, v, mass, radius, i, kind, R_drum, half_L, Y_real,
                            Y_soft, dt):
    """`sampled_impact_conductance` of bead i on the cylinder (kind 0; R* = sqrt(R R')) or on
    the nearer end cap (kind 1; R* = R), an isothermal wall [W/K]."""
    v0, R_eff = wall_impact_kinematics(x, v, mass, radius, i, kind, R_drum, half_L, Y_soft)
    return sampled_impact_conductance(v0, mass[i], R_eff, Y_real, Y_soft,
                                      bead_inverse_effusivity(law, X[i], lam), dt)


@njit(cache=True)
def touching_pair_conductance(law, X, lam, bed, i, j, F, Y_real, Y_soft, keys, n_new, dt,
                              pairs, collisional):
    """Contact conductance of the touching pair (i, j) [W/K]: Sun & Chen's sampled impact when
    collisional and the pair did not touch at the previous update, else static Hertz (when
    pairs); `bed = (radius, x, v, mass)`, `keys = (touch_keys, prev, new_keys)`: the previous
    update's sorted keys, the pointer into them (prev[0]) and the new keys, where it records
    its key i n + j at `n_new` (collisional)."""
    radius, x, v, mass = bed
    touch_keys, prev, new_keys = keys
    if collisional:
        key = i * lam.shape[0] + j
        t = prev[0]
        while t < touch_keys.shape[0] and touch_keys[t] < key:
            t += 1
        prev[0] = t
        new_keys[n_new] = key
        if not (t < touch_keys.shape[0] and touch_keys[t] == key):
            return pair_impact_conductance(law, X, lam, x, v, mass, radius, i, j, Y_real,
                                           Y_soft, dt)
    if pairs:
        R_eff = pair_radius(radius[i], radius[j])
        return hertz_conductance(bead.harmonic_mean(lam[i], lam[j]), F, R_eff, Y_real)
    return 0.0


@njit(cache=True)
def wall_impact_geometry(x, v, mass, radius, i, kind, R_drum, half_L, Y_real, Y_soft):
    """(H (1/b), t_c,soft): the heat per kelvin of bead i's impact on the cylinder (kind 0) or
    the nearer end cap (kind 1) times the bead's 1/b [m^2 s^(1/2)], and the impact's duration
    in the softened mechanics [s]; the impact speed as `wall_impact_conductance` takes it."""
    v0, R_eff = wall_impact_kinematics(x, v, mass, radius, i, kind, R_drum, half_L, Y_soft)
    if v0 <= 0.0:
        return 0.0, 1.0
    return (impact_heat(v0, mass[i], R_eff, Y_real, 1.0),
            impact_duration(v0, mass[i], R_eff, Y_soft))


@njit(cache=True)
def pair_impact_geometry(x, v, mass, radius, i, j, Y_real, Y_soft):
    """(H (1/b_i + 1/b_j), t_c,soft) of the touching pair (i, j), as `pair_impact_conductance`."""
    v0, m_eff, R_eff = pair_impact_kinematics(x, v, mass, radius, i, j, Y_soft)
    if v0 <= 0.0:
        return 0.0, 1.0
    return impact_heat(v0, m_eff, R_eff, Y_real, 1.0), impact_duration(v0, m_eff, R_eff, Y_soft)
