"""Regenerate the tables and the index of benchmarks/README.md from benchmarks/results/.

    .venv/bin/python benchmarks/make_readme.py          # rewrite the README in place
    .venv/bin/python benchmarks/make_readme.py --check  # exit 1 when the README is stale

A table in the README sits between `<!-- table: results/F.json#K -->` and `<!-- /table -->` and
is rendered from table K of F (`{"columns": [...], "rows": [[...], ...]}` under "tables"), or,
with K = `figures`, from the script's own figures by its formatter in `FROM_FIGURES`, or from
several result files by a formatter in `FROM_RESULTS`; the
index between `<!-- index:begin -->` and `<!-- index:end -->` from `INDEX` below. Everything
else in the README is prose and is left as it is. (`accuracy_paper.py` writes its own section
from `results/accuracy_paper.json`.)
"""
from __future__ import annotations

import argparse
import json
import math
import re
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
README = HERE / "README.md"

#: script -> (the question it answers, how long it runs on the shared 2-core machine)
INDEX = {
    "dem_ladder.py": ("What does full thermal DEM give as the thermal time scaling S falls towards 1 (the runs `validate --scaling ... --resume` compares the reduced model with)?",
                      "hours: ~4 s of wall time per simulated second of the paper bed, idle; S = 300 ~4 min per seed, S = 10 ~1 h, S = 3 ~3.5 h (gas gap + radiation)"),
    "renewal_gap.py": ("Why do the renewal modes miss a thermally scaled batch that the replay matches: the window's end, or the random bead-bead partners?",
                       "~13 min (the reduced model alone, 4 variants x 3 S x 2 modes)"),
    "calibration_length.py": ("How long must a calibration run be: how far do the drying and primary ends move with the calibration window (1-16 revolutions), for both reduced modes at S = 1 and at the DEM's S?",
                              "~25 min of DEM (33 revolutions of the paper bed), then ~1 h of reduced runs on 2 workers"),
    "dem_step_cost.py": ("What does a DEM step cost today against an earlier commit, mechanics alone and with the paper's heat?",
                         "~10 min (5 interleaved repeats of 3 s simulated per tree and variant)"),
    "thermal_update_cost.py": ("What does one thermal DEM update cost with one kernel for every heat path against the two kernels before?",
                               "~3-5 min"),
    "dem_threads.py": ("Do the DEM's threads pay on the paper scene (the thermal DEM on 1 thread against 2), from how many beads, and what happens on a busy machine?",
                       "~5 min idle (5 interleaved repeats per configuration)"),
    "dem_speed.py": ("How fast is the DEM against LIGGGHTS 3.8 on the paper drum, and how does it scale to 100,000 beads, sorted and on threads?",
                     "~3 min LIGGGHTS fill once, then tens of minutes (3 interleaved repeats of 55,000 steps per case and code); the beds for the bead-count table ~35 min once (cached)"),
    "penetration_table.py": ("What does the bed-average penetration model give with each heat path?",
                             "a few seconds"),
    "dem_thermal.py": ("Does the thermal DEM match LIGGGHTS' heat run, what does the thermal update cost, what does S change?",
                       "~3 min LIGGGHTS fill once; `scaling` dries a small scene per S (tens of minutes)"),
    "dem_flow_statistics.py": ("Do `lyodrum dem` and `calibrate` reproduce the LIGGGHTS flow statistics of the paper drum?",
                               "3-6 min per seed"),
    "dem_mechanics_flow.py": ("Do the bare mechanics reproduce the LIGGGHTS flow statistics, under which wall conventions?",
                              "5-8 min per seed and mode"),
    "dem_flow_repose.py": ("Why did the repose angle read 2-3 deg below LIGGGHTS'?",
                           "2.5-3.5 min per lyodrum seed; LIGGGHTS atom dumps ~3 + 9 min"),
    "reference_cost.py": ("What does the stiff reference solver (CVODE) cost against the fast one?",
                          "~6 min"),
    "validate_vapour.py": ("Does the reduced model match full thermal DEM with vapour transport, the hottest icy bead included?",
                           "~5 min per pore size (3 DEM seeds of validate_small at S = 100)"),
    "validate_pressure.py": ("Does the reduced model match full thermal DEM when a recipe changes the pressure during the run?",
                             "~9 min per case (3 DEM seeds of validate_small at S = 100, two side by side)"),
    "vapour_transport.py": ("How much does vapour transport through the dried shell slow the paper scene at 0.5 mbar with gas gap and radiation, and how hot do its icy beads get, by pore diameter?",
                            "~5 min (6 estimates)"),
    "design_cost.py": ("What does `lyodrum design` cost on the paper scene's gas + radiation variant with vapour transport, and which points are feasible?",
                       "~5 min (12 points on 2 workers, then ~12 estimates for --optimise)"),
    "sweep_throughput.py": ("How fast does `lyodrum sweep` run on 1 and 2 Dask workers, and what is the overhead?",
                            "a few minutes (8 points per worker count)"),
    "reduced_speed.py": ("How fast and how accurate is the reduced model's fast solver, from 1e3 to 1e5 beads?",
                         "~2 min on an idle machine (`--quick` less)"),
    "reduced_scaling.py": ("How does the reduced model's answer depend on S, per contact mode (replay, exact, coarse)?",
                           "~7 min at load 3-5"),
    "accuracy_paper.py": ("What does accuracy cost in time on the paper scene (`lyodrum accuracy`)?",
                          "its `--budget` (30-45 min)"),
    "dem_thermal_effects.py": ("What do the heat paths beyond the paper cost per DEM step, what do they carry, and when does the paper scene dry with each?",
                               "minutes for the cost; `--drying` hours per case"),
    "reduced_heat_paths.py": ("What does the reduced model give with each heat path, at S = 1 and at the DEM's S?",
                              "a few minutes (2-4 s per estimate, median of 3)"),
    "validate_paper.py": ("Does the reduced model reproduce the full thermal DEM on the paper scene (and with each heat path)?",
                          "0.5-1.5 h (3 thermal DEM seeds)"),
    "fit_study.py": ("Does `lyodrum fit` recover known parameters with honest 95 % intervals (coverage over noise seeds; full thermal DEM data), and what does a two-parameter fit cost?",
                     "coverage ~15-30 min (50 fits), dem ~10-20 min, cost ~5-10 min"),
    "stats_file_size.py": ("How big is a contact statistics file (the paper bed's, version 1 against 2), what does a calibration hold in memory by bed size, and do the results on the rewritten file stay the same?",
                           "~25 min for the bed sizes (5,000 beads over 12 s most of it); `--compare` ~10 min (14 reduced runs)"),
    "engine_agreement.py": ("Do LIGGGHTS and lyodrum's own DEM give the same calibration (statistics, and the estimates made from them, 3 seeds each)?",
                            "~45 min idle (3 x 20 s of the paper bed per engine, two runs at a time)"),
    "engine_scaling.py": ("How does a 20,000-bead LIGGGHTS calibration scale from 1 to 2 MPI ranks, and what would 10^6 beads cost on N cores?",
                          "~20 min idle (one run per rank count)"),
    "revalidate_reduced.py": ("Does today's reduced model still match DEM runs already made (a `validate_paper.py` JSON)?",
                              "about a minute (the reduced side only)"),
    "validate_sizes.py": ("Does the reduced model reproduce full thermal DEM on beds of several sizes (3/5 mm bidisperse, lognormal), per size class, and does their segregation change the batch end?",
                          "~15-20 min per case on one core (calibration of 11 revolutions, 3 thermal DEM seeds at S = 1e4); `--store DIR` reuses both"),
}
#: result files of a script beyond its own name's
MORE_RESULTS = {"validate_paper.py": ("validate_soft*.json",),
                "fit_study.py": ("fit_coverage.json", "fit_dem.json", "fit_cost.json")}
#: helpers, not benchmarks
TOOLS = {"bench_record.py": "writes a script's figures to results/ with commit, machine, load and date",
         "make_readme.py": "this generator"}

def _hours(t) -> str:
    return "—" if t is None else f"{t:,.0f} s ({t / 3600:.2f} h)"


def stats_file_size_rows(figures) -> dict:
    """`stats_file_size.py`: the calibrations by bed size and the 50,000-bead projection."""
    rows = [[f"{r['beads']:,}", f"{r['drum_length_mm']:g} mm", r["duration"],
             f"{r['network_n_frames']:,}", f"{r['bead_frames']:,}",
             f"{r['file_bytes'] / 1e6:.2f}", f"{r['network_bytes'] / 1e6:.2f}",
             f"{r['file_bytes'] / r['bead_frames']:.2f}", f"{r['peak_rss_bytes'] / 2 ** 20:,.0f}"]
            for r in figures["calibrations"]]
    p = figures["projection"]
    rows.append([f"**{p['beads']:,}** (fit)", "—", f"{p.get('revolutions', 3):g} revolutions",
                 f"{p['frames']:,}",
                 f"{p['beads'] * p['frames']:,}",
                 f"**{p['file_MB']:.0f}** ({p['file_MB_uncapped']:.0f} without the network cap)",
                 "—",
                 f"{p['file']['c_per_bead_frame']:.2f} (slope)",
                 f"**{p['peak_rss_GiB'] * 1024:,.0f}** ({p['peak_rss']['c_per_bead_frame']:.0f} B "
                 "per sampled bead-frame)"])
    return {"columns": ["beads", "drum length", "simulated", "window frames", "bead-frames",
                        "file [MB]", "network [MB]", "file B / bead-frame", "peak RSS [MiB]"],
            "rows": rows}


def engine_agreement_rows(figures) -> dict:
    """`engine_agreement.py`: per quantity both engines' mean +- seed scatter and the difference."""
    def fmt(v):
        return f"{v:.4g}"
    rows = []
    for key, row in figures["comparison"].items():
        a, b = row["liggghts"], row["lyodrum"]
        scale = 3600.0 if key.endswith("_end_s") else 1.0
        unit = " h" if scale != 1.0 else ""
        ok = row.get("within_tolerance", row["within_seed_scatter"])
        rows.append([key.replace("_s", " [h]") if scale != 1.0 else key,
                     f"{fmt(a['mean'] / scale)} +- {fmt(a['sd'] / scale)}{unit}",
                     f"{fmt(b['mean'] / scale)} +- {fmt(b['sd'] / scale)}{unit}",
                     "—" if row["rel_difference"] is None else f"{100 * row['rel_difference']:+.2f} %",
                     "—" if row["difference_in_se"] is None else f"{row['difference_in_se']:+.1f}",
                     "yes" if ok else "**no**"])
    return {"columns": ["quantity", "LIGGGHTS (mean +- seed sd)", "lyodrum DEM (mean +- seed sd)",
                        "difference", "in SE of the difference", "agrees"], "rows": rows}


def dem_threads_rows(figures) -> dict:
    """`dem_threads.py`: the paper bed's thermal DEM on 1 and 2 threads, the bead counts, and the
    busy machine."""
    rows = [[f"paper bed rolling, {r['mode']}", f"{r['us_per_step_1_thread']:.1f}",
             f"{r['us_per_step_2_threads']:.1f}", f"**x{r['speedup']:.2f}**",
             f"{100 * r['thermal_share_1_thread']:.1f} %",
             "yes" if r["identical_positions"] else "**no**"]
            for r in figures["paper"]["table"]]
    for r in figures["by_beads"]:
        rows.append([f"{r['beads']} beads settled, mechanics",
                     f"{r['ns_per_bead_step_1_thread'] * r['beads'] / 1e3:.1f}",
                     f"{r['ns_per_bead_step_2_threads'] * r['beads'] / 1e3:.1f}",
                     f"x{r['speedup']:.2f}", "—", "—"])
    b = figures["busy_machine"]
    rows.append(["paper bed rolling, mechanics, one core busy with another job: forced threads",
                 f"{b['us_per_step']['serial']:.1f}", f"{b['us_per_step']['threaded']:.1f}",
                 f"x{1 / b['threaded_over_serial']:.2f}", "—", "—"])
    rows.append(["the same, the step chosen as the run goes (`parallel=None`)",
                 f"{b['us_per_step']['serial']:.1f}", f"{b['us_per_step']['chosen']:.1f}",
                 f"x{1 / b['chosen_over_serial']:.2f}", "—", "—"])
    return {"columns": ["case", "1 thread [us/step]", "2 threads [us/step]", "speed-up",
                        "thermal kernels (1 thread)", "same bits"], "rows": rows}


def calibration_length_rows(figures) -> dict:
    """`calibration_length.py`: the error of the drying and primary ends per case and window
    length, mean over the windows +- their SD, and the RMS error of one window."""
    lengths = sorted({float(L) for t in figures["summary"].values() for e in t.values()
                      for L in e["by_window_revolutions"]})
    rows = []
    for case, table in figures["summary"].items():
        for key, label in (("drying_end_s", "every bead dry"),
                           ("primary_drying_end_s", "primary end")):
            per = table[key]["by_window_revolutions"]
            if not per:
                continue
            ref = table[key]["reference_s"]
            row = [case, label, f"{ref / 3600:.4g} h" if ref else "—"]
            for L in lengths:
                v = per.get(f"{L:g}")
                row.append("—" if v is None else
                           f"{100 * v['mean_error']:+.1f} ± {100 * (v['sd_between_windows'] or 0):.1f}"
                           f" ({100 * v['rms_error']:.1f}; n = {v['n_windows']})")
            rows.append(row)
    return {"columns": ["case", "end", "reference"] +
            [f"{L:g} rev: mean ± SD % (RMS; windows)" for L in lengths], "rows": rows}


def engine_scaling_rows(figures) -> dict:
    """`engine_scaling.py`: the strong-scaling table, then the projection to 10^6 beads."""
    rows = [[r["ranks"], f"{r['settle_loop_s']:.1f} s (x{r['settle_speedup']:.2f}, "
             f"{100 * r['settle_efficiency']:.0f} %)",
             f"{r['turn_loop_s']:.1f} s (x{r['turn_speedup']:.2f}, "
             f"{100 * r['turn_efficiency']:.0f} %)",
             f"{r['turn_particle_steps_per_s']:.3g}", f"{r['wall_s']:.0f} s"]
            for r in figures["table"]]
    p = figures["projection"]
    for n, h in p["wall_h_by_cores"].items():
        rows.append([f"projection: {p['beads']:.0e} beads on {n} core(s)", "—",
                     f"**{h:,.1f} h** ({p['calibration_s']:g} s + {p['settle_s']:g} s settling, "
                     f"dt {p['time_step_s']:.3g} s, efficiency {p['efficiency_assumed']:.2f})",
                     "—", "—"])
    return {"columns": ["ranks", "pour + settling (speed-up, efficiency)",
                        "turning (speed-up, efficiency)", "particle-steps/s turning",
                        "wall (with start-up)"], "rows": rows}


def penetration_rows(figures) -> dict:
    """`penetration_table.py`'s rows as the README's table."""
    return {"columns": ["case", "drying end (bed mean X <= 0.07)", "primary drying end (bed mean ice-free)",
                        "x paper (2500 s)", "alpha_WP / alpha at the plateau [W/(m^2 K)]"],
            "rows": [[r["case"], _hours(r["drying_end_s"]), _hours(r["primary_drying_end_s"]),
                      "—" if r["ratio_to_paper"] is None else f"{r['ratio_to_paper']:.1f}",
                      f"{r['alpha_WP']:.2f} / {r['alpha']:.2f}"] for r in figures]}


def reduced_heat_paths_rows(figures) -> dict:
    """`reduced_heat_paths.py`'s rows (S = 1 and the DEM comparison's S per case)."""
    return {"columns": ["paths", "S", "drying end", "primary", "bead mean", "mode", "wall (solver)"],
            "rows": [[r["paths"], f"{r['S']:g}", f"{r['drying_end_h']:.3f} h",
                      f"{r['primary_drying_end_h']:.3f} h", f"{r['bead_mean_end_h']:.3f} h",
                      r["solver_mode"], f"{r['wall_s']:.1f} s ({r['solver_wall_s']:.1f} s)"]
                     for r in figures["rows"]]}


def renewal_gap_rows(figures) -> dict:
    """`renewal_gap.py`: per variant and S, both modes' ends and the renewal's gap."""
    return {"columns": ["variant", "S", "replay: drying / primary", "renewal: drying / primary",
                        "renewal against replay: drying / primary"],
            "rows": [[r["variant"], f"{r['S']:g}",
                      f"{_hours(r['replay']['drying_end_s'])} / "
                      f"{_hours(r['replay']['primary_drying_end_s'])}",
                      f"{_hours(r['renewal']['drying_end_s'])} / "
                      f"{_hours(r['renewal']['primary_drying_end_s'])}",
                      f"{100 * r['renewal_vs_replay_drying_end_s']:+.1f} % / "
                      f"{100 * r['renewal_vs_replay_primary_drying_end_s']:+.1f} %"]
                     for r in figures["rows"]]}


def dem_step_cost_rows(figures) -> dict:
    """`dem_step_cost.py`: particle-steps/s of each tree per variant, medians and runs."""
    rows = []
    for variant, v in figures["variants"].items():
        med, runs = v["particle_steps_per_s_median"], v["particle_steps_per_s_runs"]
        rows.append([variant, *(f"**{med[k] / 1e6:.3f}e6** ("
                                + ", ".join(f"{x / 1e6:.2f}" for x in runs[k]) + ")"
                                for k in ("before", "after")),
                     f"**{v['cost_ratio_after_over_before']:.3f}**",
                     "yes" if v["same_outputs"] else "**no**"])
    return {"columns": ["variant", f"before ({figures['before']}) particle-steps/s, median (runs)",
                        "after", "cost per step after / before", "same outputs"], "rows": rows}


def dem_speed_liggghts_rows(figures) -> dict:
    """`dem_speed.py`: lyodrum and LIGGGHTS side by side per case, medians and runs."""
    rows = []
    for case, label in (("a", "(a) E = 25 MPa, dt 2.0055e-5 s"), ("b", "(b) E = 25 GPa, dt 6.342e-7 s")):
        runs = [r for r in figures["runs"] if r["case"] == case]
        med = figures["median"][case]
        rows.append([label, *(f"**{med[k] / 1e6:.2f}e6** (" + ", ".join(f"{r[k] / 1e6:.2f}" for r in runs)
                               + ")" for k in ("lyodrum", "liggghts")),
                     f"**{med['ratio']:.1f}** (" + ", ".join(f"{r['ratio']:.1f}" for r in runs) + ")",
                     ", ".join(f"{r['load_before']:.1f}" for r in runs)])
    rf, c = figures["rolling_friction_cost"], figures["compile"]
    rows.append(["rolling friction compiled in / out, case (a)",
                 f"{rf['with'] / 1e6:.2f}e6 / {rf['without'] / 1e6:.2f}e6", "", "", ""])
    rows.append(["compile, fresh process to first step: empty cache / cached",
                 f"{c['cold_s']:.1f} s / {c['cached_s']:.1f} s", "", "", ""])
    return {"columns": ["case", "lyodrum particle-steps/s, median (runs)", "LIGGGHTS, median (runs)",
                        "ratio, median (runs)", "load before each repeat"], "rows": rows}


def dem_speed_scaling_rows(figures) -> dict:
    """`dem_speed.py`: ns per bead-step by bead count, each way side by side."""
    rows = []
    ways = list(figures["scaling"][0]["ns_per_bead_step"])
    base = figures["scaling"][0]["ns_per_bead_step"]
    for r in figures["scaling"]:
        med = r["ns_per_bead_step"]
        rows.append([f"{r['beads']:,}", f"{1e3 * r['drum_diameter_m']:.0f} x "
                     f"{1e3 * r['drum_length_m']:.0f} mm", f"{r['pairs_listed']:,}",
                     *(f"**{med[w]:.0f}** (" + ", ".join(f"{x:.0f}" for x in r["runs_ns"][w]) + ")"
                       for w in ways),
                     " / ".join(f"{1e3 / med[w]:.2f}e6" for w in ways[1:]),
                     f"{r['sort_gain']:.2f}",
                     *([f"{r['thread_speedup']:.2f}"] if len(ways) > 2 else []),
                     f"{med[ways[1]] / base[ways[1]]:.2f}", f"{r['load']:.1f}"])
    names = [w.replace("_", " ") for w in ways]
    return {"columns": ["beads", "drum", "listed pairs",
                        *(f"ns/bead-step, {w}: median (runs)" for w in names),
                        "particle-steps/s, " + " / ".join(names[1:]), "sort gain",
                        *(["thread speed-up"] if len(ways) > 2 else []),
                        "cost vs 500 beads (spatial order, 1 thread)", "load at end"],
            "rows": rows}


def thermal_update_cost_rows(figures) -> dict:
    """`thermal_update_cost.py`: one thermal update before and after, per variant."""
    rows = []
    for variant, v in figures["variants"].items():
        med = v["update_us_median"]
        rows.append([variant, f"{v['kernel_before']} / {v['kernel_after']}",
                     f"{med['before']:.1f} / {med['after']:.1f} us",
                     f"{v['per_mechanical_step_us_median']['before']:.2f} / "
                     f"{v['per_mechanical_step_us_median']['after']:.2f} us",
                     f"**{v['ratio_after_over_before']:.3f}** (CPU {v['cpu_ratio_after_over_before']:.3f})",
                     "yes" if v["identical"] else "**no**"])
    return {"columns": ["variant", "kernel before / after", "update, median before / after",
                        "per mechanical step", "after / before", "bit for bit"], "rows": rows}


def reduced_scaling_modes_rows(figures) -> dict:
    """`reduced_scaling.py --name ...`: one row per S, each mode's drying / primary end."""
    modes = list(dict.fromkeys(r["mode"] for r in figures["rows"]))
    by = {(r["S"], r["mode"]): r for r in figures["rows"]}
    rows = []
    for S in sorted({r["S"] for r in figures["rows"]}, reverse=True):
        cells = [f"{S:g}"]
        for m in modes:
            r = by.get((S, m))
            cells.append("-" if r is None else f"{r['drying_end_h']:.4f} / "
                         f"{r['primary_drying_end_h']:.4f} h ({r['wall_s']:.0f} s)")
        rep, ex = by.get((S, "replay")), by.get((S, "exact"))
        cells.append("-" if not (rep and ex) else
                     f"{100 * (ex['drying_end_h'] / rep['drying_end_h'] - 1):+.2f} %")
        rows.append(cells)
    return {"columns": ["S", *(f"{m}: drying / primary end (wall)" for m in modes),
                        "exact vs replay, drying end"], "rows": rows}


#: the validation runs of `validate_paper.py`, one per heat-path case
VALIDATION_RUNS = [("validate_paper.json", "static Hertz contacts (the paper's)"),
                   ("validate_paper_coll.json", "+ collisional"),
                   ("validate_paper_gas.json", "+ gas gap"),
                   ("validate_paper_rad.json", "+ radiation"),
                   ("validate_paper_gasrad.json", "+ gas gap + radiation")]


def _S(S) -> str:
    e = math.log10(S)
    return f"1e{int(e)}" if S >= 1e4 and e == int(e) else f"{S:g}"


def _h(seconds) -> str:
    x = seconds / 3600
    return f"{x:.1f} h" if x >= 10 else f"{x:.2f} h"


def _pc(x) -> str:
    return f"{100 * x:+.1f} %"


def _end(d, key) -> str:
    rse = d["drying_end_dem_rel_se" if key == "drying_end_s" else "primary_drying_end_dem_rel_se"]
    err = d["drying_end_rel_error" if key == "drying_end_s" else "primary_drying_end_rel_error"]
    return f"{_h(d[key]['dem'])} ({100 * rse:.1f} %) / {_h(d[key]['reduced'])}: **{_pc(err)}**"


def validation_rows(load) -> dict:
    """`validate_paper.py`'s runs per heat path as one table (`load(name)` reads a result file)."""
    out = []
    for name, label in VALIDATION_RUNS:
        d = load(name)
        ren = d["renewal"]
        out.append([f"{label} ({_S(d['thermal_time_scaling'])})",
                    _end(d, "drying_end_s"), _end(d, "primary_drying_end_s"),
                    f"{d['max_abs_dX_mean']:.4f} / {d['max_abs_dT_mean_K']:.2f} K",
                    f"{d['max_abs_dX_min']:.3f} / {d['max_abs_dX_max']:.3f} "
                    f"({d['dem_X_min_se']:.3f} / {d['dem_X_max_se']:.3f})",
                    f"{_pc(ren['drying_end_rel_error'])} / {_pc(ren['primary_drying_end_rel_error'])}",
                    f"{d['dem_wall_time_s']:.0f} s / {d['reduced_wall_time_s']:.0f} s"])
    return {"columns": ["paths (S)", "drying end DEM (rel. SE) / reduced",
                        "primary end DEM (rel. SE) / reduced", "max abs dX_mean / dT_mean",
                        "X_min / X_max envelope (DEM SE)", "renewal walk instead",
                        "wall DEM / reduced"], "rows": out}


#: tables rendered from several result files (`<!-- table: results/F.json#KEY -->`, KEY not a
#: table of F): the function gets a reader of result files by name
FROM_RESULTS = {("results/validate_paper.json", "heat_paths"): validation_rows}

#: tables rendered from a script's own figures (`<!-- table: results/F.json#figures -->`)
FROM_FIGURES = {"results/penetration_table.json": penetration_rows,
                "results/dem_speed_scaling.json": dem_speed_scaling_rows,
                "results/dem_speed.json": dem_speed_liggghts_rows,
                "results/stats_file_size.json": stats_file_size_rows,
                "results/engine_agreement.json": engine_agreement_rows,
                "results/engine_scaling.json": engine_scaling_rows,
                "results/dem_threads.json": dem_threads_rows,
                "results/calibration_length.json": calibration_length_rows,
                "results/dem_step_cost.json": dem_step_cost_rows,
                "results/reduced_scaling_gasrad.json": reduced_scaling_modes_rows,
                "results/thermal_update_cost.json": thermal_update_cost_rows,
                "results/reduced_heat_paths.json": reduced_heat_paths_rows,
                "results/renewal_gap.json": renewal_gap_rows}

TABLE = re.compile(r"<!-- table: (results/[\w.-]+\.json)#(\w+) -->\n.*?<!-- /table -->", re.S)
INDEX_BLOCK = re.compile(r"<!-- index:begin -->\n.*?<!-- index:end -->", re.S)


def _cell(value) -> str:
    return "" if value is None else str(value).replace("\n", " ")


def render_table(spec: dict) -> str:
    cols = spec["columns"]
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    lines += ["| " + " | ".join(_cell(v) for v in row) + " |" for row in spec["rows"]]
    return "\n".join(lines)


def render_index() -> str:
    lines = ["| script | question it answers | runs for | results |", "|---|---|---|---|"]
    claimed = set()
    for script, (question, runtime) in INDEX.items():
        found = sorted({p.name for pattern in (f"{script[:-3]}*.json", *MORE_RESULTS.get(script, ()))
                        for p in (HERE / "results").glob(pattern)})
        claimed.update(found)
        res = ", ".join(f"[`{n}`](results/{n})" for n in found) or "—"
        lines.append(f"| `{script}` | {question} | {runtime} | {res} |")
    other = sorted(p.name for p in (HERE / "results").glob("*.json") if p.name not in claimed)
    if other:
        lines += ["", "Figures of the commands themselves (no script): "
                  + ", ".join(f"[`{n}`](results/{n})" for n in other) + "."]
    lines += ["", "Helpers: " + "; ".join(f"`{k}` {v}" for k, v in TOOLS.items()) + "."]
    return "<!-- index:begin -->\n" + "\n".join(lines) + "\n<!-- index:end -->"


def render(text: str) -> str:
    def table(m):
        data = json.loads((HERE / m.group(1)).read_text(encoding="utf-8"))
        if (m.group(1), m.group(2)) in FROM_RESULTS:
            spec = FROM_RESULTS[m.group(1), m.group(2)](
                lambda name: json.loads((HERE / "results" / name).read_text(encoding="utf-8")))
        elif m.group(2) == "figures":
            spec = FROM_FIGURES[m.group(1)](data.get("figures", data))
        else:
            spec = data["tables"][m.group(2)]
        return f"<!-- table: {m.group(1)}#{m.group(2)} -->\n{render_table(spec)}\n<!-- /table -->"

    return INDEX_BLOCK.sub(lambda m: render_index(), TABLE.sub(table, text))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="exit 1 when the README is stale")
    a = ap.parse_args(argv)
    text = README.read_text(encoding="utf-8")
    new = render(text)
    if a.check:
        if new != text:
            print("benchmarks/README.md is stale: run .venv/bin/python benchmarks/make_readme.py",
                  file=sys.stderr)
            return 1
        return 0
    README.write_text(new, encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
