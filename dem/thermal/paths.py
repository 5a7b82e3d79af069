"""The heat paths beyond the paper in the thermal DEM: gas-gap conduction, wall radiation and
collisional conduction (docs/model.md §5), computed by the one thermal update
`dem.thermal.conduction.make_thermal_update` beside the static Hertz contacts, and the packed
parameters `pp` they read (`path_params`). A scene without them compiles the variant whose
path branches are removed, which computes exactly the paper's paths. Operator splitting and
the held contacts are those of `dem.thermal.conduction`; per interval:

1. wall: every bead's conductances to the wall at ``T_wall`` are summed and exchanged in one
   piecewise-exact step (`reduced.bead.exchange_fixed`):
   - Hertz contact ``2 lam_iw a(F_n)`` (wall_conduction; cylinder and heated caps);
   - gas gap (gas_conduction): the lens integral ``G(h + l(T_m) + delta)`` of a bead whose
     surface is within the cut-off of the cylinder (or a heated cap), ``h`` its surface gap
     (0 when it touches), ``T_m = (T_i + T_wall)/2`` (`reduced.gas_gap_table`);
   - radiation (radiation): ``K_rad`` of the wall layer or the free surface
     (`dem.thermal.radiation_view`);
   - collisional (collisional_conduction): a wall contact that did not touch at the previous
     update is an impact: Sun & Chen's heat with the real modulus, sampled
     (`dem.thermal.collisional`), instead of its static Hertz conductance for this interval.
   The heat goes to the bead's wall-heat ledger and is split over the paths in proportion to
   their conductances (they share the driving difference) into ``path_heat`` =
   [Hertz contact, gas gap, radiation to the wall layer, to the free surface, impacts];
2. bead-bead: with gas conduction, every pair whose surfaces are less than the cut-off apart
   exchanges through ``G_pair(h + l(T_ij) + delta)`` plus, when touching and bead_conduction
   is on, its Hertz conductance, in one exact two-body step
   (`reduced.bead.pair_exchange`); without gas the touching pairs of the Verlet list as in
   `dem.thermal.conduction`. The near pairs come from a Verlet list of the gas path's own
   (pairs closer than cutoff + `skin` when built by `dem.neighbors.build_pairs`; rebuilt once
   two beads may together have moved `skin` since, so it always holds every pair closer than
   the cut-off; the mechanics' list does not guarantee that). Only the pairs closer than the
   cut-off exchange, in (i, j) order, whenever the list was built: a run's result does not
   depend on the list's history (a resumed run rebuilds it). One merge with the mechanics'
   (sorted) list finds each touching pair's force. A touching pair that is new since the
   previous update exchanges its sampled impact heat instead of its Hertz conductance
   (collisional);
3. first crossings of the limit and of X_des (`dem.thermal.conduction.record_crossings`).

A table or a coefficient of a path that is off is never read (pass zeros).
"""
from __future__ import annotations

import numpy as np

# layout of the path parameter array `pp`
PP_HALF_L = 0  # [m] half the drum length
PP_CUTOFF = 1  # [m] surface gap beyond which a pair or a bead-wall gap carries no gas
PP_L_REF = 2  # [m] modified mean free path at PP_T_REF
PP_T_REF = 3  # [K]
PP_ROUGH = 4  # [m] roughness delta
PP_LN_L0 = 5  # ln of the table's first node [ln m]
PP_D_LN_L = 6  # node spacing in ln L
PP_RAD_WALL = 7  # [W/K^4] sigma eps_WS A_cell of a wall-layer bead
PP_RAD_FREE = 8  # [W/K^4] sigma eps_s A_cell of a free-surface bead
PP_RAD_NEAR = 9  # [m] surface gap below which a bead belongs to the wall layer
PP_SKIN = 10  # [m] skin of the gas list (pairs closer than cutoff + skin at its build)
PP_Y_SOFT_BB = 11  # [Pa] effective modulus the mechanics use, bead-bead (collisional)
PP_Y_SOFT_BW = 12  # [Pa] the same, bead-wall
PP_SIZE = 13

#: indices of `path_heat`
PATH_CONTACT, PATH_GAS, PATH_RAD_WALL, PATH_RAD_FREE, PATH_COLLISION = 0, 1, 2, 3, 4
PATH_NAMES = ("contact", "gas_gap", "radiation_wall_layer", "radiation_free_surface",
              "collisional")


def path_params(*, half_length: float, cutoff: float = 0.0, l_ref: float = 0.0,
                T_ref: float = 1.0, roughness: float = 0.0, ln_L0: float = 0.0,
                d_ln_L: float = 1.0, rad_wall: float = 0.0, rad_free: float = 0.0,
                rad_near: float = 0.0, skin: float = 0.0, Y_soft_bead_bead: float = 0.0,
                Y_soft_bead_wall: float = 0.0) -> np.ndarray:
    """Pack the path parameters (SI) into the array `pp`."""
    pp = np.zeros(PP_SIZE)
    pp[PP_HALF_L] = half_length
    pp[PP_CUTOFF] = cutoff
    pp[PP_L_REF] = l_ref
    pp[PP_T_REF] = T_ref
    pp[PP_ROUGH] = roughness
    pp[PP_LN_L0] = ln_L0
    pp[PP_D_LN_L] = d_ln_L
    pp[PP_RAD_WALL] = rad_wall
    pp[PP_RAD_FREE] = rad_free
    pp[PP_RAD_NEAR] = rad_near
    pp[PP_SKIN] = skin
    pp[PP_Y_SOFT_BB] = Y_soft_bead_bead
    pp[PP_Y_SOFT_BW] = Y_soft_bead_wall
    return pp
