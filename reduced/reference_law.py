"""The bead law's state function and boundaries, written independently for the reference solver.

Deliberately not shared with `reduced.bead` (the fast solver's path map): the reference solver
and its energy ledger are meant to check that code, so they re-derive everything from docs/model.md §1
and use only the packed parameter record of `reduced.law`.

Stage codes (docs/model.md §1): 1 heating, 2 sublimation, 3 desorption, 4 ice-free sensible.
"""
from __future__ import annotations

import numpy as np

from reduced.law import C_DES, C_DRY, C_ICE, C_W, DH_SUB, DH_TOT, DRYING, T_SUB, X_DES

HEATING = 1
SUBLIMATION = 2
DESORPTION = 3
SENSIBLE = 4


def isobar_constants(law: np.ndarray) -> tuple[float, float]:
    """`A = c_dry + X_des c_w + C_des Δh_tot` and `B = C_des c_w` (docs/model.md §1).

    On the isobar the apparent capacity is `c_app = A - B s` with `s = T - T_sub`.
    """
    A = law[C_DRY] + law[X_DES] * law[C_W] + law[C_DES] * law[DH_TOT]
    B = law[C_DES] * law[C_W]
    return float(A), float(B)


def isobar_excess(law: np.ndarray, X: np.ndarray) -> np.ndarray:
    """`s_eq(X) = (X_des - X) / C_des`, the isobar temperature of an ice-free bead above T_sub.

    0 when `C_des = 0` (docs/model.md §1: the isobar is then vertical at `X_des`).
    """
    X = np.asarray(X, dtype=float)
    if law[C_DES] == 0.0:
        return np.zeros_like(X)
    return (law[X_DES] - X) / law[C_DES]


def stored_heat(law: np.ndarray, T: np.ndarray, X: np.ndarray) -> np.ndarray:
    """Stored heat per kg of dry matter, `h(T, X)` [J/kg, ÷ S like the law] (docs/model.md §1).

    With `s = T - T_sub`::

        ice present (X > X_des):  h = Δh_sub (X_des - X) + (c_dry + X c_ice) s
        no ice      (X <= X_des): h = A s_eq - B s_eq²/2 + (c_dry + X c_w) (s - s_eq)

    `h = 0` at `(T_sub, X_des)`. Along every allowed path `m_d dh/dt = Q`, so the heat a bead
    stored is `m_d [h(T, X) - h(T0, X0)]`.
    """
    T = np.asarray(T, dtype=float)
    X = np.asarray(X, dtype=float)
    s = T - law[T_SUB]
    A, B = isobar_constants(law)
    ice = law[DH_SUB] * (law[X_DES] - X) + (law[C_DRY] + X * law[C_ICE]) * s
    s_eq = isobar_excess(law, X)
    dry = A * s_eq - 0.5 * B * s_eq**2 + (law[C_DRY] + X * law[C_W]) * (s - s_eq)
    return np.where(X > law[X_DES], ice, dry)


def isobar_excess_of_heat(law: np.ndarray, h: np.ndarray) -> np.ndarray:
    """The `s >= 0` on the isobar where `h = A s - B s²/2` (the smaller root), for `h >= 0`."""
    A, B = isobar_constants(law)
    h = np.asarray(h, dtype=float)
    disc = A * A - 2.0 * B * h
    if np.any(disc < 0.0):
        raise ValueError("stored heat exceeds the isobar's maximum: the state is unphysical")
    # 2h / (A + sqrt(A² - 2Bh)) is the smaller root without cancellation (and = h/A for B = 0)
    return 2.0 * h / (A + np.sqrt(disc))


def isobar_state_of_heat(law: np.ndarray, h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """`(s, X)` of an ice-free bead with stored heat `h >= 0` that followed the isobar up.

    The isobar ends at `X = 0`, `s_dry = X_des / C_des` (reached only with a wall hotter than
    `T_sub + s_dry`): heat beyond `h_dry = A s_dry - B s_dry²/2` is sensible with `c_dry`.
    """
    h = np.asarray(h, dtype=float)
    if law[C_DES] == 0.0:
        return isobar_excess_of_heat(law, h), np.full(h.shape, law[X_DES])
    A, B = isobar_constants(law)
    s_dry = law[X_DES] / law[C_DES]
    h_dry = A * s_dry - 0.5 * B * s_dry**2
    on = h <= h_dry
    s = np.where(on, isobar_excess_of_heat(law, np.minimum(h, h_dry)),
                 s_dry + (h - h_dry) / law[C_DRY])
    return s, np.where(on, law[X_DES] - law[C_DES] * s, 0.0)


def flash_to_equilibrium(
    law: np.ndarray, T: np.ndarray, X: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Move off-equilibrium initial states adiabatically onto the boundary (docs/model.md §1).

    A bead with ice above `T_sub`, or ice-free above its isobar, keeps its stored heat `h(T, X)`
    and ends at `T_sub` with less ice, or on the isobar. With drying off nothing flashes.

    Returns
    -------
    T, X : the flashed states; flashed : bool mask of the beads that moved.
    """
    T = np.array(T, dtype=float, copy=True)
    X = np.array(X, dtype=float, copy=True)
    if law[DRYING] == 0.0:
        return T, X, np.zeros(T.shape, dtype=bool)
    T_sub, X_des, C_des = law[T_SUB], law[X_DES], law[C_DES]
    ice = X > X_des
    if C_des > 0.0:  # a dry bead (X = 0) has nothing left to desorb
        above_isobar = (~ice) & (X > 0.0) & (T > T_sub + isobar_excess(law, X))
    else:
        # vertical isobar: only an ice-free bead exactly at X_des is on it; nothing lies above
        above_isobar = np.zeros(T.shape, dtype=bool)
    flashed = (ice & (T > T_sub)) | above_isobar
    if not np.any(flashed):
        return T, X, flashed
    h = stored_heat(law, T[flashed], X[flashed])
    Tf = np.empty_like(h)
    Xf = np.empty_like(h)
    latent = h <= 0.0  # the sensible excess is used up by sublimation: ice remains at T_sub
    Tf[latent] = T_sub
    Xf[latent] = X_des - h[latent] / law[DH_SUB]
    s, X_iso = isobar_state_of_heat(law, h[~latent])
    Tf[~latent] = T_sub + s
    Xf[~latent] = X_iso
    T[flashed] = Tf
    X[flashed] = Xf
    return T, X, flashed
