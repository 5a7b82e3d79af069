"""Observers attached to a running simulation on triggers, and the flow statistics they measure.

Like HOOMD-blue's writers: each observer has a `period` in simulated seconds and is called
with the simulation whenever that much time has passed; the run loop (`run_observed`) advances
the simulation in whole steps between trigger times. Observers keep numpy data only; their
state is a plain dict so that a checkpoint can store it and a resumed run reports exactly what
an uninterrupted one would.

Flow statistics (docs/outputs.md §3, as the LIGGGHTS reference case's `analyze_stats.py` takes them):
- coordination number: bead-bead contacts with overlap > 0, `2 n_pairs / N`, per frame;
- wall-contact fraction: beads with overlap > 0 on the peripheral cylinder, per frame;
- dynamic angle of repose: straight-line fit to the column tops of the bed across the central
  60 % of its width seen along the axis (`repose_angle_deg`), median over frames;
- distributions of wall-contact episodes and gaps, bead-wall and bead-bead normal forces
  (`coupling.statistics.calibration` reduces the samples).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
@dataclass(frozen=True)
class ContactSamples:
    dt: float  # [s simulated] sampling interval
    t0: float  # [s simulated] time of the first sample
    # float32 forces and int32 indices as a sampler takes them (other engines may give wider)
    wall_F: np.ndarray  # (n_frames, n_beads) [N] cylinder elastic normal force, 0 = no contact
    cap_F: np.ndarray  # (n_frames, n_beads) [N] end-cap elastic normal force (sum of both caps)
    pair_frame: np.ndarray  # (n_pairs,) int32 frame of each sampled bead-bead contact
    pair_i: np.ndarray  # (n_pairs,) int32, i < j
    pair_j: np.ndarray  # (n_pairs,) int32
    pair_F: np.ndarray  # (n_pairs,) [N] elastic normal force (> 0)

    @property
    def n_frames(self) -> int:
        return self.wall_F.shape[0]

    @property
    def n_beads(self) -> int:
        return self.wall_F.shape[1]

    @property
    def window_s(self) -> float:
        return self.n_frames * self.dt

    def frames(self, lo: int, hi: int) -> "ContactSamples":
        """The samples of frames `lo .. hi-1` (frame numbers restart at 0)."""
        keep = (self.pair_frame >= lo) & (self.pair_frame < hi)
        return ContactSamples(
            dt=self.dt, t0=self.t0 + lo * self.dt,
            wall_F=self.wall_F[lo:hi], cap_F=self.cap_F[lo:hi],
            pair_frame=self.pair_frame[keep] - lo, pair_i=self.pair_i[keep],
            pair_j=self.pair_j[keep], pair_F=self.pair_F[keep])


@dataclass(frozen=True)
class PathSamples:
    """Per-frame geometry of the heat paths beyond the paper (`PathSampler`), same frames as
    the `ContactSamples` taken beside it."""

    dt: float
    cutoff: float  # [m] the gas cut-off the gap codes and near pairs are taken at
    cyl_code: np.ndarray  # (n_frames, n_beads) uint8 gap code to the cylinder
    cap_code: np.ndarray  # (n_frames, n_beads) uint8 gap code to the nearer end cap
    flags: np.ndarray  # (n_frames, n_beads) uint8 layer flags (dem.thermal.path_geometry)
    near_frame: np.ndarray  # (k,) int32 frame of each near pair (surfaces < cutoff apart)
    near_i: np.ndarray  # (k,) int32, i < j
    near_j: np.ndarray
    near_h: np.ndarray  # (k,) [m] surface gap (float32), 0 when touching
    # impacts (collisional conduction): contacts touching at a sample but not at the previous
    # one, each with Sun & Chen's heat times 1/b and its sampling weight (`PathSampler`);
    # None when not sampled
    wall_impacts: tuple | None = None  # (frame, bead, kind 0 cylinder / 1 cap, geometry)
    pair_impacts: tuple | None = None  # (frame, i, j, geometry)

    @property
    def n_frames(self) -> int:
        return self.cyl_code.shape[0]

    def frames(self, lo: int, hi: int) -> "PathSamples":
        keep = (self.near_frame >= lo) & (self.near_frame < hi)
        cut = lambda imp: None if imp is None else tuple(  # noqa: E731
            (a[(imp[0] >= lo) & (imp[0] < hi)] - (lo if k == 0 else 0))
            for k, a in enumerate(imp))
        return PathSamples(self.dt, self.cutoff, self.cyl_code[lo:hi], self.cap_code[lo:hi],
                           self.flags[lo:hi], self.near_frame[keep] - lo, self.near_i[keep],
                           self.near_j[keep], self.near_h[keep], cut(self.wall_impacts),
                           cut(self.pair_impacts))


def concat_samples(parts: list[ContactSamples]) -> ContactSamples:
    """Join consecutive sample blocks (same dt, same beads) into one."""
    if not parts:
        raise ValueError("no samples")
    offsets = np.cumsum([0] + [p.n_frames for p in parts[:-1]])
    return ContactSamples(
        dt=parts[0].dt, t0=parts[0].t0,
        wall_F=np.concatenate([p.wall_F for p in parts]),
        cap_F=np.concatenate([p.cap_F for p in parts]),
        pair_frame=np.concatenate([p.pair_frame + o for p, o in zip(parts, offsets)]),
        pair_i=np.concatenate([p.pair_i for p in parts]),
        pair_j=np.concatenate([p.pair_j for p in parts]),
        pair_F=np.concatenate([p.pair_F for p in parts]))


def repose_angle_deg(x: np.ndarray, y: np.ndarray, R: float) -> float:
    """Dynamic angle of repose of one frame [deg] (docs/outputs.md §3; as `analyze_stats.py` of the LIGGGHTS reference case).

    Seen along the drum axis (x horizontal, y up): the bed's width is the 2nd-98th percentile
    range of the bead centres' `x`; over its central 60 % the beads are binned in columns one
    bead diameter wide, each column with at least 3 beads gives its highest centre, and a
    least-squares line through these tops gives the angle `atan(|slope|)`. NaN with fewer than
    3 columns.

    The n = floor(0.6 W / 2R) columns are centred in the window, so that a bed and its mirror
    image (the drum turning the other way) give the same angle. The anchor's script lays them
    from the low-x end and drops the remainder at the high-x end; on the S-shaped surface of
    a rolling bed that reads ~2 deg steeper when the rising wall is at low x (LIGGGHTS' drum)
    than at high x (lyodrum's): benchmarks/README.md,
    "Why did the repose angle read lower than LIGGGHTS'?".
    """
    lo, hi = np.percentile(x, 2), np.percentile(x, 98)
    mid, half = 0.5 * (lo + hi), 0.3 * (hi - lo)
    n_col = int(np.floor(half / R + 1e-9))
    if n_col < 3:
        return float("nan")
    edges = mid + (np.arange(n_col + 1) - 0.5 * n_col) * 2.0 * R
    col = np.searchsorted(edges, x, side="right") - 1
    inside = (col >= 0) & (col < edges.size - 1)
    counts = np.bincount(col[inside], minlength=edges.size - 1)
    tops = np.full(edges.size - 1, -np.inf)
    np.maximum.at(tops, col[inside], y[inside])
    ok = counts >= 3
    if ok.sum() < 3:
        return float("nan")
    centres = 0.5 * (edges[:-1] + edges[1:])
    slope = np.polyfit(centres[ok], tops[ok], 1)[0]
    return float(np.degrees(np.arctan(abs(slope))))


# ------------------------------------------------------------------ observers on triggers
class Observer:
    """Base: called every `period` simulated seconds (at whole steps, see `trigger_steps`).

    Subclasses implement `observe(sim)`; `get_state`/`set_state` return/restore everything
    they accumulated (plain numpy arrays and numbers), for checkpoints.
    """

    name = "observer"

    #: `next_step` once the observer has taken `max_count` observations
    NEVER = 2**62

    def __init__(self, period: float, start: float = 0.0, max_count: int | None = None):
        if not period > 0.0:
            raise ValueError(f"{self.name}: period must be > 0, got {period}")
        self.period = float(period)
        self.start = float(start)
        self.max_count = max_count  # None: no limit
        self.count = 0  # number of times observed so far

    def next_step(self, dt: float) -> int:
        """The step number of the next observation: round((start + count period) / dt)."""
        if self.max_count is not None and self.count >= self.max_count:
            return self.NEVER
        return int(round((self.start + self.count * self.period) / dt))

    def __call__(self, sim) -> None:
        self.observe(sim)
        self.count += 1

    def observe(self, sim) -> None:  # pragma: no cover - abstract
        raise NotImplementedError

    def get_state(self) -> dict:
        return {"count": self.count}

    def set_state(self, state: dict) -> None:
        self.count = int(state["count"])


#: a sampler merges its per-frame arrays into one block per field every this many frames:
#: thousands of small arrays stay in the allocator's heap once freed (the process keeps their
#: memory), while a block is large enough to be mapped on its own and given back when freed
BLOCK_FRAMES = 64


def _merge_blocks(sampler, dense: tuple, sparse: tuple) -> None:
    """Merge the trailing per-frame arrays of the sampler's lists into one block each, once
    there are `BLOCK_FRAMES` of them: a dense field's (n_beads,) rows into a (frames, n_beads)
    block, a sparse field's entries concatenated (`_joiner` joins both kinds)."""
    first = getattr(sampler, dense[0])
    loose = 0
    while loose < len(first) and first[-1 - loose].ndim == 1:
        loose += 1
    if loose < BLOCK_FRAMES:
        return
    for name in dense + sparse:
        blocks = getattr(sampler, name)
        tail = blocks[-loose:]
        del blocks[-loose:]
        blocks.append(np.stack(tail) if name in dense else np.concatenate(tail))


def _joiner(sampler, release: bool):
    """`take(name, dtype)`: the sampler's list `name` of blocks joined (a dense field's rows
    and blocks stacked into frames x beads when `dtype` is None, else concatenated); with
    `release` the list is dropped once joined."""
    def take(name: str, dtype):
        blocks = getattr(sampler, name)
        if release:
            setattr(sampler, name, [])
        if dtype is None:
            return np.concatenate([b if b.ndim == 2 else b[None, :] for b in blocks])
        return np.concatenate(blocks) if blocks else np.zeros(0, dtype)
    return take


class ContactSampler(Observer):
    """Samples every bead's wall forces and every bead-bead contact (`ContactSamples`).

    Reads `sim.contacts.wall_F_n` (N, 2: cylinder, cap) and `pair_i, pair_j, pair_F_n` (the
    elastic Hertz normal force, 0 when not touching); a contact counts when its force is > 0.
    """

    name = "contacts"

    def __init__(self, period: float, start: float = 0.0, max_count: int | None = None):
        super().__init__(period, start, max_count)
        self.t0 = None
        self.wall, self.cap, self.pf, self.pi, self.pj, self.pF = ([] for _ in range(6))

    def observe(self, sim) -> None:
        c = sim.contacts
        if self.t0 is None:
            self.t0 = float(sim.time)
        # forces kept in float32 (7 digits; halves the memory of long or large runs)
        self.wall.append(np.maximum(c.wall_F_n[:, 0], 0.0).astype(np.float32))
        self.cap.append(np.maximum(c.wall_F_n[:, 1], 0.0).astype(np.float32))
        on = c.pair_F_n > 0.0
        self.pi.append(c.pair_i[on].astype(np.int32))
        self.pj.append(c.pair_j[on].astype(np.int32))
        self.pF.append(c.pair_F_n[on].astype(np.float32))
        self.pf.append(np.full(int(on.sum()), self.count, np.int32))
        _merge_blocks(self, ("wall", "cap"), ("pf", "pi", "pj", "pF"))

    def samples(self, release: bool = False) -> ContactSamples:
        """Everything sampled so far; with `release` the sampler lets go of its blocks one
        field at a time as it joins them (it is empty afterwards), so that the join never holds
        two copies of every sample (a calibration's peak memory)."""
        if not self.wall:
            raise ValueError("no contact samples taken")
        take = _joiner(self, release)
        # kept as sampled (float32, int32): widening them doubled a calibration's peak memory;
        # the reduction widens what it computes with, a selection at a time
        return ContactSamples(
            dt=self.period, t0=self.t0, wall_F=take("wall", None), cap_F=take("cap", None),
            pair_frame=take("pf", np.int32), pair_i=take("pi", np.int32),
            pair_j=take("pj", np.int32), pair_F=take("pF", np.float32))

    def get_state(self) -> dict:
        return {"count": self.count, "t0": self.t0, "wall": list(self.wall), "cap": list(self.cap),
                "pf": list(self.pf), "pi": list(self.pi), "pj": list(self.pj), "pF": list(self.pF)}

    def set_state(self, state: dict) -> None:
        self.count, self.t0 = int(state["count"]), state["t0"]
        for k in ("wall", "cap", "pf", "pi", "pj", "pF"):
            setattr(self, k, list(state[k]))


class PathSampler(Observer):
    """Samples the geometry the gas gap and radiation act on (`PathSamples`): every bead's gaps
    to the cylinder and the end caps (coded up to the gas cut-off), its layer flags, and the
    bead pairs whose surfaces are less than the cut-off apart with their gaps; the definitions
    of the thermal DEM's paths (`dem.thermal.path_geometry`)."""

    name = "paths"

    def __init__(self, period: float, cutoff: float, start: float = 0.0,
                 max_count: int | None = None, moduli: tuple | None = None):
        """`moduli`: (Y*_real, Y*_used) bead-bead and bead-wall [Pa], to sample the impacts."""
        super().__init__(period, start, max_count)
        if not cutoff >= 0.0:
            raise ValueError(f"paths: the gas cut-off must be >= 0, got {cutoff}")
        self.cutoff = float(cutoff)
        self.moduli = None if moduli is None else tuple(float(m) for m in moduli)
        self.cyl, self.cap, self.flags, self.nf, self.ni, self.nj, self.nh = (
            [] for _ in range(7))
        self.wimp, self.pimp = [], []
        self.prev_wall = None  # (N, 2) touching at the previous sample
        self.prev_keys = None  # sorted i N + j of the pairs touching then
        self.pending = None  # the last sample's impacts, weighed at the next sample

    def observe(self, sim) -> None:
        from dem.thermal.path_geometry import near_pair_gaps, wall_frame

        x, radius = sim.beads.x, sim.beads.radius
        R_drum, half_L = sim.params.drum_radius, 0.5 * sim.params.drum_length
        n = x.shape[0]
        cyl = np.empty(n, np.uint8)
        cap = np.empty(n, np.uint8)
        flags = np.empty(n, np.uint8)
        wall_frame(x, radius, R_drum, half_L, self.cutoff, cyl, cap, flags)
        i, j, h = near_pair_gaps(x, radius, self.cutoff, R_drum, half_L)
        keep = h < self.cutoff if self.cutoff > 0.0 else h <= 0.0
        self.cyl.append(cyl)
        self.cap.append(cap)
        self.flags.append(flags)
        self.ni.append(i[keep].astype(np.int32))
        self.nj.append(j[keep].astype(np.int32))
        self.nh.append(h[keep].astype(np.float32))
        self.nf.append(np.full(int(keep.sum()), self.count, np.int32))
        _merge_blocks(self, ("cyl", "cap", "flags"), ("nf", "ni", "nj", "nh"))
        if self.moduli is not None:
            self._impacts(sim)

    def _impacts(self, sim) -> None:
        """New contacts since the previous sample are impacts, each with Sun & Chen's heat
        (without the beads' 1/b, which the reduced model supplies). Sampling weight, decided
        at the next sample: a contact still touching then has lasted longer than the interval
        and was certain to be seen (weight 1); one gone again was a bounce, seen with
        probability t_c,soft / dt (weight max(1, dt / t_c,soft)), so the impacts' heat is
        unbiased for both. (The thermal DEM weighs every new contact as a bounce: at its
        ~1 ms interval that overstates an arrival that stays by dt_th / t_c,soft.)"""
        from dem.thermal.collisional import pair_impact_geometry, wall_impact_geometry

        b, c = sim.beads, sim.contacts
        Y_bb, Ys_bb, Y_bw, Ys_bw = self.moduli
        R_drum, half_L = sim.params.drum_radius, 0.5 * sim.params.drum_length
        n = b.x.shape[0]
        touch = c.wall_F_n > 0.0
        on = c.pair_F_n > 0.0
        keys = np.sort(c.pair_i[on].astype(np.int64) * n + c.pair_j[on])
        if self.pending is not None:  # last sample's impacts: weigh them now
            (f, bead, kind, g, tw), (fp, key, gp, tp) = self.pending
            w = np.where(touch[bead, kind], 1.0, np.maximum(1.0, self.period / tw))
            self.wimp.append((f, bead.astype(np.int32), kind.astype(np.uint8),
                              (g * w).astype(np.float32)))
            wp = np.where(np.isin(key, keys), 1.0, np.maximum(1.0, self.period / tp))
            self.pimp.append((fp, (key // n).astype(np.int32), (key % n).astype(np.int32),
                              (gp * wp).astype(np.float32)))
            self.pending = None
        if self.prev_wall is not None:
            bead, kind = np.nonzero(touch & ~self.prev_wall)
            gw = np.array([wall_impact_geometry(b.x, b.v, b.mass, b.radius, i, k, R_drum,
                                                half_L, Y_bw, Ys_bw) for i, k in zip(bead, kind)],
                          float).reshape(-1, 2)
            new = keys[~np.isin(keys, self.prev_keys, assume_unique=True)]
            gp = np.array([pair_impact_geometry(b.x, b.v, b.mass, b.radius, k // n, k % n,
                                                Y_bb, Ys_bb) for k in new], float).reshape(-1, 2)
            frame = np.full(bead.size, self.count, np.int32)
            self.pending = ((frame, bead, kind, gw[:, 0], gw[:, 1]),
                            (np.full(new.size, self.count, np.int32), new, gp[:, 0], gp[:, 1]))
        self.prev_wall, self.prev_keys = touch.copy(), keys

    def samples(self, release: bool = False) -> PathSamples:
        """Everything sampled so far (`release`: as `ContactSampler.samples`)."""
        if not self.cyl:
            raise ValueError("no path samples taken")
        last_wall, last_pair = self._last()
        take = _joiner(self, release)
        return PathSamples(
            dt=self.period, cutoff=self.cutoff, cyl_code=take("cyl", None),
            cap_code=take("cap", None), flags=take("flags", None),
            near_frame=take("nf", np.int32), near_i=take("ni", np.int32),
            near_j=take("nj", np.int32), near_h=take("nh", np.float32),
            wall_impacts=self._joined(self.wimp, (np.int32, np.int32, np.uint8, np.float32),
                                      last_wall),
            pair_impacts=self._joined(self.pimp, (np.int32, np.int32, np.int32, np.float32),
                                      last_pair))

    def _joined(self, parts, dtypes, last):
        if self.moduli is None:
            return None
        parts = parts + ([last] if last is not None else [])
        return tuple(np.concatenate([p[k] for p in parts]) if parts else np.zeros(0, dt)
                     for k, dt in enumerate(dtypes))

    def _last(self):
        """The last sample's impacts (their weight not yet known) as arrivals (weight 1)."""
        if self.pending is None:
            return None, None
        (f, bead, kind, g, _), (fp, key, gp, _) = self.pending
        n = self.cyl[-1].shape[-1]
        return ((f, bead.astype(np.int32), kind.astype(np.uint8), g.astype(np.float32)),
                (fp, (key // n).astype(np.int32), (key % n).astype(np.int32),
                 gp.astype(np.float32)))

    _STATE = ("cyl", "cap", "flags", "nf", "ni", "nj", "nh", "wimp", "pimp")

    def get_state(self) -> dict:
        st = {k: list(getattr(self, k)) for k in self._STATE}
        st.update(count=self.count, cutoff=self.cutoff, moduli=self.moduli,
                  prev_wall=self.prev_wall, prev_keys=self.prev_keys, pending=self.pending)
        return st

    def set_state(self, state: dict) -> None:
        self.count, self.cutoff = int(state["count"]), float(state["cutoff"])
        self.moduli, self.prev_wall = state["moduli"], state["prev_wall"]
        self.prev_keys, self.pending = state["prev_keys"], state["pending"]
        for k in self._STATE:
            setattr(self, k, list(state[k]))


def centroid_angle_deg(x: np.ndarray, y: np.ndarray) -> float:
    """Bed angle from the direction drum centre -> bed centroid [deg] (the anchor's second
    estimate: for a flat-surfaced circular segment the surface is perpendicular to it)."""
    return float(abs(np.degrees(np.arctan2(-x.mean(), -y.mean()))))


def wall_angle_deg(x: np.ndarray, y: np.ndarray, drum_speed: float) -> np.ndarray:
    """Angular position on the drum wall [deg]: 0 at the bottom, positive towards the rising
    side (the side the wall moves up on: +x for a counter-clockwise drum, -x for clockwise)."""
    side = -1.0 if drum_speed < 0 else 1.0
    return np.degrees(np.arctan2(side * x, -y))


class FlowSampler(Observer):
    """Per frame: time, angle of repose, mean bead speed, wall fraction, coordination number,
    and the beads high on the rising wall.

    `high_on_wall` counts beads whose centre is within `HIGH_GAP` of the wall at more than
    `HIGH_ANGLE_DEG` from the bottom on the rising side (the LIGGGHTS anchor's count of the
    layer that rides up the wall, `in.wallcheck`); `wall_angles` keeps, per frame, the angular
    positions of the beads touching the cylinder (`wall_angle_deg`).
    """

    name = "flow"
    columns = ("time_s", "repose_deg", "mean_speed_m_per_s", "wall_fraction", "coordination",
               "high_on_wall", "repose_centroid_deg")
    HIGH_GAP = 1e-4  # [m]
    HIGH_ANGLE_DEG = 60.0

    def __init__(self, period: float, start: float = 0.0, max_count: int | None = None):
        super().__init__(period, start, max_count)
        self.rows: list[tuple] = []
        self.wall_angles: list[np.ndarray] = []

    def observe(self, sim) -> None:
        b, c = sim.beads, sim.contacts
        n = b.x.shape[0]
        R = float(b.radius.mean())
        R_drum, speed = sim.params.drum_radius, sim.params.drum_speed
        theta = wall_angle_deg(b.x[:, 0], b.x[:, 1], speed)
        rho = np.hypot(b.x[:, 0], b.x[:, 1])
        near = rho + b.radius > R_drum - self.HIGH_GAP
        on = c.wall_F_n[:, 0] > 0.0
        self.wall_angles.append(theta[on].astype(np.float32))
        self.rows.append((
            float(sim.time), repose_angle_deg(b.x[:, 0], b.x[:, 1], R),
            float(np.linalg.norm(b.v, axis=1).mean()), float(on.sum() / n),
            float(2.0 * (c.pair_F_n > 0.0).sum() / n),
            float((near & (theta > self.HIGH_ANGLE_DEG)).sum()),
            centroid_angle_deg(b.x[:, 0], b.x[:, 1])))

    def table(self) -> dict[str, np.ndarray]:
        a = np.array(self.rows, float).reshape(-1, len(self.columns))
        out = {k: a[:, i] for i, k in enumerate(self.columns)}
        out["wall_angles"] = (np.concatenate(self.wall_angles) if self.wall_angles
                              else np.zeros(0, np.float32))
        return out

    def get_state(self) -> dict:
        return {"count": self.count, "rows": list(self.rows), "wall_angles": list(self.wall_angles)}

    def set_state(self, state: dict) -> None:
        self.count, self.rows = int(state["count"]), list(state["rows"])
        self.wall_angles = list(state["wall_angles"])


class SnapshotSampler(Observer):
    """Bead positions and velocities (for a trajectory table or a recording)."""

    name = "snapshots"

    def __init__(self, period: float, start: float = 0.0, sink=None):
        super().__init__(period, start)
        self.times: list[float] = []
        self.x: list[np.ndarray] = []
        self.v: list[np.ndarray] = []
        self.sink = sink  # optional callable(t, x, v) called on every frame (e.g. a recording)

    def observe(self, sim) -> None:
        self.times.append(float(sim.time))
        self.x.append(sim.beads.x.copy())
        self.v.append(sim.beads.v.copy())
        if self.sink is not None:
            self.sink(self.times[-1], self.x[-1], self.v[-1])

    def replay(self) -> None:
        """Feed every stored frame to the sink again (a resumed run's new recording)."""
        if self.sink is not None:
            for t, x, v in zip(self.times, self.x, self.v):
                self.sink(t, x, v)

    def get_state(self) -> dict:
        return {"count": self.count, "times": list(self.times), "x": list(self.x), "v": list(self.v)}

    def set_state(self, state: dict) -> None:
        self.count = int(state["count"])
        self.times, self.x, self.v = list(state["times"]), list(state["x"]), list(state["v"])


def run_observed(sim, end_step: int, observers, *, chunk_steps: int = 2000, on_chunk=None,
                 should_stop=None) -> bool:
    """Advance `sim` to step `end_step`, calling each observer at its trigger steps.

    Observers due at the same step are called in list order (put a checkpoint last, so that
    it stores what the others saw at that step). The simulation advances in whole steps
    between trigger steps and at most `chunk_steps` at a time (for `on_chunk`, e.g. a progress
    bar, and `should_stop`, e.g. a Ctrl-C flag, checked between chunks). The partition into
    chunks depends on absolute step numbers only, so an interrupted and resumed run makes the
    same `advance` calls from the resume point on as an uninterrupted one.

    Returns
    -------
    bool
        True when `end_step` was reached (the observers due at `end_step` called), False when
        `should_stop()` stopped it early.
    """
    dt = sim.dt

    def fire_due() -> None:
        for o in observers:
            if o.next_step(dt) <= sim.step:
                o(sim)
                while o.next_step(dt) <= sim.step:  # a period shorter than dt: once per step
                    o.count += 1

    while sim.step < end_step:
        fire_due()
        target = min([end_step, sim.step + chunk_steps] + [o.next_step(dt) for o in observers])
        sim.advance(max(target - sim.step, 1))
        if on_chunk is not None:
            on_chunk(sim)
        if should_stop is not None and should_stop():
            return False
    fire_due()
    return True
