"""How long must a calibration run be? The drying end against the calibration window.

    .venv/bin/python benchmarks/calibration_length.py [--revolutions 32] [--lengths 1,2,4,8,16]
        [--max-windows 8] [--work DIR] [--workers 2]

Question it answers (the Markov-chain literature's trade-off: length of the DEM learning run
against accuracy): how far the drying end and the primary drying end move with the length of
the calibration window, for both reduced modes at S = 1 and at the S of the stored thermal DEM,
on the paper scene and on the physically complete paper scene (gas gap + radiation).

1. One mechanics-only DEM run of the paper bed (`coupling.statistics.calibrate.sample_run`,
   seed of the scene): the warm-up `calibrate` detects, then `--revolutions` of drum rotation.
2. The window after the warm-up cut into consecutive, non-overlapping windows of each length L
   of `--lengths` (revolutions; at most `--max-windows` per L, from the start): each one's
   contact statistics as `calibrate` makes them (`window_statistics`), written to
   `WORK/L{L}_k{k}.stats.json`.
3. The reduced model on each window's statistics, the same reduced seed for all (common random
   numbers: what differs between windows is the statistics alone), in each case of `CASES`:
   - the paper scene at S = 1 (the estimate's modes) and at S = 10^4 (replay and renewal),
     against its thermal DEM at S = 10^4 (`results/validate_paper.json`, 3 seeds);
   - gas gap + radiation at S = 1, against the DEM's limit S -> 1 carried along the replay
     (`results/ladder/gasrad_validate.json`), and at S = 30 (replay and renewal) against the 3
     DEM seeds there.
   At S = 1 the reference of the paper scene is the mean over the longest windows (there is no
   DEM at S = 1): its column is the window's deviation from it.
4. Per case and L: the mean error, the scatter between windows (SD) and the RMS error (bias and
   scatter: what one calibration of that length gets wrong), and the plot.

Each finished reduced run is kept in `WORK/runs.jsonl` and never redone; the window files are
made once. The DEM run (~25 min at 32 revolutions, one thread of the 2-core machine) is not
checkpointed: an interruption in it loses it. Writes `results/calibration_length.json` and
`results/calibration_length.png`.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import bench_record  # noqa: E402  (a sibling: scripts run as benchmarks/X.py)

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "scenes" / "paper_drum.toml"
GASRAD = ["effects.gas_conduction=true", "effects.radiation=true", "reduced.replicates=4"]
RESULTS = ROOT / "benchmarks" / "results"

#: (name, scene overrides, S, validate's --reduced-mode, windows per length at most or None).
#: The replay at S = 1 goes frame by frame over ~2 h of process time (~8 min a run with 4
#: replicates): two windows per length, 2 replicates.
CASES = (("paper S=1", [], 1.0, "auto", None),
         ("paper S=1e4 replay", [], 1e4, "replay", None),
         ("paper S=1e4 renewal", [], 1e4, "renewal", None),
         ("gasrad S=1", GASRAD, 1.0, "auto", None),
         ("gasrad S=30 replay", GASRAD, 30.0, "replay", None),
         ("gasrad S=30 renewal", GASRAD, 30.0, "renewal", None),
         ("gasrad S=1 replay", GASRAD[:2] + ["reduced.replicates=2", "process.duration=2.5 h"],
          1.0, "replay", 2))
ENDS = ("drying_end_s", "primary_drying_end_s")


def references() -> dict:
    """The DEM ends each case is measured against, from the stored validations."""
    paper = json.loads((RESULTS / "validate_paper.json").read_text())
    gas = json.loads((RESULTS / "ladder" / "gasrad_validate.json").read_text())
    at30 = next(r for r in gas["ladder"] if r["thermal_time_scaling"] == 30.0)
    carried = gas["dem_limit_carried"]
    paper_dem = {k: paper[k]["dem"] for k in ENDS}
    gas30 = {k: at30[k]["dem"] for k in ENDS}
    return {"paper S=1": None, "gasrad S=1 replay": {k: carried[k]["at_S1_s"] for k in ENDS},
            "paper S=1e4 replay": paper_dem, "paper S=1e4 renewal": paper_dem,
            "gasrad S=1": {k: carried[k]["at_S1_s"] for k in ENDS},
            "gasrad S=30 replay": gas30, "gasrad S=30 renewal": gas30,
            "_sources": {
                "paper S=1e4": "results/validate_paper.json: thermal DEM, 3 seeds, S = 1e4",
                "gasrad S=1": "results/ladder/gasrad_validate.json dem_limit_carried: the DEM "
                              f"at S = {carried['drying_end_s']['from_S']:g} carried to S = 1 "
                              "along the replay",
                "gasrad S=30": "results/ladder/gasrad_validate.json: thermal DEM, 3 seeds, "
                               "S = 30"}}


def make_windows(scene, revolutions: float, lengths: list[float], max_windows: int,
                 work: Path) -> dict:
    """Run the DEM (unless every window file is there) and write each window's statistics."""
    from coupling.statistics.calibrate import (detect_warmup, revolutions as revs,
                                               sample_run, window_statistics)
    from coupling.statistics.file import write_statistics

    plan = {f"{L:g}": min(max_windows, int(revolutions // L)) for L in lengths}
    names = [f"L{L}_k{k}" for L, n in plan.items() for k in range(n)]
    info_path = work / "run.json"
    if info_path.exists() and all((work / f"{n}.stats.json").exists() for n in names):
        return json.loads(info_path.read_text())
    period = 2.0 * math.pi / abs(scene.drum.speed)
    # a first guess of the warm-up: the detected one is ~0.1-0.3 revolutions
    duration = (revolutions + 1.0) * period
    print(f"DEM: {duration:g} s of drum time ({duration / period:g} revolutions)", flush=True)
    t = time.perf_counter()
    params, samplers, run, _ = sample_run(scene, duration, progress=True)
    dem_wall = time.perf_counter() - t
    sampler, flow, path_sampler = samplers
    samples = sampler.samples()
    paths = path_sampler.samples()
    start, steady, block = detect_warmup(samples, flow.table(), scene)
    per_rev = int(round(period / samples.dt))
    # the window starts after the detected warm-up, and the study needs `revolutions` after it
    start = min(start, samples.n_frames - int(revolutions * per_rev))
    t0 = samples.t0
    for L in lengths:
        n = plan[f"{L:g}"]
        frames = int(round(L * per_rev))
        for k in range(n):
            lo = start + k * frames
            win = samples.frames(lo, lo + frames)
            stats = window_statistics(
                scene, params, win, paths.frames(lo, lo + frames), run,
                requested_s=duration,
                warmup={"steady_state_found": steady, "block_s": block * samples.dt,
                        "discarded_s": win.t0 - t0})
            write_statistics(stats, work / f"L{L:g}_k{k}.stats.json")
        print(f"windows of {L:g} revolutions: {n} written", flush=True)
    info = {"dem_wall_s": dem_wall, "simulated_s": duration, "warmup_s": start * samples.dt,
            "steady_state_found": steady, "frames": samples.n_frames, "revolutions": revolutions,
            "windows": plan, "run_revolutions": revs(scene, duration),
            "particle_steps_per_s": run["dem"]["particle_steps_per_s"]}
    info_path.write_text(json.dumps(info, indent=1))
    return info


def one_run(task: tuple) -> dict:
    """The reduced model of one case on one window's statistics (in a worker process)."""
    import numba

    numba.set_num_threads(1)
    from coupling.scene.load import load
    from coupling.statistics.file import read_statistics
    from coupling.studies.validate import reduced_at

    case, overrides, S, mode, window, path = task
    scene = load(PAPER, overrides)
    stats = read_statistics(path)
    red, wall = reduced_at(scene, S, stats, None, mode)
    return {"case": case, "window": window, "wall_s": wall,
            "solver_mode": red.summary["solver_mode"],
            **{k: red.summary[k] for k in ENDS}}


def summarise(runs: list[dict], refs: dict, lengths: list[float]) -> dict:
    out = {}
    longest = max(lengths)
    for case, *_ in CASES:
        rows = [r for r in runs if r["case"] == case]
        table = {}
        for key in ENDS:
            ref = (refs[case] or {}).get(key)
            if ref is None:  # no DEM: the mean of the longest windows
                vals = [r[key] for r in rows if r["window"].startswith(f"L{longest:g}_")]
                ref = float(np.mean(vals)) if vals else None
            per_L = {}
            for L in lengths:
                v = np.array([r[key] for r in rows if r["window"].startswith(f"L{L:g}_")
                              and r[key] is not None], float)
                if v.size == 0 or ref is None:
                    continue
                e = v / ref - 1.0
                per_L[f"{L:g}"] = {"n_windows": int(e.size), "mean_error": float(e.mean()),
                                   "sd_between_windows": float(e.std(ddof=1)) if e.size > 1
                                   else None,
                                   "rms_error": float(np.sqrt(np.mean(e ** 2))),
                                   "max_abs_error": float(np.abs(e).max()),
                                   "values_s": v.tolist()}
            table[key] = {"reference_s": ref, "by_window_revolutions": per_L}
        out[case] = table
    return out


#: the target a calibration's default is set from: the S = 1 estimate (what users get) within
#: TARGET of the longest windows' mean, as the RMS error of one window, on both scenes
TARGET = 0.01
ESTIMATE_CASES = ("paper S=1", "gasrad S=1")
#: and the one `validate` calibrates for: its replay at the DEM's S within VALIDATE_TARGET of
#: the DEM (the mean over the windows, beside their scatter): the low-S acceptance of issue 15
VALIDATE_TARGET = 0.03
VALIDATE_CASES = ("paper S=1e4 replay", "gasrad S=30 replay")


def shortest_within(summary: dict, cases, target: float, what: str) -> dict:
    """The shortest window length whose `what` (``rms_error`` or |``mean_error``|) of both ends
    is within `target` in every one of `cases`, and the figures it was chosen on."""
    lengths = sorted({float(L) for c in cases for e in summary[c].values()
                      for L in e["by_window_revolutions"]})
    for L in lengths:
        figs = {c: {k: summary[c][k]["by_window_revolutions"].get(f"{L:g}", {}).get(what)
                    for k in ENDS} for c in cases}
        if all(v is not None and abs(v) <= target for f in figs.values() for v in f.values()):
            return {"revolutions": L, "target": target, "criterion": what, "cases": list(cases),
                    "figures": figs}
    return {"revolutions": None, "target": target, "criterion": what, "cases": list(cases)}


def budget_check(work: Path, lengths: list[float], windows: dict) -> dict:
    """Per L, the estimate's own error budget for the window (`coupling.estimate.error_budget.
    window_error`: a 95 % half-width from the file's sampling errors), mean over the windows:
    set beside 1.96 x the measured SD between windows it claims to bound."""
    from coupling.estimate.error_budget import window_error
    from coupling.statistics.file import read_statistics

    out = {}
    for L in lengths:
        rel = [window_error(read_statistics(work / f"L{L:g}_k{k}.stats.json"), False,
                            1.0)["relative"] for k in range(windows.get(f"{L:g}", 0))]
        rel = [r for r in rel if r is not None]
        if rel:
            out[f"{L:g}"] = {"mean_predicted_rel_95": float(np.mean(rel)), "n_windows": len(rel)}
    return out


def plot(summary: dict, lengths: list[float], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
    for ax, key, title in zip(axes, ENDS, ("every bead dry", "primary drying end")):
        for case, table in summary.items():
            per = table[key]["by_window_revolutions"]
            Ls = [L for L in lengths if f"{L:g}" in per]
            if not Ls:
                continue
            m = [100 * per[f"{L:g}"]["mean_error"] for L in Ls]
            sd = [100 * (per[f"{L:g}"]["sd_between_windows"] or 0.0) for L in Ls]
            ax.errorbar(Ls, m, yerr=sd, marker="o", capsize=3, label=case)
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set_xscale("log", base=2)
        ax.set_xticks(lengths, [f"{L:g}" for L in lengths])
        ax.set_xlabel("calibration window [drum revolutions]")
        ax.set_title(title)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("error [%], mean ± SD over the windows")
    axes[1].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--revolutions", type=float, default=32.0,
                    help="drum revolutions after the warm-up (default 32)")
    ap.add_argument("--lengths", default="1,2,4,8,16", help="window lengths [revolutions]")
    ap.add_argument("--max-windows", type=int, default=8, help="windows per length at most")
    ap.add_argument("--work", default=str(ROOT / "run" / "calibration_length"),
                    help="window files and finished runs (default run/calibration_length)")
    ap.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1))
    ap.add_argument("--cases", default=None, help="comma list of case names (default all)")
    a = ap.parse_args()
    from coupling.scene.load import load

    lengths = [float(x) for x in a.lengths.split(",")]
    work = Path(a.work)
    work.mkdir(parents=True, exist_ok=True)
    info = make_windows(load(PAPER), a.revolutions, lengths, a.max_windows, work)
    refs = references()
    done_path = work / "runs.jsonl"
    runs = [json.loads(x) for x in done_path.read_text().splitlines()] if done_path.exists() else []
    seen = {(r["case"], r["window"]) for r in runs}
    chosen = set(a.cases.split(",")) if a.cases else None
    tasks = [(case, ov, S, mode, f"L{L:g}_k{k}", str(work / f"L{L:g}_k{k}.stats.json"))
             for case, ov, S, mode, cap in CASES if chosen is None or case in chosen
             for L in lengths for k in range(min(info["windows"].get(f"{L:g}", 0), cap or 10**9))
             if (case, f"L{L:g}_k{k}") not in seen]
    print(f"{len(tasks)} reduced runs to do, {len(runs)} done before", flush=True)
    t = time.perf_counter()
    ctx = __import__("multiprocessing").get_context("spawn")
    with ProcessPoolExecutor(a.workers, mp_context=ctx) as pool, done_path.open("a") as f:
        for r in pool.map(one_run, tasks):
            runs.append(r)
            f.write(json.dumps(r) + "\n")
            f.flush()
            print(f"{r['case']:22s} {r['window']:8s} drying end "
                  f"{(r['drying_end_s'] or math.nan) / 3600:.4g} h ({r['wall_s']:.0f} s)",
                  flush=True)
    summary = summarise(runs, refs, lengths)
    budget = budget_check(work, lengths, info["windows"])
    choice = {"estimate": shortest_within(summary, ESTIMATE_CASES, TARGET, "rms_error"),
              "validate": shortest_within(summary, VALIDATE_CASES, VALIDATE_TARGET,
                                          "mean_error")}
    plot(summary, lengths, RESULTS / "calibration_length.png")
    bench_record.write("calibration_length", {
        "dem": info, "references": refs, "cases": [list(c) for c in CASES],
        "reduced_wall_s_sum": sum(r["wall_s"] for r in runs),
        "reduced_wall_s_this_invocation": time.perf_counter() - t, "summary": summary,
        "error_budget_window": budget, "window_choice": choice},
        RESULTS / "calibration_length.json")
    for case, table in summary.items():
        for key in ENDS:
            per = table[key]["by_window_revolutions"]
            row = "  ".join(f"{L}: {100 * v['mean_error']:+.1f}"
                            f"±{100 * (v['sd_between_windows'] or 0):.1f}" for L, v in per.items())
            print(f"{case:22s} {key:22s} {row}")


if __name__ == "__main__":
    main()
