"""The DEM trajectory as VTK files, for ParaView and the other tools DEM users know
(`lyodrum dem --vtk DIR`).

DIR holds one XML PolyData file per frame, ``beads_NNNNN.vtp`` (the bead centres as points with
one vertex cell each; point data ``radius_m``, ``velocity_m_per_s`` (3 components), ``speed_m_per_s``,
``bead``, and ``T_C``, ``X`` when the run is thermal), ``drum.vtp`` (the wall's rim circles and
axial lines, in the drum's frame at t = 0; open it beside the beads: the wall is a surface of
revolution, its outline does not move), and ``trajectory.pvd``, the time index of the frames
(``timestep`` = process time in s) that ParaView opens as one animated dataset (File > Open,
trajectory.pvd; a Glyph filter, sphere, scale array ``radius_m``, factor 2, draws the beads).

Coordinates in m: the drum axis is z, gravity -y (as the DEM's). Binary data arrays are inline
base64 (``format="binary"``, ``header_type="UInt64"``, little-endian), the standard VTK XML
encoding; every file is written atomically.
"""
from __future__ import annotations

import base64
import os
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from coupling.output.tables import atomic_write_text

PVD_NAME = "trajectory.pvd"
DRUM_NAME = "drum.vtp"
FRAME_PATTERN = "beads_{:05d}.vtp"
_TYPES = {np.dtype("<f8"): "Float64", np.dtype("<f4"): "Float32", np.dtype("<i8"): "Int64",
          np.dtype("<i4"): "Int32"}


def _array(name: str, values: np.ndarray, components: int = 1) -> str:
    """A binary `DataArray` element: base64 of (UInt64 byte count, raw little-endian data)."""
    values = np.ascontiguousarray(values)
    values = values.astype(values.dtype.newbyteorder("<"), copy=False)
    raw = values.tobytes()
    blob = base64.b64encode(np.uint64(len(raw)).astype("<u8").tobytes() + raw).decode("ascii")
    comps = f' NumberOfComponents="{components}"' if components != 1 else ""
    return (f'<DataArray type="{_TYPES[values.dtype]}" Name={quoteattr(name)}{comps} '
            f'format="binary">{blob}</DataArray>')


def _polydata(points: np.ndarray, point_data: dict, verts: bool = True,
              lines: list[np.ndarray] | None = None) -> str:
    """A VTKFile of type PolyData: points, one vertex per point (or polylines), point data."""
    n = points.shape[0]
    pieces = [f'<Piece NumberOfPoints="{n}" NumberOfVerts="{n if verts else 0}" '
              f'NumberOfLines="{len(lines or [])}" NumberOfStrips="0" NumberOfPolys="0">']
    if point_data:
        pieces.append("<PointData>")
        for name, values in point_data.items():
            v = np.asarray(values)
            pieces.append(_array(name, v.reshape(n, -1), 1 if v.ndim == 1 else v.shape[1]))
        pieces.append("</PointData>")
    pieces.append("<Points>" + _array("Points", np.asarray(points, "<f8"), 3) + "</Points>")
    if verts:
        pieces.append("<Verts>" + _array("connectivity", np.arange(n, dtype="<i8"))
                      + _array("offsets", np.arange(1, n + 1, dtype="<i8")) + "</Verts>")
    if lines:
        conn = np.concatenate(lines).astype("<i8")
        offsets = np.cumsum([len(line) for line in lines]).astype("<i8")
        pieces.append("<Lines>" + _array("connectivity", conn) + _array("offsets", offsets)
                      + "</Lines>")
    pieces.append("</Piece>")
    return ('<?xml version="1.0"?>\n<VTKFile type="PolyData" version="1.0" '
            'byte_order="LittleEndian" header_type="UInt64">\n<PolyData>\n'
            + "\n".join(pieces) + "\n</PolyData>\n</VTKFile>\n")


def drum_outline(R_drum: float, L: float, n_circle: int = 96, n_axial: int = 6):
    """(points, polylines) of the drum wall: two rim circles and `n_axial` axial lines."""
    phi = np.linspace(0.0, 2 * np.pi, n_circle + 1)
    ring = np.stack([R_drum * np.cos(phi), R_drum * np.sin(phi), np.zeros_like(phi)], axis=1)
    pts = [ring + [0, 0, -0.5 * L], ring + [0, 0, 0.5 * L]]
    lines = [np.arange(n_circle + 1), np.arange(n_circle + 1, 2 * (n_circle + 1))]
    base = 2 * (n_circle + 1)
    for k in range(n_axial):
        p = 2 * np.pi * k / n_axial - 0.5 * np.pi
        c, s = R_drum * np.cos(p), R_drum * np.sin(p)
        pts.append(np.array([[c, s, -0.5 * L], [c, s, 0.5 * L]]))
        lines.append(np.array([base + 2 * k, base + 2 * k + 1]))
    return np.concatenate(pts), lines


def write_vtk(directory: str | os.PathLike, trajectory, *, R_bead: float, R_drum: float,
              L: float) -> Path:
    """Write a trajectory table (`lyodrum dem`'s: ``time_s`` (process time), ``bead``,
    ``x_m``..``vz_m_per_s``, ``T_C``, ``X``) as VTK files in `directory`; returns the .pvd path.

    Files of an earlier run in `directory` (frames beyond this run's count) are removed, so the
    folder holds one run.
    """
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    entries = []
    thermal = [c for c in ("T_C", "X") if c in trajectory
               and np.isfinite(trajectory[c].to_numpy(float)).any()]
    for k, (t, frame) in enumerate(trajectory.groupby("time_s", sort=True)):
        frame = frame.sort_values("bead")
        x = frame[["x_m", "y_m", "z_m"]].to_numpy("<f8")
        v = frame[["vx_m_per_s", "vy_m_per_s", "vz_m_per_s"]].to_numpy("<f8")
        radius = (0.5 * frame["diameter_m"].to_numpy("<f8") if "diameter_m" in frame
                  else np.full(len(frame), float(R_bead)))
        data = {"radius_m": radius, "velocity_m_per_s": v,
                "speed_m_per_s": np.linalg.norm(v, axis=1),
                "bead": frame["bead"].to_numpy("<i8")}
        data.update({c: frame[c].to_numpy("<f8") for c in thermal})
        name = FRAME_PATTERN.format(k)
        atomic_write_text(d / name, _polydata(x, data))
        entries.append((float(t), name))
    for old in d.glob("beads_*.vtp"):
        if old.name not in {e[1] for e in entries}:
            old.unlink()
    pts, lines = drum_outline(R_drum, L)
    atomic_write_text(d / DRUM_NAME, _polydata(pts, {}, verts=False, lines=lines))
    rows = "".join(f'  <DataSet timestep="{t!r}" group="" part="0" file="{name}"/>\n'
                   for t, name in entries)
    pvd = ('<?xml version="1.0"?>\n<VTKFile type="Collection" version="1.0" '
           'byte_order="LittleEndian">\n<Collection>\n' + rows + "</Collection>\n</VTKFile>\n")
    atomic_write_text(d / PVD_NAME, pvd)
    return d / PVD_NAME
