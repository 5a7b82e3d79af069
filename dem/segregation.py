"""Radial segregation of a polydisperse bed, per frame (docs/model.md §11).

In a rolling drum the small beads of a size mixture collect in the core of the bed's
cross-section and the large ones on its outside (they roll down the free surface further and
ride the wall). The index of a frame compares the small beads' number fraction among the
`CORE_FRACTION` of the beads nearest the bed's centroid (seen along the drum axis: the x-y
plane) with their fraction in the whole bed:

    I = (x_core - x_bed) / (1 - x_bed)

0 for a mixed bed (the core holds small beads as the bed does), 1 when the core holds small
beads only, negative when they collect outside it.
"""
from __future__ import annotations

import numpy as np

from dem.observers import Observer

#: the core: this fraction of the beads (by number) nearest the bed's centroid
CORE_FRACTION = 0.25


def core_small_fraction(x: np.ndarray, y: np.ndarray, small: np.ndarray,
                        core_fraction: float = CORE_FRACTION) -> float:
    """x_core: the number fraction of `small` beads among the `core_fraction` of the beads
    nearest the centroid of (x, y) (ties broken by bead index)."""
    n = x.shape[0]
    k = max(1, int(round(core_fraction * n)))
    r2 = (x - x.mean()) ** 2 + (y - y.mean()) ** 2
    core = np.argsort(r2, kind="stable")[:k]
    return float(small[core].mean())


def segregation_index(x_core, x_bed: float):
    """I = (x_core - x_bed) / (1 - x_bed) (module docstring); NaN when every bead is small."""
    if not x_bed < 1.0:
        return np.full_like(np.asarray(x_core, float), np.nan)
    return (np.asarray(x_core, float) - x_bed) / (1.0 - x_bed)


class SegregationSampler(Observer):
    """The core's small-bead fraction of every frame (`core_small_fraction`)."""

    name = "segregation"

    def __init__(self, period: float, small: np.ndarray, start: float = 0.0,
                 max_count: int | None = None):
        super().__init__(period, start, max_count)
        self.small = np.asarray(small, bool)
        self.rows: list[float] = []

    def observe(self, sim) -> None:
        x = sim.beads.x
        self.rows.append(core_small_fraction(x[:, 0], x[:, 1], self.small))

    def series(self) -> np.ndarray:
        return np.asarray(self.rows, float)

    def get_state(self) -> dict:
        return {"count": self.count, "rows": list(self.rows)}

    def set_state(self, state: dict) -> None:
        self.count, self.rows = int(state["count"]), list(state["rows"])
