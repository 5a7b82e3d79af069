"""Structure-of-arrays state of the beads and of their contacts.

Plain numpy arrays only, so the compiled kernels take them directly and a checkpoint is a
dict of arrays (`as_dict` / `from_dict`). Shapes: N beads, P candidate pairs (the Verlet
list: every pair closer than R_i + R_j + skin when the list was built; a pair in the list is
*in contact* while its overlap is > 0).

Per-contact history (Mindlin tangential spring, dem.contact.tangential_mindlin): `pair_xi`
for bead-bead pairs, `wall_xi[:, 0]` for the cylinder and `wall_xi[:, 1]` for the end cap a
bead touches (a bead can touch only one cap since L > 2R). A history is reset to zero when
its contact opens.
"""
from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

#: wall kinds in `wall_xi`, `wall_F_n`, `wall_delta` and in the wall-contact observations
WALL_CYLINDER = 0
WALL_CAP = 1


@dataclass
class BeadState:
    """Beads. All arrays float64; vectors are (N, 3).

    x [m], v [m/s], omega [rad/s], radius R (N,) [m], mass m (N,) [kg], inertia I (N,)
    [kg m^2]; force F (N, 3) [N] and torque T (N, 3) [N m] from the last force evaluation
    (velocity Verlet needs them to continue bit for bit).
    """

    x: np.ndarray
    v: np.ndarray
    omega: np.ndarray
    radius: np.ndarray
    mass: np.ndarray
    inertia: np.ndarray
    force: np.ndarray
    torque: np.ndarray

    @classmethod
    def create(cls, x, v=None, omega=None, *, radius: float | np.ndarray, mass: float | np.ndarray) -> "BeadState":
        """Beads at positions x (N, 3) with velocities v and spins omega (default 0), radius
        and mass (scalars or (N,)); inertia = 2/5 m R^2; force and torque zero."""
        x = np.ascontiguousarray(np.asarray(x, dtype=np.float64).reshape(-1, 3))
        n = x.shape[0]
        v = np.zeros((n, 3)) if v is None else np.ascontiguousarray(np.asarray(v, np.float64).reshape(n, 3))
        omega = np.zeros((n, 3)) if omega is None else np.ascontiguousarray(np.asarray(omega, np.float64).reshape(n, 3))
        radius = np.broadcast_to(np.asarray(radius, np.float64), (n,)).copy()
        mass = np.broadcast_to(np.asarray(mass, np.float64), (n,)).copy()
        return cls(x=x.copy(), v=v.copy(), omega=omega.copy(), radius=radius, mass=mass,
                   inertia=0.4 * mass * radius ** 2, force=np.zeros((n, 3)), torque=np.zeros((n, 3)))

    @property
    def n(self) -> int:
        return self.x.shape[0]

    def copy(self) -> "BeadState":
        return BeadState(**{f.name: getattr(self, f.name).copy() for f in fields(self)})


@dataclass
class ContactState:
    """Contacts and neighbour list.

    pair_i, pair_j (P,) int64 with pair_i < pair_j, sorted by (i, j);
    pair_xi (P, 3) tangential spring displacement [m];
    pair_F_n (P,) elastic (Hertz) normal force of the last step, 0 when not touching [N];
    pair_delta (P,) overlap of the last step, 0 when not touching [m];
    wall_xi (N, 2, 3), wall_F_n (N, 2), wall_delta (N, 2): the same for the cylinder (kind 0)
    and the end cap (kind 1);
    x_ref (N, 3): bead positions when the list was built (rebuild when a bead moved > skin/2);
    builds: number of list builds so far.
    """

    pair_i: np.ndarray
    pair_j: np.ndarray
    pair_xi: np.ndarray
    pair_F_n: np.ndarray
    pair_delta: np.ndarray
    wall_xi: np.ndarray
    wall_F_n: np.ndarray
    wall_delta: np.ndarray
    x_ref: np.ndarray
    builds: int = 0

    @classmethod
    def empty(cls, n: int) -> "ContactState":
        """No pairs and no history; `x_ref` = NaN forces a build at the first step."""
        return cls(pair_i=np.zeros(0, np.int64), pair_j=np.zeros(0, np.int64),
                   pair_xi=np.zeros((0, 3)), pair_F_n=np.zeros(0), pair_delta=np.zeros(0),
                   wall_xi=np.zeros((n, 2, 3)), wall_F_n=np.zeros((n, 2)),
                   wall_delta=np.zeros((n, 2)), x_ref=np.full((n, 3), np.nan), builds=0)

    def copy(self) -> "ContactState":
        kw = {f.name: getattr(self, f.name) for f in fields(self)}
        return ContactState(**{k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in kw.items()})


def as_dict(beads: BeadState, contacts: ContactState) -> dict[str, np.ndarray | int]:
    """Flat dict of copies: keys `beads.<field>` and `contacts.<field>`."""
    out: dict[str, np.ndarray | int] = {}
    for f in fields(beads):
        out["beads." + f.name] = getattr(beads, f.name).copy()
    for f in fields(contacts):
        v = getattr(contacts, f.name)
        out["contacts." + f.name] = v.copy() if isinstance(v, np.ndarray) else int(v)
    return out


def from_dict(d) -> tuple[BeadState, ContactState]:
    """Inverse of `as_dict` (copies, contiguous, with the dtypes the kernels need)."""
    b = {f.name: np.ascontiguousarray(np.array(d["beads." + f.name], dtype=np.float64))
         for f in fields(BeadState)}
    c = {}
    for f in fields(ContactState):
        v = d["contacts." + f.name]
        if f.name == "builds":
            c[f.name] = int(np.asarray(v))
        elif f.name in ("pair_i", "pair_j"):
            c[f.name] = np.ascontiguousarray(np.array(v, dtype=np.int64))
        else:
            c[f.name] = np.ascontiguousarray(np.array(v, dtype=np.float64))
    return BeadState(**b), ContactState(**c)


#: the shape of every field of a state dict (`as_dict`), N beads and P pairs
_SHAPES = {"beads.x": ("N", 3), "beads.v": ("N", 3), "beads.omega": ("N", 3),
           "beads.radius": ("N",), "beads.mass": ("N",), "beads.inertia": ("N",),
           "beads.force": ("N", 3), "beads.torque": ("N", 3),
           "contacts.pair_i": ("P",), "contacts.pair_j": ("P",), "contacts.pair_xi": ("P", 3),
           "contacts.pair_F_n": ("P",), "contacts.pair_delta": ("P",),
           "contacts.wall_xi": ("N", 2, 3), "contacts.wall_F_n": ("N", 2),
           "contacts.wall_delta": ("N", 2), "contacts.x_ref": ("N", 3)}


def check_dict(d: dict, n_beads: int) -> None:
    """ValueError unless `d` is a state of `n_beads` beads as `as_dict` makes it: every field
    present with its shape and dtype (float64; int64 pair indices, 0 <= i < j < N), positions
    and masses finite (x_ref may be NaN: a list still to build)."""
    missing = [k for k in (*_SHAPES, "contacts.builds") if k not in d]
    if missing:
        raise ValueError(f"the state lacks {', '.join(missing)}")
    n_pairs = np.shape(d["contacts.pair_i"])[0] if np.ndim(d["contacts.pair_i"]) == 1 else -1
    for k, shape in _SHAPES.items():
        a = d[k]
        want = tuple({"N": n_beads, "P": n_pairs}.get(s, s) for s in shape)
        dtype = np.int64 if k in ("contacts.pair_i", "contacts.pair_j") else np.float64
        if not isinstance(a, np.ndarray) or a.shape != want or a.dtype != dtype:
            raise ValueError(f"{k} is {getattr(a, 'dtype', type(a).__name__)} of shape "
                             f"{np.shape(a)}, expected {np.dtype(dtype)} of shape {want}")
        if k != "contacts.x_ref" and not np.isfinite(a).all():
            raise ValueError(f"{k} holds non-finite values")
    i, j = d["contacts.pair_i"], d["contacts.pair_j"]
    if i.size and (i.min() < 0 or j.max() >= n_beads or np.any(i >= j)):
        raise ValueError("contacts.pair_i/pair_j are not bead pairs i < j")
    if not (np.all(d["beads.radius"] > 0) and np.all(d["beads.mass"] > 0)):
        raise ValueError("beads.radius and beads.mass must be positive")
    for k in ("contacts.builds", "step", "version"):
        v = d.get(k)
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 0:
            raise ValueError(f"{k} is not a count")
    t0 = d.get("t0")
    if isinstance(t0, bool) or not isinstance(t0, (float, int, np.floating)) or not np.isfinite(t0):
        raise ValueError("t0 is not a finite time")
