"""The choice between the serial and the threaded DEM step as a run goes (dem.threads)."""
import numpy as np
import pytest

from dem import threads
from dem.threads import MIN_TIMED_STEPS, PROBE_STEPS, REPROBE_WALL_S, StepChooser


def drive(chooser, cost, n_chunks, chunk=2000):
    """Run `n_chunks` chunks whose wall time per step is `cost[threaded]` (a callable of the
    chunk number, or a number); returns the modes used, chunk by chunk."""
    used = []
    for k in range(n_chunks):
        mode = chooser.mode()
        n = min(chunk, chooser.chunk_limit() or chunk)
        c = cost[mode](k) if callable(cost[mode]) else cost[mode]
        chooser.record(mode, n, n * c)
        used.append((mode, n))
    return used


@pytest.fixture(autouse=True)
def _fresh_memory(monkeypatch):
    monkeypatch.setattr(threads, "_MEASURED", {})


def test_threads_that_pay_are_kept():
    c = StepChooser()
    used = drive(c, {True: 50e-6, False: 85e-6}, 40)
    assert c.current is True and c.switches == 0
    # each kernel's first call alone (one step), then the comparison: the step in use, then
    # the other, back to back in short chunks; then long chunks of the faster
    assert used[:4] == [(True, 1), (False, 1), (True, PROBE_STEPS), (False, PROBE_STEPS)]
    assert used[4:] == [(True, 2000)] * 36
    assert c.cost[True] == pytest.approx(50e-6) and c.cost[False] == pytest.approx(85e-6)


def test_threads_that_wait_on_a_busy_machine_are_dropped_and_retried():
    """190x slower threads (two 2-thread processes on 2 cores, benchmarks/dem_threads.py): the
    serial step takes over at the first comparison, the threads are tried again now and then
    at a bounded cost, and when the machine is free again they come back."""
    busy_until = 600  # chunks: ~100 s of serial wall time
    c = StepChooser()
    used = drive(c, {True: lambda k: 15e-3 if k < busy_until else 50e-6, False: 85e-6}, 1200)
    assert used[4] == (False, 2000)  # serial from the first long chunk on
    busy = used[4:busy_until]
    trials = [n for m, n in busy if m]
    assert trials and all(n == PROBE_STEPS for n in trials)
    wall_trials = sum(n * 15e-3 for n in trials)
    wall_serial = sum(n * 85e-6 for m, n in busy if not m)
    assert wall_trials <= 0.06 * (wall_serial + wall_trials)
    assert c.current is True and used[-1] == (True, 2000) and c.switches == 2


def test_a_slow_step_is_tried_less_often():
    c = StepChooser()
    drive(c, {True: 15e-3, False: 85e-6}, 6)
    assert c.current is False
    # a trial costs PROBE_STEPS x 15 ms = 3 s: the next one waits 20x that, not REPROBE_WALL_S
    assert c._wait == pytest.approx(threads.PROBE_SHARE * PROBE_STEPS * 15e-3)
    assert c._wait > REPROBE_WALL_S


def test_a_chunk_cut_short_does_not_count_in_a_comparison():
    c = StepChooser()
    drive(c, {True: 50e-6, False: 85e-6}, 2)  # the two warm-ups
    c.record(True, MIN_TIMED_STEPS - 1, 1.0)  # cut by a callback: 52 ms per step
    assert np.isnan(c.cost[True]) and c.mode() is True and c.chunk_limit() == PROBE_STEPS
    c.record(True, PROBE_STEPS, PROBE_STEPS * 50e-6)
    assert c.cost[True] == pytest.approx(50e-6) and c.mode() is False


def test_a_new_simulation_starts_from_what_this_process_chose():
    a = StepChooser(key="k")
    drive(a, {True: 15e-3, False: 85e-6}, 6)
    b = StepChooser(key="k")
    # serial first, no warm-ups (the kernels are loaded), and still a comparison on its own bed
    assert b.mode() is False and b.chunk_limit() == PROBE_STEPS
    used = drive(b, {True: 50e-6, False: 85e-6}, 4)
    assert used == [(False, PROBE_STEPS), (True, PROBE_STEPS), (True, 2000), (True, 2000)]


def test_the_chosen_step_gives_the_serial_bits(monkeypatch):
    """A 500-bead bed with threads allowed (parallel=None, 2 threads): trial chunks of both
    steps, then the faster; the run is the serial run bit for bit whichever was used."""
    import numba

    from dem.effects import Effects
    from dem.fill import place, random_positions
    from dem.params import MechParams
    from dem.simulate import PARALLEL_MIN_BEADS, Simulation

    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("one core")
    p = MechParams(bead_radius=2.5e-3, dry_mass=63.5e-6, water_content=0.33,
                   youngs_modulus=25e9, stiffness_scaling=1e-3, drum_speed=0.0)
    x = random_positions(p, PARALLEL_MIN_BEADS, 5)
    serial = Simulation(p, Effects(), place(p, x), parallel=False)
    serial.advance(1500)
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(2)
        auto = Simulation(p, Effects(), place(p, x))
        assert auto._chooser is not None
        auto.advance(1500)
    finally:
        numba.set_num_threads(before)
    s = auto._chooser.summary()
    assert np.isfinite(s["us_per_step_serial"]) and np.isfinite(s["us_per_step_threaded"])
    for name in ("x", "v", "omega"):
        assert np.array_equal(getattr(serial, name), getattr(auto, name)), name
    for name in ("pair_F_n", "pair_delta", "wall_F_n", "wall_delta"):
        assert np.array_equal(getattr(serial.contacts, name), getattr(auto.contacts, name)), name
