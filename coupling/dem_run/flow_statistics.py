"""Flow statistics of a rolling bed, as the LIGGGHTS anchor's `analyze_stats.py` measures them.

From the contact samples and the per-frame flow table of one statistics window
(`dem.observers.ContactSampler`, `FlowSampler`): coordination number, fractions of beads on
the cylinder and the caps, dynamic angle of repose (median over frames), mean speed, angular
positions of the wall contacts and the layer high on the rising wall, the episode and gap
distributions of cylinder contacts (raw and bridged), the normal-force distributions, and
batch-means sampling errors. Definitions as in `coupling.statistics.calibration`.
"""
from __future__ import annotations

import math

import numpy as np

from coupling.statistics.calibration import DEFAULT_BATCHES, DEFAULT_BRIDGING_S
from coupling.statistics.episodes import batch_edges, batch_se, extract_episodes
from dem.observers import ContactSamples


def distribution(x: np.ndarray) -> dict:
    """mean, p10, p50, p90, max and n of a sample (NaN when empty)."""
    x = np.asarray(x, float)
    if x.size == 0:
        return {"mean": math.nan, "p10": math.nan, "p50": math.nan, "p90": math.nan,
                "max": math.nan, "n": 0}
    p10, p50, p90 = np.percentile(x, [10, 50, 90])
    return {"mean": float(x.mean()), "p10": float(p10), "p50": float(p50), "p90": float(p90),
            "max": float(x.max()), "n": int(x.size)}


def _angles(theta) -> dict:
    """Angular positions of cylinder-contact beads [deg from the bottom, + rising side]."""
    theta = np.asarray(theta, float)
    if theta.size == 0:
        return {"p5": math.nan, "p50": math.nan, "p95": math.nan, "max": math.nan,
                "share_above_60": math.nan}
    p5, p50, p95 = np.percentile(theta, [5, 50, 95])
    return {"p5": float(p5), "p50": float(p50), "p95": float(p95), "max": float(theta.max()),
            "share_above_60": float(np.mean(theta > 60.0))}


def flow_statistics(samples: ContactSamples, flow: dict, *, n_batches: int = DEFAULT_BATCHES,
                    bridging_s: float = DEFAULT_BRIDGING_S) -> dict:
    """The flow statistics of a rolling bed, as the LIGGGHTS anchor measured them.

    Parameters
    ----------
    samples : contact samples of the statistics window
    flow : per-frame table of `dem.observers.FlowSampler` over the same window

    Returns
    -------
    dict with `coordination_number`, `wall_contact_fraction`, `cap_contact_fraction`,
    `angle_of_repose_deg` (median over frames) and its p10/p90, `mean_speed_m_per_s`, the
    angular positions of the beads on the cylinder and the count of beads high on the rising
    wall (the anchor's observation of a layer riding up the wall), the
    episode and gap distributions of the cylinder contacts raw and with gaps <= `bridging_s`
    bridged, the normal-force distributions per contact (elastic Hertz part) and batch-means
    `sampling_errors`.
    """
    dt = samples.dt
    touch = samples.wall_F > 0.0
    coord = 2.0 * np.bincount(samples.pair_frame, minlength=samples.n_frames) / samples.n_beads
    frac = touch.mean(axis=1)
    rep = np.asarray(flow["repose_deg"], float)
    edges = batch_edges(samples.n_frames, n_batches)
    rep_edges = batch_edges(rep.size, n_batches)
    nb = int(round(bridging_s / dt))
    raw = extract_episodes(touch.astype(float), dt, 0)
    bridged = extract_episodes(touch.astype(float), dt, nb)
    wall_force = samples.wall_F[touch]
    # a short run has empty batches: NaN for them, no numpy warning (batch_se skips NaN)
    errors = {
        "coordination_number": batch_se([_mean(coord[a:b]) for a, b in zip(edges[:-1], edges[1:])]),
        "wall_contact_fraction": batch_se([_mean(frac[a:b]) for a, b in zip(edges[:-1], edges[1:])]),
        "angle_of_repose_deg": batch_se([_median(rep[a:b]) for a, b in
                                         zip(rep_edges[:-1], rep_edges[1:]) if b > a]),
        "wall_force_mean_N": batch_se([_mean(samples.wall_F[a:b][touch[a:b]])
                                       for a, b in zip(edges[:-1], edges[1:])]),
    }
    finite = rep[np.isfinite(rep)]
    return {
        "coordination_number": float(coord.mean()),
        "wall_contact_fraction": float(frac.mean()),
        "cap_contact_fraction": float((samples.cap_F > 0.0).mean()),
        "angle_of_repose_deg": float(np.median(finite)) if finite.size else math.nan,
        "angle_of_repose_p10_p90_deg": [float(np.percentile(finite, 10)), float(np.percentile(
            finite, 90))] if finite.size else [math.nan, math.nan],
        "angle_of_repose_centroid_deg": (float(np.median(flow["repose_centroid_deg"]))
                                         if "repose_centroid_deg" in flow else math.nan),
        "mean_speed_m_per_s": float(np.mean(flow["mean_speed_m_per_s"])),
        "wall_episodes_s": {"raw": distribution(raw["episode_s"]),
                            f"bridged_{nb * dt:.3g}_s": distribution(bridged["episode_s"])},
        "wall_gaps_s": {"raw": distribution(raw["gap_s"]),
                        f"bridged_{nb * dt:.3g}_s": distribution(bridged["gap_s"])},
        "wall_episodes_censored": {"raw": raw["censored"], f"bridged_{nb * dt:.3g}_s":
                                   bridged["censored"]},
        "wall_force_N": distribution(wall_force),
        "cap_force_N": distribution(samples.cap_F[samples.cap_F > 0.0]),
        "pair_force_N": distribution(samples.pair_F),
        "wall_contact_angle_deg": _angles(flow.get("wall_angles", np.zeros(0))),
        "beads_high_on_rising_wall": distribution(flow.get("high_on_wall", np.zeros(0))),
        "sampling_errors": errors,
    }


def _mean(x) -> float:
    return float(np.mean(np.asarray(x, float))) if np.size(x) else math.nan


def _median(x) -> float:
    """Median of the finite values (NaN when there are none)."""
    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    return float(np.median(x)) if x.size else math.nan
