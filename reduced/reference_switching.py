"""Stage switching of the reference solver (MODEL.md §1): what a bead on a boundary does.

Used by `reduced.reference` at CVODE roots and at history step starts. States are `y = [s, X, W]`
with `s = T - T_sub` (see `reduced.reference_kernels`).
"""
from __future__ import annotations

import numpy as np

from reduced.law import C_DES, X_DES
from reduced.reference_law import DESORPTION, HEATING, SENSIBLE, SUBLIMATION

# A bead within this distance of a boundary at a step start counts as on it (then projected):
# far below the solver's own error (~rtol K near the plateau), so the ledger does not notice.
_ON_BOUNDARY_T = 1e-12  # [K]
_ON_BOUNDARY_X = 1e-13  # [kg/kg]
# A bead that starts to cool on its boundary starts this far inside (`_start_cooling`), in units
# of the solver's absolute error allowance on T - T_sub near zero: inside that band CVODE's
# solution can wobble, and each wobble across the boundary would be a spurious switch. The heat
# this moves, m_d c * 10 atol (1e-7 K at the default rtol 1e-8), is ~1e-9 of a bead's budget.
INSIDE_ATOL = 10.0


def _on_isobar(law, s, X):
    if law[C_DES] > 0.0:  # a dry bead (X = 0) is past the isobar's end: sensible only
        return X > 0.0 and s >= (law[X_DES] - X) / law[C_DES] - _ON_BOUNDARY_T
    return X >= law[X_DES] - _ON_BOUNDARY_X


def _start_cooling(law, y, stage, i, inside_T):
    """Bead `i` on its boundary (plateau or isobar) loses heat: stage 1 or 4, just inside.

    It starts `inside_T` below the boundary, so that its switch function (`T_sub - T`, or
    `T_iso(X) - T`) begins clearly positive: right at zero, roundoff (1 ulp of T) and the
    solver's error wobble would read as crossings and restart it over and over.
    """
    n = stage.size
    if stage[i] in (HEATING, SUBLIMATION):
        stage[i] = HEATING
        y[i] = min(y[i], -inside_T)
    else:
        stage[i] = SENSIBLE
        if law[C_DES] > 0.0:
            s_iso = (law[X_DES] - y[n + i]) / law[C_DES]
            y[i] = min(y[i], s_iso - inside_T)


def _start_heating_on_boundary(law, y, stage, i):
    """Bead `i` on its boundary gains heat: sublimation at T_sub (desorption once the ice is
    gone) or desorption on its isobar, projected exactly onto it."""
    n = stage.size
    X_des = law[X_DES]
    if stage[i] in (HEATING, SUBLIMATION):
        y[i] = 0.0
        if y[n + i] <= X_des + _ON_BOUNDARY_X:
            stage[i] = DESORPTION
            y[n + i] = X_des
        else:
            stage[i] = SUBLIMATION
    else:
        stage[i] = DESORPTION
        if law[C_DES] > 0.0:
            y[i] = (X_des - y[n + i]) / law[C_DES]


def classify_at_step_start(law, y, stage, Q, inside_T):
    """Stages of beads on a boundary, now that the coefficients (and so `Q`) changed."""
    n = stage.size
    for i in range(n):
        st = stage[i]
        if st == HEATING and y[i] >= -_ON_BOUNDARY_T and Q[i] >= 0.0:
            _start_heating_on_boundary(law, y, stage, i)
        elif st == SUBLIMATION:
            if Q[i] < 0.0:
                _start_cooling(law, y, stage, i, inside_T)
            else:
                _start_heating_on_boundary(law, y, stage, i)  # ice gone at the step's end?
        if stage[i] == DESORPTION and Q[i] < 0.0:
            _start_cooling(law, y, stage, i, inside_T)
        elif stage[i] == SENSIBLE and Q[i] >= 0.0 and _on_isobar(law, y[i], y[n + i]):
            _start_heating_on_boundary(law, y, stage, i)


def switch_at_root(law, y, stage, fired, Q, inside_T):
    """Apply the stage switches whose switch functions fell through zero (`fired`), with `Q`
    the beads' heat flows at the root."""
    n = stage.size
    X_des = law[X_DES]
    for i in np.flatnonzero((fired[0::2] != 0) | (fired[1::2] != 0)):
        st = stage[i]
        first, second = fired[2 * i] != 0, fired[2 * i + 1] != 0
        if st == SUBLIMATION and second:  # ice gone: on the isobar at its foot
            y[n + i] = X_des
            y[i] = 0.0
            stage[i] = DESORPTION
        if st == DESORPTION and second:  # dry: the isobar ends, sensible from here on
            y[n + i] = 0.0
            y[i] = X_des / law[C_DES]
            stage[i] = SENSIBLE
            continue
        if st == HEATING or (st == SENSIBLE and first):  # reached its plateau / isobar
            _start_heating_on_boundary(law, y, stage, i)
        elif st in (SUBLIMATION, DESORPTION) and first:  # began to lose heat
            _start_cooling(law, y, stage, i, inside_T)
    _leave_on_heat_loss(law, y, stage, Q, inside_T)


def _leave_on_heat_loss(law, y, stage, Q, inside_T):
    """After a root: no bead may sit in a heat-gaining stage (2, 3) while it loses heat.

    A bead whose plateau (or isobar) is reached just as its heat flow changes sign can arrive
    there with `Q < 0` already; CVODE would then never see its `Q` fall through zero (it is
    negative from the restart on) and the bead would re-freeze vapour. Switching it now is
    what its own root would have done a moment later.
    """
    for i in np.flatnonzero(((stage == SUBLIMATION) | (stage == DESORPTION)) & (Q < 0.0)):
        _start_cooling(law, y, stage, i, inside_T)
