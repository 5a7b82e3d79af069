"""Provisional contact statistics from a geometric estimate of the rolling bed.

Used until `lyodrum calibrate` has measured the scene with the DEM; the record says
`provisional: true` and the estimate output warns about it. The estimate (docs/sources.md §6):

- filling degree f = N V_bead / (packing * pi R^2 L), packing 0.6 (the LIGGGHTS anchor's);
  the bed's half central angle eps from f = (eps - sin eps cos eps)/pi;
- the passive (plug-flow) layer rides the wall for t_pass = 2 eps / omega per pass;
- beads on the wall: a hexagonal monolayer over the covered wall 2 eps R L, one bead per
  2 sqrt(3) r^2, so phi_w = 2 eps R L / (2 sqrt(3) r^2 N); by ergodicity a bead's mean cycle is
  t_pass / phi_w, i.e. its mean gap t_pass (1 - phi_w)/phi_w;
- episode lengths lognormal around t_pass (coefficient of variation 0.6), gaps lognormal around
  their mean (CV 1.0): beads that dive deep into the core stay away long;
- wall force on a bead of the first layer: its own weight plus the hydrostatic load of the bed
  above it, rho_bulk g h over its area 2 sqrt(3) r^2, h uniform from 0 to the bed depth
  H = R (1 - cos eps) at the lowest point (a bed's deepest wall point); the time-mean contact
  radius of an episode a = (3 F R*/(4 E*))^(1/3) with the real moduli, R* of the concave wall;
- bead-bead: coordination number 3 and contact force ~ 3.4 bead weights (the LIGGGHTS anchor
  measured 2.95 and 2.85 mN for the paper's bed: geometry alone does not give them), pair
  lifetimes exponential with mean t_pass / 3.

Every number is a stated estimate, not a measurement; `calibrate` replaces it.
"""
from __future__ import annotations

import math
from datetime import datetime, timezone

import numpy as np
from scipy import stats as sps

from coupling.statistics.calibration import cylinder_effective_radius, effective_modulus, hertz_radius
from coupling.scene.bed import PACKING
from coupling.scene.settings import Scene
from coupling.statistics.file import mechanics_of
from reduced.statistics_record import ContactStatistics, EpisodeStatistics, PairStatistics

G = 9.81
N_SAMPLES = 400


def _lognormal_quantiles(mean: float, cv: float, n: int) -> np.ndarray:
    s2 = math.log(1.0 + cv * cv)
    mu = math.log(mean) - 0.5 * s2
    q = (np.arange(n) + 0.5) / n
    return np.exp(mu + math.sqrt(s2) * sps.norm.ppf(q))


def provisional_statistics(scene: Scene) -> ContactStatistics:
    d, b = scene.drum, scene.beads
    r, R = b.radius, d.radius
    bed = scene.resolved.bed
    V, f, eps = bed.bead_volume, bed.filling_degree, bed.half_angle
    omega = max(abs(d.speed), 1e-6)
    t_pass = 2.0 * eps / omega
    area_per_bead = 2.0 * math.sqrt(3.0) * r * r
    phi = min(0.9, 2.0 * eps * R * d.length / area_per_bead / b.count)
    gap_mean = t_pass * (1.0 - phi) / phi
    ep = _lognormal_quantiles(t_pass, 0.6, N_SAMPLES)
    gaps = _lognormal_quantiles(gap_mean, 1.0, N_SAMPLES)
    mass = b.dry_mass * (1.0 + b.initial_water_content)
    rho_bulk = PACKING * mass / V
    H = R * (1.0 - math.cos(eps))
    depth = (np.arange(N_SAMPLES) + 0.5) / N_SAMPLES * H
    F_wall = mass * G + rho_bulk * G * depth * area_per_bead
    E_w = effective_modulus(b.youngs_modulus, b.poisson_ratio, d.youngs_modulus, d.poisson_ratio)
    a_wall = hertz_radius(F_wall, cylinder_effective_radius(r, R), E_w)
    rng = np.random.default_rng(0)
    a_wall_ep = rng.permutation(a_wall)  # depth is independent of the episode length here
    E_b = effective_modulus(b.youngs_modulus, b.poisson_ratio, b.youngs_modulus, b.poisson_ratio)
    F_pair = 3.4 * mass * G * rng.gamma(2.0, 0.5, N_SAMPLES)
    a_pair = hertz_radius(F_pair, 0.5 * r, E_b)
    life = t_pass / 3.0 * rng.exponential(1.0, N_SAMPLES)
    pct = lambda F: {"mean": float(np.mean(F)), "p10": float(np.percentile(F, 10)),  # noqa
                     "p50": float(np.percentile(F, 50)), "p90": float(np.percentile(F, 90))}
    wall = EpisodeStatistics(ep, a_wall_ep, gaps, phi, float(np.sum(a_wall_ep * ep) / ep.sum()),
                             pct(F_wall))
    caps = EpisodeStatistics(ep, hertz_radius(F_wall, r, E_w), gaps, 0.5 * phi,
                             float(np.mean(hertz_radius(F_wall, r, E_w))), pct(F_wall))
    pairs = PairStatistics(3.0, float(np.mean(a_pair)), a_pair, life, pct(F_pair))
    return ContactStatistics(
        wall=wall, caps=caps, pairs=pairs, bridging_s=0.0, sampling_interval_s=0.0,
        window_s=0.0, warmup_s=0.0, mechanics=mechanics_of(scene),
        provenance={
            "provisional": True,
            "method": "geometric estimate of the rolling bed (coupling/statistics/provisional.py): "
                      f"filling {f:.3f}, bed half angle {math.degrees(eps):.1f} deg, "
                      f"t_pass {t_pass:.2f} s, phi_w {phi:.3f}",
            "scene": str(scene.path),
            "scene_digest": scene.digest,
            "created": datetime.now(timezone.utc).isoformat(timespec="seconds"),
            "code_version": _version(),
        },
    )


def _version() -> str:
    try:
        from importlib.metadata import version

        return version("lyodrum")
    except Exception:  # not installed: running from a source tree
        return "unknown"


def main(argv=None) -> int:
    """python -m coupling.statistics.provisional SCENE OUT.stats.json: write the provisional statistics."""
    import sys

    from coupling.scene.load import load
    from coupling.statistics.file import write_statistics

    scene_path, out = (argv if argv is not None else sys.argv[1:])[:2]
    write_statistics(provisional_statistics(load(scene_path)), out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
