"""Flow statistics of dem/observers.py on synthetic beds of known geometry."""
import numpy as np
import pytest

from dem.observers import repose_angle_deg

R = 2.5e-3


def tilted_bed(theta_deg, seed=0, n=3000, R_drum=0.06):
    """Points filling the part of the drum below a line through the centre-ish at angle theta."""
    rng = np.random.default_rng(seed)
    x = rng.uniform(-R_drum, R_drum, 6 * n)
    y = rng.uniform(-R_drum, R_drum, 6 * n)
    surface = np.tan(np.radians(theta_deg)) * x - 0.03
    keep = (x**2 + y**2 < (R_drum - R) ** 2) & (y < surface)
    return x[keep][:n], y[keep][:n]


@pytest.mark.parametrize("theta", [0.0, 15.0, 24.8, 35.0])
def test_repose_angle_of_synthetic_tilted_bed(theta):
    x, y = tilted_bed(theta)
    assert repose_angle_deg(x, y, R) == pytest.approx(theta, abs=1.0)


def test_repose_angle_sign_free_and_nan_when_too_few_columns():
    x, y = tilted_bed(20.0, seed=2)
    # the mirrored bed (surface falling the other way) has the same angle (bins shift: 1 deg)
    assert repose_angle_deg(-x, y, R) == pytest.approx(20.0, abs=1.5)
    assert np.isnan(repose_angle_deg(np.array([0.0, 1e-3, 2e-3]), np.zeros(3), R))


def s_shaped_bed(seed, n_cols=34):
    """Columns of 6 beads under a surface that steepens from 22 deg to 45 deg towards +x, as
    a rolling bed's does towards the rising wall (benchmarks/README.md, "Why did the repose angle read lower
    than LIGGGHTS'?": the measured profile)."""
    rng = np.random.default_rng(seed)
    xs, ys = [], []
    for k in range(n_cols):
        x = -0.025 + (k + rng.random()) * 0.0024
        top = 0.4 * x + 10.0 * max(x - 0.02, 0.0) ** 2
        for m in range(6):
            xs.append(x + 1e-4 * rng.standard_normal())
            ys.append(top - m * 2 * R)
    return np.array(xs), np.array(ys)


def test_repose_angle_of_a_curved_surface_is_mirror_free():
    # A drum turning the other way is the mirror image x -> -x of the same bed. With columns
    # laid from the low-x end (the anchor's script) the two differed by 0.4-2.7 deg here.
    for seed in range(5):
        x, y = s_shaped_bed(seed)
        assert repose_angle_deg(x, y, R) == pytest.approx(repose_angle_deg(-x, y, R), abs=1e-9)


class CountingSim:
    """A stand-in simulation: a counter advanced in whole steps, recording every advance."""

    def __init__(self, dt=0.1):
        self.dt, self.step, self.calls = dt, 0, []

    @property
    def time(self):
        return self.step * self.dt

    def advance(self, n):
        self.calls.append(n)
        self.step += n


class Recorder:
    def __init__(self, name, period, log, start=0.0):
        from dem.observers import Observer
        self.o = type("O", (Observer,), {"observe": lambda s, sim: log.append((name, sim.step))})(
            period, start)


def test_run_observed_triggers_and_resume_partition():
    from dem.observers import run_observed
    log = []
    a, b = Recorder("a", 0.5, log).o, Recorder("b", 0.3, log, start=1.0).o
    sim = CountingSim()
    assert run_observed(sim, 20, [a, b], chunk_steps=4)
    assert [s for n, s in log if n == "a"] == [0, 5, 10, 15, 20]
    assert [s for n, s in log if n == "b"] == [10, 13, 16, 19]
    full_calls = sim.calls
    # stop after 9 steps (a should_stop flag), then resume with restored counters
    log2 = []
    a2, b2 = Recorder("a", 0.5, log2).o, Recorder("b", 0.3, log2, start=1.0).o
    sim2 = CountingSim()
    assert not run_observed(sim2, 20, [a2, b2], chunk_steps=4, should_stop=lambda: sim2.step >= 9)
    state = {"a": a2.get_state(), "b": b2.get_state(), "step": sim2.step}
    a3, b3 = Recorder("a", 0.5, log2).o, Recorder("b", 0.3, log2, start=1.0).o
    a3.set_state(state["a"]), b3.set_state(state["b"])
    sim3 = CountingSim()
    sim3.step = state["step"]
    assert run_observed(sim3, 20, [a3, b3], chunk_steps=4)
    assert log2 == log
    # from the first trigger step after the stop the advances are those of the full run
    assert sim3.calls[1:] == full_calls[-len(sim3.calls) + 1:]


def test_wall_angle_is_positive_on_the_rising_side():
    from dem.observers import wall_angle_deg
    # counter-clockwise drum: the wall moves up on the +x side
    np.testing.assert_allclose(wall_angle_deg(np.array([0.0, 1.0, -1.0]), np.array([-1.0, 0.0, 0.0]),
                                              0.6), [0.0, 90.0, -90.0])
    np.testing.assert_allclose(wall_angle_deg(np.array([1.0]), np.array([0.0]), -0.6), [-90.0])


def test_observer_with_max_count_stops_observing():
    from dem.observers import run_observed
    log = []
    a = Recorder("a", 0.2, log).o
    a.max_count = 3
    sim = CountingSim()
    run_observed(sim, 30, [a], chunk_steps=7)
    assert [s for _, s in log] == [0, 2, 4] and sim.step == 30


def test_centroid_angle_of_a_tilted_segment():
    from dem.observers import centroid_angle_deg
    x, y = tilted_bed(0.0, n=100000)  # all points below the flat surface: centroid noise ~0.2 deg
    assert centroid_angle_deg(x, y) == pytest.approx(0.0, abs=0.6)
    # rotate the flat bed by 25 deg about the drum axis: the centroid turns with it
    c, s = np.cos(np.radians(25)), np.sin(np.radians(25))
    assert centroid_angle_deg(c * x - s * y, s * x + c * y) == pytest.approx(25.0, abs=0.6)
