"""What does accuracy cost in time on the paper scene? `lyodrum accuracy` with a stated budget,
its table and plot written into the accuracy section of benchmarks/README.md (with date and
machine).

    .venv/bin/python benchmarks/accuracy_paper.py [--budget "20 min"] [--no-readme]

Runs the real CLI (`python -m cli accuracy scenes/paper_drum.toml --budget B --json --plot
benchmarks/results/accuracy_paper.png --out benchmarks/results/accuracy_paper.csv`), keeps its
JSON (with its provenance, `bench_record`) in benchmarks/results/accuracy_paper.json, and replaces the text between the two markers
of the section in benchmarks/README.md by the table, the omitted settings and the plot's path.
"""
import argparse
import datetime
import json
import os
import platform
import subprocess
import sys
from pathlib import Path

import bench_record

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"
BEGIN, END = "<!-- accuracy_paper:begin -->", "<!-- accuracy_paper:end -->"


def markdown(out: dict, budget: str, command: str, started: str, load: str) -> str:
    lines = [f"Measured {started} on {platform.node() or 'this machine'} "
             f"({os.cpu_count()} cores shared with other jobs; load average at the "
             f"start {load}: wall times are upper bounds), budget {budget}, "
             f"study wall time {out['wall_time_s']:.0f} s:", "", "```sh", command, "```", "",
             "| knob | setting | wall [s] | drying end [h] | rel. error | max abs dX_mean | "
             "max abs dX_max |", "| --- | --- | ---: | ---: | ---: | ---: | ---: |"]
    for r in out["rows"]:
        lines.append(f"| {r['knob']} | {r['setting']} | {r['wall_time_s']:.3g} | "
                     f"{r['drying_end_s'] / 3600:.4g} | {100 * r['drying_end_rel_error']:+.3f} % | "
                     f"{r['max_abs_dX_mean']:.2e} | {r.get('max_abs_dX_max', 0.0):.2e} |")
    lines += ["", "References:", ""]
    lines += [f"- `{k}`: {v}" for k, v in out["reference"].items()]
    lines += ["", "Omitted:", ""]
    lines += [f"- `{o['knob']}` = {o['setting']}: {o['reason']}" for o in out["omitted"]]
    if "hybrid" in out:
        h = out["hybrid"]
        lines += ["", f"Hybrid vs full DEM at S = {h['thermal_time_scaling']:g}: reduced "
                  f"{h['reduced_wall_time_s']:.3g} s vs DEM {h['dem_wall_time_s']:.4g} s wall, "
                  f"speed-up **{h['speedup']:.3g}x**, drying end "
                  f"{100 * h['drying_end_rel_error']:+.2f} % against the DEM; the cheapest DEM "
                  f"setting at least as accurate: {h['dem_at_equal_accuracy']} "
                  f"({h['speedup_at_equal_accuracy']:.3g}x). {h['note']}."]
        a = h.get("at_process_scale")
        if a:
            cal = (f"; with the calibration run ({a['calibration_wall_time_s']:.4g} s) "
                   f"**{a['speedup_with_calibration']:.3g}x**"
                   if a.get("speedup_with_calibration") else "")
            lines += ["", f"At the process's own scale (S = 1, drying end "
                      f"{a['drying_end_s'] / 3600:.4g} h): reduced model "
                      f"{a['reduced_wall_time_s']:.3g} s vs full DEM "
                      f"~{a['dem_wall_time_s_extrapolated']:.3g} s (extrapolated), speed-up "
                      f"**{a['speedup']:.3g}x**{cal}. {a['note']}."]
    lines += ["", "Plot: [`benchmarks/results/accuracy_paper.png`](results/accuracy_paper.png) "
              "(wall time vs |drying-end error|, one series per knob; references on the floor "
              "line); rows: `benchmarks/results/accuracy_paper.csv`, JSON: "
              "`benchmarks/results/accuracy_paper.json`."]
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--budget", default="20 min")
    ap.add_argument("--scene", default="scenes/paper_drum.toml")
    ap.add_argument("--no-readme", action="store_true")
    a = ap.parse_args()
    RESULTS.mkdir(exist_ok=True)
    cmd = [sys.executable, "-m", "cli", "accuracy", a.scene, "--budget", a.budget, "--json",
           "--plot", "benchmarks/results/accuracy_paper.png",
           "--out", "benchmarks/results/accuracy_paper.csv"]
    started = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    load = " ".join(f"{x:.1f}" for x in os.getloadavg())
    p = subprocess.run(cmd, cwd=ROOT, stdout=subprocess.PIPE, text=True)
    if p.returncode != 0:
        sys.exit(p.returncode)
    out = json.loads(p.stdout)
    (RESULTS / "accuracy_paper.json").write_text(json.dumps(bench_record.stamp(out), indent=1) + "\n")
    command = (f".venv/bin/python -m cli accuracy {a.scene} --budget '{a.budget}' --json "
               "--plot benchmarks/results/accuracy_paper.png --out "
               "benchmarks/results/accuracy_paper.csv")
    text = markdown(out, a.budget, command, started, load)
    print(text)
    if not a.no_readme:
        readme = ROOT / "benchmarks" / "README.md"
        s = readme.read_text()
        i, j = s.index(BEGIN) + len(BEGIN), s.index(END)
        readme.write_text(s[:i] + "\n" + text + "\n" + s[j:])


if __name__ == "__main__":
    main()
