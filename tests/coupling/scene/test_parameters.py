"""Scene -> solver records (`coupling.scene.parameters`): the bead law packs the paper scene's
values (typed here by hand from scenes/paper_drum.toml, so a swapped argument fails), the
residual water content, and the contact environment with its mechanics check."""
import math

import numpy as np
import pytest

from coupling.errors import InputError
from coupling.scene.load import load
from coupling.scene.parameters import law_from_scene, load_environment, residual
from reduced import law as L
from tests.common import PAPER

PAPER_LAW = {  # scenes/paper_drum.toml in SI
    L.T_SUB: 246.45, L.X_DES: 0.105, L.C_DES: 0.001, L.C_DRY: 1674.0, L.C_ICE: 1950.0,
    L.C_W: 4180.0, L.DH_SUB: 2.83e6, L.DH_TOT: 2.45e6, L.M_D: 63.5e-6, L.LAM_DRY: 0.24,
    L.LAM_ICE: 2.4, L.EPS_DRY: 0.34, L.V_BEAD: math.pi / 6 * 0.005 ** 3, L.RHO_ICE: 917.0,
    L.X_INI: 0.33, L.DRYING: 1.0, L.SCALING: 1.0}
SCALED = (L.C_DRY, L.C_ICE, L.C_W, L.DH_SUB, L.DH_TOT)


@pytest.fixture(scope="module")
def paper():
    return load(PAPER)


def test_the_law_holds_the_scene_s_values(paper):
    law = law_from_scene(paper)
    assert law.shape == (L.N_PARAMS,)
    for index, value in PAPER_LAW.items():
        assert law[index] == pytest.approx(value, rel=1e-12), index


def test_thermal_time_scaling_divides_capacities_and_enthalpies_only(paper):
    one, scaled = law_from_scene(paper, 1.0), law_from_scene(paper, 400.0)
    for i in range(L.N_PARAMS):
        if i in SCALED:
            assert scaled[i] == pytest.approx(one[i] / 400.0, rel=1e-15), i
        elif i == L.SCALING:
            assert scaled[i] == 400.0
        else:
            assert scaled[i] == one[i], i
    # by default the scene's own S (the reduced estimate passes S = 1 explicitly)
    s = load(PAPER, ["dem.thermal_time_scaling=50"])
    np.testing.assert_array_equal(law_from_scene(s), law_from_scene(s, 50.0))


def test_drying_off_and_desorption_enthalpy(paper):
    law = law_from_scene(load(PAPER, ["effects.drying=false",
                                      "material.desorption_enthalpy=0.3 MJ/kg"]))
    assert law[L.DRYING] == 0.0
    assert law[L.DH_TOT] == pytest.approx(2.45e6 + 0.3e6, rel=1e-14)


def test_residual_is_the_isobar_at_the_wall(paper):
    assert residual(paper) == pytest.approx(0.105 - 0.001 * (293.15 - 246.45), rel=1e-12)
    assert math.isnan(residual(load(PAPER, ["drum.wall_temperature=-30 degC"])))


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
