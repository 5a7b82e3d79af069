"""`lyodrum validate SCENE`: the reduced model against full thermal DEM (INTERFACE.md, issue 5)."""
from __future__ import annotations

import sys

from coupling.errors import InputError
from coupling.settings import Scene
from coupling.tables import check_output_path

#: acceptance of issue 5 (drying ends: 5 % or twice the DEM mean's relative standard error)
TOLERANCES = {"drying_end_rel": 0.05, "max_abs_dX_mean": 0.01, "max_abs_dT_mean_K": 2.0,
              "envelope_dX": 0.02}


def verdict(out: dict) -> dict:
    """Which acceptance criteria of issue 5 hold (True/False, None when not computable)."""
    def end_ok(err, rse):
        if err is None:
            return None
        return abs(err) <= max(TOLERANCES["drying_end_rel"], 2.0 * (rse or 0.0))

    env = [out.get("max_abs_dX_min"), out.get("max_abs_dX_max")]
    se = [out.get("dem_X_min_se") or 0.0, out.get("dem_X_max_se") or 0.0]
    return {
        "drying_end": end_ok(out["drying_end_rel_error"], out["drying_end_dem_rel_se"]),
        "primary_drying_end": end_ok(out["primary_drying_end_rel_error"],
                                     out["primary_drying_end_dem_rel_se"]),
        "X_mean": None if out["max_abs_dX_mean"] is None
        else out["max_abs_dX_mean"] <= TOLERANCES["max_abs_dX_mean"],
        "T_mean": None if out["max_abs_dT_mean_K"] is None
        else out["max_abs_dT_mean_K"] <= TOLERANCES["max_abs_dT_mean_K"],
        "X_envelopes": None if None in env else max(env) <= TOLERANCES["envelope_dX"],
        # the same, allowing twice the DEM seeds' own scatter of their batch extremes
        "X_envelopes_within_dem_scatter": None if None in env else all(
            e <= max(TOLERANCES["envelope_dX"], 2.0 * s) for e, s in zip(env, se)),
    }


def _line(out: dict) -> str:
    d, r = out["drying_end_s"]["dem"], out["drying_end_s"]["reduced"]
    pd_, pr = out["primary_drying_end_s"]["dem"], out["primary_drying_end_s"]["reduced"]
    h = lambda x: "-" if x is None else f"{x / 3600:.3g} h"  # noqa: E731
    pct = lambda x: "-" if x is None else f"{100 * x:+.1f} %"  # noqa: E731
    ok = out["acceptance"]
    return (f"lyodrum validate: S = {out['thermal_time_scaling']:.4g}; drying end DEM {h(d)} "
            f"(rel. SE {pct(out['drying_end_dem_rel_se'])}, {out['dem_seeds']} seeds) vs reduced "
            f"{h(r)} ({pct(out['drying_end_rel_error'])}); primary end DEM {h(pd_)} vs "
            f"reduced {h(pr)} ({pct(out['primary_drying_end_rel_error'])}); max |dX_mean| "
            f"{out['max_abs_dX_mean']:.4f}, max |dT_mean| {out['max_abs_dT_mean_K']:.2f} K, "
            f"X envelopes {max(out['max_abs_dX_min'], out['max_abs_dX_max']):.4f}; "
            f"DEM {out['dem_wall_time_s']:.0f} s vs reduced {out['reduced_wall_time_s']:.2f} s "
            f"wall; acceptance: {', '.join(f'{k} {v}' for k, v in ok.items())}")


def run(scene: Scene, args) -> int:
    for option, path in (("--plot", args.plot), ("--record", args.record)):
        if path:
            check_output_path(path, option)
    budget = args.budget if args.budget is not None else 1800.0
    if budget <= 0:
        raise InputError("--budget", (), "the wall-time budget must be positive")
    from coupling.validate import minimum_wall_time, validate

    need, what = minimum_wall_time(scene)
    if budget < need:  # refused now, not after a calibration
        raise InputError("--budget", (), f"{budget:g} s is less than the ~{need:.3g} s of wall "
                         f"time that {what} need before the comparison can start")
    stages = []

    def log(msg):
        stages.append(msg.removeprefix("validate: "))
        print(msg, file=sys.stderr)

    try:
        out = validate(scene, budget_s=budget, log=log)
    except ValueError as exc:
        raise InputError(scene.path, (), str(exc)) from None
    except KeyboardInterrupt:
        where = stages[-1] if stages else "setting up"
        print(f"interrupted during: {where}. A comparison needs the calibration, the reduced "
              "run and every DEM seed: nothing was compared and nothing written", file=sys.stderr)
        return 130
    tables = out.pop("tables")
    out["acceptance"] = verdict(out)
    out["tolerances"] = dict(TOLERANCES)
    if args.plot:
        from coupling.plots import plot_comparison

        ends = {"DEM": {"drying_end_s": out["drying_end_s"]["dem"],
                        "primary_drying_end_s": out["primary_drying_end_s"]["dem"]},
                "reduced": {"drying_end_s": out["drying_end_s"]["reduced"],
                            "primary_drying_end_s": out["primary_drying_end_s"]["reduced"]}}
        plot_comparison(args.plot, {"DEM": tables["dem"], "reduced": tables["reduced"]},
                        scene.process.sublimation_temperature,
                        scene.process.water_content_limit,
                        f"{scene.name}: reduced model vs thermal DEM at S = "
                        f"{out['thermal_time_scaling']:.3g}", ends=ends)
    if args.record:
        from coupling.recording.estimate import record_estimate

        # one recording per run: the file names get .dem / .reduced before the suffix
        from pathlib import Path

        p = Path(args.record)
        for name in ("dem", "reduced"):
            record_estimate(p.with_name(f"{p.stem}.{name}{p.suffix}"), tables[name],
                            T_sub_K=scene.process.sublimation_temperature,
                            limit=scene.process.water_content_limit)
    print(_line(out), file=sys.stderr)
    if args.json:
        from coupling.tables import json_text

        print(json_text(out, indent=1))
    return 0
