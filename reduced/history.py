"""The contact history of one reduced-model realisation, as both solvers see it.

The fast ensemble integrator draws the history step by step from the contact statistics; it
can also record it, so that the scikit-sundae reference solver integrates exactly the same
realisation. Within macro step `k` (process time `t_edges[k] .. t_edges[k+1]`) every coefficient
is constant:

- wall (cylinder, and heated end caps): bead `i` is coupled to the wall temperature with the
  geometric factor `g_wall[k, i]` [m]. With `wall_mode == GEOMETRY` the conductance is
  `K = lam_iw(X_i) * s_i(X_i) * g_wall[k, i]`, where `g_wall = 2 * a` is twice the time-mean Hertz
  contact radius over the step (zero off the wall) at the beads' initial mass, `lam_iw` is the
  harmonic mean of the bead's and the wall's conductivity and `s_i = ((1 + X_i)/(1 + X_ini))^(1/3)`
  the contact-size factor of a lighter bead (docs/model.md §2, §6). With `wall_mode == FIXED`,
  `g_wall[k, i]` already is the conductance [W/K] (the constant contact model).
- bead-bead: the pairs active in step `k` are `pair_i[p], pair_j[p]` for `p` in
  `pair_ptr[k] .. pair_ptr[k+1]`, each with geometric factor `pair_g[p] = 2 * a` [m]; the
  conductance is `lam_ij * 0.5 * (s_i + s_j) * pair_g[p]` with `lam_ij` the harmonic mean of the
  two beads' conductivities.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

GEOMETRY = 0
FIXED = 1


@dataclass(frozen=True)
class ContactHistory:
    t_edges: np.ndarray  # (n_steps + 1,) [s] process time
    g_wall: np.ndarray  # (n_steps, n_beads) [m] (GEOMETRY) or [W/K] (FIXED)
    pair_ptr: np.ndarray  # (n_steps + 1,) int64
    pair_i: np.ndarray  # (n_pairs,) int64
    pair_j: np.ndarray  # (n_pairs,) int64
    pair_g: np.ndarray  # (n_pairs,) [m]
    wall_mode: int = GEOMETRY
    wall_conductivity: float = 16.0  # [W/(m K)]

    @property
    def n_steps(self) -> int:
        return self.g_wall.shape[0]

    @property
    def n_beads(self) -> int:
        return self.g_wall.shape[1]

    def pairs(self, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The pairs active in step `k`: (i, j, g)."""
        lo, hi = self.pair_ptr[k], self.pair_ptr[k + 1]
        return self.pair_i[lo:hi], self.pair_j[lo:hi], self.pair_g[lo:hi]
