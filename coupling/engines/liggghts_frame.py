"""The LIGGGHTS deck's frame and lyodrum's (dem.drum, dem.params).

The deck keeps the LIGGGHTS anchor's frame (benchmarks against it compare like for like): drum
axis along +y from y = 0 to y = L, gravity along -z. lyodrum's drum turns about +z with its end
caps at z = -L/2 and +L/2, gravity along -y. The map is a proper rotation plus a shift, so
that a drum turning counter-clockwise about lyodrum's +z turns counter-clockwise about the
deck's +y and the rising wall is on the same side of the bed:

    x_lyo = -x_eng,   y_lyo = z_eng,   z_lyo = y_eng - L/2     (velocities without the shift)
"""
from __future__ import annotations

import numpy as np

#: rows: lyodrum axes in the engine's components (det +1: a rotation, not a mirror)
ROTATION = np.array([[-1.0, 0.0, 0.0],
                     [0.0, 0.0, 1.0],
                     [0.0, 1.0, 0.0]])
#: the deck's drum axis (lyodrum's +z) and the direction of gravity (lyodrum's -y)
AXIS = (0.0, 1.0, 0.0)
GRAVITY = (0.0, 0.0, -1.0)


def to_lyodrum(x_eng: np.ndarray, drum_length: float) -> np.ndarray:
    """Positions (n, 3) from the deck's frame to lyodrum's [m]."""
    out = np.asarray(x_eng, float) @ ROTATION.T
    out[:, 2] -= 0.5 * drum_length
    return out


def velocity_to_lyodrum(v_eng: np.ndarray) -> np.ndarray:
    """Velocities (n, 3) from the deck's frame to lyodrum's [m/s]."""
    return np.asarray(v_eng, float) @ ROTATION.T


def to_engine(x_lyo: np.ndarray, drum_length: float) -> np.ndarray:
    """Positions (n, 3) from lyodrum's frame to the deck's [m] (the inverse of `to_lyodrum`)."""
    x = np.array(x_lyo, float)
    x[:, 2] += 0.5 * drum_length
    return x @ ROTATION
