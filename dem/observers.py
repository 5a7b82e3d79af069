"""Observers attached to a running simulation on triggers, and the flow statistics they measure.

Like HOOMD-blue's writers: each observer has a `period` in simulated seconds and is called
with the simulation whenever that much time has passed; the run loop (`run_observed`) advances
the simulation in whole steps between trigger times. Observers keep numpy data only; their
state is a plain dict so that a checkpoint can store it and a resumed run reports exactly what
an uninterrupted one would.

Flow statistics (INTERFACE.md, the LIGGGHTS anchor's `analyze_stats.py`):
- coordination number: bead-bead contacts with overlap > 0, `2 n_pairs / N`, per frame;
- wall-contact fraction: beads with overlap > 0 on the peripheral cylinder, per frame;
- dynamic angle of repose: straight-line fit to the column tops of the bed across the central
  60 % of its width seen along the axis (`repose_angle_deg`), median over frames;
- distributions of wall-contact episodes and gaps, bead-wall and bead-bead normal forces
  (`coupling.calibration` reduces the samples).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
@dataclass(frozen=True)
class ContactSamples:
    dt: float  # [s simulated] sampling interval
    t0: float  # [s simulated] time of the first sample
    wall_F: np.ndarray  # (n_frames, n_beads) [N] cylinder elastic normal force, 0 = no contact
    cap_F: np.ndarray  # (n_frames, n_beads) [N] end-cap elastic normal force (sum of both caps)
    pair_frame: np.ndarray  # (n_pairs,) int64 frame of each sampled bead-bead contact
    pair_i: np.ndarray  # (n_pairs,) int64, i < j
    pair_j: np.ndarray  # (n_pairs,) int64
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
    """Dynamic angle of repose of one frame [deg] (INTERFACE.md; anchor `analyze_stats.py`).

    Seen along the drum axis (x horizontal, y up): the bed's width is the 2nd-98th percentile
    range of the bead centres' `x`; over its central 60 % the beads are binned in columns one
    bead diameter wide, each column with at least 3 beads gives its highest centre, and a
    least-squares line through these tops gives the angle `atan(|slope|)`. NaN with fewer than
    3 columns.
    """
    lo, hi = np.percentile(x, 2), np.percentile(x, 98)
    mid, half = 0.5 * (lo + hi), 0.3 * (hi - lo)
    edges = np.arange(mid - half, mid + half + 1e-9, 2.0 * R)
    if edges.size < 4:
        return float("nan")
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
