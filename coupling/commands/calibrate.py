"""`lyodrum calibrate SCENE --out F.stats.json [--duration D] [--allow-short] [--engine liggghts
[--mpi N] [--mpirun CMD] [--write-only DIR | --from DIR]]`: writes the contact statistics of a
short, mechanics-only DEM run (`coupling.statistics.calibrate`), run by lyodrum's own DEM or by
LIGGGHTS (`coupling.engines.liggghts_run`)."""
from __future__ import annotations

import math
import sys

from coupling.errors import InputError
from coupling.statistics.calibrate import MIN_REVOLUTIONS, calibrate, check_duration, partial_path
from coupling.statistics.file import write_statistics


def run(scene, args) -> int:
    """`lyodrum calibrate`: writes the statistics file (and keeps it in the calibration cache);
    returns 0."""
    from coupling.statistics import cache as calibration_cache
    from coupling.output.tables import check_output_path

    engine = getattr(args, "engine", "lyodrum") or "lyodrum"
    _check_engine_options(args, engine)
    if engine != "lyodrum" and scene.beads.polydisperse:
        raise InputError(scene.path, "beads.diameter", f"calibrate --engine {engine}: the deck "
                         "is written for one bead size; a size distribution is calibrated by "
                         "lyodrum's own DEM (no --engine)")
    if getattr(args, "write_only", None):
        return _write_only(scene, args)
    check_output_path(args.out, "--out")
    if engine == "liggghts":
        stats = _liggghts(scene, args)
    else:
        check_duration(scene, args.duration, getattr(args, "allow_short", False))
        stats = calibrate(scene, args.duration, keep_partial=True)
    p = stats.provenance
    cut = p.get("interrupted")
    path = write_statistics(stats, partial_path(args.out) if cut else args.out)
    if not cut:
        calibration_cache.store(stats, scene, warn=lambda m: print(f"lyodrum calibrate: {m}",
                                                                    file=sys.stderr))
    if p.get("short_window"):
        print(f"lyodrum calibrate: warning: the statistics window is "
              f"{p['window_revolutions']:.2g} drum revolutions (< {MIN_REVOLUTIONS:g}): flagged "
              "short in the file; every estimate on it says so", file=sys.stderr)
    if not p["warmup"]["steady_state_found"]:
        print("lyodrum calibrate: warning: no statistically steady state found; the first half "
              "of the run was discarded (a longer --duration helps)", file=sys.stderr)
    se = stats.sampling_errors
    print(f"lyodrum calibrate: {path}: wall fraction {stats.wall.contact_fraction:.3f} "
          f"(+- {se.get('wall.contact_fraction', math.nan):.3f}), coordination "
          f"{stats.pairs.coordination_number:.2f} (+- "
          f"{se.get('pairs.coordination_number', math.nan):.2f}), "
          f"{stats.wall.episode_s.size} wall episodes; warm-up {stats.warmup_s:.2f} s, "
          f"window {stats.window_s:.2f} s simulated; {p['wall_time_s']:.0f} s wall",
          file=sys.stderr)
    if stats.size_classes is not None:
        _print_classes(stats.size_classes)
    if cut:
        print(f"interrupted at {cut['at_s']:.3g} s of {cut['of_s']:.3g} s simulated: the "
              f"statistics of the window sampled so far are in {path}; {args.out} was not "
              "written (rerun to calibrate the whole duration)", file=sys.stderr)
        return 130
    return 0


def _print_classes(sc) -> None:
    """One stderr line per size class, and the segregation index."""
    for k, c in enumerate(sc.classes):
        lo, hi = f"{c.diameter_lo_m * 1e3:.3g}", f"{c.diameter_hi_m * 1e3:.3g}"
        print(f"lyodrum calibrate:   class {k} ({lo if lo == hi else f'{lo}-{hi}'} mm, "
              f"{c.beads} beads): wall fraction "
              f"{c.wall.contact_fraction:.3f} (+- "
              f"{c.sampling_errors.get('wall.contact_fraction', math.nan):.3f}), coordination "
              f"{c.pairs.coordination_number:.2f}", file=sys.stderr)
    seg = sc.segregation
    if seg.get("index") is not None:
        print(f"lyodrum calibrate: radial segregation index {seg['index']:.3f} (+- "
              f"{seg['index_se'] or math.nan:.3f}; 0 mixed, 1 the core all small beads)",
              file=sys.stderr)


def _check_engine_options(args, engine: str) -> None:
    """The engine options go together: InputError (exit 2) naming the option otherwise."""
    from coupling.errors import InputError

    given = [o for o, a in (("--mpi", "mpi"), ("--mpirun", "mpirun"),
                            ("--write-only", "write_only"), ("--from", "from_dir"))
             if getattr(args, a, None)]
    if engine == "lyodrum" and given:
        raise InputError(given[0], (), "needs --engine liggghts (lyodrum's own DEM runs here, "
                         "on this machine's threads)")
    if getattr(args, "write_only", None) and getattr(args, "from_dir", None):
        raise InputError("--from", (), "either --write-only DIR (write the deck) or --from DIR "
                         "(read a finished run), not both")
    if not getattr(args, "write_only", None) and not args.out:
        raise InputError("--out", (), "required (the statistics file to write)")


def _engine_duration(scene, args) -> float:
    from coupling.statistics.calibrate import MIN_PARTIAL_FRAMES, SAMPLE_S, default_duration
    from coupling.errors import InputError

    check_duration(scene, args.duration, getattr(args, "allow_short", False))
    duration = default_duration(scene) if args.duration is None else float(args.duration)
    if duration < MIN_PARTIAL_FRAMES * SAMPLE_S:
        raise InputError("--duration", (), f"{duration:g} s: a calibration needs at least "
                         f"{MIN_PARTIAL_FRAMES * SAMPLE_S:g} s")
    return duration


def _write_only(scene, args) -> int:
    """--write-only DIR: the deck, its meshes and manifest; the command on stdout."""
    import shlex

    from coupling.engines import liggghts_run

    m = liggghts_run.prepare(scene, args.write_only, _engine_duration(scene, args),
                             args.mpi, args.mpirun)
    print(f"cd {shlex.quote(str(args.write_only))} && {shlex.join(m['command'])}")
    print(f"lyodrum calibrate: deck of {scene.path} written to {args.write_only} ({m['beads']} "
          f"beads, {m['steps']} steps of {m['time_step_s']:.4g} s, {m['frames']} frames; "
          f"~{liggghts_run.expected_wall_s(m) / 60:.0f} min on one core at the anchor's "
          f"speed); then: lyodrum calibrate {scene.path} --engine liggghts --from "
          f"{args.write_only} --out F.stats.json", file=sys.stderr)
    return 0


def _liggghts(scene, args):
    """The statistics of a LIGGGHTS run: --from DIR, or a run in a scratch directory beside
    --out (removed once the statistics are written, kept and named when the run fails)."""
    import shutil
    import tempfile
    from pathlib import Path

    from coupling.engines import liggghts_run
    from coupling.errors import InputError

    if args.from_dir:
        return liggghts_run.statistics_from(args.from_dir, scene)
    duration = _engine_duration(scene, args)
    liggghts_run.check_installed(liggghts_run.command(args.mpi, args.mpirun))
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(prefix=f".{out.name}.liggghts.", dir=out.parent))
    try:
        m = liggghts_run.prepare(scene, work, duration, args.mpi, args.mpirun)
        wall = liggghts_run.run(work, m)
        stats = liggghts_run.statistics_from(work, scene, wall_s=wall)
    except InputError:
        raise  # its one line names the log or dump inside the kept folder
    except BaseException:
        print(f"lyodrum calibrate: the LIGGGHTS run is kept in {work}", file=sys.stderr)
        raise
    shutil.rmtree(work, ignore_errors=True)
    return stats
