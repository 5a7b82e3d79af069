"""`lyodrum estimate SCENE`: when is every bead dry? (docs/outputs.md §2)."""
from __future__ import annotations

import sys
import time

from coupling.errors import InputError
from coupling.scene.settings import Scene
from coupling.output.tables import check_output_path


class _ProcessBar:
    """Process hours on stderr (shown once a run takes more than a few seconds), with one rate;
    `finish` ends it at the run's actual stop: every bead dry, or the cap process.duration."""

    def __init__(self, total_s: float):
        from tqdm import tqdm

        self.bar = tqdm(total=total_s / 3600.0, unit="h", delay=3.0, file=sys.stderr,
                        leave=False, bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} h process "
                        "time [{elapsed}, {rate_fmt}]{postfix}")

    def update(self, done_s, _total_s):
        self.bar.update(done_s / 3600.0 - self.bar.n)

    def finish(self, stop_s: float, why: str, complete: bool = True) -> None:
        """The run stopped at `stop_s` (process s) because `why`: the bar's end is there when
        the run was complete (dry, or the cap); an interrupted run keeps the cap as its total."""
        if complete:
            self.bar.total = max(stop_s / 3600.0, 1e-12)
        self.bar.n = stop_s / 3600.0
        self.bar.set_postfix_str(why, refresh=False)
        if time.time() - self.bar.start_t >= self.bar.delay:  # the bar was shown: keep its end
            self.bar.leave = True
            self.bar.refresh()
            self.bar.last_print_t = time.time()  # so that closing ends the line

    def close(self):
        self.bar.close()


_STOPS = {"dry": "every bead dry", "duration": "cap process.duration reached",
          "interrupted": "interrupted"}


def _check_outputs(args) -> None:
    for option, path, table in (("--timeseries", args.timeseries, True),
                                ("--beads-out", args.beads_out, True),
                                ("--record", args.record, False), ("--plot", args.plot, False)):
        if path:
            check_output_path(path, option, table=table)
    if args.plot:
        from coupling.output.figures import figure_format

        figure_format(args.plot, "--plot")


def run(scene: Scene, args) -> int:
    if args.model == "penetration":
        return _run_penetration(scene, args)
    _check_outputs(args)
    if args.every is not None and args.every <= 0:
        raise InputError("--every", (), "the output interval must be positive")
    from coupling.estimate.reduced_run import estimate_fields, run_reduced

    bar = _ProcessBar(scene.process.duration)
    try:
        out = run_reduced(scene, S=1.0, every=args.every, progress=bar.update,
                          every_option="--every" if args.every is not None else None)
        stop = out.summary["stopped_by"]
        bar.finish(out.summary["process_time_simulated_s"], _STOPS[stop],
                   complete=stop != "interrupted")
    finally:
        bar.close()
    summary = estimate_fields(scene, out.summary)
    if scene.fit is not None and scene.fit.keys and scene.fit.draws > 0 and not out.result.interrupted:
        summary.update(_parameter_interval(scene, summary))
    written = _write_outputs(scene, args, out, summary)
    if written:
        summary["notes"] = summary["notes"] + [f"wrote {w}" for w in written]
    from coupling.output.summary_text import estimate_summary

    _print_results(estimate_summary(summary), summary, args.json)
    if out.result.interrupted:
        print("interrupted: the outputs above hold what was computed so far", file=sys.stderr)
        return 130
    return 0


def _parameter_interval(scene, summary: dict) -> dict:
    """The drying end re-estimated over parameter sets drawn from the scene's [fit] table
    (`coupling.fit.propagate`), with a bar on stderr."""
    from tqdm import tqdm

    from coupling.fit.propagate import propagate
    from coupling.output.tables import json_ready

    bar = tqdm(total=scene.fit.draws, unit="set", file=sys.stderr, leave=False, delay=1.0,
               desc="parameter uncertainty")
    try:
        extra = propagate(scene, summary, progress=lambda k, n: bar.update(k - bar.n))
    finally:
        bar.close()
    extra["notes"] = summary["notes"] + extra["parameter_uncertainty"]["notes"]
    return json_ready(extra)


def _print_results(text: str, summary: dict, as_json: bool) -> None:
    """With --json the one JSON object on stdout and the summary on stderr; without it the
    summary on stdout (so that `> result.txt` keeps it)."""
    if as_json:
        from coupling.output.tables import json_text

        print(text, file=sys.stderr)
        print(json_text(summary, indent=1))
    else:
        print(text)


def _plot_lines(scene, ts, summary) -> dict:
    """The wall temperature of a recipe, row by row, T_sub at a recipe's pressure when it
    changes, and the product's limit (drawn when an icy bead can pass T_sub: vapour transport,
    or a collapse temperature given)."""
    from coupling.scene import recipe

    lines = {}
    t = ts["time_s"].to_numpy(float)
    if scene.process.recipe:
        lines["wall_C"] = recipe.wall_at(scene, t) - 273.15
    if recipe.pressure_schedule(scene) is not None:
        lines["T_sub_C"] = recipe.sublimation_temperature_at(scene, t) - 273.15
    block = summary.get("product_temperature") or {}
    if block.get("limit_C") is not None and (scene.effects.vapour_transport
                                             or scene.material.collapse_temperature is not None):
        lines["product_limit_C"] = block["limit_C"]
    return lines


def _plot_note(summary) -> str | None:
    parts = []
    if summary.get("reason"):
        parts.append("not dry: " + summary["reason"])
    if summary.get("statistics_provisional"):
        parts.append("contact statistics PROVISIONAL (geometric estimate, not DEM)")
    return "; ".join(parts) or None


def _write_outputs(scene: Scene, args, out, summary) -> list[str]:
    from coupling.output.tables import write_table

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
        from coupling.output.plots.estimate import plot_estimate

        plot_estimate(args.plot, out.ts, summary["indicators"],
                      scene.process.sublimation_temperature, scene.process.water_content_limit,
                      f"{scene.name}: reduced model, batch of {scene.beads.count} beads "
                      f"(mean over {summary['replicates']} replicates)",
                      primary_drying_end_s=summary["primary_drying_end_s"],
                      drying_end_s=summary["drying_end_s"],
                      drying_end_ci_s=summary["drying_end_ci_s"], note=_plot_note(summary),
                      wall_area_m2=summary["process_quantities"]["wetted_wall_area_m2"],
                      **_plot_lines(scene, out.ts, summary))
        written.append(args.plot)
    if args.record:
        from coupling.output.recording.estimate import record_estimate

        res = out.result
        record_estimate(args.record, out.ts, out.hist, res.hist_edges,
                        T_sub_K=scene.process.sublimation_temperature,
                        limit=scene.process.water_content_limit,
                        indicators=summary["indicators"],
                        primary_drying_end_s=summary["primary_drying_end_s"],
                        drying_end_s=summary["drying_end_s"],
                        bed={"n": scene.beads.count, "r": scene.beads.radius,
                             "R": scene.drum.radius, "L": scene.drum.length,
                             "X0": scene.beads.initial_water_content})
        written.append(args.record)
    return written


def _run_penetration(scene: Scene, args) -> int:
    """``--model penetration``: the bed-average continuum estimate (coupling.estimate.penetration_run)."""
    if args.beads_out:
        raise InputError("--beads-out", (), "the penetration model is a bed average: it has no "
                         "per-bead state (use the default reduced model)")
    _check_outputs(args)
    if args.every is not None and args.every <= 0:
        raise InputError("--every", (), "the output interval must be positive")
    from coupling.estimate.penetration_run import run_penetration
    from coupling.output.summary_text import estimate_summary
    from coupling.output.tables import write_table
    from coupling.sizes import check_rows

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
        from coupling.output.plots.estimate import plot_estimate

        plot_estimate(args.plot, out.ts, summary["indicators"], scene.process.sublimation_temperature,
                      scene.process.water_content_limit,
                      f"{scene.name}: penetration model (bed mean), batch of {scene.beads.count} beads",
                      primary_drying_end_s=summary["primary_drying_end_s"],
                      drying_end_s=summary["drying_end_s"],
                      wall_area_m2=summary["process_quantities"]["wetted_wall_area_m2"],
                      note=_plot_note(summary) or "bed-average model: no bead-to-bead dispersion")
        written.append(args.plot)
    if args.record:
        from coupling.output.recording.estimate import record_estimate

        record_estimate(args.record, out.ts, T_sub_K=scene.process.sublimation_temperature,
                        limit=scene.process.water_content_limit, indicators=summary["indicators"],
                        primary_drying_end_s=summary["primary_drying_end_s"],
                        drying_end_s=summary["drying_end_s"])
        written.append(args.record)
    summary["notes"] = summary["notes"] + [f"wrote {w}" for w in written]
    text = estimate_summary(summary)  # its wording is per bead: say what a bed average means
    text = text.replace("(every bead X <=", "(bed mean X <=")
    text = text.replace("(last bead ice-free)", "(bed mean ice-free)")
    _print_results(text, summary, args.json)
    return 0
