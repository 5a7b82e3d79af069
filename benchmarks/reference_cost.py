"""Cost of the scikit-sundae reference solver (`reduced.reference`), to set against the fast one.

Two kinds of contact history:

- `synthetic`: `reduced.reference_synthetic.random_history` — 10 s steps, a quarter of the beads
  on the wall each step (a ~ 60 µm), 3 bead-bead pairs per bead with random partners, thermal
  time scaling S = 10 so that one hour of (scaled) process time runs through heating,
  sublimation and desorption (every kind of stage switch);
- `fast`: the history the fast ensemble integrator (`reduced.ensemble.run_ensemble`, record
  mode, default step) draws and records for the same beads; both solvers' wall times are given,
  and the reference's agreement (X_mean, X_max, batch drying end).

Run (from the repository root; 1000 beads take a few minutes):

    .venv/bin/python benchmarks/reference_cost.py                 # both, 10/100/1000 beads
    .venv/bin/python benchmarks/reference_cost.py --beads 10 100 --kind synthetic
    .venv/bin/python benchmarks/reference_cost.py --beads 100 1000 --kind scene

- `scene`: the issue's performance scene (paper scene, 25 MPa real modulus, geometric contact
  statistics, 24 h; see `benchmarks/reduced_speed.py`), one recorded replicate.
"""
from __future__ import annotations

import argparse
import json
import time

import numpy as np

import bench_record  # a sibling: scripts run as benchmarks/X.py

from reduced.law import make_law
from reduced.reference import solve_reference
from reduced.reference_synthetic import paper_law_kwargs, random_history

T_WALL, T0, X0, LIMIT = 293.15, 233.15, 0.33, 0.07


def synthetic(n: int, hours: float, step: float, S: float) -> dict:
    law = make_law(**paper_law_kwargs(S=S))
    t_end = hours * 3600.0
    h = random_history(n, t_end, step, seed=1)
    r = solve_reference(law, h, T0, X0, T_WALL, np.linspace(0.0, t_end, 61))
    return dict(kind="synthetic", beads=n, process_s=t_end, steps=h.n_steps, S=S,
                wall_s=r.wall_time_s, n_rhs=r.n_rhs, n_jac=r.n_jac, n_events=r.n_events,
                n_restarts=r.n_restarts, closure=r.energy_closure,
                us_per_bead_step=1e6 * r.wall_time_s / (n * h.n_steps),
                X_mean_end=float(r.X[-1].mean()), X_max_end=float(r.X[-1].max()))


def against_fast(n: int, hours: float, S: float) -> dict:
    from reduced.contacts import Environment, PairProcess, renewal_from_episodes
    from reduced.ensemble import EnsembleSettings, run_ensemble
    from reduced.kernel import O_X_MAX, O_X_SUM
    from reduced.statistics_record import EpisodeStatistics

    rng = np.random.default_rng(0)
    ep = rng.lognormal(np.log(1.5), 0.6, 300)
    a = 3e-5 * rng.uniform(0.5, 1.5, 300)
    gap = rng.lognormal(np.log(3.0), 0.9, 300)
    env = Environment((renewal_from_episodes(EpisodeStatistics(ep, a, gap, 0.3, 3e-5)),),
                      PairProcess(3.0, 3, 2.0 * 2e-5 * rng.uniform(0.7, 1.3, 200), 1.0))
    law = make_law(**paper_law_kwargs(S=S))
    every = 60.0
    st = EnsembleSettings(replicates=1, beads=n, batch=n, duration=hours * 3600.0, every=every,
                          limit=LIMIT, T_wall=T_WALL, lam_wall=16.0, T0=T0, X0=X0, seed=1,
                          record=True, stop_when_dry=False)
    run_ensemble(law, env, EnsembleSettings(**{**st.__dict__, "beads": 4, "batch": 4,
                                               "duration": 600.0}))  # compile
    t = time.perf_counter()
    fast = run_ensemble(law, env, st)
    fast_s = time.perf_counter() - t
    h = fast.history
    r = solve_reference(law, h, T0, X0, T_WALL, h.t_edges, limit=LIMIT)
    stride = int(round(every / fast.dt))
    Xr = r.X[::stride][: fast.rows.shape[1]]
    dry_fast = float(np.max(fast.drying_time[0]))
    dry_ref = float(np.max(r.drying_time_s))  # nan if a bead is still wet
    return dict(kind="fast", beads=n, process_s=hours * 3600.0, steps=h.n_steps, S=S,
                fast_dt=fast.dt, fast_wall_s=fast_s, wall_s=r.wall_time_s, n_rhs=r.n_rhs,
                n_jac=r.n_jac, n_events=r.n_events, n_restarts=r.n_restarts,
                closure=r.energy_closure,
                us_per_bead_step=1e6 * r.wall_time_s / (n * h.n_steps),
                dX_mean=float(np.abs(fast.rows[0, :, O_X_SUM] / n - Xr.mean(1)).max()),
                dX_max=float(np.abs(fast.rows[0, :, O_X_MAX] - Xr.max(1)).max()),
                drying_end_fast_s=dry_fast, drying_end_ref_s=dry_ref)


def against_scene(n: int) -> dict:
    """The stochastic scene of the issue's performance target (`benchmarks/reduced_speed.py`:
    the paper scene with a 25 MPa real bead modulus, its geometric contact statistics, 24 h):
    one replicate of `n` beads recorded by the fast solver at its own step, then the reference."""
    from dataclasses import replace
    from pathlib import Path

    from coupling.scene.resolved import law_from_scene
    from coupling.statistics.provisional import provisional_statistics
    from coupling.estimate.reduced_run import ensemble_settings
    from coupling.scene.load import load
    from reduced.contacts import environment_from_statistics
    from reduced.ensemble import run_ensemble
    from reduced.kernel import O_X_MAX, O_X_SUM

    root = Path(__file__).resolve().parents[1]
    sc = load(root / "scenes" / "paper_drum.toml",
              ["beads.youngs_modulus=25 MPa", "process.duration=24 h"])
    env = environment_from_statistics(provisional_statistics(sc), False)
    law = law_from_scene(sc, 1.0)
    st = replace(ensemble_settings(sc, 1.0), replicates=1, beads=n, batch=n, record=True,
                 stop_when_dry=False)
    run_ensemble(law, env, replace(st, duration=st.every * 2))  # compile
    t = time.perf_counter()
    fast = run_ensemble(law, env, st)
    fast_s = time.perf_counter() - t
    h = fast.history
    r = solve_reference(law, h, st.T0, st.X0, st.T_wall, h.t_edges, limit=st.limit)
    stride = int(round(st.every / fast.dt))
    Xr = r.X[::stride][: fast.rows.shape[1]]
    return dict(kind="scene", beads=n, process_s=st.duration, steps=h.n_steps, S=1.0,
                fast_dt=fast.dt, fast_wall_s=fast_s, wall_s=r.wall_time_s, n_rhs=r.n_rhs,
                n_jac=r.n_jac, n_events=r.n_events, n_restarts=r.n_restarts,
                closure=r.energy_closure,
                us_per_bead_step=1e6 * r.wall_time_s / (n * h.n_steps),
                dX_mean=float(np.abs(fast.rows[0, :, O_X_SUM] / n - Xr.mean(1)).max()),
                dX_max=float(np.abs(fast.rows[0, :, O_X_MAX] - Xr.max(1)).max()),
                drying_end_fast_s=float(np.max(fast.drying_time[0])),
                drying_end_ref_s=float(np.max(r.drying_time_s)))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--beads", type=int, nargs="+", default=[10, 100, 1000])
    ap.add_argument("--kind", choices=["synthetic", "fast", "both", "scene"], default="both",
                    help="scene: the issue's 24 h stochastic scene (not part of 'both')")
    ap.add_argument("--hours", type=float, default=1.0, help="synthetic process time [h]")
    ap.add_argument("--fast-hours", type=float, default=6.0, help="fast-history duration [h]")
    ap.add_argument("--json", help="write the rows here instead of benchmarks/results/reference_cost.json")
    args = ap.parse_args()
    # compile the reference's kernels (both linear-solver paths) outside the timings
    law = make_law(**paper_law_kwargs(S=10.0))
    for dm in (0, 100):
        solve_reference(law, random_history(8, 30.0, 10.0, seed=2), T0, X0, T_WALL, [0.0, 30.0],
                        dense_max_beads=dm)
    rows = []
    for n in args.beads:
        if args.kind in ("synthetic", "both"):
            rows.append(synthetic(n, args.hours, 10.0, 10.0))
            print(json.dumps(rows[-1]), flush=True)
        if args.kind in ("fast", "both"):
            rows.append(against_fast(n, args.fast_hours, 4.0))
            print(json.dumps(rows[-1]), flush=True)
        if args.kind == "scene":
            rows.append(against_scene(n))
            print(json.dumps(rows[-1]), flush=True)
    bench_record.write("reference_cost", rows, args.json)


if __name__ == "__main__":
    main()
