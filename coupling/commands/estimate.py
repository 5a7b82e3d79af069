"""`lyodrum estimate SCENE`: when is every bead dry? (INTERFACE.md, issue 2)."""
from __future__ import annotations

import sys

from coupling.errors import InputError
from coupling.settings import Scene
from coupling.tables import check_output_path


def _progress_bar(total_s: float):
    from tqdm import tqdm

    # shown only when the run takes more than a few seconds
    bar = tqdm(total=total_s / 3600.0, unit="h", delay=3.0, file=sys.stderr, leave=False,
               bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} h process time [{elapsed}]")

    def update(done_s, _total_s):
        bar.update(done_s / 3600.0 - bar.n)

    return bar, update


def _check_outputs(args) -> None:
    for option, path, table in (("--timeseries", args.timeseries, True),
                                ("--beads-out", args.beads_out, True),
                                ("--record", args.record, False), ("--plot", args.plot, False)):
        if path:
            check_output_path(path, option, table=table)


def run(scene: Scene, args) -> int:
    if args.model == "penetration":
        return _run_penetration(scene, args)
    _check_outputs(args)
    if args.every is not None and args.every <= 0:
        raise InputError("--every", (), "the output interval must be positive")
    from coupling.reduced_run import estimate_fields, run_reduced

    bar, update = _progress_bar(scene.process.duration)
    try:
        out = run_reduced(scene, S=1.0, every=args.every, progress=update,
                          every_option="--every" if args.every is not None else None)
    finally:
        bar.close()
    summary = estimate_fields(scene, out.summary)
    written = _write_outputs(scene, args, out, summary)
    if written:
        summary["notes"] = summary["notes"] + [f"wrote {w}" for w in written]
    from coupling.summary_text import estimate_summary

    print(estimate_summary(summary), file=sys.stderr)
    if args.json:
        from coupling.tables import json_text

        print(json_text(summary, indent=1))
    if out.result.interrupted:
        print("interrupted: the outputs above hold what was computed so far", file=sys.stderr)
        return 130
    return 0


def _plot_note(summary) -> str | None:
    parts = []
    if summary.get("reason"):
        parts.append("not dry: " + summary["reason"])
    if summary.get("statistics_provisional"):
        parts.append("contact statistics PROVISIONAL (geometric estimate, not DEM)")
    return "; ".join(parts) or None


def _write_outputs(scene: Scene, args, out, summary) -> list[str]:
    from coupling.tables import write_table

    meta = {"scene": str(scene.path), "scene_digest": scene.digest,
            "effects": list(scene.effects.on()), "model": "reduced",
            "thermal_time_scaling": out.S}
    written = []
    if args.timeseries:
        write_table(out.ts, args.timeseries, metadata=meta)
        written.append(args.timeseries)
    if args.beads_out:
        write_table(out.beads, args.beads_out, metadata=meta)
        written.append(args.beads_out)
    if args.plot:
        from coupling.plots import plot_estimate

        plot_estimate(args.plot, out.ts, summary["indicators"],
                      scene.process.sublimation_temperature, scene.process.water_content_limit,
                      f"{scene.name}: reduced model, {summary['beads']} beads",
                      primary_drying_end_s=summary["primary_drying_end_s"],
                      drying_end_s=summary["drying_end_s"],
                      drying_end_ci_s=summary["drying_end_ci_s"], note=_plot_note(summary))
        written.append(args.plot)
    if args.record:
        from coupling.recording.estimate import record_estimate

        res = out.result
        record_estimate(args.record, out.ts, res.hist.sum(axis=0), res.hist_edges,
                        T_sub_K=scene.process.sublimation_temperature,
                        limit=scene.process.water_content_limit,
                        indicators=summary["indicators"],
                        primary_drying_end_s=summary["primary_drying_end_s"],
                        drying_end_s=summary["drying_end_s"])
        written.append(args.record)
    return written


def _run_penetration(scene: Scene, args) -> int:
    """``--model penetration``: the bed-average continuum estimate (coupling.penetration_run)."""
    if args.beads_out:
        raise InputError("--beads-out", (), "the penetration model is a bed average: it has no "
                         "per-bead state (use the default reduced model)")
    _check_outputs(args)
    if args.every is not None and args.every <= 0:
        raise InputError("--every", (), "the output interval must be positive")
    from coupling.penetration_run import run_penetration
    from coupling.sizes import check_rows
    from coupling.summary_text import estimate_summary
    from coupling.tables import json_text, write_table

    check_rows(scene.process.duration, args.every if args.every is not None
               else scene.process.duration / 1000.0, "--every" if args.every else None,
               str(scene.path))

    out = run_penetration(scene, every=args.every)
    summary, written = dict(out.summary), []
    if args.timeseries:
        write_table(out.ts, args.timeseries, metadata={
            "scene": str(scene.path), "scene_digest": scene.digest,
            "effects": list(scene.effects.on()), "model": "penetration", "thermal_time_scaling": 1.0})
        written.append(args.timeseries)
    if args.plot:
        from coupling.plots import plot_estimate

        plot_estimate(args.plot, out.ts, summary["indicators"], scene.process.sublimation_temperature,
                      scene.process.water_content_limit, f"{scene.name}: penetration model (bed mean)",
                      primary_drying_end_s=summary["primary_drying_end_s"],
                      drying_end_s=summary["drying_end_s"],
                      note=_plot_note(summary) or "bed-average model: no bead-to-bead dispersion")
        written.append(args.plot)
    if args.record:
        from coupling.recording.estimate import record_estimate

        record_estimate(args.record, out.ts, T_sub_K=scene.process.sublimation_temperature,
                        limit=scene.process.water_content_limit, indicators=summary["indicators"],
                        primary_drying_end_s=summary["primary_drying_end_s"],
                        drying_end_s=summary["drying_end_s"])
        written.append(args.record)
    summary["notes"] = summary["notes"] + [f"wrote {w}" for w in written]
    text = estimate_summary(summary)  # its wording is per bead: say what a bed average means
    text = text.replace("(every bead X <=", "(bed mean X <=")
    text = text.replace("(last bead ice-free)", "(bed mean ice-free)")
    print(text, file=sys.stderr)
    if args.json:
        print(json_text(summary, indent=1))
    return 0
