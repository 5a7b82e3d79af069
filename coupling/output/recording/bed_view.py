"""The 3-D bed view of an estimate's recording (``bed/``): the batch's beads in the drum,
coloured by water content, beside the curves.

What it shows, and what not: the reduced model follows each bead's state, not its place, and a
statistics file keeps the calibration window's contacts, not bead positions. So the view is
illustrative: the batch's ``beads.count`` beads at a lattice packing of the bed at rest in the
drum (layers from the bottom up, a flat surface), and at each time the batch's water-content
distribution (the model's histogram over every simulated bead) painted on them by rank: the
bead nearest the wall shows the driest quantile, the one deepest in the bed the wettest (in a
rolling bed the buried beads miss the wall longest). The drying pattern between beads is the
model's; their positions are not. The view's name and a static text entity say so.

Entities: ``bed/beads`` (`Points3D`: static positions and radii, colours on ``process_time``),
``bed/drum`` (static line strips of the wall), ``bed/about`` (`TextDocument`). Colours: viridis
of ``X / X_ini`` (dark: dry; yellow: the initial water content).
"""
from __future__ import annotations

import math

import numpy as np

from coupling.output.recording import PROCESS_TIME
from coupling.output.recording.dem import drum_wall_strips, viridis

MAX_FRAMES = 300  # colour frames at most (the rows are thinned evenly beyond)
ABOUT = ("Illustrative bed view. Positions: the batch's beads at a lattice packing of the bed at "
         "rest (not DEM positions: the contact statistics keep contacts, not positions). Colours: "
         "the batch's water-content distribution at that time (all simulated beads), by rank: the "
         "bead nearest the wall shows the driest quantile, the deepest the wettest. Colour scale: "
         "viridis of X / X_ini (dark = dry, yellow = as loaded).")


def bed_positions(n: int, r: float, R: float, L: float) -> np.ndarray:
    """(n, 3) centres [m] of `n` beads of radius `r` packed from the bottom of a drum of radius
    `R` and length `L` (axis z, gravity -y): hexagonal rows in the cross-section, layers along
    the axis offset by half a spacing, every bead inside the wall and the end caps."""
    d = 2.0 * r
    dy = d * math.sqrt(3.0) / 2.0
    nz = max(1, int(math.floor((L - d) / d)) + 1)
    z0 = -0.5 * (nz - 1) * d
    pts = []
    k = 0
    while len(pts) < n:
        y = -R + r + k * dy
        if y > R - r:
            break  # the drum is full: every lattice site taken
        half = math.sqrt(max((R - r) ** 2 - y * y, 0.0))
        for m in range(nz):
            # one global lattice (x = shift + j d), so neighbouring rows sit d apart
            shift = 0.5 * d * ((k + m) % 2)
            j = math.ceil((-half - shift) / d - 1e-12)
            while shift + j * d <= half + 1e-15:
                pts.append((shift + j * d, y, z0 + m * d))
                j += 1
        k += 1
    pts = np.array(pts, float).reshape(-1, 3)
    # the lowest first; within a row from the middle out, so that a partial row is centred
    order = np.lexsort((np.abs(pts[:, 0]), pts[:, 1]))
    return pts[order[:n]]


def quantile_values(counts: np.ndarray, edges: np.ndarray, n: int) -> np.ndarray:
    """`n` values at the mid-quantiles (k + 1/2)/n of the histogram `counts` over `edges`
    (linear within a bin), ascending."""
    counts = np.asarray(counts, float)
    cdf = np.concatenate([[0.0], np.cumsum(counts)])
    total = cdf[-1]
    if total <= 0:
        return np.full(n, np.nan)
    q = (np.arange(n) + 0.5) / n * total
    return np.interp(q, cdf, np.asarray(edges, float))


def log_bed(rec, times: np.ndarray, counts: np.ndarray, edges: np.ndarray, *, n: int,
            r: float, R: float, L: float, X0: float) -> int:
    """Log the bed view (module docstring); returns the number of colour frames."""
    import rerun as rr

    pos = bed_positions(n, r, R, L)
    depth = R - np.hypot(pos[:, 0], pos[:, 1])  # distance from the wall
    rank = np.argsort(np.argsort(depth, kind="stable"), kind="stable")  # 0 = nearest the wall
    rec.log("bed/beads", rr.Points3D(pos, radii=np.full(len(pos), r)), static=True)
    rec.log("bed/drum", rr.LineStrips3D(drum_wall_strips(R, L), colors=[[150, 150, 150]],
                                        radii=[0.15e-3]), static=True)
    rec.log("bed/about", rr.TextDocument(ABOUT), static=True)
    rows = np.arange(len(times))
    if len(rows) > MAX_FRAMES:
        rows = np.unique(np.linspace(0, len(times) - 1, MAX_FRAMES).round().astype(int))
    for i in rows:
        X = quantile_values(counts[i], edges, len(pos))[rank]
        rec.set_time(PROCESS_TIME, duration=float(times[i]))
        rec.log("bed/beads", rr.Points3D.from_fields(colors=viridis(X / X0)))
    return len(rows)
