"""A chamber pressure that changes during a run (a [[process.recipe]] whose rows give different
pressures, docs/model.md §10): the bead law at each step's pressure, and every bead's move onto it.

The pressure sets the sublimation temperature `T_sub = T_sub(p)` (IAPWS R14-08,
`reduced.sublimation`), with it the start of the desorption isobar `X_eq(T) = X_des - C_des (T -
T_sub)`, the back pressure `p_c` of vapour transport, and the gas gap's mean free path (`l ~ 1/p`,
`reduced.heat_paths`). A model takes each step's mean pressure, as it takes the wall's
(`reduced.recipe`).

Between two steps at different pressures every bead moves onto the new law (`to_pressure`): when
the pressure fell, an icy bead above the new `T_sub` (the heat-limited law; with vapour transport
an icy bead may be warmer) and an ice-free bead above its new isobar flash adiabatically onto their
boundary (`reduced.bead.flash`: the sensible heat above it goes into sublimation or desorption);
when it rose, every bead stays where it is and, now below its boundary, heats sensibly up to it.
Water never returns.

The stored heat `h(T, X)` is referenced to `(T_sub, X_des)` (`reduced.bead.stored_heat`), so a new
`T_sub` changes the `h` of an unchanged state without any heat flowing. Each bead's `shift`
[J/kg dry] adds up those changes, and the energy ledger reads

    sum m_d [h_now(T, X) - h_0(T_0, X_0) - shift] = heat delivered

to rounding (`reduced.ensemble`'s ledger and `dem.thermal.run.ThermalCoupling.stored_heat`).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from reduced import bead
from reduced.law import P_C, T_SUB, VAPOUR
from reduced.recipe import integral
from reduced.sublimation import sublimation_temperatures

#: columns of a law row: the sublimation temperature [K], vapour transport's back pressure [Pa]
#: and the pressure itself [Pa]
LAW_T_SUB, LAW_P_C, LAW_P = 0, 1, 2
LAW_COLUMNS = 3


def law_rows(pressures: np.ndarray) -> np.ndarray:
    """(n, LAW_COLUMNS) law rows of n pressures [Pa]."""
    p = np.asarray(pressures, dtype=float)
    return np.ascontiguousarray(np.column_stack([sublimation_temperatures(p), p, p]))


def law_steps(times: np.ndarray, pressures: np.ndarray, k0: int, dt: float, n: int
              ) -> np.ndarray:
    """(n + 1, LAW_COLUMNS): row 0 the law the beads are on before step k0 (the recipe's mean
    over step k0 - 1; before step 0 the pressure at 0), rows 1..n the law of steps k0..k0+n-1
    (the recipe's mean pressure over [k dt, (k + 1) dt]). A step's row depends on k alone, so
    consecutive calls agree bit for bit where they meet."""
    edges = (np.arange(n + 2) + (k0 - 1)) * dt
    p = np.diff(integral(times, pressures, np.maximum(edges, 0.0))) / dt
    if k0 == 0:
        p[0] = pressures[0]
    return law_rows(p)


def no_law_steps() -> np.ndarray:
    """The kernels' argument when the pressure does not change: no rows."""
    return np.zeros((0, LAW_COLUMNS))


@njit(cache=True)
def set_law(p, row):
    """Set the packed law `p` to a law row's pressure (no bead moves: the initial law)."""
    p[T_SUB] = row[LAW_T_SUB]
    if p[VAPOUR] > 0.0:
        p[P_C] = row[LAW_P_C]


@njit(cache=True)
def to_pressure(p, row, T, X, shift):
    """Set the law `p` (a replicate's own copy) to a law row's pressure and move every bead
    (`T`, `X`, their `shift`) onto it (module docstring). Nothing happens at an unchanged
    pressure."""
    if p[T_SUB] == row[LAW_T_SUB] and (p[VAPOUR] <= 0.0 or p[P_C] == row[LAW_P_C]):
        return
    old = p.copy()
    set_law(p, row)
    for i in range(T.shape[0]):
        shift[i] += bead.stored_heat(p, T[i], X[i]) - bead.stored_heat(old, T[i], X[i])
        T[i], X[i], _ = bead.flash(p, T[i], X[i])


def law_at(law: np.ndarray, row: np.ndarray | None) -> np.ndarray:
    """A copy of the packed law at a law row's pressure (None: the law itself)."""
    out = np.array(law, dtype=float)
    if row is not None:
        set_law(out, np.asarray(row, dtype=float))
    return out
