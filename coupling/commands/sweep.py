"""`lyodrum sweep SCENE --set KEY=V1,V2,... --out F`: a design-space sweep on Dask.

The grid and the table are `coupling.studies.sweep`'s; this module runs the points on Dask
distributed: an in-process `LocalCluster` (``--workers N`` processes, default 2, one thread
each, no dashboard, ``NUMBA_NUM_THREADS=1``) or the cluster of ``--scheduler ADDR``. Numba
kernels are cached on disk (``cache=True`` in their modules), so each worker process compiles
or loads them once, at its first point, not per task.

``--calibrate``: a point whose mechanics differ from its statistics file's
(`coupling.statistics.file.check_mechanics`) runs on a calibration of its own mechanics, made
once per distinct mechanics by a Dask task and cached in ``F.calibration/`` next to the output
(a later sweep reuses the files) and in the calibration cache (`coupling.statistics.cache`),
which also serves points of mechanics calibrated before by `lyodrum calibrate`. Each calibration runs `lyodrum calibrate`'s default duration,
or ``args.calibrate_duration`` when the parser provides ``--calibrate-duration``. The workers
write the files, so a remote cluster needs the output's directory on a shared file system
(as it needs the scene and its statistics file).

Exit status: 0 when the sweep ran (failed points included), 2 for input that spoils every
point (also a scheduler that cannot be reached), 130 after Ctrl-C (with the finished points
written).
"""
from __future__ import annotations

import contextlib
import functools
import logging
import os
import signal
import sys
import time
from pathlib import Path

from coupling.studies import sweep as sw
from coupling.errors import InputError
from coupling.scene.settings import Scene

DEFAULT_WORKERS = 2
CONNECT_TIMEOUT_S = 10.0
WORKER_ENV = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
              "OPENBLAS_NUM_THREADS": "1"}


def _check_args(args, axes) -> None:
    from coupling.output.tables import check_output_path

    check_output_path(args.out, "--out", table=True)
    if args.plot:
        from coupling.output.figures import check_figure_path

        check_figure_path(args.plot, "--plot")
        if len(plot_keys(axes)) not in (1, 2):
            raise InputError("--plot", (), "draws the drying end over one or two swept keys with "
                             f"several values; this sweep has {len(plot_keys(axes))}")
    most = max(64, 4 * (os.cpu_count() or 1))
    if args.workers and args.workers > most:  # each is a process with its own interpreter
        raise InputError("--workers", (), f"{args.workers} local worker processes on a machine "
                         f"of {os.cpu_count()} CPUs: at most {most} (a larger cluster: --scheduler)")
    if args.scheduler and args.workers:
        print("lyodrum sweep: note: --workers sets the size of the local cluster; with "
              "--scheduler the cluster's own workers run the points", file=sys.stderr)


def plot_keys(axes) -> list[str]:
    """The keys a plot runs over: those with more than one value (else the first key)."""
    return [k for k, v in axes if len(v) > 1] or [k for k, _ in axes][:1]


def calibration_duration(args) -> float | None:
    """Simulated seconds of each calibration: ``--calibrate-duration`` when the parser has it,
    else calibrate's default (`coupling.statistics.calibrate.default_duration`)."""
    value = getattr(args, "calibrate_duration", None)
    if isinstance(value, str):
        from coupling.scene.load import parse_duration

        value = parse_duration(value, "--calibrate-duration")
    return value


def needs_calibration(point_scene, read=None) -> bool:
    """A point on the statistics model whose statistics file is missing or of other mechanics.

    ``read(path)`` reads a statistics file (default `read_statistics`; the planner caches it).
    """
    from coupling.statistics.file import check_mechanics, read_statistics

    if point_scene.reduced.contacts.model != "statistics":
        return False
    path = point_scene.reduced.statistics
    if path is None or not Path(path).is_file():
        return True
    try:
        return bool(check_mechanics((read or read_statistics)(path), point_scene))
    except InputError:  # an unreadable statistics file: calibrate afresh
        return True


def plan_calibrations(scene_path: Path, axes, duration):
    """For ``--calibrate``: load every point (cheap) and find the distinct mechanics to calibrate.

    Returns ``({grid index: calibration key}, {calibration key: overrides of a first point},
    {grid index: load error})``.
    """
    from coupling.scene.load import load
    from coupling.statistics.file import mechanics_of, read_statistics

    read = functools.lru_cache(maxsize=None)(read_statistics)  # one read per file, not per point
    by_point, first, errors = {}, {}, {}
    for i, values in enumerate(sw.grid(axes)):
        try:
            point_scene = load(scene_path, [f"{k}={v}" for k, v in values])
        except InputError as exc:
            errors[i] = str(exc)
            continue
        if needs_calibration(point_scene, read):
            key = sw.calibration_key(mechanics_of(point_scene), duration)
            by_point[i] = key
            first.setdefault(key, [f"{k}={v}" for k, v in values])
    return by_point, first, errors


def _client(args):
    """(client, cluster or None, description)."""
    from distributed import Client, LocalCluster

    if args.scheduler:
        try:
            client = Client(args.scheduler, timeout=CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError, ValueError) as exc:
            raise InputError("--scheduler", (), f"cannot connect to {args.scheduler}: "
                             f"{' '.join(str(exc).split()) or type(exc).__name__}") from None
        return client, None, args.scheduler
    n = args.workers or DEFAULT_WORKERS
    # Ctrl-C in a terminal reaches the whole process group: the worker processes are spawned
    # with SIGINT ignored (inherited; Python keeps an ignored SIGINT), so that only this process
    # handles it — writes the table, closes the cluster — and no worker prints a traceback.
    with _sigint_ignored():
        # loopback only; no dashboard (the scheduler's HTTP server, which starts regardless for
        # its health routes, gets a free port instead of 8787); the cluster's own logs are
        # silenced (a point's failure is in its row; closing races log spurious errors)
        cluster = LocalCluster(
            n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
            dashboard_address=None, silence_logs=logging.CRITICAL, env=WORKER_ENV,
            scheduler_kwargs={"dashboard": False, "dashboard_address": "127.0.0.1:0"})
    return Client(cluster), cluster, f"local cluster of {n} worker processes"


@contextlib.contextmanager
def _sigint_ignored():
    try:
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:  # not the main thread: leave signals alone
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _progress(total: int, initial: int, desc: str = "sweep"):
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, unit="point", desc=desc, file=sys.stderr,
                leave=False, dynamic_ncols=True)


def run(scene: Scene, args) -> int:
    """`lyodrum sweep`: returns 0 (also with failed points) or 130 after Ctrl-C."""
    from coupling.scene.load import sweep_axes

    t0 = time.perf_counter()
    axes = sweep_axes(args.scene, args.set)
    _check_args(args, axes)
    scene_path = Path(args.scene).resolve()
    scene_text = scene_path.read_text(encoding="utf-8")
    duration = calibration_duration(args)
    _mechanical_keys_warning(axes, args)
    cal_of, cal_first, load_errors = ({}, {}, {})
    if args.calibrate:
        cal_of, cal_first, load_errors = plan_calibrations(scene_path, axes, duration)
    points = sw.plan(scene, axes, cal_of)
    table = sw.SweepTable(args.out, [k for k, _ in axes], points, metadata={
        "scene": str(args.scene), "scene_digest": scene.digest, "model": "reduced",
        "axes": [[k, list(v)] for k, v in axes]})
    skipped = table.load_previous()
    if table.dropped:
        what = "an unreadable table" if table.dropped < 0 else f"{table.dropped} rows of another sweep"
        print(f"lyodrum sweep: {args.out} held {what}; they are replaced", file=sys.stderr)
    todo = [p for p in points if not table.done(p)]
    for p in todo:  # points that cannot even load (found while planning calibrations)
        if p.index in load_errors:
            table.add(p, sw.failed_row(p.values, load_errors[p.index]))
    todo = [p for p in todo if not table.done(p)]
    cal_dir = Path(str(args.out) + ".calibration")
    interrupted, where, calibrations = run_grid(args, len(points), todo, table, scene_text,
                                                scene_path, cal_first, cal_dir, duration)
    counts, computed = table.counts(), table.added
    summary = {"points": len(points), "ok": counts["ok"], "failed": counts["failed"],
               "computed": computed, "skipped": skipped, "calibrations": calibrations,
               "out": str(args.out), "cluster": where, "keys": [k for k, _ in axes],
               "wall_time_s": time.perf_counter() - t0, "interrupted": interrupted}
    if args.plot and not interrupted:
        from coupling.output.plots.sweep import plot_sweep

        plot_sweep(args.plot, table.frame(), plot_keys(axes), title=f"{scene.name}: sweep")
        summary["plot"] = str(args.plot)
    print(f"lyodrum sweep: {summary['points']} points ({counts['ok']} ok, {counts['failed']} "
          f"failed; {computed} computed, {skipped} kept from {args.out}) on {where}, "
          f"{summary['wall_time_s']:.1f} s -> {args.out}", file=sys.stderr)
    return finish(summary, args, interrupted)


def finish(summary: dict, args, interrupted: bool) -> int:
    """Print the `--json` object and, after Ctrl-C, how to resume; the exit status."""
    if args.json:
        from coupling.output.tables import json_text

        print(json_text(summary, indent=1))
    if interrupted:
        print("interrupted: the table holds the points finished so far; the same command "
              "resumes", file=sys.stderr)
        return 130
    return 0


def run_grid(args, n_points: int, todo, table, scene_text, scene_path, cal_first, cal_dir,
             duration, extra=(), desc: str = "sweep"):
    """Run the points `todo` on the cluster of `args` into `table`, with a progress bar; the
    table is flushed and the cluster closed whatever happens. Returns (interrupted, where the
    points ran, {"run": calibrations run, "cached": reused})."""
    interrupted, where = False, "none needed (every point kept)"
    calibrations = {"run": 0, "cached": 0}
    client = cluster = None
    if todo:  # a scheduler that cannot be reached spoils every point: exit 2, nothing written
        client, cluster, where = _client(args)
    bar = _progress(n_points, n_points - len(todo), desc)
    try:
        if todo:
            calibrations = _run_points(client, todo, table, bar, scene_text, scene_path,
                                       cal_first, cal_dir, duration, extra)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        bar.close()
        try:
            table.flush()
        finally:
            if client is not None:
                _close(client, cluster)
    return interrupted, where, calibrations


def _run_points(client, todo, table, bar, scene_text, scene_path, cal_first, cal_dir, duration,
                extra=()):
    """Submit the calibrations and points, collect rows as they complete; `extra` are
    overrides every point takes that are not columns (`lyodrum design`'s --set).

    Returns ``{"run": calibrations run, "cached": calibrations reused}``.
    """
    from distributed import as_completed

    cal_futures, cached = {}, 0
    needed = {p.calibration for p in todo if p.calibration}
    if needed:
        cal_dir.mkdir(parents=True, exist_ok=True)
    for key in sorted(needed):
        file = cal_dir / f"{key}.stats.json"
        if file.is_file():  # calibrated by an earlier sweep: equal mechanics, equal duration
            cal_futures[key] = {"status": sw.STATUS_OK, "file": str(file), "cached": True}
            cached += 1
            continue
        hit = _user_cached(scene_path, cal_first[key], duration)
        if hit is not None:  # `lyodrum calibrate` or another sweep made it (calibration_cache)
            cal_futures[key] = {"status": sw.STATUS_OK, "file": str(hit), "cached": True}
            cached += 1
            continue
        cal_futures[key] = client.submit(
            sw.calibrate_point, scene_text, str(scene_path), cal_first[key], str(file), duration,
            key=f"lyodrum-calibrate-{key}", pure=False)
    futures = {}
    for p in todo:
        f = client.submit(sw.run_point, scene_text, str(scene_path), p.values, tuple(extra),
                          cal_futures.get(p.calibration), key=f"lyodrum-point-{p.id}-{p.index}",
                          pure=False)
        futures[f] = p
    for f in as_completed(list(futures)):
        p = futures[f]
        try:
            row = f.result()
        except Exception as exc:  # the task itself was lost (a worker died, ...)
            row = sw.failed_row(p.values, sw.LOST + sw.short_error(exc))
        table.add(p, row)
        table.maybe_write()
        bar.update(1)
    return {"run": len(cal_futures) - cached, "cached": cached}


def _user_cached(scene_path, overrides, duration):
    """The calibration cache's file for a point's mechanics at least as long as this sweep's
    calibrations would be, or None."""
    from coupling.statistics import cache as calibration_cache
    from coupling.statistics.calibrate import default_duration
    from coupling.scene.load import load

    try:
        point_scene = load(scene_path, overrides)
    except InputError:
        return None
    need = default_duration(point_scene) if duration is None else float(duration)
    hit = calibration_cache.lookup(point_scene, need)
    return None if hit is None else hit[0]


def _mechanical_keys_warning(axes, args) -> None:
    from coupling.statistics.file import MECHANICS_KEYS

    keys = [k for k, v in axes if k in MECHANICS_KEYS and len(v) > 1]
    if keys and not args.calibrate:
        print(f"lyodrum sweep: note: {', '.join(keys)} change the contact mechanics: a point "
              "with no calibration of its mechanics (the scene's file, the calibration cache) "
              "fails; --calibrate makes one per distinct mechanics", file=sys.stderr)


def _close(client, cluster) -> None:
    try:
        client.close()
    finally:
        if cluster is not None:
            cluster.close()
