"""The DEM seeds of one S side by side, one process and one numba thread per core.

Why: on the 2-core machine two seeds of the paper scene side by side took 154 s against 257 s
one after the other on two threads each (x1.67): the threads of one run give the paper bed only
~1.2x (benchmarks/dem_threads.py, docs/commands.md "Large beds: spatial order and threads").
Each worker runs on one numba thread (`numba.set_num_threads(1)`), so that no worker's threads
wait on another's. A worker ignores SIGINT: Ctrl-C (or SIGTERM) reaches the parent, which sets
a shared stop event: a worker's run sees it between two chunks, saves its checkpoint when it
keeps one and returns; the parent then kills the workers (at once after a second Ctrl-C, at the
latest after `STOP_GRACE_S`). The seeds finished by then are stored already. (A signal sent to
the workers would do for a busy one, but it also ends the idle ones, and a worker's death
breaks the pool, which then kills the busy ones before they have saved.)
"""
from __future__ import annotations

import os
import signal

#: this worker's index among the pool's (None outside a pool): the line of its progress bar
_SLOT = None

#: how long a stopped worker may take to finish its chunk and save its checkpoint
STOP_GRACE_S = 60.0


def _init_worker(stop, slots, bar_lock) -> None:
    global _SLOT
    import numba
    from tqdm import tqdm

    with slots.get_lock():
        _SLOT, slots.value = slots.value, slots.value + 1
    tqdm.set_lock(bar_lock)  # the workers' bars share one lock and keep to their own lines

    # at run time, not through NUMBA_NUM_THREADS: a worker may have loaded numba already (spawn
    # imports the parent's main module), and numba refuses a changed variable at its next compile
    numba.set_num_threads(1)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    from coupling import interrupts

    interrupts.stop_when(stop.is_set)


def worker_slot() -> int | None:
    """This process's index among the pool's workers (0, 1, ...), None outside a pool."""
    return _SLOT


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
              log=None, checkpoint_of=None) -> dict:
    """{seed: run(scene, seed, max_process, every=every)} for `seeds` (`run` a module-level
    function, e.g. `coupling.studies.validate.thermal_dem`, so that workers can import it);
    `on_done(seed, result)` as each finishes (the caller stores it); with `checkpoint_of`, each
    run also gets ``checkpoint=checkpoint_of(seed)``. Side by side when there are two seeds or
    more and two cores or more; else one after the other in this process."""
    workers = min(len(seeds), cores())
    runs = {}

    def kw(seed) -> dict:
        return {"every": every} | ({} if checkpoint_of is None
                                   else {"checkpoint": checkpoint_of(seed)})

    if workers < 2:
        for seed in seeds:
            runs[seed] = run(scene, seed, max_process, **kw(seed))
            on_done(seed, runs[seed])
        return runs
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    if log:
        log(f"validate: DEM seeds {', '.join(map(str, seeds))} side by side on {workers} "
            "cores, one numba thread each")
    context = multiprocessing.get_context("spawn")
    stop = context.Event()
    pool = ProcessPoolExecutor(max_workers=workers, initializer=_init_worker,
                               initargs=(stop, context.Value("i", 0), context.RLock()),
                               mp_context=context)
    futures = {}
    try:
        futures = {pool.submit(run, scene, seed, max_process, **kw(seed)): seed
                   for seed in seeds}
        for f in as_completed(futures):
            seed = futures[f]
            runs[seed] = f.result()  # a worker's InputError (exit 2) is raised here
            on_done(seed, runs[seed])
    except BaseException:
        _stop(stop, futures, pool)
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown()
    return runs


def _stop(stop, futures, pool) -> None:
    """Set the workers' stop event; wait until the seeds under way have returned (stopped
    between chunks, checkpoint saved) or `STOP_GRACE_S` has passed, or a second Ctrl-C; then
    let the idle workers exit (a killed one leaves its semaphores, e.g. tqdm's lock, to the
    resource tracker's "leaked semaphore" warning) and kill any still running."""
    from concurrent.futures import wait

    processes = list(getattr(pool, "_processes", {}).values())
    try:
        for f in futures:
            f.cancel()  # the seeds not started yet
        stop.set()
        _, running = wait([f for f in futures if not f.done()], timeout=STOP_GRACE_S)
        if not running:
            pool.shutdown(wait=True)
    finally:
        for p in processes:
            if p.is_alive():
                p.kill()
