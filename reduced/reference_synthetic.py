"""Synthetic contact histories for the reference solver's tests and cost benchmark.

Not a model of the drum (that is `reduced.ensemble`, driven by DEM statistics): a plain random
environment with the right orders of magnitude (docs/model.md §2, §5), so that every stage, switch and
conductance rule of the bead law gets exercised on a known history.
"""
from __future__ import annotations

import numpy as np

from reduced.history import FIXED, GEOMETRY, ContactHistory


def constant_wall_history(n_beads: int, t_end: float, n_steps: int,
                          K_wall: float) -> ContactHistory:
    """Every bead on the wall with the same fixed conductance `K_wall` [W/K], no pairs."""
    return ContactHistory(
        t_edges=np.linspace(0.0, t_end, n_steps + 1),
        g_wall=np.full((n_steps, n_beads), float(K_wall)),
        pair_ptr=np.zeros(n_steps + 1, dtype=np.int64),
        pair_i=np.zeros(0, dtype=np.int64),
        pair_j=np.zeros(0, dtype=np.int64),
        pair_g=np.zeros(0),
        wall_mode=FIXED,
    )


def random_history(
    n_beads: int,
    t_end: float,
    dt: float,
    seed: int,
    wall_fraction: float = 0.25,
    a_wall_m: float = 60e-6,
    coordination: float = 6.0,
    a_pair_m: float = 60e-6,
    spread: float = 0.5,
    wall_conductivity: float = 16.0,
) -> ContactHistory:
    """A GEOMETRY-mode history with steps of `dt` [s] up to `t_end`.

    Each step every bead touches the wall with probability `wall_fraction` (`g = 2a`, `a`
    log-normal around `a_wall_m` with log-spread `spread`) and the step has
    `coordination * n / 2` bead-bead pairs between random distinct partners (`g = 2a`, `a`
    around `a_pair_m`). The default radii are those of a softened-modulus DEM (docs/model.md §5,
    50-110 µm), so that 1 h of process time shows heating, sublimation and desorption.
    """
    rng = np.random.default_rng(seed)
    n_steps = int(round(t_end / dt))
    t_edges = np.linspace(0.0, n_steps * dt, n_steps + 1)
    on_wall = rng.random((n_steps, n_beads)) < wall_fraction
    a_w = a_wall_m * rng.lognormal(-0.5 * spread**2, spread, (n_steps, n_beads))
    g_wall = np.where(on_wall, 2.0 * a_w, 0.0)
    n_pairs = int(round(0.5 * coordination * n_beads)) if n_beads > 1 else 0
    pi = rng.integers(0, n_beads, (n_steps, n_pairs))
    shift = rng.integers(1, max(n_beads, 2), (n_steps, n_pairs))
    pj = (pi + shift) % max(n_beads, 1)  # never the bead itself
    a_p = a_pair_m * rng.lognormal(-0.5 * spread**2, spread, (n_steps, n_pairs))
    return ContactHistory(
        t_edges=t_edges,
        g_wall=g_wall,
        pair_ptr=np.arange(n_steps + 1, dtype=np.int64) * n_pairs,
        pair_i=pi.ravel().astype(np.int64),
        pair_j=pj.ravel().astype(np.int64),
        pair_g=(2.0 * a_p).ravel(),
        wall_mode=GEOMETRY,
        wall_conductivity=wall_conductivity,
    )


def paper_law_kwargs(S: float = 1.0) -> dict:
    """The paper's bead (docs/model.md §3) with its documented defaults, for `reduced.law.make_law`."""
    d = 5e-3
    return dict(
        T_sub=273.15 - 26.7, X_des=0.105, C_des=0.001, c_dry=1674.0, c_ice=1950.0, c_w=4180.0,
        dh_sub=2.83e6, dh_vap=2.45e6, m_d=63.5e-6, lam_dry=0.24, lam_ice=2.4, eps_dry=0.34,
        V_bead=np.pi * d**3 / 6.0, X_ini=0.33, S=S,
    )
