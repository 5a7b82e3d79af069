"""A piecewise-linear schedule (the wall temperature of a [[process.recipe]], linear between its
nodes, the last node held), and its exact mean over each step of a model (docs/model.md §10).

The models take the recipe's mean over each of their steps: a sensible exchange with a source at
that mean is second-order accurate within a step, and over a step with a node inside it the
wall gives the heat of the recipe's own integral.
"""
from __future__ import annotations

import numpy as np


def value_at(times: np.ndarray, values: np.ndarray, t) -> np.ndarray:
    """The schedule at times t (linear, the last node held)."""
    return np.interp(np.asarray(t, dtype=float), times, values)


def integral(times: np.ndarray, values: np.ndarray, t) -> np.ndarray:
    """int_0^t schedule(s) ds for t >= 0."""
    t = np.asarray(t, dtype=float)
    seg = np.concatenate([[0.0], np.cumsum(0.5 * (values[1:] + values[:-1]) * np.diff(times))])
    k = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 1)
    return seg[k] + 0.5 * (values[k] + value_at(times, values, t)) * (t - times[k])


def step_means(times: np.ndarray, values: np.ndarray, t0: float, dt: float, n: int) -> np.ndarray:
    """The schedule's mean over each of the n steps [t0 + k dt, t0 + (k+1) dt]."""
    edges = t0 + dt * np.arange(n + 1)
    return np.diff(integral(times, values, edges)) / dt
