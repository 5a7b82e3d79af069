"""A scene's wall temperature over process time: its [[process.recipe]] (`reduced.recipe`: linear
between rows, the last row held) or its constant `drum.wall_temperature` (docs/model.md §10)."""
from __future__ import annotations

import numpy as np

from reduced.recipe import value_at
from reduced.sublimation import sublimation_temperatures


def schedule(scene, S: float = 1.0) -> tuple[np.ndarray, np.ndarray] | None:
    """(node times [s simulated at thermal time scaling S], wall temperatures [K]) of the
    scene's recipe, or None (a constant wall)."""
    rows = scene.process.recipe
    if not rows:
        return None
    return (np.array([r.time for r in rows], dtype=float) / S,
            np.array([r.wall_temperature for r in rows], dtype=float))


def pressure_schedule(scene, S: float = 1.0) -> tuple[np.ndarray, np.ndarray] | None:
    """(node times [s simulated at thermal time scaling S], pressures [Pa]) of a recipe whose
    pressure changes during the run (`reduced.pressure`), or None (one pressure throughout)."""
    rows = scene.process.recipe
    if not rows or all(r.pressure == rows[0].pressure for r in rows):
        return None
    return (np.array([r.time for r in rows], dtype=float) / S,
            np.array([r.pressure for r in rows], dtype=float))


def pressure_at(scene, t) -> np.ndarray:
    """The pressure [Pa] at process times t."""
    s = pressure_schedule(scene)
    if s is None:
        return np.full(np.shape(t), scene.process.pressure, dtype=float)
    return value_at(s[0], s[1], np.asarray(t, dtype=float))


def sublimation_temperature_at(scene, t) -> float | np.ndarray:
    """T_sub [K] at process times t: the scene's one value, or with a recipe whose pressure
    changes the equilibrium at its pressure at each time (IAPWS R14-08, `reduced.sublimation`)."""
    if pressure_schedule(scene) is None:
        return scene.process.sublimation_temperature
    return sublimation_temperatures(pressure_at(scene, t))


def pressure_range(scene) -> tuple[float, float] | None:
    """The lowest and highest pressure [Pa] of a recipe whose pressure changes, else None."""
    s = pressure_schedule(scene)
    if s is None:
        return None
    return float(s[1].min()), float(s[1].max())


def wall_range(scene) -> tuple[float, float]:
    """The lowest and highest wall temperature of the run [K]."""
    s = schedule(scene)
    if s is None:
        return scene.drum.wall_temperature, scene.drum.wall_temperature
    return float(s[1].min()), float(s[1].max())


def wall_at(scene, t) -> np.ndarray:
    """The wall temperature [K] at process times t."""
    s = schedule(scene)
    if s is None:
        return np.full(np.shape(t), scene.drum.wall_temperature, dtype=float)
    return value_at(s[0], s[1], t)
