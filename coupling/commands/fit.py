"""`lyodrum fit SCENE --data F --free KEY[=LO:HI] ... --out FITTED.toml`: uncertain parameters
from pilot-plant measurements (docs/commands.md "Fitting to pilot data"; the fit itself is
`coupling.fit.solve`)."""
from __future__ import annotations

import math
import sys
import time

from coupling.errors import InputError
from coupling.output.tables import check_output_path


def _check(scene, args):
    from coupling.fit.data import read_measurements
    from coupling.fit.free import parse_all

    out = check_output_path(args.out, "--out")
    if out.suffix.lower() != ".toml":
        raise InputError("--out", (), f"the fitted scene is a .toml file, got {args.out!r}")
    if args.plot:
        from coupling.output.figures import figure_format

        check_output_path(args.plot, "--plot")
        figure_format(args.plot, "--plot")
    data = read_measurements(args.data)
    free = parse_all(scene, args.free)
    if args.model == "penetration":
        if scene.process.recipe:
            raise InputError("--model", (), "the penetration model runs at one wall temperature: "
                             "fit a recipe scene with --model reduced")
        if scene.effects.vapour_transport:
            raise InputError("--model", (), "the penetration model has no vapour transport: "
                             "fit with --model reduced")
    if args.draws is not None and args.draws < 0:
        raise InputError("--draws", (), "must be 0 or more")
    return data, free


def run(scene, args) -> int:
    from coupling.fit.model import ModelCurves
    from coupling.fit.solve import fit
    from coupling.fit.scene_out import interval_text, write_fitted_scene

    data, free = _check(scene, args)
    t0 = time.perf_counter()
    say = lambda m: print(m, file=sys.stderr, flush=True)  # noqa: E731
    say(f"lyodrum fit: {len(free)} free key(s), {sum(data.count(c) for c in data.columns)} "
        f"measured values in {len(data.columns)} column(s), {args.model} model")
    curves = ModelCurves(scene, free, data, model=args.model)
    result = fit(curves, log=say)
    method = "weighted least squares, Gauss-Newton covariance, profile-checked 95 % intervals"
    draws = 16 if args.draws is None else args.draws
    write_fitted_scene(scene, result, args.data, args.model, args.out, method, draws)
    written = [args.out]
    if args.plot:
        from coupling.output.plots.fit import plot_fit

        start = curves.tables.get(tuple(float(fk.value) for fk in free))
        plot_fit(args.plot, data, result, start, f"{scene.name}: fit to {args.data}")
        written.append(args.plot)
    summary = _summary(scene, args, result, time.perf_counter() - t0, written)
    summary["model_wall_time_s"] = curves.wall_time_s
    summary["pinned_numerics"] = {"time_step_s": curves.pinned.get("dt"),
                                  "mode": curves.pinned.get("mode"),
                                  "replicates": curves.pinned.get("replicates")}
    lines = [f"lyodrum fit: {scene.name} ({args.model} model), chi2/dof "
             f"{_g(summary['chi2_per_dof'])}, {result.evaluations} model runs, "
             f"{summary['wall_time_s']:.0f} s"]
    for i, fk in enumerate(free):
        p = summary["parameters"][fk.key]
        unit = f" {p['unit']}" if p["unit"] else ""
        if p["identifiable"]:
            lines.append(f"  {fk.key} = {p['value']:.4g}{unit} ({interval_text(fk, result.ci_x[i])}, "
                         f"{p['interval_method']})")
        else:
            lines.append(f"  {fk.key}: NOT IDENTIFIABLE from these columns: {p['reason']} "
                         f"(kept at {p['value']:.4g}{unit})")
    for c, rms in summary["residual_rms"].items():
        lines.append(f"  residual rms {c}: {rms:.4g} (sd from {result.sd_source[c]})")
    lines += [f"wrote {w}" for w in written]
    text = "\n".join(lines)
    if args.json:
        from coupling.output.tables import json_text

        print(text, file=sys.stderr)
        print(json_text(summary, indent=1))
    else:
        print(text)
    return 0


def _g(x):
    return "-" if x is None or not math.isfinite(x) else f"{x:.3g}"


def _summary(scene, args, result, wall, written) -> dict:
    from coupling.output.tables import json_ready

    params = {}
    for i, fk in enumerate(result.free):
        x = float(result.x[i])
        se = float(result.stderr_x[i])
        ci = result.ci_x[i]
        params[fk.key] = {
            "value": fk.in_unit(x), "unit": fk.unit,
            "stderr": (fk.in_unit(x + se) - fk.in_unit(x)) if math.isfinite(se) and result.identifiable[i] else None,
            "ci95": [fk.in_unit(ci[0]), fk.in_unit(ci[1])] if ci else None,
            "identifiable": bool(result.identifiable[i]),
            "reason": result.reasons[i],
            "interval_method": result.interval_method[i],
            "start": fk.in_unit(fk.value),
            "bounds": [fk.in_unit(fk.lower) if math.isfinite(fk.lower) else None,
                       fk.in_unit(fk.upper) if math.isfinite(fk.upper) else None],
            "scale": fk.scale,
            "value_si": x,
        }
    keys = [fk.key for fk in result.free]
    corr = {a: {b: (None if not math.isfinite(result.correlation[i, j]) else float(result.correlation[i, j]))
                for j, b in enumerate(keys)} for i, a in enumerate(keys)}
    return json_ready({
        "scene": str(scene.path), "name": scene.name, "data": str(args.data),
        "model": args.model, "out": str(args.out),
        "parameters": params, "correlation": corr,
        "residual_rms": result.residual_rms,
        "sd_source": result.sd_source,
        "autocorrelation_inflation": result.inflation,
        "chi2": result.chi2, "dof": result.dof, "chi2_per_dof": result.chi2_per_dof,
        "evaluations": result.evaluations, "wall_time_s": wall,
        "optimiser": result.message,
        "notes": [f"wrote {w}" for w in written],
    })
