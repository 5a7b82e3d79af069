"""Does `lyodrum fit` recover known parameters with honest intervals, from reduced-model data and
from full thermal DEM data, and what does a fit cost?

    .venv/bin/python benchmarks/fit_study.py coverage [--seeds 30]
    .venv/bin/python benchmarks/fit_study.py dem [--run benchmarks/results/ladder/fit_truth/S100/seed1001]
    .venv/bin/python benchmarks/fit_study.py cost

`coverage`: data made by the reduced model (the constant contact model, 100 beads, so that a fit
takes seconds) with the wall conductance 2e-3 W/K and the sublimation enthalpy 2.83 MJ/kg,
Gaussian noise of 0.5 K on T_mean_C and 0.005 on X_mean at 120 times over 4 h, fitted from
1.4e-3 W/K and 2.5 MJ/kg for `--seeds` noise seeds, once with the sds given (`_sd` columns) and
once weighted from the residuals: the fraction of seeds whose 95 % interval holds the true
value, and the rms of the standardised errors (1 when the standard errors are right).
`results/fit_coverage.json`, ~10-20 min.

`dem`: the data are a full thermal DEM run (`dem_ladder.py --name fit_truth --S 100 --seeds 1
--set effects.gas_conduction=true --set effects.radiation=true --set
process.gas.accommodation=0.45 --set drum.emissivity=0.3`: accommodation and wall emissivity
away from the scene's 0.7 and 0.85), its T_mean_C and X_mean (a bed thermocouple and sample
thieves) without sds; the reduced model at the same S fits the two keys from the scene's
values. `results/fit_dem.json` and `fit_dem.png`, ~10-20 min.

`cost`: the issue's cost case as a user runs it: the paper scene's gas + radiation variant, two
free keys (accommodation, wall emissivity), 200 rows of reduced-model data (S = 1, accommodation
0.45, wall emissivity 0.3) with noise and sds, `lyodrum fit` from the scene's values (0.7,
0.85), then `lyodrum estimate` on the fitted scene. `results/fit_cost.json`, `fit_cost.png`,
`fit_cost.fitted.toml`, ~5-10 min.
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import pandas as pd

import bench_record  # noqa: E402  (a sibling: scripts run as benchmarks/X.py)

from coupling.fit.data import Measurements, read_measurements
from coupling.fit.free import parse_all
from coupling.fit.model import ModelCurves
from coupling.fit.solve import fit
from coupling.scene.load import load

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "scenes" / "paper_drum.toml"
GASRAD = ["effects.gas_conduction=true", "effects.radiation=true"]
CHEAP = ["beads.count=100", "reduced.beads=100", "reduced.replicates=2",
         'reduced.contacts.model="constant"', "reduced.contacts.wall_contact_fraction=0.3"]


def _blank(times, columns):
    return Measurements("synthetic", times, {c: np.zeros(times.size) for c in columns},
                        {c: None for c in columns})


def _row(result, truth: dict) -> dict:
    out = {"evaluations": result.evaluations, "wall_time_s": result.wall_time_s,
           "chi2_per_dof": result.chi2_per_dof, "parameters": {}}
    for i, fk in enumerate(result.free):
        ci = result.ci_x[i]
        t = truth.get(fk.key)
        out["parameters"][fk.key] = {
            "true": t, "start": fk.value, "fitted": float(result.x[i]),
            "stderr": float(result.stderr_x[i]), "ci95": list(ci) if ci else None,
            "identifiable": bool(result.identifiable[i]), "method": result.interval_method[i],
            "covered": None if ci is None or t is None else bool(ci[0] <= t <= ci[1]),
            "z": None if t is None or not result.stderr_x[i] > 0 else
            float((result.x[i] - t) / result.stderr_x[i])}
    return out


def coverage(seeds: int) -> None:
    truth = {"reduced.contacts.wall_conductance": 2e-3, "material.sublimation_enthalpy": 2.83e6}
    keys = list(truth)
    times = np.linspace(0.0, 4 * 3600.0, 120)
    true_scene = load(PAPER, [*CHEAP, 'reduced.contacts.wall_conductance="2e-3 W/K"'])
    curves = ModelCurves(true_scene, parse_all(true_scene, keys[:1]), _blank(times, ("T_mean_C", "X_mean"))
                         ).curves([2e-3])
    start = load(PAPER, [*CHEAP, 'reduced.contacts.wall_conductance="1.4e-3 W/K"',
                         'material.sublimation_enthalpy="2.5 MJ/kg"'])
    summary = {}
    for mode in ("sd given", "sd from residuals"):
        rows = []
        for seed in range(seeds):
            rng = np.random.default_rng(seed)
            values = {"T_mean_C": curves["T_mean_C"] + rng.normal(0, 0.5, times.size),
                      "X_mean": curves["X_mean"] + rng.normal(0, 0.005, times.size)}
            sd = ({"T_mean_C": np.full(times.size, 0.5), "X_mean": np.full(times.size, 0.005)}
                  if mode == "sd given" else {"T_mean_C": None, "X_mean": None})
            data = Measurements(f"seed {seed}", times, values, sd)
            r = fit(ModelCurves(start, parse_all(start, [keys[0], "material.sublimation_enthalpy=2 MJ/kg:4 MJ/kg"]), data))
            row = {"seed": seed, **_row(r, truth)}
            print(json.dumps({"mode": mode, **row}, default=float), flush=True)
            rows.append(row)
        per = {}
        for k in keys:
            cov = [r["parameters"][k]["covered"] for r in rows if r["parameters"][k]["covered"] is not None]
            z = [r["parameters"][k]["z"] for r in rows if r["parameters"][k]["z"] is not None]
            n, c = len(cov), sum(cov)
            per[k] = {"covered": c, "fits": n, "coverage": c / n if n else None,
                      # exact binomial 95 % range of the count for a true 95 % interval
                      "expected_range": _binomial_range(n, 0.95),
                      "z_rms": float(np.sqrt(np.mean(np.square(z)))) if z else None,
                      "identifiable_fits": sum(r["parameters"][k]["identifiable"] for r in rows)}
        summary[mode] = {"per_key": per, "rows": rows,
                         "evaluations_median": float(np.median([r["evaluations"] for r in rows])),
                         "wall_time_median_s": float(np.median([r["wall_time_s"] for r in rows]))}
        print(json.dumps({"mode": mode, "per_key": per}), flush=True)
    bench_record.write("fit_coverage", {"truth": truth, "seeds": seeds, "times": "120 over 4 h",
                                        "noise": {"T_mean_C": 0.5, "X_mean": 0.005},
                                        "scene": "scenes/paper_drum.toml + " + " ".join(CHEAP),
                                        "modes": summary})


def _binomial_range(n: int, p: float) -> list[int]:
    from scipy.stats import binom

    return [int(binom.ppf(0.025, n, p)), int(binom.ppf(0.975, n, p))]


def dem(run_dir: Path, S: float, every: int) -> None:
    from coupling.output.plots.fit import plot_fit

    truth = {"process.gas.accommodation": 0.45, "drum.emissivity": 0.3}
    ts = pd.read_csv(run_dir / "timeseries.csv")
    ts = ts.iloc[::every].reset_index(drop=True)
    data_path = ROOT / "benchmarks" / "results" / "fit_dem_data.csv"
    ts[["time_s", "T_mean_C", "X_mean"]].to_csv(data_path, index=False)
    data = read_measurements(data_path)
    scene = load(PAPER, GASRAD)
    free = parse_all(scene, ["process.gas.accommodation", "drum.emissivity=0.05:1"])
    t0 = time.perf_counter()
    curves = ModelCurves(scene, free, data, S=S)
    r = fit(curves, log=print)
    row = _row(r, truth)
    row["wall_time_total_s"] = time.perf_counter() - t0
    row["residual_rms"] = r.residual_rms
    row["autocorrelation_inflation"] = r.inflation
    row["pinned"] = curves.pinned
    print(json.dumps(row, default=float, indent=1), flush=True)
    plot_fit(ROOT / "benchmarks" / "results" / "fit_dem.png", data, r,
             curves.tables.get(tuple(float(fk.value) for fk in free)),
             f"reduced model (S = {S:g}) fitted to thermal DEM (accommodation 0.45, wall emissivity 0.3)")
    bench_record.write("fit_dem", {"truth": truth, "S": S, "run": str(run_dir.relative_to(ROOT)),
                                   "rows": int(data.time_s.size), "columns": data.columns,
                                   "scene": "scenes/paper_drum.toml + " + " ".join(GASRAD),
                                   "result": row})


def cost() -> None:
    """The command as a user runs it: `lyodrum fit` on 200 rows, then `lyodrum estimate` on the
    fitted scene (its two intervals)."""
    import subprocess
    import sys

    truth = {"process.gas.accommodation": 0.45, "drum.emissivity": 0.3}
    times = np.linspace(0.0, 3 * 3600.0, 200)
    true_scene = load(PAPER, [*GASRAD, "process.gas.accommodation=0.45", "drum.emissivity=0.3"])
    keys = list(truth)
    c = ModelCurves(true_scene, parse_all(true_scene, keys), _blank(times, ("T_mean_C", "X_mean"))
                    ).curves([0.45, 0.3])
    rng = np.random.default_rng(1)
    res = ROOT / "benchmarks" / "results"
    data = res / "fit_cost_data.csv"
    pd.DataFrame({"time_s": times, "T_mean_C": c["T_mean_C"] + rng.normal(0, 0.5, times.size),
                  "T_mean_C_sd": 0.5, "X_mean": c["X_mean"] + rng.normal(0, 0.005, times.size),
                  "X_mean_sd": 0.005}).to_csv(data, index=False)
    lyodrum = [sys.executable, "-m", "cli"]
    fitted = res / "fit_cost.fitted.toml"
    argv = [*lyodrum, "fit", str(PAPER), *[a for s_ in GASRAD for a in ("--set", s_)],
            "--data", str(data), "--free", "process.gas.accommodation",
            "--free", "drum.emissivity=0.05:1", "--out", str(fitted),
            "--plot", str(res / "fit_cost.png"), "--json"]
    t0 = time.perf_counter()
    out = subprocess.run(argv, cwd=ROOT, capture_output=True, text=True, check=True)
    fit_wall = time.perf_counter() - t0
    fit_json = json.loads(out.stdout)
    print(out.stderr, flush=True)
    t0 = time.perf_counter()
    out = subprocess.run([*lyodrum, "estimate", str(fitted), "--json"], cwd=ROOT,
                         capture_output=True, text=True, check=True)
    est_wall = time.perf_counter() - t0
    est = json.loads(out.stdout)
    print(out.stderr[-3000:], flush=True)
    params = {k: {"true": truth[k], **{f: v[f] for f in ("value", "stderr", "ci95", "identifiable",
                                                          "interval_method", "start")},
                  "covered": v["ci95"] is not None and v["ci95"][0] <= truth[k] <= v["ci95"][1]}
              for k, v in fit_json["parameters"].items()}
    record = {
        "truth": truth, "rows": 200, "columns": ["T_mean_C", "X_mean"], "noise": "0.5 K, 0.005 (given as _sd)",
        "scene": "scenes/paper_drum.toml + " + " ".join(GASRAD),
        "fit": {"wall_time_s": fit_wall, "evaluations": fit_json["evaluations"],
                "model_wall_time_s": fit_json["model_wall_time_s"],
                "chi2_per_dof": fit_json["chi2_per_dof"], "parameters": params,
                "correlation": fit_json["correlation"], "pinned": fit_json["pinned_numerics"]},
        "estimate": {"wall_time_s": est_wall, "drying_end_s": est["drying_end_s"],
                     "drying_end_ci_s": est["drying_end_ci_s"],
                     "drying_end_total_ci_s": est.get("drying_end_total_ci_s"),
                     "primary_drying_end_s": est["primary_drying_end_s"],
                     "primary_drying_end_ci_s": est["primary_drying_end_ci_s"],
                     "primary_drying_end_total_ci_s": est.get("primary_drying_end_total_ci_s"),
                     "parameter_draws": est["parameter_uncertainty"]["draws"],
                     "drying_end_sd_s": est["parameter_uncertainty"]["drying_end_sd_s"]},
    }
    print(json.dumps(record, indent=1, default=float), flush=True)
    bench_record.write("fit_cost", record)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("part", choices=("coverage", "dem", "cost"))
    ap.add_argument("--seeds", type=int, default=30)
    ap.add_argument("--run", default=str(ROOT / "benchmarks/results/ladder/fit_truth/S100/seed1001"))
    ap.add_argument("--S", type=float, default=100.0)
    ap.add_argument("--every", type=int, default=1, help="dem: use every k-th DEM row")
    a = ap.parse_args()
    if a.part == "coverage":
        coverage(a.seeds)
    elif a.part == "dem":
        dem(Path(a.run).resolve(), a.S, a.every)
    else:
        cost()


if __name__ == "__main__":
    main()
