"""The DEM seeds of one S side by side, one process and one numba thread per core.

Why: on the 2-core machine two seeds of the paper scene side by side took 154 s against 257 s
one after the other on two threads each (x1.67): the threads of one run give the paper bed only
~1.2x (benchmarks/dem_threads.py, docs/commands.md "Large beds: spatial order and threads").
Each worker runs on one numba thread (`numba.set_num_threads(1)`), so that no worker's threads
wait on another's. A worker ignores SIGINT: Ctrl-C reaches the parent, which stops the workers;
the seeds finished by then are stored already.
"""
from __future__ import annotations

import os
import signal


def _init_worker() -> None:
    import numba

    # at run time, not through NUMBA_NUM_THREADS: a worker may have loaded numba already (spawn
    # imports the parent's main module), and numba refuses a changed variable at its next compile
    numba.set_num_threads(1)
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def rounds(n_seeds: int) -> int:
    """How many seeds' run times `n_seeds` seeds of one S take here, as `run_seeds` runs them:
    one per core side by side (seeds of one S run about equally long, and single-threaded DEM
    processes on separate cores barely slow each other: two paper-scene seeds side by side took
    154 s against 257 s one after the other, benchmarks/results/dem_threads_seeds.json)."""
    workers = min(n_seeds, cores())
    return n_seeds if workers < 2 else -(-n_seeds // workers)


def run_seeds(run, scene, seeds: list[int], max_process: float, every, on_done,
              log=None) -> dict:
    """{seed: run(scene, seed, max_process, every=every)} for `seeds` (`run` a module-level
    function, e.g. `coupling.studies.validate.thermal_dem`, so that workers can import it);
    `on_done(seed, result)` as each finishes (the caller stores it). Side by side when there are
    two seeds or more and two cores or more; else one after the other in this process."""
    workers = min(len(seeds), cores())
    runs = {}
    if workers < 2:
        for seed in seeds:
            runs[seed] = run(scene, seed, max_process, every=every)
            on_done(seed, runs[seed])
        return runs
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    if log:
        log(f"validate: DEM seeds {', '.join(map(str, seeds))} side by side on {workers} "
            "cores, one numba thread each")
    pool = ProcessPoolExecutor(max_workers=workers, initializer=_init_worker,
                               mp_context=multiprocessing.get_context("spawn"))
    try:
        futures = {pool.submit(run, scene, seed, max_process, every=every): seed
                   for seed in seeds}
        for f in as_completed(futures):
            seed = futures[f]
            runs[seed] = f.result()  # a worker's InputError (exit 2) is raised here
            on_done(seed, runs[seed])
    except BaseException:
        for p in list(getattr(pool, "_processes", {}).values()):
            p.kill()
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown()
    return runs
