"""The product-temperature record: each bead's highest temperature while it held ice, and when
(docs/model.md §9; `estimate --json` "product_temperature", docs/outputs.md).

With the paper's heat-limited law an icy bead never rises above `T_sub`; with vapour transport
it does, and a bead that passes the product's collapse temperature (or 0 °C, melting) while it
still holds ice is lost. The kernels update the record after every step, from the states at the
step's end (the peak within a step is not resolved: the bead heats fastest just before its ice
is gone, so the record can miss it by up to the step times that rate).
"""
from __future__ import annotations

import numpy as np
from numba import njit



@njit(cache=True)
def track_icy_peak(T, X, X_des, t, peak, peak_time):
    """Raise `peak[i]` [K] to `T[i]` (and set `peak_time[i]` = t) for every bead still icy."""
    for i in range(T.shape[0]):
        if X[i] > X_des and not T[i] <= peak[i]:
            peak[i] = T[i]
            peak_time[i] = t


def initial_peak(T0: float, X0: float, X_des: float, shape) -> tuple[np.ndarray, np.ndarray]:
    """The record at t = 0: the initial temperature for an icy bead, NaN for one without ice."""
    icy = X0 > X_des
    return (np.full(shape, T0 if icy else np.nan), np.full(shape, 0.0 if icy else np.nan))
