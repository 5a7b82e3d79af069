"""`lyodrum accuracy SCENE`: what accuracy costs in time (docs/outputs.md §6).

The table goes to stderr; `--json` prints one object on stdout (`rows`, `reference`, `omitted`,
plus `budget_s`, `wall_time_s`, `pilot`, `hybrid` when the DEM ran); `--plot F.png` the
error/cost plot; `--out F.csv|F.parquet` the rows. `--budget D` bounds the study's wall time
(default 10 min; `coupling.studies.accuracy` says how and by what slack).
"""
from __future__ import annotations

import sys

import pandas as pd

from coupling.errors import InputError
from coupling.scene.settings import Scene
from coupling.output.tables import check_output_path

DEFAULT_BUDGET_S = 600.0


def table_text(rows: list[dict]) -> str:
    head = f"{'knob':<26} {'setting':<34} {'wall [s]':>9} {'drying end [h]':>14} " \
           f"{'rel. error':>10} {'max|dX_mean|':>12} {'max|dX_max|':>11}"
    lines = [head, "-" * len(head)]
    for r in rows:
        lines.append(f"{r['knob']:<26} {str(r['setting'])[:34]:<34} {r['wall_time_s']:>9.3g} "
                     f"{r['drying_end_s'] / 3600:>14.5g} {100 * r['drying_end_rel_error']:>+9.3f}% "
                     f"{r['max_abs_dX_mean']:>12.2e} {r.get('max_abs_dX_max', 0.0):>11.2e}")
    return "\n".join(lines)


def run(scene: Scene, args) -> int:
    if args.plot:
        from coupling.output.figures import check_figure_path

        check_figure_path(args.plot, "--plot")
    if args.out:
        check_output_path(args.out, "--out", table=True)
    budget = args.budget if args.budget is not None else DEFAULT_BUDGET_S
    if budget <= 0:
        raise InputError("--budget", (), "the wall-time budget must be positive")
    from coupling.studies.accuracy.study import study

    out = study(scene, budget, log=lambda msg: print(msg, file=sys.stderr))
    print(table_text(out["rows"]), file=sys.stderr)
    for o in out["omitted"]:
        print(f"omitted: {o['knob']} = {o['setting']}: {o['reason']}", file=sys.stderr)
    if "hybrid" in out:
        h = out["hybrid"]
        print(f"hybrid: the reduced model is {h['speedup']:.3g}x faster than the full DEM at "
              f"S = {h['thermal_time_scaling']:g} (drying end {100 * h['drying_end_rel_error']:+.2f} %)",
              file=sys.stderr)
    print(f"lyodrum accuracy: {len(out['rows'])} rows, {len(out['omitted'])} omitted, "
          f"{out['wall_time_s']:.1f} s wall of a {budget:.0f} s budget", file=sys.stderr)
    written = [p for p in (args.out, args.plot if out["rows"] else None) if p]
    if args.plot and not out["rows"]:
        print(f"no plot written to {args.plot}: no setting finished within the budget "
              "(raise --budget)", file=sys.stderr)
    if args.plot and out["rows"]:
        from coupling.output.plots.accuracy import plot_accuracy

        plot_accuracy(args.plot, out["rows"], f"{scene.name}: accuracy against cost "
                      f"(budget {budget:.0f} s)")
    if args.out:
        from coupling.output.tables import write_table

        from coupling.studies.accuracy.ledger import ROW_KEYS

        columns = list(ROW_KEYS) + ["max_abs_dX_max"]
        write_table(pd.DataFrame(out["rows"], columns=columns), args.out, {"scene": str(scene.path)}, "--out")
    if args.json:
        from coupling.output.tables import json_text

        print(json_text(out, indent=1))
    if out["interrupted"]:
        print(f"interrupted: the {len(out['rows'])} rows above are the settings finished so far"
              + (f" (also in {', '.join(written)})" if written else ""), file=sys.stderr)
        return 130
    return 0
