"""Stage switching of the reference solver (docs/model.md §1): what a bead on a boundary does.

Used by `reduced.reference` at CVODE roots and at history step starts. States are `y = [s, X, W]`
with `s = T - T_sub` (see `reduced.reference_kernels`). `inflow(y)` returns each bead's heat
inflow `Q` [W] and the sum `K_sum` of its conductances [W/K]; every decision below reads the
heat flows of the state as it is after the beads were moved onto their boundaries.

A bead that has come to the temperature of what it touches on a boundary (a wall at `T_sub`, a
bead at the residual of its wall on the isobar) has `Q = 0` to rounding, and the sign of `Q`
there is noise. Two rules keep such a bead from switching over and over (each switch a CVODE
restart, each nudge a little heat out of the ledger):
- hysteresis: a bead in a cooling stage (1, 4) re-enters its heat-gaining stage only once it is
  a margin beyond its boundary (`reference_kernels.ENTRY_MARGIN_T`, more on the isobar), so a
  bead left on its boundary is not switched back by rounding or the solver's wobble;
- a bead that starts to cool is nudged into its cooling stage by at most half the distance to
  its own equilibrium, `-Q / K_sum` (`_start_cooling`): never past it, where it would heat back
  to the boundary and cross it again.
"""
from __future__ import annotations

import numpy as np

from reduced.law import C_DES, T_SUB, X_DES
from reduced.reference_kernels import ENTRY_MARGIN_T
from reduced.reference_law import (
    DESORPTION, HEATING, SENSIBLE, SUBLIMATION, flash_to_equilibrium,
)

# A bead within this distance of a boundary at a step start counts as on it (then projected):
# far below the solver's own error (~rtol K near the plateau), so the ledger does not notice.
# The same as the hysteresis margin: a bead left on its boundary may sit that far beyond it.
_ON_BOUNDARY_T = ENTRY_MARGIN_T  # [K]
_ON_BOUNDARY_X = 1e-13  # [kg/kg]
# A bead that starts to cool on its boundary starts up to this far inside (`_start_cooling`), in
# units of the solver's absolute error allowance on T - T_sub near zero: inside that band CVODE's
# solution can wobble, and each wobble across the boundary would be a spurious switch. The heat
# this moves, m_d c * 10 atol (1e-7 K at the default rtol 1e-8), is ~1e-9 of a bead's budget.
INSIDE_ATOL = 10.0


def _on_isobar(law, s, X):
    if law[C_DES] > 0.0:  # a dry bead (X = 0) is past the isobar's end: sensible only
        return X > 0.0 and s >= (law[X_DES] - X) / law[C_DES] - _ON_BOUNDARY_T
    return X >= law[X_DES] - _ON_BOUNDARY_X


def _start_cooling(law, y, stage, i, inside_T, Q, K_sum):
    """Bead `i` on its boundary (plateau or isobar) loses heat: stage 1 or 4, just inside.

    It starts `min(inside_T, -Q_i / (2 K_sum_i))` below the boundary, so that its switch
    function (`T_sub - T`, or `T_iso(X) - T`) begins clearly positive: right at zero, roundoff
    (1 ulp of T) and the solver's error wobble would read as crossings and restart it over and
    over. Never more than half the way to the temperature it is heading for (`s_i + Q_i/K_sum_i`,
    the K-weighted temperature of what it touches): past that it would heat back up to its
    boundary, cross it, and be nudged again — a cycle per few time constants, each one moving
    `m_d c inside_T` out of the ledger.
    """
    n = stage.size
    depth = inside_T
    if K_sum[i] > 0.0:
        depth = min(inside_T, max(-0.5 * Q[i] / K_sum[i], 0.0))
    if stage[i] in (HEATING, SUBLIMATION):
        stage[i] = HEATING
        y[i] = min(y[i], -depth)
    else:
        stage[i] = SENSIBLE
        if law[C_DES] > 0.0:
            s_iso = (law[X_DES] - y[n + i]) / law[C_DES]
            y[i] = min(y[i], s_iso - depth)


def _start_heating_on_boundary(law, y, stage, i):
    """Bead `i` on its boundary gains heat: sublimation at T_sub (desorption once the ice is
    gone) or desorption on its isobar, projected exactly onto it.

    A bead that arrives on its isobar a little above it (the hysteresis margin, up to ~5e-8 K)
    is first flashed back onto it with its stored heat kept (docs/model.md §1), so that the margin
    costs no heat from the ledger; the projection then only removes rounding. On the plateau
    the margin is 1e-10 K, and moving the bead back at fixed X costs m_d c 1e-10 K (~4e-13 of
    its latent budget) but keeps X exactly where it was (a wall at T_sub dries nothing).
    """
    n = stage.size
    X_des = law[X_DES]
    if stage[i] == SENSIBLE:
        T_f, X_f, flashed = flash_to_equilibrium(law, [y[i] + law[T_SUB]], [y[n + i]])
        if flashed[0]:
            y[i] = T_f[0] - law[T_SUB]
            y[n + i] = X_f[0]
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


def classify_at_step_start(law, y, stage, inflow, inside_T):
    """Stages of beads on a boundary, now that the coefficients (and so the heat flows) changed.

    Beads on a boundary first take the heat-gaining stage if they gain heat (or none), and are
    projected onto it; then every bead in a heat-gaining stage that loses heat in the state so
    made leaves it (`_leave_on_heat_loss`).
    """
    n = stage.size
    Q, _ = inflow(y)
    for i in range(n):
        st = stage[i]
        if st == HEATING and y[i] >= -_ON_BOUNDARY_T and Q[i] >= 0.0:
            _start_heating_on_boundary(law, y, stage, i)
        elif st == SUBLIMATION:
            _start_heating_on_boundary(law, y, stage, i)  # ice gone at the step's end?
        elif st == SENSIBLE and Q[i] >= 0.0 and _on_isobar(law, y[i], y[n + i]):
            _start_heating_on_boundary(law, y, stage, i)
    _leave_on_heat_loss(law, y, stage, inflow, inside_T)


def switch_at_root(law, y, stage, fired, inflow, inside_T):
    """Apply the stage switches whose switch functions fell through zero (`fired`).

    Beads that reached a boundary (or an end of their stage: ice gone, dry) are moved onto it
    first; beads whose heat flow fell through zero then start to cool, with their nudge taken
    from the heat flows of that state; then `_leave_on_heat_loss`.
    """
    n = stage.size
    X_des = law[X_DES]
    losing = []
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
            losing.append(i)
    if losing:
        Q, K_sum = inflow(y)
        for i in losing:
            _start_cooling(law, y, stage, i, inside_T, Q, K_sum)
    _leave_on_heat_loss(law, y, stage, inflow, inside_T)


def _leave_on_heat_loss(law, y, stage, inflow, inside_T):
    """No bead may sit in a heat-gaining stage (2, 3) while it loses heat.

    A bead whose plateau (or isobar) is reached just as its heat flow changes sign can arrive
    there with `Q < 0` already; CVODE would then never see its `Q` fall through zero (it is
    negative from the restart on) and the bead would re-freeze vapour. Switching it now is
    what its own root would have done a moment later.

    The heat flows are those after the beads were moved onto (or just inside) their
    boundaries: a bead at exactly its partner's temperature has `Q = 0` before the partner is
    moved and `Q < 0` after. Each bead moved to cooling lowers its partners' `Q` in turn, so
    this repeats until no bead changes (at most once per bead: beads only leave stages 2, 3).
    """
    while True:
        Q, K_sum = inflow(y)
        losing = np.flatnonzero(((stage == SUBLIMATION) | (stage == DESORPTION)) & (Q < 0.0))
        if losing.size == 0:
            return
        for i in losing:
            _start_cooling(law, y, stage, i, inside_T, Q, K_sum)
