"""Constant directional torque rolling resistance (LIGGGHTS `rolling_friction cdt`).

For a contact with elastic normal force F_el, rolling radius R_r (R* = R_i R_j/(R_i + R_j)
for two beads; the lever arm R_i - delta/2 on a wall, as LIGGGHTS) and relative angular
velocity w_r, the torque
on this bead is

    T_r = -mu_r F_el R_r w_r / |w_r|,   minus its component along the normal n (no torsion),

and the other body receives -T_r. Unlike LIGGGHTS, which takes w_r = omega_i on a wall, the
wall's own angular velocity is subtracted (w_r = omega_i - Omega z): a bead carried in
solid-body rotation with the drum does not roll and feels no rolling torque
(`MechParams.wall_rolling_relative = False` restores LIGGGHTS' convention).
"""
from __future__ import annotations

import math

from numba import njit


@njit(cache=True, error_model="numpy")
def cdt_rolling_torque(wr1, wr2, wr3, n1, n2, n3, mu_r, F_el, R_roll):
    """Rolling-resistance torque on this bead [N m], as (T1, T2, T3); zero when w_r = 0."""
    wr_sq = wr1 * wr1 + wr2 * wr2 + wr3 * wr3
    if wr_sq == 0.0:
        return 0.0, 0.0, 0.0
    s = -mu_r * F_el * R_roll / math.sqrt(wr_sq)
    T1 = s * wr1
    T2 = s * wr2
    T3 = s * wr3
    tn = T1 * n1 + T2 * n2 + T3 * n3
    return T1 - tn * n1, T2 - tn * n2, T3 - tn * n3
