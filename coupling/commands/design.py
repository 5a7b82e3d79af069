"""`lyodrum design SCENE --wall-temperature LIST --pressure LIST [--speed LIST] --out F`: the
design space of a cycle (`coupling.studies.design`), one reduced-model estimate per point, on the
sweep's Dask machinery (`coupling.commands.sweep`: a local cluster, or ``--scheduler``; the table
resumes: a point already in ``--out`` is kept).

``--set KEY=VALUE`` applies to every point (not a column). A scene that pins
`process.sublimation_temperature` is run with it following the pressure ("auto"), and says so:
over a pressure axis a pinned T_sub would make the pressure change nothing but the gas gap.

Exit status: 0 when the design ran (failed or infeasible points included), 2 for bad input, 130
after Ctrl-C (the finished points written).
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

from coupling.commands import sweep as sweep_cmd
from coupling.errors import InputError
from coupling.scene.settings import Scene
from coupling.studies import design as D
from coupling.studies.design import AUTO_SUBLIMATION, check_sets
from coupling.studies import sweep as sw



def design_axes(args) -> list[tuple[str, tuple[str, ...]]]:
    axes = []
    for option, key, kind in D.AXES:
        tokens = getattr(args, option[2:].replace("-", "_"), None)
        if tokens is None:
            continue
        axes.append((key, tuple(D.parse_grid(option, tokens, kind))))
    return axes


def _pinned_sublimation(path) -> float | None:
    """The scene file's own pinned T_sub [K], or None ("auto" or absent)."""
    import tomllib

    from coupling.scene.units import quantity, TEMPERATURE

    raw = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    value = (raw.get("process") or {}).get("sublimation_temperature")
    if value is None or value == "auto":
        return None
    return quantity(value, TEMPERATURE)


def _check_args(args) -> None:
    from coupling.output.tables import check_output_path

    check_output_path(args.out, "--out", table=True)
    if args.plot:
        from coupling.output.figures import check_figure_path

        check_figure_path(args.plot, "--plot")
    check_sets(args.set)
    if args.optimise:
        margin_of(args)
        check_output_path(recipe_path(args), "--recipe-out")
        if recipe_path(args).suffix.lower() != ".toml":
            raise InputError("--recipe-out", (), f"the recipe scene is a .toml file, got "
                             f"{recipe_path(args)}")


def recipe_path(args) -> Path:
    if args.recipe_out:
        return Path(args.recipe_out)
    out = Path(args.out)
    return out.with_name(out.stem + ".recipe.toml")


def margin_of(args) -> float:
    from coupling.scene.units import BadValue, TEMPERATURE_DIFFERENCE, quantity

    try:
        m = quantity(args.margin, TEMPERATURE_DIFFERENCE)
    except BadValue as exc:
        raise InputError("--margin", (), str(exc)) from None
    if not m >= 0.0:
        raise InputError("--margin", (), f"must be at least 0 K, got {args.margin}")
    return m


#: replicates of each estimate the optimiser makes (the final recipe is the user's to estimate)
OPTIMISE_REPLICATES = 4


def _optimise(args, base, axes, table, best, extra) -> dict:
    """`--optimise` at the pressure of the fastest feasible point (else the grid's first)."""
    from coupling.scene.load import load
    from coupling.scene.units import TEMPERATURE, quantity
    from coupling.studies.optimise import optimise, write_recipe_scene
    from reduced.sublimation import MELTING

    walls = dict(axes)["drum.wall_temperature"]
    T_hot = max(quantity(v, TEMPERATURE) for v in walls)
    pressures = dict(axes)["process.pressure"]
    pressure = best["process.pressure"] if best is not None else pressures[0]
    if best is None:
        print(f"lyodrum design: note: no feasible grid point; optimising at "
              f"process.pressure = {pressure}", file=sys.stderr)
    limit = base.material.collapse_temperature or MELTING
    others = [f"{k}={v[0]}" for k, v in axes
              if k not in ("drum.wall_temperature", "process.pressure")]
    if any(len(v) > 1 for k, v in axes if k == "drum.speed"):
        s = best["drum.speed"] if best is not None else dict(axes)["drum.speed"][0]
        others = [f"drum.speed={s}"]
    scene_path = Path(args.scene)
    sets = [*extra, *others]
    print(f"lyodrum design: optimising the wall recipe at {pressure} (limit "
          f"{limit - 273.15:.1f} degC, margin {margin_of(args):g} K, {OPTIMISE_REPLICATES} "
          "replicates per estimate):", file=sys.stderr)
    target = recipe_path(args)
    # each candidate recipe is written as the scene it will be (statistics path and all) and
    # loaded from there: the file holds the best one at the end

    def load_recipe(rows):
        return load(write_recipe_scene(scene_path, sets, rows, target))

    def load_constant(T):
        return load(scene_path, [*sets, f"drum.wall_temperature={T - 273.15:.6g} degC",
                                 f"process.pressure={pressure}"])

    out = optimise(load_constant, load_recipe, pressure, T_hot, limit, margin_of(args),
                   OPTIMISE_REPLICATES, log=lambda line: print(line, file=sys.stderr))
    path = write_recipe_scene(scene_path, sets, out["recipe"]["rows"], target)
    out["recipe_scene"] = str(path)
    c, r = out["best_constant"], out["recipe"]
    gain = out["drying_end_gain"]
    print(f"lyodrum design: best constant wall {c['wall_temperature_C']:.1f} degC: drying end "
          f"{c['drying_end_s'] / 3600:.3f} h; recipe: drying end "
          f"{r['drying_end_s'] / 3600:.3f} h, hottest icy bead {r['max_icy_C']:.1f} degC"
          + (f" ({100 * gain:+.1f} % sooner)" if gain is not None else "")
          + f" -> {path} (run it: lyodrum estimate {path})", file=sys.stderr)
    return out


def run(scene: Scene, args) -> int:
    t0 = time.perf_counter()
    _check_args(args)
    axes = design_axes(args)
    keys = [k for k, _ in axes]
    extra = [*args.set, AUTO_SUBLIMATION]
    pinned = _pinned_sublimation(args.scene)
    if pinned is not None:
        print(f"lyodrum design: note: process.sublimation_temperature follows process.pressure "
              f"(the scene pins {pinned - 273.15:.2f} degC, which would leave the pressure axis "
              "without its effect on T_sub)", file=sys.stderr)
    scene_path = Path(args.scene).resolve()
    scene_text = scene_path.read_text(encoding="utf-8")
    # a point that cannot load (a limit its wall cannot reach, ...) fails alone, in its row
    from coupling.scene.load import load

    load_errors = {}
    for i, values in enumerate(sw.grid(axes)):
        try:
            load(scene_path, [f"{k}={v}" for k, v in values] + extra)
        except InputError as exc:
            load_errors[i] = sw.short_error(exc)
    base = load(scene_path, extra)
    points = sw.plan(base, axes)
    table = sw.SweepTable(args.out, keys, points, metadata={
        "scene": str(args.scene), "scene_digest": base.digest, "model": "reduced",
        "command": "design", "axes": [[k, list(v)] for k, v in axes], "set": extra})
    skipped = table.load_previous()
    for p in points:
        if p.index in load_errors and not table.done(p):
            table.add(p, sw.failed_row(p.values, load_errors[p.index]))
    todo = [p for p in points if not table.done(p)]
    interrupted, where, _ = sweep_cmd.run_grid(
        args, len(points), todo, table, scene_text, scene_path, {},
        Path(str(args.out) + ".calibration"), None, extra=extra, desc="design")
    rows = table.frame()
    result = D.design_table(rows, keys, base.process.max_vapour_flow)
    from coupling.output.tables import write_table

    write_table(result, args.out, metadata=table.metadata, option="--out")
    best = D.fastest_feasible(result, keys)
    summary = {"points": len(points), "feasible": int(result["feasible"].sum()),
               "computed": table.added, "skipped": skipped, "keys": keys, "out": str(args.out),
               "cluster": where, "fastest_feasible": best,
               "wall_time_s": time.perf_counter() - t0, "interrupted": interrupted}
    if args.plot and not interrupted:
        from coupling.output.plots.design import plot_design

        plot_design(args.plot, result, best, title=f"{base.name}: design space")
        summary["plot"] = str(args.plot)
    if best is None:
        line = "no feasible point"
    else:
        where_best = ", ".join(f"{k} = {best[k]}" for k in keys)
        line = (f"fastest feasible: {where_best}: drying end {best['drying_end_h']:.2f} h, "
                f"hottest icy bead {best['max_icy_C']:.1f} degC (limit {best['limit_C']:.1f})")
    print(f"lyodrum design: {len(points)} points ({summary['feasible']} feasible; "
          f"{table.added} computed, {skipped} kept) on {where}, {summary['wall_time_s']:.1f} s "
          f"-> {args.out}; {line}", file=sys.stderr)
    if args.optimise and not interrupted:
        summary["optimised"] = _optimise(args, base, axes, result, best, extra)
    return sweep_cmd.finish(summary, args, interrupted)
