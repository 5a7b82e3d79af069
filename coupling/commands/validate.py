"""`lyodrum validate SCENE`: the reduced model against full thermal DEM (docs/outputs.md §5)."""
from __future__ import annotations

import math
import sys

from coupling.errors import InputError
from coupling.scene.settings import Scene
from coupling.output.tables import check_output_path

#: the validation's acceptance criteria (drying ends: 5 % or twice the DEM mean's relative standard error)
TOLERANCES = {"drying_end_rel": 0.05, "max_abs_dX_mean": 0.01, "max_abs_dT_mean_K": 2.0,
              "envelope_dX": 0.02, "max_icy_K": 2.0}
#: at low S, where users' estimates live, the drying ends must agree more closely
LOW_S = 100.0
LOW_S_END_REL = 0.03
MODES = ("auto", "replay", "renewal")


def end_tolerance(S: float) -> float:
    return LOW_S_END_REL if S <= LOW_S else TOLERANCES["drying_end_rel"]


def verdict(out: dict) -> dict:
    """Which acceptance criteria (`TOLERANCES`) hold (True/False, None when not computable)."""
    tol = end_tolerance(out["thermal_time_scaling"])

    def end_ok(err, rse):
        if err is None:
            return None
        return abs(err) <= max(tol, 2.0 * (rse or 0.0))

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
        # the hottest icy bead of a batch (vapour transport; docs/model.md §9)
        **({} if out.get("max_icy_abs_error_K") is None else
           {"max_icy": out["max_icy_abs_error_K"] <= TOLERANCES["max_icy_K"]}),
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


def _scalings(text: str | None) -> list[float] | None:
    if text is None:
        return None
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise InputError("--scaling", (), f'"{text}" is not a comma list of numbers') from None
    bad = [v for v in values if not (math.isfinite(v) and v >= 1.0)]
    if bad or not values:
        raise InputError("--scaling", (), f"each thermal time scaling S must be a finite number "
                                          f">= 1 (S = 1 is real time), got {text}")
    if len(set(values)) != len(values):
        raise InputError("--scaling", (), f"an S is given twice in {text}")
    return values


def _seed_counts(text: str | None, scalings: list[float] | None):
    """`--seeds`: None (the default), one count (int) for every S, or {S: count}, one count per
    `--scaling` value in its order."""
    if text is None:
        return None
    try:
        counts = [int(v) for v in str(text).split(",")]
    except ValueError:
        raise InputError("--seeds", (), f'"{text}" is not a whole number or a comma list of '
                                        "them") from None
    if any(c < 1 for c in counts):
        raise InputError("--seeds", (), f"each seed count must be at least 1, got {text}")
    if len(counts) == 1:
        return counts[0]
    if scalings is None or len(counts) != len(scalings):
        raise InputError("--seeds", (), f"{len(counts)} seed counts need as many --scaling "
                                        f"values, one count per S (got {text})")
    return dict(zip(scalings, counts))


def _modes(text: str) -> list[str]:
    modes = [m.strip() for m in text.split(",")]
    bad = [m for m in modes if m not in MODES]
    if bad or len(set(modes)) != len(modes):
        raise InputError("--reduced-mode", (), f'"{text}": each mode once, of {", ".join(MODES)}')
    return modes


def _statistics(scene: Scene, path: str | None):
    if path is None:
        return None
    from coupling.statistics.file import check_mechanics, read_statistics

    stats = read_statistics(path)
    differ = check_mechanics(stats, scene)
    if differ:
        raise InputError(path, tuple(differ), "these contact statistics come from other "
                         "mechanics than the scene's (these keys differ): calibrate this scene")
    return stats


def run(scene: Scene, args) -> int:
    scalings = _scalings(getattr(args, "scaling", None))
    modes = _modes(getattr(args, "reduced_mode", None) or "auto")
    stats = _statistics(scene, getattr(args, "statistics", None))
    seeds = _seed_counts(getattr(args, "seeds", None), scalings)
    store = getattr(args, "resume", None)
    if scalings is None and len(modes) > 1:
        raise InputError("--reduced-mode", (), "several modes are compared on a ladder: give "
                         "--scaling S[,S...] as well")
    if scalings is not None and (len(scalings) > 1 or len(modes) > 1):
        return _run_ladder(scene, args, scalings, modes, stats, seeds, store)
    for option, path in (("--plot", args.plot), ("--record", args.record)):
        if path:
            check_output_path(path, option)
    if args.plot:
        from coupling.output.figures import figure_format

        figure_format(args.plot, "--plot")
    budget = args.budget if args.budget is not None else 1800.0
    if budget <= 0:
        raise InputError("--budget", (), "the wall-time budget must be positive")
    from coupling.studies.validate import DEFAULT_SEEDS, minimum_wall_time, validate

    need, what = minimum_wall_time(scene)
    if budget < need:  # refused now, not after a calibration
        raise InputError("--budget", (), f"{budget:g} s is less than the ~{need:.3g} s of wall "
                         f"time that {what} need before the comparison can start")
    stages = []

    def log(msg):
        stages.append(msg.removeprefix("validate: "))
        print(msg, file=sys.stderr)

    try:
        out = validate(scene, budget_s=budget, S=scalings[0] if scalings else None, stats=stats,
                       n_seeds=seeds or DEFAULT_SEEDS, mode=modes[0], store=store, log=log)
    except ValueError as exc:
        raise InputError(scene.path, (), str(exc)) from None
    except KeyboardInterrupt:
        where = stages[-1] if stages else "setting up"
        kept = (f"; the finished DEM runs are kept in {store} and the unfinished ones' "
                "checkpoints beside them: rerun the same command to continue" if store else
                ": nothing written (with --resume DIR the DEM runs would be kept)")
        print(file=sys.stderr)  # off the line of the last worker's progress bar
        print(f"interrupted during: {where}. A comparison needs the calibration, the reduced "
              f"run and every DEM seed: nothing was compared{kept}", file=sys.stderr)
        return 130
    tables = out.pop("tables")
    out["acceptance"] = verdict(out)
    out["tolerances"] = dict(TOLERANCES)
    if args.plot:
        from coupling.output.plots.estimate import plot_comparison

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
        from coupling.output.recording.estimate import record_estimate

        # one recording per run: the file names get .dem / .reduced before the suffix
        from pathlib import Path

        p = Path(args.record)
        for name in ("dem", "reduced"):
            record_estimate(p.with_name(f"{p.stem}.{name}{p.suffix}"), tables[name],
                            T_sub_K=scene.process.sublimation_temperature,
                            limit=scene.process.water_content_limit)
    print(_line(out), file=sys.stderr)
    for line in _class_lines(out):
        print(line, file=sys.stderr)
    if args.json:
        from coupling.output.tables import json_text

        print(json_text(out, indent=1))
    return 0


def _class_lines(out: dict) -> list[str]:
    """One stderr line per size class of a polydisperse batch (none for one size)."""
    h = lambda x: "-" if x is None else f"{x / 3600:.3g} h"  # noqa: E731
    pct = lambda x: "-" if x is None else f"{100 * x:+.1f} %"  # noqa: E731
    return [f"lyodrum validate:   {c['diameter_mean_m'] * 1e3:.3g} mm class "
            f"({c['beads_per_batch']} beads): drying end DEM {h(c['drying_end_s']['dem'])} vs "
            f"reduced {h(c['drying_end_s']['reduced'])} ({pct(c['drying_end_rel_error'])}); "
            f"primary end DEM {h(c['primary_drying_end_s']['dem'])} vs reduced "
            f"{h(c['primary_drying_end_s']['reduced'])} "
            f"({pct(c['primary_drying_end_rel_error'])})"
            for c in out.get("size_classes") or []]


def _run_ladder(scene: Scene, args, scalings, modes, stats, seeds, store) -> int:
    from coupling.studies.ladder import validate_ladder
    from coupling.studies.validate import DEFAULT_SEEDS

    for option, path in (("--plot", args.plot),):
        if path:
            check_output_path(path, option)
    try:
        out = validate_ladder(scene, scalings, modes=modes, n_seeds=seeds or DEFAULT_SEEDS,
                              stats=stats, store=store, budget_s=args.budget)
    except ValueError as exc:
        raise InputError(scene.path, (), str(exc)) from None
    except KeyboardInterrupt:
        print(file=sys.stderr)  # off the line of the last worker's progress bar
        print("interrupted: the ladder compares nothing until every S has its DEM seeds; "
              + (f"the finished DEM runs are kept in {store} and the unfinished ones' "
                 "checkpoints beside them: rerun the same command to continue" if store else
                 "nothing written (with --resume DIR the DEM runs would be kept)"),
              file=sys.stderr)
        return 130
    out.pop("tables")
    for row in out["ladder"]:
        row["acceptance"] = verdict(row)
        row["drying_end_tolerance"] = end_tolerance(row["thermal_time_scaling"])
    out["tolerances"] = {**TOLERANCES, "drying_end_rel_at_low_S": LOW_S_END_REL, "low_S": LOW_S}
    if args.plot:
        from coupling.output.plots.ladder import plot_ladder

        plot_ladder(args.plot, out, f"{scene.name}: drying ends against S")
    for row in out["ladder"]:
        print(_line(row), file=sys.stderr)
    for limit_key, agree_key, how in (
            ("dem_limit", "estimate_vs_dem_limit", "linear fit in S of S <= 100"),
            ("dem_limit_sqrt", None, "fit in sqrt(S) of S <= 100"),
            ("dem_limit_carried", "estimate_vs_dem_limit_carried",
             "carried along the replay from the lowest S")):
        lim = (out.get(limit_key) or {}).get("drying_end_s")
        if lim is None:
            continue
        est = out["estimate_S1"]["drying_end_s"]
        se = lim["at_S1_se_s"]
        agree = (out.get(agree_key) or {}).get("drying_end_s") if agree_key else None
        verdict_text = (f", within {100 * agree['tolerance']:.1f} %: {agree['within']}"
                        if agree else "")
        print(f"lyodrum validate: DEM limit S -> 1 ({how}): drying end "
              f"{lim['at_S1_s'] / 3600:.4g} h (SE {'-' if se is None else format(se / 3600, '.2g')}"
              f" h); the S = 1 estimate {est / 3600:.4g} h "
              f"({100 * (est / lim['at_S1_s'] - 1):+.1f} %{verdict_text})", file=sys.stderr)
    if args.json:
        from coupling.output.tables import json_text

        print(json_text(out, indent=1))
    return 0
