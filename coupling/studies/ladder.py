"""Validation as the thermal time scaling S falls towards 1 (`validate --scaling S1,S2,...`).

At each S of the ladder: the DEM seeds (stored and reused with ``--resume DIR``), the reduced
model in each requested mode at that S, the comparison of `coupling.studies.validate.compare`.
Then the DEM's own limit S -> 1, fitted to the low-S points, against the S = 1 estimate (the
number users get).

The DEM's limit S -> 1 is an extrapolation, stated three ways:
- `dem_limit`: the drying end (and the primary end) linear in S over the points with S <=
  `FIT_MAX_S` (at least two; else the lowest two), weighted by the inverse variance of each
  point's seed mean, evaluated at S = 1 with its standard error from the weighted least squares
  (residual-scaled when there are more points than parameters);
- `dem_limit_sqrt`: the same fit in sqrt(S). The batch end is set by the least exposed beads, and
  the scatter of a bead's wall exposure over its drying falls as 1/sqrt(revolutions), i.e. as
  sqrt(S); on the gas + radiation paper scene the replay's own ends lie between the two shapes;
- `dem_limit_carried` (when the replay is among the modes): each DEM point carried to S = 1 by
  the replay's own dependence on S, DEM(S) x replay(1) / replay(S), from the lowest S. It needs
  the replay at S = 1 (frame by frame: minutes) and holds where the replay matches the DEM.
Each is compared with the S = 1 estimate within max(3 %, 2 SE).
"""
from __future__ import annotations

import dataclasses
import math
import sys
import time

import numpy as np

from coupling.errors import InputError
from coupling.estimate.reduced_run import run_reduced
from coupling.studies.seed_pool import rounds
from coupling.studies.validate import (DRY_MARGIN, calibrated, compare, dem_runs, reduced_at,
                                       warmup_seconds)

FIT_MAX_S = 100.0
#: output interval of a ladder's runs: this fraction of the S = 1 drying end (the curves need
#: hundreds of rows over the drying, whatever `process.duration` is)
EVERY_FRACTION = 1.0 / 300.0


def seeds_at(n_seeds, S: float) -> int:
    """The DEM seeds at S: `n_seeds` an int for every S, or {S: count}."""
    return int(n_seeds[S]) if isinstance(n_seeds, dict) else int(n_seeds)


def ladder_cost_s(scene, scalings, n_seeds, t_dry: float, rate: float, dt: float) -> float:
    """Wall seconds the DEM runs of the ladder need (none stored): per S, the seeds side by side
    on the cores (`coupling.studies.seed_pool.rounds` seeds' run times) x (warm-up + DRY_MARGIN
    x drying end / S) / dt x N / rate."""
    per_step = scene.beads.count / rate
    return sum(rounds(seeds_at(n_seeds, S)) * (warmup_seconds(scene) + DRY_MARGIN * t_dry / S) / dt * per_step
               for S in scalings)


def stored_interval(store) -> float | None:
    """The output interval [s] of the runs already in `store` (None: none stored yet)."""
    import json
    from pathlib import Path

    if store is None:
        return None
    for path in sorted(Path(store).glob("S*/seed*/summary.json")):
        every = json.loads(path.read_text()).get("every_s")
        if every:
            return float(every)
    return None


def limit_fit(points: list[tuple[float, float, float]], power: float = 1.0) -> dict | None:
    """Weighted fit t = a + b S^power of (S, mean, se) points, evaluated at S = 1."""
    pts = sorted(p for p in points if p[1] is not None and math.isfinite(p[1]))
    low = [p for p in pts if p[0] <= FIT_MAX_S]
    if len(low) < 2:
        low = pts[:2]
    if len(low) < 2:
        return None
    S = np.array([p[0] for p in low])
    y = np.array([p[1] for p in low])
    se = np.array([p[2] if p[2] and math.isfinite(p[2]) and p[2] > 0 else math.nan for p in low])
    known = bool(np.isfinite(se).all())
    if not known:  # a point without its scatter (one seed): equal weights, error from residuals
        se = np.ones_like(y)
    w = 1.0 / se**2
    A = np.stack([np.ones_like(S), S**power], axis=1)
    cov = np.linalg.inv(A.T @ (A * w[:, None]))
    a, b = cov @ (A.T @ (w * y))
    resid = y - (a + b * S**power)
    dof = len(S) - 2
    if dof > 0:
        chi2 = float(np.sum(w * resid**2)) / dof
        cov = cov * (max(1.0, chi2) if known else chi2)
    elif not known:
        cov = cov * math.nan  # two points without their scatter: no error to state
    x1 = np.array([1.0, 1.0])
    value = float(x1 @ np.array([a, b]))
    se1 = float(math.sqrt(x1 @ cov @ x1))
    return {"model": f"t = a + b S{'' if power == 1.0 else f'^{power:g}'} "
                     "(weighted least squares, 1/SE^2)", "power": power,
            "points_S": S.tolist(), "a_s": float(a), "b_s": float(b),
            "at_S1_s": value, "at_S1_se_s": se1 if math.isfinite(se1) else None,
            "residuals_s": resid.tolist(), "dof": dof}


def validate_ladder(scene, scalings, *, modes=("auto",), n_seeds=3, stats=None,
                    store=None, budget_s: float | None = None, log=None) -> dict:
    """The ladder (module docstring): ``ladder`` (one `validate` object per S and mode),
    ``dem_limit`` (the fits), ``estimate_S1`` (the reduced model at S = 1 as `estimate` runs
    it), their agreement, and ``tables`` per S and mode (not JSON)."""
    log = log or (lambda msg: print(msg, file=sys.stderr))
    wall0 = time.perf_counter()
    stats = calibrated(scene, stats, None, log)
    dt = scene.resolved.mechanics[0].dt
    rate = (stats.provenance.get("dem", {}) or {}).get("particle_steps_per_s") or 1e6
    estimate = run_reduced(scene, S=1.0, stats=stats)
    t_dry = estimate.summary["drying_end_s"]
    if t_dry is None:
        raise ValueError("the reduced model finds no drying end within process.duration: "
                         "nothing to validate")
    cost = ladder_cost_s(scene, scalings, n_seeds, t_dry, rate, dt)
    log(f"validate: ladder S = {', '.join(f'{S:g}' for S in scalings)}, "
        f"{', '.join(str(seeds_at(n_seeds, S)) for S in scalings)} DEM seeds: "
        f"~{cost / 3600:.2g} h of DEM on this machine if none is stored")
    if budget_s is not None and cost > budget_s and store is None:
        raise ValueError(f"the ladder's DEM runs need ~{cost:.0f} s, the budget is "
                         f"{budget_s:.0f} s: give a larger --budget, fewer S or seeds, or "
                         "--resume DIR to spread it over several runs")
    # the DEM curves of one S are averaged row by row: every run of a store shares one interval
    every = stored_interval(store) or EVERY_FRACTION * t_dry
    rows, tables, notes = [], {}, []
    for S in sorted(scalings, reverse=True):
        reduced = {m: reduced_at(scene, S, stats, every, m) for m in modes}
        t_red = max((r[0].summary["drying_end_s"] or 0.0) for r in reduced.values())
        max_process = min(scene.process.duration,
                          DRY_MARGIN * 2.0 * t_red if t_red else scene.process.duration)
        dem, run_notes = dem_runs(scene, S, seeds_at(n_seeds, S), max_process, every, store,
                                  log)
        notes.extend(run_notes)
        for m in modes:
            out = compare(scene, S, stats, dem, every, m, reduced[m])
            tables[(S, m)] = out.pop("tables")
            rows.append(out)
            log(f"validate: S = {S:g} ({m}): drying end DEM "
                f"{out['drying_end_s']['dem'] / 3600:.4g} h vs reduced "
                f"{out['drying_end_s']['reduced'] / 3600:.4g} h "
                f"({100 * out['drying_end_rel_error']:+.1f} %)")
    by_S = {}
    for out in rows:
        by_S.setdefault(out["thermal_time_scaling"], out)
    fits, sqrt_fits = {}, {}
    for key, rse_key in ENDS:
        pts = []
        for S, out in sorted(by_S.items()):
            mean, rse = out[key]["dem"], out[rse_key]
            pts.append((S, mean, None if mean is None or rse is None else mean * rse))
        fits[key] = limit_fit(pts)
        sqrt_fits[key] = limit_fit(pts, power=0.5)
    est = {"drying_end_s": t_dry,
           "primary_drying_end_s": estimate.summary["primary_drying_end_s"],
           "solver_mode": estimate.summary["solver_mode"]}
    result = {"scene": str(scene.path), "ladder": rows, "dem_limit": fits,
              "dem_limit_sqrt": sqrt_fits, "estimate_S1": est,
              "estimate_vs_dem_limit": agreement_with(est, fits)}
    if "replay" in modes:
        replay_S1 = replay_at_S1(scene, stats, every, t_dry, log)
        if replay_S1 is not None:
            carried = carried_limit(rows, replay_S1)
            result.update(replay_S1=replay_S1, dem_limit_carried=carried,
                          estimate_vs_dem_limit_carried=agreement_with(est, carried))
    result.update(statistics_provenance=dict(stats.provenance), notes=notes,
                  wall_time_s=time.perf_counter() - wall0, tables=tables)
    return result


ENDS = (("drying_end_s", "drying_end_dem_rel_se"),
        ("primary_drying_end_s", "primary_drying_end_dem_rel_se"))


def agreement_with(est: dict, limits: dict) -> dict:
    """The S = 1 estimate against each limit: relative error, tolerance max(3 %, 2 SE)."""
    agreement = {}
    for key, lim in limits.items():
        if lim is None or est[key] is None:
            agreement[key] = None
            continue
        err = est[key] / lim["at_S1_s"] - 1.0
        tol = max(0.03, 2.0 * (lim["at_S1_se_s"] or 0.0) / lim["at_S1_s"])
        agreement[key] = {"rel_error": err, "tolerance": tol, "within": abs(err) <= tol}
    return agreement


def replay_at_S1(scene, stats, every: float, t_dry: float, log) -> dict | None:
    """The replay of the recorded contacts at S = 1, frame by frame (minutes: it is what the
    ladder's DEM points are carried to S = 1 with, see `carried_limit`), over DRY_MARGIN x the
    estimate's drying end; None (and a log line) when that run is larger than a run may be."""
    duration = min(scene.process.duration, DRY_MARGIN * t_dry)
    s1 = dataclasses.replace(scene, process=dataclasses.replace(scene.process,
                                                                duration=duration))
    log(f"validate: the replay at S = 1 over {duration / 3600:.3g} h (frame by frame: minutes)")
    try:
        red, wall = reduced_at(s1, 1.0, stats, every, "replay")
    except InputError as exc:
        log(f"validate: no replay at S = 1, so no carried limit: {exc}")
        return None
    return {"drying_end_s": red.summary["drying_end_s"],
            "primary_drying_end_s": red.summary["primary_drying_end_s"], "wall_time_s": wall}


def carried_limit(rows: list[dict], replay_S1: dict) -> dict:
    """The DEM's limit S -> 1 carried along the replay's own dependence on S: at each S <=
    FIT_MAX_S, DEM mean(S) x replay(S = 1) / replay(S). Where the replay matches the DEM at that
    S, this extrapolates with the shape of the bed's memory the replay holds instead of a
    polynomial in S; the lowest S (the shortest carry) is the limit, its SE the DEM mean's
    carried with it."""
    out = {}
    for key, rse_key in ENDS:
        pts = []
        for r in sorted((r for r in rows if r["reduced_mode"] == "replay"),
                        key=lambda r: r["thermal_time_scaling"]):
            dem, red, S1 = r[key]["dem"], r[key]["reduced"], replay_S1.get(key)
            if None in (dem, red, S1):
                continue
            ratio = S1 / red
            se = dem * r[rse_key] * ratio if r[rse_key] is not None else None
            pts.append({"S": r["thermal_time_scaling"], "value_s": dem * ratio, "se_s": se,
                        "replay_ratio": ratio})
        low = [p for p in pts if p["S"] <= FIT_MAX_S] or pts[:1]
        out[key] = None if not low else {
            "model": "DEM mean(S) x replay(S = 1) / replay(S), at the lowest S",
            "points": pts, "from_S": low[0]["S"], "at_S1_s": low[0]["value_s"],
            "at_S1_se_s": low[0]["se_s"]}
    return out
