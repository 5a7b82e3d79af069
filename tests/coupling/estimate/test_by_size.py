"""The estimate of a polydisperse batch (coupling/estimate/by_size.py and the environment of
coupling/statistics/environment.py): per-class ends, the bead table's diameters, and the
combinations refused with exit 2."""
import dataclasses
from pathlib import Path

import numpy as np
import pytest

from coupling.errors import InputError
from coupling.estimate.reduced_run import run_reduced
from coupling.scene.load import load
from coupling.statistics.calibrate import size_classes_of
from coupling.statistics.calibration import contact_statistics
from coupling.statistics.file import mechanics_of
from dem.observers import ContactSamples

ROOT = Path(__file__).resolve().parents[3]
BIDISPERSE = ROOT / "scenes" / "bidisperse.toml"
N = 20


def _scene(*more):
    return load(BIDISPERSE, [f"beads.count={N}", "reduced.replicates=3", *more])


def _stats(scene, small_on_wall=0.5, large_on_wall=0.25):
    """Synthetic samples of the scene's batch: the small beads on the wall `small_on_wall` of
    the time, the large ones `large_on_wall`, one force; a few random pairs."""
    rng = np.random.default_rng(2)
    bounds, rule, d = size_classes_of(scene)
    T = 400
    small = d < 4e-3
    p = np.where(small, small_on_wall, large_on_wall)
    # episodes of 4 samples, so the renewal process has episodes and gaps to draw from
    on = rng.random((T // 4, N)) < p
    F = np.repeat(on, 4, axis=0) * 5e-3
    F[0] = F[-1] = 0.0
    pf = np.repeat(np.arange(T), 2)
    pi = rng.integers(0, N // 2, 2 * T)
    pj = rng.integers(N // 2, N, 2 * T)
    s = ContactSamples(0.02, 0.0, F, np.zeros_like(F), pf, pi, pj, np.full(2 * T, 2e-3))
    return contact_statistics(s, R=0.5 * scene.beads.diameter, R_drum=0.06, E_bead=25e9,
                              nu_bead=0.4, E_wall=200e9, nu_wall=0.3, caps=True,
                              bridging_s=0.0, mechanics=mechanics_of(scene), radii=0.5 * d,
                              classes=(bounds, rule, np.full(T, 0.6)))


def test_pair_weights_give_each_class_its_contacts_and_average_one():
    from coupling.statistics.environment import environment_for

    scene = _scene()
    stats = _stats(scene)
    sz = environment_for(scene, stats, "x")[0].sizes
    t = sz.pair_weight
    assert t.mean() == pytest.approx(1.0, rel=1e-9)
    for c, cl in enumerate(stats.size_classes.classes):
        want = cl.pairs.coordination_number * cl.pairs.mean_a_m / (
            stats.pairs.coordination_number * stats.pairs.mean_a_m)
        assert t[sz.bead_class == c] == pytest.approx(want, rel=1e-12)


def test_each_class_gets_its_end_and_the_batch_its_last():
    scene = _scene()
    out = run_reduced(scene, stats=_stats(scene))
    s = out.summary
    small, large = s["size_classes"]
    assert (small["beads_per_batch"], large["beads_per_batch"]) == (N // 2, N // 2)
    assert s["segregation_index"] == pytest.approx((0.6 - 0.5) / 0.5)
    # the batch's end is its last bead's: at least every class's, and the latest class's when
    # that class is last in every replicate
    assert s["drying_end_s"] >= max(small["drying_end_s"], large["drying_end_s"]) - 1e-6
    assert s["drying_end_s"] == pytest.approx(max(small["drying_end_s"], large["drying_end_s"]),
                                              rel=0.02)
    # the small beads: on the wall twice as often, with a smaller radius and a fifth of the mass
    assert small["drying_end_s"] < large["drying_end_s"]
    assert s["energy_closure"] < 1e-10
    d = out.beads["diameter_m"].to_numpy()
    np.testing.assert_array_equal(np.unique(d), [0.003, 0.005])
    assert out.beads.groupby("replicate")["diameter_m"].apply(
        lambda x: (x.to_numpy() == np.asarray(scene.beads.diameters())).all()).all()


def test_what_is_not_yet_per_size_is_refused_naming_the_key():
    scene = _scene()
    stats = _stats(scene)
    with pytest.raises(InputError) as e:
        run_reduced(scene, stats=dataclasses.replace(stats, size_classes=None))
    assert e.value.keys == ("size_classes",)
    with pytest.raises(InputError) as e:
        run_reduced(_scene("effects.radiation=true"), stats=stats)
    assert e.value.keys == ("effects.radiation",)
    with pytest.raises(InputError) as e:  # another batch: 30 beads, 15/15
        run_reduced(_scene("beads.count=30", "reduced.allow_other_mechanics=true"), stats=stats)
    assert e.value.keys == ("size_classes.classes",)


@pytest.mark.parametrize("command", ["accuracy", "sweep", "fit"])
def test_the_commands_not_yet_per_size_refuse_a_distribution(command):
    from cli.main import build_parser
    from coupling.run import dispatch

    extra = {"sweep": ["--set", "drum.speed=5 rpm,6 rpm", "--out", "x.csv"],
             "fit": ["--data", "x.csv", "--free", "beads.restitution", "--out", "x.toml"]}
    args = build_parser().parse_args([command, str(BIDISPERSE), *extra.get(command, [])])
    with pytest.raises(InputError) as info:
        dispatch(command, args)
    assert info.value.keys == ("beads.diameter",)
    assert "treats beads as one size" in info.value.reason
