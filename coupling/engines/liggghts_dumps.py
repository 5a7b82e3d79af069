"""LIGGGHTS dumps read back frame by frame as `Simulation` look-alikes (`EngineFrame`), so that
lyodrum's own calibration observers (`dem.observers.ContactSampler`, `FlowSampler`,
`PathSampler`) sample an engine's run unchanged.

Three text dumps written at the same steps (`coupling.engines.liggghts_input`): the atoms
(`dump custom`: id type radius mass x y z vx vy vz, sorted by id), the wall contacts
(`compute wall/gran/local id force_normal delta`: mesh 0 = cylinder, 1 = end caps) and the
bead-bead contacts (`compute pair/gran/local id force_normal delta`). What each frame gives the
observers:

- positions and velocities mapped into lyodrum's frame (`coupling.engines.liggghts_frame`);
- a contact where the dumped overlap is > 0; its *elastic* normal force is the one LIGGGHTS
  applied, recomputed from that overlap with LIGGGHTS' law, `F = 4/3 Y*_used sqrt(R*) delta^1.5`
  with R* = R on the cylinder's flat facets (the dumped `force_normal` equals it: ratio 1.000,
  p10-p90 0.998-1.002, in a settled paper bed). The force is what the bed's weight and motion
  put on a contact, the same in either engine; the overlap is what a contact law makes of it,
  and LIGGGHTS' flat facet (R* = R) is softer than lyodrum's concave drum (R* = sqrt(R R'),
  2 % larger for 5 mm beads in the 120 mm drum), so an overlap taken through lyodrum's law
  overstated the force by 1 % and the wall contact radius by 0.3 % (measured, 3 seeds per
  engine: +0.30 %, twice the seed scatter). The calibration then takes the contact radius from that force with the real moduli
  and lyodrum's R*, exactly as for its own run;
- a bead touching several triangles of one mesh (a facet edge) keeps the largest overlap, as
  lyodrum's single analytic contact would; a pair listed twice (MPI ghost atoms with
  `newton off`) is counted once.

A dump that ends inside a frame, lacks a column, or whose steps disagree with the others is an
InputError naming the file and the frame (exit 2): statistics are never made from a part-read
run.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from coupling.engines.liggghts_frame import to_lyodrum, velocity_to_lyodrum
from coupling.errors import InputError

NEEDED_ATOM_COLUMNS = ("id", "radius", "mass", "x", "y", "z", "vx", "vy", "vz")
LOCAL_COLUMNS = 7  # id (3 numbers) + force_normal (3) + delta, for walls and pairs alike


@dataclass
class DumpFrame:
    step: int
    columns: tuple[str, ...]  # the ATOMS header's names; () for a local dump
    rows: np.ndarray  # (n, k) float


def dump_frames(path):
    """Yield the `DumpFrame`s of a LAMMPS/LIGGGHTS text dump (atoms or local), checking that
    every frame is complete."""
    path = Path(path)
    try:
        f = open(path, encoding="ascii", errors="replace")
    except OSError as e:
        raise InputError(path, (), f"cannot read the engine's dump: {e.strerror or e}") from None
    with f:
        k = 0
        while True:
            line = f.readline()
            if not line:
                return
            if not line.strip():
                continue
            where = f"frame {k}"
            if not line.startswith("ITEM: TIMESTEP"):
                raise InputError(path, (), f"{where}: expected 'ITEM: TIMESTEP', got {line.strip()[:40]!r}")
            try:
                step = int(f.readline())
                kind = f.readline()
                n = int(f.readline())
                if not kind.startswith("ITEM: NUMBER OF"):
                    raise ValueError
                box = f.readline()
                if not box.startswith("ITEM: BOX BOUNDS"):
                    raise ValueError
                for _ in range(3):
                    if len(f.readline().split()) < 2:
                        raise ValueError
                header = f.readline()
                if not header.startswith(("ITEM: ATOMS", "ITEM: ENTRIES")):
                    raise ValueError
            except ValueError:
                raise InputError(path, (), f"{where}: truncated or malformed frame header "
                                 "(the run stopped while writing it?)") from None
            names = tuple(header.split()[2:]) if header.startswith("ITEM: ATOMS") else ()
            text = [f.readline() for _ in range(n)]
            width = len(names) if names else LOCAL_COLUMNS
            try:
                rows = (np.array([t.split() for t in text], dtype=float).reshape(n, width)
                        if n else np.zeros((0, width)))
            except ValueError:
                raise InputError(path, (), f"{where} (step {step}): truncated or malformed: "
                                 f"expected {n} rows of {width} numbers") from None
            yield DumpFrame(step, names, rows)
            k += 1


@dataclass
class FrameBeads:
    x: np.ndarray
    v: np.ndarray
    radius: np.ndarray
    mass: np.ndarray

    @property
    def n(self) -> int:
        return self.x.shape[0]


@dataclass
class FrameContacts:
    wall_F_n: np.ndarray  # (n, 2) elastic normal force on the cylinder, end caps [N]
    wall_delta: np.ndarray  # (n, 2) overlap [m], 0 off contact
    pair_i: np.ndarray  # (p,) i < j
    pair_j: np.ndarray
    pair_F_n: np.ndarray  # (p,) elastic normal force [N], > 0
    pair_delta: np.ndarray


@dataclass
class EngineFrame:
    """What the calibration observers read from a `Simulation`, at one dumped frame."""

    params: object  # dem.params.MechParams of the scene
    step: int
    dt: float
    beads: FrameBeads
    contacts: FrameContacts

    @property
    def time(self) -> float:
        return self.step * self.dt

    @property
    def drum_angle(self) -> float:
        return self.params.drum_speed * self.time

    @property
    def n(self) -> int:
        return self.beads.n


def _beads(frame: DumpFrame, path, n_beads: int, L: float) -> FrameBeads:
    missing = [c for c in NEEDED_ATOM_COLUMNS if c not in frame.columns]
    if missing:
        raise InputError(path, (), f"step {frame.step}: the atom dump lacks the columns "
                         f"{', '.join(missing)}")
    col = {c: frame.rows[:, frame.columns.index(c)] for c in NEEDED_ATOM_COLUMNS}
    ids = col["id"].astype(np.int64)
    if ids.size != n_beads or not np.array_equal(np.sort(ids), np.arange(1, n_beads + 1)):
        raise InputError(path, (), f"step {frame.step}: {ids.size} atoms, the scene has "
                         f"{n_beads} beads (ids 1..{n_beads}); a bead was lost or the dump is "
                         "of another run")
    order = np.argsort(ids)
    xyz = np.stack([col["x"], col["y"], col["z"]], axis=1)[order]
    v = np.stack([col["vx"], col["vy"], col["vz"]], axis=1)[order]
    return FrameBeads(to_lyodrum(xyz, L), velocity_to_lyodrum(v),
                      col["radius"][order].copy(), col["mass"][order].copy())


def _elastic(delta, Y_eff, R_eff):
    return 4.0 / 3.0 * Y_eff * np.sqrt(R_eff) * np.maximum(delta, 0.0) ** 1.5


def _contacts(wall: DumpFrame, pair: DumpFrame, beads: FrameBeads, params, paths) -> FrameContacts:
    n = beads.n
    R = beads.radius
    delta_w = np.zeros((n, 2))
    w = wall.rows[wall.rows[:, 6] > 0.0]
    mesh, atom = w[:, 0].astype(np.int64), w[:, 2].astype(np.int64) - 1
    if w.size and (mesh.min() < 0 or mesh.max() > 1 or atom.min() < 0 or atom.max() >= n):
        raise InputError(paths[1], (), f"step {wall.step}: a wall contact names mesh "
                         f"{mesh.max()} or atom {atom.max() + 1}: not this deck's drum")
    np.maximum.at(delta_w, (atom, mesh), w[:, 6])
    # the force LIGGGHTS applied: R* = R on the flat facets of both meshes (module docstring)
    F_w = _elastic(delta_w, params.Y_eff_bead_wall, R[:, None])
    p = pair.rows[pair.rows[:, 6] > 0.0]
    a, b = p[:, 0].astype(np.int64) - 1, p[:, 1].astype(np.int64) - 1
    if p.size and (min(a.min(), b.min()) < 0 or max(a.max(), b.max()) >= n):
        raise InputError(paths[2], (), f"step {pair.step}: a pair names an atom beyond the "
                         f"{n} beads")
    i, j = np.minimum(a, b), np.maximum(a, b)
    key = i * n + j
    order = np.lexsort((-p[:, 6], key))  # per pair the largest overlap first
    first = np.ones(order.size, bool)
    first[1:] = key[order][1:] != key[order][:-1]
    keep = order[first]
    i, j, d = i[keep], j[keep], p[keep, 6]
    R_eff = R[i] * R[j] / (R[i] + R[j])
    return FrameContacts(F_w, delta_w, i, j, _elastic(d, params.Y_eff_bead_bead, R_eff), d)


def engine_frames(atoms, wall, pair, params, n_beads: int, dt: float):
    """Yield an `EngineFrame` per dumped step of the three dumps (paths), in order."""
    paths = (Path(atoms), Path(wall), Path(pair))
    streams = [dump_frames(p) for p in paths]
    k = 0
    while True:
        got = [next(s, None) for s in streams]
        if all(g is None for g in got):
            return
        if any(g is None for g in got):
            short = paths[[g is None for g in got].index(True)]
            raise InputError(short, (), f"ends after {k} frames while the other dumps go on "
                             "(truncated?)")
        fa, fw, fp = got
        if fa.columns == () or fw.columns != () or fp.columns != ():
            raise InputError(paths[0], (), f"frame {k}: expected an atom dump and two local "
                             "dumps (wall, pair)")
        if not fa.step == fw.step == fp.step:
            raise InputError(paths[1], (), f"frame {k}: steps {fa.step}, {fw.step}, {fp.step} "
                             "of the atom, wall and pair dumps differ")
        beads = _beads(fa, paths[0], n_beads, params.drum_length)
        yield EngineFrame(params, fa.step, dt, beads, _contacts(fw, fp, beads, params, paths))
        k += 1
