"""Automatic time step: a fraction of the Rayleigh time and of the Hertz collision time.

    dt_R = pi R sqrt(rho / G) / (0.1631 nu + 0.8766),   G = E_used / (2 (1 + nu))

(the formula of LIGGGHTS `fix check/timestep/gran`, as in the anchor's in.common), with the
*used* (softened) bead modulus and the bead density rho = m / (4/3 pi R^3), and the undamped
Hertz duration (dem.contact.normal_hertz.hertz_contact_time) of the stiffest contact a bead
can have (bead-wall: the wall is stiffer than a bead) at the highest expected impact speed

    v_max = |Omega| R_drum + sqrt(2 g (2 R_drum))   (free fall across the drum onto the wall)

unless `MechParams.impact_speed` states it. Then

    dt = min(rayleigh_fraction dt_R, hertz_fraction t_c(v_max))      (defaults 0.2 and 0.1)

0.2 dt_R is what the LIGGGHTS anchor runs with; 0.1 t_c is LIGGGHTS' own warning threshold.
For the paper drum at stiffness_scaling 1e-3 (E = 25 MPa) both give ~2.0e-5 s.

A polydisperse bed (`MechParams.size_range`) takes the smallest bead R_min, at the beads' one
density: the Rayleigh time is ∝ R, and so is the Hertz time of a bead on the wall and of a pair
(m*^2/R* ∝ R^5 at equal density; two smallest beads make the shortest pair contact).
"""
from __future__ import annotations

import math

from dem.contact.normal_hertz import hertz_contact_time


def rayleigh_time(R: float, rho: float, E: float, nu: float) -> float:
    """dt_R = pi R sqrt(rho/G) / (0.1631 nu + 0.8766), G = E/(2(1+nu)) [s]."""
    G = E / (2.0 * (1.0 + nu))
    return math.pi * R * math.sqrt(rho / G) / (0.1631 * nu + 0.8766)


def expected_impact_speed(params) -> float:
    """v_max [m/s]: `params.impact_speed`, else |Omega| R_drum + sqrt(2 g 2 R_drum)."""
    if params.impact_speed is not None:
        return params.impact_speed
    return abs(params.drum_speed) * params.drum_radius + math.sqrt(4.0 * params.gravity * params.drum_radius)


def auto_time_step_parts(params) -> dict[str, float]:
    """The pieces of the automatic step [s] and the speed used: `rayleigh`, `hertz`,
    `impact_speed`, `dt`."""
    p = params
    R, m = p.bead_radius, p.bead_mass
    if p.size_range is not None:  # the smallest bead: every time scale here grows with R
        R = p.smallest_radius
        m = float(p.bead_mass_of(R))
    dt_R = rayleigh_time(R, p.bead_density, p.youngs_modulus_used, p.poisson_ratio)
    v = expected_impact_speed(p)
    t_c = hertz_contact_time(m, R, p.Y_eff_bead_wall, v)
    t_c_bb = hertz_contact_time(0.5 * m, 0.5 * R, p.Y_eff_bead_bead, v)
    t_c = min(t_c, t_c_bb)
    dt = min(p.rayleigh_fraction * dt_R, p.hertz_fraction * t_c)
    return dict(rayleigh=dt_R, hertz=t_c, impact_speed=v, dt=dt)


def auto_time_step(params) -> float:
    """min(rayleigh_fraction dt_R, hertz_fraction t_c(v_max)) [s] (module docstring)."""
    return auto_time_step_parts(params)["dt"]
