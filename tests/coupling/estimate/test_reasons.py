"""Why a scene cannot dry (`coupling.estimate.reasons`): each reason, and none for the paper
scene or a scene heated by a path other than wall contact."""
import pytest

from coupling.estimate.reasons import why_no_drying
from coupling.scene.load import load
from tests.common import PAPER


@pytest.mark.parametrize("sets, words", [
    ([], None),
    (["drum.wall_temperature=-30 degC"], "not above the sublimation temperature"),
    (["drum.wall_temperature=-26.7 degC"], "not above the sublimation temperature"),
    (["effects.drying=false"], "effects.drying is off"),
    (["effects.wall_conduction=false"], "effects.wall_conduction is off"),
    (["effects.wall_conduction=false", "effects.radiation=true"], None),
    (["effects.wall_conduction=false", "effects.gas_conduction=true"], None),
])
def test_reasons(sets, words):
    reason = why_no_drying(load(PAPER, sets + ["reduced.allow_other_mechanics=true"]))
    if words is None:
        assert reason is None
    else:
        assert words in reason
