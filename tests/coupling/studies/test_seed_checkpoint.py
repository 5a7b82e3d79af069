"""Checkpoints of an unfinished DEM run of a ladder (coupling.studies.seed_checkpoint): a run
stopped by a signal and continued from its checkpoint is the uninterrupted run, bit for bit."""
import signal

import pandas as pd
import pytest

from coupling import interrupts
from coupling.errors import InputError
from coupling.studies import dem_store, seed_checkpoint
from coupling.studies import validate as v
from dem.checkpoint import checkpoint_path, read_checkpoint
from tests.common import small_scene

SEED, CAP = 12, 1e6  # the bed is dry at ~6.7e5 s of process time


@pytest.fixture
def frequent(monkeypatch):
    """A checkpoint every 400 steps of the 40-bead bed, so that the run holds several."""
    monkeypatch.setattr(seed_checkpoint, "CHECKPOINT_PARTICLE_STEPS", 40 * 400)


def stop_after(monkeypatch, chunks: int):
    """The thermal run of `thermal_dem` gets SIGTERM (as from a batch scheduler) after `chunks`
    chunks; the warm-up is left alone."""
    real = v.run_contained

    def run_contained(scene, sim, end_step, observers, *, on_chunk=None, **kw):
        seen = [0]

        def chunk(s):
            seen[0] += 1
            if observers and seen[0] == chunks:
                interrupts._handle(signal.SIGTERM, None)  # inside the deferred block: a flag
        return real(scene, sim, end_step, observers, on_chunk=chunk, **kw)

    monkeypatch.setattr(v, "run_contained", run_contained)


def test_an_interrupted_run_continues_bit_for_bit(tmp_path, monkeypatch, frequent, capsys):
    whole = v.thermal_dem(small_scene(), SEED, CAP, progress=False, checkpoint=tmp_path / "a")
    assert whole.summary["drying_end_s"] is not None  # it ran until every bead was dry
    # periodic checkpoints were written on the way (the last one of the finished run remains
    # until the store takes the run)
    last = read_checkpoint(checkpoint_path(tmp_path / "a"))
    assert last["observers"]["checkpoint"]["count"] >= 3

    with monkeypatch.context() as m:
        stop_after(m, 150)
        with pytest.raises(KeyboardInterrupt):
            v.thermal_dem(small_scene(), SEED, CAP, progress=False, checkpoint=tmp_path / "b")
    interrupts.reset()
    stopped = read_checkpoint(checkpoint_path(tmp_path / "b"))
    assert 0 < stopped["step"] < last["step"]
    assert stopped["step"] % seed_checkpoint.period_steps(40) != 0  # saved at the signal
    capsys.readouterr()
    rest = v.thermal_dem(small_scene(), SEED, CAP, progress=False, checkpoint=tmp_path / "b")
    assert "continuing from" in capsys.readouterr().err
    pd.testing.assert_frame_equal(rest.beads, whole.beads, check_exact=True)
    pd.testing.assert_frame_equal(rest.ts, whole.ts, check_exact=True)
    for key in ("drying_end_s", "primary_drying_end_s", "wall_heat_J", "energy_closure"):
        assert rest.summary[key] == whole.summary[key], key
    assert rest.wall_time_s > 0 and rest.particle_steps_per_s > 0


def test_a_checkpoint_of_other_settings_is_exit_2_naming_them(tmp_path, monkeypatch, frequent):
    with monkeypatch.context() as m:
        stop_after(m, 40)
        with pytest.raises(KeyboardInterrupt):
            v.thermal_dem(small_scene(), SEED, CAP, progress=False, checkpoint=tmp_path)
    interrupts.reset()
    with pytest.raises(InputError) as err:
        v.thermal_dem(small_scene("drum.wall_temperature=30 degC"), SEED, 2 * CAP,
                      progress=False, checkpoint=tmp_path)
    assert set(err.value.keys) == {"cap_s", "drum.wall_temperature"}
    assert str(checkpoint_path(tmp_path)) in str(err.value)
    (tmp_path / "checkpoint.npz").write_bytes(b"not a checkpoint")
    with pytest.raises(InputError, match="not a checkpoint of lyodrum"):
        v.thermal_dem(small_scene(), SEED, CAP, progress=False, checkpoint=tmp_path)


def test_with_an_output_interval_another_cap_continues_the_same_run(tmp_path, monkeypatch,
                                                                   frequent):
    """`dem_ladder.py` and `validate` cap a run differently; with an output interval the cap
    is not part of the key, and a run that dries before both caps is the same run."""
    every = 2000.0  # [s of process time]
    whole = v.thermal_dem(small_scene(), SEED, CAP, every=every, progress=False,
                          checkpoint=tmp_path / "a")
    with monkeypatch.context() as m:
        stop_after(m, 60)
        with pytest.raises(KeyboardInterrupt):
            v.thermal_dem(small_scene(), SEED, 3 * CAP, every=every, progress=False,
                          checkpoint=tmp_path / "b")
    interrupts.reset()
    rest = v.thermal_dem(small_scene(), SEED, CAP, every=every, progress=False,
                         checkpoint=tmp_path / "b")
    pd.testing.assert_frame_equal(rest.beads, whole.beads, check_exact=True)
    pd.testing.assert_frame_equal(rest.ts, whole.ts, check_exact=True)


def test_the_store_drops_the_checkpoint_of_a_run_it_keeps(tmp_path, monkeypatch, frequent):
    scene = small_scene()
    S = float(scene.dem.thermal_time_scaling)
    folder = dem_store.run_dir(tmp_path, S, SEED)
    run = v.thermal_dem(scene, SEED, CAP, progress=False, checkpoint=folder)
    assert checkpoint_path(folder).exists()
    dem_store.save_run(tmp_path, scene, S, SEED, run, None)
    assert not checkpoint_path(folder).exists()
    stored = dem_store.load_run(tmp_path, scene, S, SEED)
    assert stored.summary["drying_end_s"] == run.summary["drying_end_s"]
