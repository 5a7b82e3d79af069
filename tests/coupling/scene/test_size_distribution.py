"""Size distributions in a scene (issue 19 item 1): every form, every refusal with its key, and
the drawn sizes' statistics."""
import math
from pathlib import Path

import numpy as np
import pytest

from coupling.errors import InputError
from coupling.scene.load import load, loads
from coupling.scene.size_distribution import (SizeDistribution, read_distribution,
                                              sample_diameters, table_counts)

ROOT = Path(__file__).resolve().parents[3]
BIDISPERSE = ROOT / "scenes" / "bidisperse.toml"
PAPER = ROOT / "scenes" / "paper_drum.toml"


def with_diameter(table: str, *more: str):
    return load(BIDISPERSE, [f"beads.diameter={table}", *more])


def refused(overrides, scene=BIDISPERSE) -> InputError:
    with pytest.raises(InputError) as info:
        load(scene, overrides)
    assert "\n" not in str(info.value)
    return info.value


def test_the_shipped_bidisperse_scene_is_250_and_250_with_masses_from_the_volume():
    sc = load(BIDISPERSE)
    d = sc.beads.diameters()
    sizes, counts = np.unique(d, return_counts=True)
    assert sizes.tolist() == [0.003, 0.005] and counts.tolist() == [250, 250]
    m = sc.beads.dry_masses()
    assert m[d == 0.005][0] == pytest.approx(970 * math.pi / 6 * 0.005 ** 3, rel=1e-12)
    assert m[d == 0.003][0] / m[d == 0.005][0] == pytest.approx(0.6 ** 3, rel=1e-12)
    assert sc.beads.diameter == pytest.approx(0.004)  # the number mean
    assert sc.beads.dry_mass == pytest.approx(m.mean(), rel=1e-12)  # the batch's mean
    assert np.array_equal(d, load(BIDISPERSE).beads.diameters())  # the seed fixes them
    assert not np.array_equal(d, load(BIDISPERSE, ["beads.seed=2"]).beads.diameters())


def test_one_size_scenes_are_unchanged_and_may_state_a_density_instead_of_a_mass():
    sc = load(PAPER)
    assert sc.beads.size_distribution is None and not sc.beads.polydisperse
    assert np.all(sc.beads.diameters() == 0.005)
    text = PAPER.read_text().replace('dry_mass = "63.5 mg"', 'dry_density = "970 kg/m^3"')
    sc2 = loads(text, PAPER)
    assert sc2.beads.dry_mass == pytest.approx(970 * math.pi / 6 * 0.005 ** 3, rel=1e-12)
    e = refused(["beads.dry_density=970 kg/m^3"], PAPER)
    assert e.keys == ("beads.dry_mass", "beads.dry_density")


@pytest.mark.parametrize("kind", ["normal", "lognormal"])
def test_mean_and_sd_are_those_of_the_diameter_itself(kind):
    d = read_distribution({"distribution": kind, "mean": "2 mm", "sd": "0.3 mm"})
    x = np.asarray(sample_diameters(d, 200_000, 7))
    se = 0.3e-3 / math.sqrt(x.size)
    assert abs(x.mean() - 2e-3) < 5 * se
    assert x.std() == pytest.approx(0.3e-3, rel=0.01)
    if kind == "lognormal":  # and the log is normal with sigma^2 = ln(1 + sd^2/mean^2)
        mu, s = d.lognormal_parameters
        assert s ** 2 == pytest.approx(math.log(1 + 0.15 ** 2), rel=1e-12)
        assert np.log(x).std() == pytest.approx(s, rel=0.01)
        assert abs(np.log(x).mean() - mu) < 5 * s / math.sqrt(x.size)


@pytest.mark.parametrize("kind", ["normal", "lognormal"])
def test_min_and_max_truncate(kind):
    d = read_distribution({"distribution": kind, "mean": "2 mm", "sd": "0.3 mm",
                           "min": "1.8 mm", "max": "2.5 mm"})
    x = np.asarray(sample_diameters(d, 50_000, 3))
    assert x.min() >= 1.8e-3 and x.max() <= 2.5e-3
    assert x.min() < 1.81e-3 and x.max() > 2.49e-3  # the bounds cut, not the draws' range
    # the truncated normal's mean, closed form: mu + sigma (phi(a) - phi(b)) / (Phi(b) - Phi(a))
    if kind == "normal":
        a, b = (1.8 - 2.0) / 0.3, (2.5 - 2.0) / 0.3
        phi = lambda z: math.exp(-z * z / 2) / math.sqrt(2 * math.pi)  # noqa: E731
        Phi = lambda z: 0.5 * math.erfc(-z / math.sqrt(2))  # noqa: E731
        mean = 2.0 + 0.3 * (phi(a) - phi(b)) / (Phi(b) - Phi(a))
        assert x.mean() * 1e3 == pytest.approx(mean, abs=5 * 0.3 / math.sqrt(x.size))


def test_a_table_is_drawn_as_exact_counts():
    assert table_counts([1 / 3, 1 / 3, 1 / 3], 10).tolist() in ([4, 3, 3], [3, 4, 3], [3, 3, 4])
    assert table_counts([0.25, 0.75], 7).sum() == 7
    d = read_distribution({"sizes": ["1 mm", "2 mm", "3 mm"], "fractions": [0.2, 0.3, 0.5]})
    x = np.asarray(sample_diameters(d, 1000, 1))
    assert [int(np.sum(x == s)) for s in (1e-3, 2e-3, 3e-3)] == [200, 300, 500]
    assert d == SizeDistribution("table", sizes=(1e-3, 2e-3, 3e-3), fractions=(0.2, 0.3, 0.5))


@pytest.mark.parametrize("table, key, words", [
    ('{ distribution = "normal", mean = "2 mm", sd = "-0.3 mm" }', "beads.diameter.sd", "negative"),
    ('{ distribution = "normal", mean = "2 mm", sd = "0.3 mm", min = "2.5 mm", max = "1.5 mm" }',
     "beads.diameter.min", "below max"),
    ('{ distribution = "normal", mean = "3 mm", sd = "0.3 mm", min = "1.5 mm", max = "2.5 mm" }',
     "beads.diameter.mean", "outside"),
    ('{ distribution = "normal", mean = "2 mm", sd = "0.3 mm", min = "3 mm", max = "3.001 mm" }',
     "beads.diameter.mean", "outside"),
    ('{ distribution = "normal", mean = "2 mm", sd = "0.3 mm", min = "1.99999 mm", '
     'max = "2.00001 mm" }', "beads.diameter.min", "keeps less"),
    ('{ distribution = "gamma", mean = "2 mm", sd = "0.3 mm" }', "beads.diameter.distribution",
     "normal"),
    ('{ distribution = "normal", mean = "2 kg", sd = "0.3 mm" }', "beads.diameter.mean", "length"),
    ('{ distribution = "normal", mean = "2 mm" }', "beads.diameter.sd", "missing"),
    ('{ distribution = "normal", mean = "2 mm", sd = "0.3 mm", mode = "2 mm" }',
     "beads.diameter.mode", "unknown"),
    ('{ sizes = ["3 mm", "5 mm"], fractions = [0.5, 0.6] }', "beads.diameter.fractions", "sum"),
    ('{ sizes = ["3 mm", "5 mm"], fractions = [1.0] }', "beads.diameter.fractions", "2 sizes"),
    ('{ sizes = ["3 mm", "5 mm"], fractions = [1.5, -0.5] }', "beads.diameter.fractions[1]", ">= 0"),
    ('{ sizes = ["3 mm", "3 mm"], fractions = [0.5, 0.5] }', "beads.diameter.sizes", "twice"),
    ('{ sizes = ["3 mm", "-5 mm"], fractions = [0.5, 0.5] }', "beads.diameter.sizes[1]", "positive"),
    ('{ sizes = [], fractions = [] }', "beads.diameter.sizes", "non-empty"),
])
def test_each_bad_distribution_is_refused_naming_its_entry(table, key, words):
    e = refused([f"beads.diameter={table}"])
    assert e.keys == (key,) and words in e.reason


def test_masses_sizes_and_fit_are_checked_with_the_distribution():
    e = refused(["beads.dry_mass=63.5 mg"])
    assert set(e.keys) == {"beads.dry_mass", "beads.diameter"}
    text = BIDISPERSE.read_text().replace('dry_density = "970 kg/m^3"', "")
    with pytest.raises(InputError) as info:
        loads(text, BIDISPERSE)
    assert "beads.dry_density" in info.value.keys
    e = refused(["beads.dry_density=9700 kg/m^3"])
    assert e.keys == ("beads.dry_density",)
    e = refused(['beads.diameter={ sizes = ["3 mm", "150 mm"], fractions = [0.9, 0.1] }'])
    assert set(e.keys) == {"beads.diameter", "drum.diameter"}
    e = refused(['beads.diameter={ sizes = ["3 mm", "30 mm"], fractions = [0.5, 0.5] }'])
    assert "beads.count" in e.keys and "up to 30 mm" in e.reason
    e = refused(["effects.gas_conduction=true"])
    assert e.keys == ("beads.diameter", "effects.gas_conduction")


def test_placements_take_each_beads_drawn_size():
    over = ["beads.count=2", 'beads.diameter={ sizes = ["3 mm", "5 mm"], fractions = [0.5, 0.5] }']
    sc = load(BIDISPERSE, over)
    d = sc.beads.diameters()
    gap = 0.5 * float(d.sum())  # centre distance at touching
    at = ('beads.at=[{ position = ["0 mm", "-40 mm", "0 mm"] }, '
          '{ position = ["%g mm", "-40 mm", "0 mm"] }]')
    load(BIDISPERSE, [*over, at % (gap * 1e3 * 1.001)])
    e = refused([*over, at % (gap * 1e3 * 0.99)])
    assert "sum of their radii" in e.reason


@pytest.mark.parametrize("command", ["accuracy", "design"])
def test_the_one_size_commands_refuse_a_distribution_with_exit_2(command):
    from coupling.run import dispatch
    from cli.main import build_parser

    argv = [command, str(BIDISPERSE)] + (["--wall-temperature", "10 degC", "--pressure",
                                          "0.5 mbar", "--out", "x.csv"] if command == "design"
                                         else [])
    args = build_parser().parse_args(argv)
    with pytest.raises(InputError) as info:
        dispatch(command, args)
    assert info.value.keys == ("beads.diameter",)
    assert "treats beads as one size" in info.value.reason
