"""Why lyodrum's repose angle read 2-3 deg below LIGGGHTS': the fit depends on the x direction.

    NUMBA_NUM_THREADS=1 .venv/bin/python benchmarks/dem_flow_repose.py --seeds 1 2 \
        --liggghts /tmp/ligA/post/stats_E25e6_cf0.5_atoms.txt [more atom dumps] [--save DIR]

The anchor's column-top fit (`analyze_stats.py`, `dem.observers.repose_angle_deg`) lays
columns one bead diameter wide from the *low-x* end of the central 60 % of the bed and drops
the remainder (< 2R) at the high-x end. The bed's free surface is S-shaped, steepest near the
rising wall, so the result depends on which side the drum lifts the bed: LIGGGHTS' drum turns
about +y with gravity along -z, its rising side is at -x (the low end, kept whole); lyodrum's
turns about +z with gravity along -y, its rising side is at +x (the end cut short). Same
definition, mirrored beds, different numbers.

This script measures each bed in both orientations and with the columns centred in the window
(remainder split evenly: the same number for a bed and its mirror image):

- lyodrum: the anchor's protocol on `dem.simulate` (benchmarks/dem_mechanics_flow.py: E = 25
  MPa, dt = 2.0055e-5 s, fill + 0.5 s settling, 20 s of rotation, then 10 s sampled every
  0.02 s = 500 frames), ~2.5-4 min per seed on one core;
- LIGGGHTS: the atom dumps of the anchor's `in.stats` (id x y z vx vy vz, same window and
  sampling), mapped to lyodrum's frame by X = -x, Y = z, Z = y - L/2 (a mirror image, so that
  the rising side is at +X in both).

Prints one JSON line per bed: median over frames of each angle, the batch-means standard error
of the centred one (8 batches), the centroid angle, and the mean column-top profile of the
bed surface on a fixed 5 mm grid.
"""
from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

import bench_record  # noqa: E402  (a sibling: scripts run as benchmarks/X.py)

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from dem.observers import centroid_angle_deg, repose_angle_deg  # noqa: E402

R = 2.5e-3  # bead radius [m]
HALF_L = 0.02  # half drum length [m]
PROFILE_EDGES = np.arange(-0.06, 0.0601, 2 * R)


def repose_angle_centred_deg(x: np.ndarray, y: np.ndarray, R: float) -> float:
    """The anchor's column-top fit with the columns centred in the window [deg].

    Same window (central 60 % of the 2nd-98th percentile range of x), same columns (2R wide,
    >= 3 beads, highest centre), same least-squares line; the n = floor(0.6 W / 2R) columns
    are placed symmetrically about the window's middle, so the angle of a bed and of its
    mirror image x -> -x are the same.
    """
    lo, hi = np.percentile(x, 2), np.percentile(x, 98)
    mid, half = 0.5 * (lo + hi), 0.3 * (hi - lo)
    nb = int(np.floor(2.0 * half / (2.0 * R) + 1e-9))
    if nb < 3:
        return float("nan")
    edges = mid + (np.arange(nb + 1) - 0.5 * nb) * 2.0 * R
    col = np.searchsorted(edges, x, side="right") - 1
    inside = (col >= 0) & (col < nb)
    counts = np.bincount(col[inside], minlength=nb)
    tops = np.full(nb, -np.inf)
    np.maximum.at(tops, col[inside], y[inside])
    ok = counts >= 3
    if ok.sum() < 3:
        return float("nan")
    centres = 0.5 * (edges[:-1] + edges[1:])
    return float(np.degrees(np.arctan(abs(np.polyfit(centres[ok], tops[ok], 1)[0]))))


def column_tops(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Highest bead centre per fixed 2R column (NaN with < 3 beads) [m]."""
    col = np.searchsorted(PROFILE_EDGES, x, side="right") - 1
    n = PROFILE_EDGES.size - 1
    ok = (col >= 0) & (col < n)
    counts = np.bincount(col[ok], minlength=n)
    tops = np.full(n, -np.inf)
    np.maximum.at(tops, col[ok], y[ok])
    tops[counts < 3] = np.nan
    return tops


def lyodrum_frames(seed: int) -> np.ndarray:
    """Bead positions (n_frames, 500, 3) over t = 20-30 s of rotation, every 0.02 s."""
    import dem_speed as d
    from dem.effects import Effects
    from dem.fill import fill_and_settle
    from dem.simulate import Simulation

    p = d.params("a")
    bed = fill_and_settle(p, Effects(), 500, seed, t_min=0.5, t_max=0.5)
    sim = Simulation(p, Effects(), bed.beads, bed.contacts)
    sim.run_for(20.0)
    frames = []
    sim.add_callback(lambda s: frames.append(s.x.copy()), every=int(round(0.02 / sim.dt)))
    sim.run_for(10.0)
    return np.array(frames)


def liggghts_frames(path: str) -> np.ndarray:
    """Atom frames of a LIGGGHTS `dump custom ... id x y z vx vy vz`, in lyodrum's frame."""
    frames = []
    with open(path) as f:
        while True:
            line = f.readline()
            if not line:
                break
            if not line.startswith("ITEM: TIMESTEP"):
                continue
            f.readline()
            f.readline()
            n = int(f.readline())
            for _ in range(5):  # box bounds (4 lines) and the ITEM: ATOMS header
                f.readline()
            a = np.array([f.readline().split() for _ in range(n)], dtype=float)
            a = a[np.argsort(a[:, 0])]
            # mirror image: rising side (-x there) at +X, Y up, Z along the axis
            frames.append(np.c_[-a[:, 1], a[:, 3], a[:, 2] - HALF_L])
    return np.array(frames)


def batch_se(values: np.ndarray, n_batches: int = 8) -> float:
    """Standard error of the time mean from n_batches consecutive batch means."""
    b = np.array([np.nanmean(c) for c in np.array_split(values, n_batches)])
    return float(b.std(ddof=1) / np.sqrt(n_batches))


def measure(name: str, frames: np.ndarray) -> dict:
    x, y = frames[:, :, 0], frames[:, :, 1]
    rising_high = np.array([repose_angle_deg(a, b, R) for a, b in zip(x, y)])
    rising_low = np.array([repose_angle_deg(-a, b, R) for a, b in zip(x, y)])
    centred = np.array([repose_angle_centred_deg(a, b, R) for a, b in zip(x, y)])
    centroid = np.array([centroid_angle_deg(a, b) for a, b in zip(x, y)])
    tops = np.array([column_tops(a, b) for a, b in zip(x, y)])
    seen = np.isfinite(tops)
    profile = np.where(seen, tops, 0.0).sum(0) / np.maximum(seen.sum(0), 1)
    profile[~seen.any(0)] = np.nan
    return {
        "bed": name, "frames": int(len(frames)),
        "repose_rising_side_high_x_deg": float(np.nanmedian(rising_high)),
        "repose_rising_side_low_x_deg": float(np.nanmedian(rising_low)),
        "repose_centred_deg": float(np.nanmedian(centred)),
        "repose_centred_mean_deg": float(np.nanmean(centred)),
        "repose_centred_mean_se_deg": batch_se(centred),
        "repose_centroid_deg": float(np.median(centroid)),
        "surface_profile_mm": {f"{1e3 * (e + R):.1f}": round(1e3 * float(v), 2)
                               for e, v in zip(PROFILE_EDGES[:-1], profile) if np.isfinite(v)},
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, nargs="*", default=[1, 2])
    ap.add_argument("--liggghts", nargs="*", default=[], help="anchor in.stats atom dumps")
    ap.add_argument("--save", help="directory for the frames (npz)")
    a = ap.parse_args()
    beds = [(f"liggghts {p}", lambda p=p: liggghts_frames(p)) for p in a.liggghts]
    beds += [(f"lyodrum seed {s}", lambda s=s: lyodrum_frames(s)) for s in a.seeds]
    measured = []
    for name, get in beds:
        frames = get()
        if a.save:
            Path(a.save).mkdir(parents=True, exist_ok=True)
            np.savez(Path(a.save) / (name.replace(" ", "_").replace("/", "_") + ".npz"),
                     x=frames)
        measured.append(measure(name, frames))
        print(json.dumps(measured[-1]), flush=True)
    bench_record.write("dem_flow_repose", measured)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
