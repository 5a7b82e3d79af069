"""Rerun recording of a DEM run: beads as 3D points, the drum wall turning with the drum.

Entities (rerun-sdk 0.41):
- ``world/beads``: `Points3D` of the bead centres with their radii, coloured by speed
  (viridis, 0 .. `v_color_max`), or by a given scalar (temperature, water content);
- ``world/drum``: a `Transform3D` per frame, the rotation `theta = omega t` about +z, so that
  its child ``world/drum/wall`` (static line strips: the two rim circles and `N_AXIAL` axial
  lines, one of them highlighted) turns with the drum.

Frames are on the timeline ``sim_time`` (simulated seconds; a thermal run may add
``process_time``, `coupling.output.recording.PROCESS_TIME`). The file is written to a temporary name beside the target and renamed on
`close()`, so a reader never sees a half-written recording.
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import rerun as rr

from coupling.output.recording import close_stream, new_stream

TIMELINE = "sim_time"
N_AXIAL = 6
N_CIRCLE = 96

#: viridis at 0, 1/4, 1/2, 3/4, 1 (RGB 0-255)
_VIRIDIS = np.array([[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]],
                    float)


def viridis(u: np.ndarray) -> np.ndarray:
    """RGB colours (uint8, (n, 3)) for values `u` in [0, 1] (clipped), piecewise-linear viridis."""
    u = np.clip(np.nan_to_num(np.asarray(u, float)), 0.0, 1.0) * (len(_VIRIDIS) - 1)
    k = np.minimum(u.astype(int), len(_VIRIDIS) - 2)
    w = (u - k)[:, None]
    return ((1 - w) * _VIRIDIS[k] + w * _VIRIDIS[k + 1]).round().astype(np.uint8)


def drum_wall_strips(R_drum: float, L: float) -> list[np.ndarray]:
    """Line strips of the drum wall in the drum's frame: two rims and `N_AXIAL` axial lines."""
    phi = np.linspace(0.0, 2 * np.pi, N_CIRCLE + 1)
    rim = np.stack([R_drum * np.cos(phi), R_drum * np.sin(phi), np.zeros_like(phi)], axis=1)
    strips = [rim + [0, 0, -0.5 * L], rim + [0, 0, 0.5 * L]]
    for k in range(N_AXIAL):
        p = 2 * np.pi * k / N_AXIAL - 0.5 * np.pi  # line 0 starts at the bottom
        c, s = R_drum * np.cos(p), R_drum * np.sin(p)
        strips.append(np.array([[c, s, -0.5 * L], [c, s, 0.5 * L]]))
    return strips


class DemRecording:
    """A rerun recording of bead positions and the turning drum.

    Parameters
    ----------
    path : target ``.rrd`` file
    R_drum, L : drum radius and length [m]
    R_bead : bead radius [m]
    omega : drum speed [rad/s]
    v_color_max : speed mapped to the top of the colour scale [m/s]
    """

    def __init__(self, path, *, R_drum: float, L: float, R_bead: float, omega: float,
                 v_color_max: float | None = None, recording_id: str | None = None):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._tmp = self.path.with_name(f".{self.path.name}.{os.getpid()}.tmp")
        self.omega = float(omega)
        # one radius, or each bead's (a polydisperse bed)
        self.R_bead = float(R_bead) if np.ndim(R_bead) == 0 else np.asarray(R_bead, np.float32)
        # wall speed, or what a bead falling one drum radius reaches at 0 rpm
        self.v_color_max = v_color_max or max(abs(omega) * R_drum, 0.1 * np.sqrt(9.81 * R_drum))
        self.frames = 0
        self.rec = new_stream(recording_id)
        self.rec.save(self._tmp)
        self.rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Y_UP, static=True)
        strips = drum_wall_strips(R_drum, L)
        colors = [[150, 150, 150]] * 2 + [[220, 60, 60]] + [[150, 150, 150]] * (N_AXIAL - 1)
        self.rec.log("world/drum/wall", rr.LineStrips3D(strips, colors=colors, radii=2e-4),
                     static=True)

    def log_frame(self, t: float, positions: np.ndarray, velocities: np.ndarray,
                  values: np.ndarray | None = None, value_range: tuple[float, float] | None = None,
                  extra_times: dict[str, float] | None = None) -> None:
        """One frame at simulated time `t` [s]: beads coloured by speed (or by `values`)."""
        self.rec.set_time(TIMELINE, duration=float(t))
        for name, value in (extra_times or {}).items():
            self.rec.set_time(name, duration=float(value))
        if values is None:
            u = np.linalg.norm(velocities, axis=1) / self.v_color_max
        else:
            lo, hi = value_range if value_range else (np.nanmin(values), np.nanmax(values))
            u = (np.asarray(values, float) - lo) / ((hi - lo) or 1.0)
        self.rec.log("world/beads", rr.Points3D(np.asarray(positions, np.float32),
                                                radii=self.R_bead, colors=viridis(u)))
        self.rec.log("world/drum", rr.Transform3D(
            rotation=rr.RotationAxisAngle(axis=[0.0, 0.0, 1.0], radians=self.omega * t)))
        self.frames += 1

    def close(self) -> Path:
        """Finish the file and move it into place atomically. Returns the path."""
        close_stream(self.rec)
        os.replace(self._tmp, self.path)
        return self.path

    def abort(self) -> None:
        """Drop the partial file (a failed run leaves no recording behind)."""
        try:
            self.rec.disconnect()
        finally:
            if self._tmp.exists():
                self._tmp.unlink()
