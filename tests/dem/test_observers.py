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


def _random_frames(n_frames=23, n=12, seed=5):
    """Synthetic frames for the samplers: beads in the drum, wall forces, touching pairs."""
    from types import SimpleNamespace

    rng = np.random.default_rng(seed)
    R, R_drum, L = 0.0025, 0.03, 0.02
    frames = []
    for _ in range(n_frames):
        r = (R_drum - R) * np.sqrt(rng.uniform(0.0, 1.0, n))
        phi = rng.uniform(0.0, 2.0 * np.pi, n)
        x = np.column_stack([r * np.cos(phi), r * np.sin(phi), rng.uniform(-L / 2 + R, L / 2 - R, n)])
        wall_F = np.where(rng.uniform(size=(n, 2)) < 0.3, rng.uniform(0.0, 1e-3, (n, 2)), 0.0)
        i = rng.integers(0, n - 1, 8)
        j = i + 1 + rng.integers(0, 3, 8) % (n - 1 - i)
        key = np.unique(i * n + j)
        frames.append(SimpleNamespace(
            beads=SimpleNamespace(x=x, v=rng.normal(0.0, 0.05, (n, 3)), mass=np.full(n, 6e-5),
                                  radius=np.full(n, R)),
            contacts=SimpleNamespace(wall_F_n=wall_F, pair_i=key // n, pair_j=key % n,
                                     pair_F_n=np.where(rng.uniform(size=key.size) < 0.7,
                                                       rng.uniform(0.0, 1e-3, key.size), 0.0)),
            params=SimpleNamespace(drum_radius=R_drum, drum_length=L), time=0.0))
    return frames


def _sampled(make, frames, block_frames, monkeypatch, resume_at=None):
    """The samples of `frames` with the samplers merging every `block_frames` frames; with
    `resume_at`, the samplers are rebuilt from their state after that many frames."""
    import dem.observers as observers

    monkeypatch.setattr(observers, "BLOCK_FRAMES", block_frames)
    s = make()
    for k, f in enumerate(frames):
        if k == resume_at:
            state, s = s.get_state(), make()
            s.set_state(state)
        s(f)
    return s.samples(release=True)


@pytest.mark.parametrize("kind", ["contacts", "paths"])
def test_samples_merged_into_blocks_are_the_per_frame_ones_and_resume(monkeypatch, kind):
    """Merging a sampler's per-frame arrays into blocks (its memory) changes no sample, a
    checkpoint taken between merges resumes into the same samples, and release empties it."""
    from dem.observers import ContactSampler, PathSampler

    make = {"contacts": lambda: ContactSampler(0.02),
            "paths": lambda: PathSampler(0.02, 5e-4, moduli=(1.5e10, 1.5e7, 1.5e10, 1.5e7))}[kind]
    frames = _random_frames()
    plain = _sampled(make, frames, 10**9, monkeypatch)
    for block, resume_at in ((5, None), (5, 12), (7, 7), (1, None)):
        merged = _sampled(make, frames, block, monkeypatch, resume_at)
        for name in plain.__dataclass_fields__:
            a, b = getattr(plain, name), getattr(merged, name)
            if isinstance(a, np.ndarray):
                assert a.dtype == b.dtype and np.array_equal(a, b), (name, block, resume_at)
            elif isinstance(a, tuple):
                assert all(np.array_equal(x, y) and x.dtype == y.dtype for x, y in zip(a, b))
            else:
                assert a == b, name
    assert plain.n_frames == len(frames)
    s = make()
    for f in frames:
        s(f)
    s.samples(release=True)
    with pytest.raises(ValueError):
        s.samples()
