"""The resolved record of a scene (`coupling.scene.resolved`): the bead law packs the paper
scene's values (typed here by hand from scenes/paper_drum.toml, so a swapped argument fails),
the bed geometry, and each record derived once per scene object."""
import math

import numpy as np
import pytest

from coupling.scene.load import load
from coupling.scene.resolved import law_from_scene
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


def test_the_bed_geometry_is_the_segment_of_the_filling_degree(paper):
    bed = paper.resolved.bed
    # 500 beads of 5 mm in a 120 x 40 mm drum at packing 0.6
    f = 500 * math.pi / 6 * 0.005 ** 3 / (0.6 * math.pi * 0.06 ** 2 * 0.04)
    assert bed.filling_degree == pytest.approx(f, rel=1e-14)
    eps = bed.half_angle
    assert (eps - math.sin(eps) * math.cos(eps)) / math.pi == pytest.approx(f, rel=1e-12)


def test_each_record_is_derived_once_per_scene_and_afresh_for_a_changed_one(paper):
    import dataclasses

    assert paper.resolved is paper.resolved
    assert paper.resolved.mechanics is paper.resolved.mechanics
    np.testing.assert_array_equal(paper.resolved.law(1.0), law_from_scene(paper, 1.0))
    other = dataclasses.replace(paper, dem=dataclasses.replace(paper.dem, time_step=1e-5))
    assert other.resolved is not paper.resolved
    assert other.resolved.mechanics[0].dt == 1e-5 != paper.resolved.mechanics[0].dt
