"""The reduced model's contact environment of a scene (`coupling.statistics.environment`): the
constant model, the scene's statistics file, and its mechanics check."""
import pytest

from coupling.errors import InputError
from coupling.scene.load import load
from coupling.statistics.environment import load_environment
from tests.common import PAPER


@pytest.fixture(scope="module")
def paper():
    return load(PAPER)


def test_environment_constant_and_from_statistics(paper):
    env, info = load_environment(load(PAPER, ["reduced.contacts.model=constant"]))
    assert info == {"model": "constant", "statistics": None, "provisional": False,
                    "provenance": {}}
    env, info = load_environment(paper)
    assert info["model"] == "statistics" and info["provisional"] is False
    assert info["statistics"].endswith("paper_drum.stats.json")


def test_statistics_of_other_mechanics_are_refused_or_warned(paper):
    other = load(PAPER, ["drum.speed=3 rpm"])
    with pytest.raises(InputError) as refused:
        load_environment(other)
    assert "drum.speed" in str(refused.value)
    said = []
    load_environment(load(PAPER, ["drum.speed=3 rpm", "reduced.allow_other_mechanics=true"]),
                     warn=said.append)
    assert len(said) == 1 and "drum.speed" in said[0]
