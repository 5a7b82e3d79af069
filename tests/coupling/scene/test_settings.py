"""The scene's frozen settings (`coupling.scene.settings`) as `dem` reads them (duck-typed):
the mechanics' parameters of the paper scene."""
import pytest

from dem.params import MechParams


def test_mech_params_from_scene_settings():
    """The paper scene's drum and beads with the default [dem] table."""
    from types import SimpleNamespace

    from coupling.scene.settings import Beads, Dem, Drum

    drum = Drum(diameter=0.12, length=0.04, speed=0.6283, wall_temperature=293.15)
    beads = Beads(count=500, diameter=5e-3, dry_mass=63.5e-6, initial_temperature=233.15,
                  initial_water_content=0.33)
    scene = SimpleNamespace(drum=drum, beads=beads, dem=Dem())
    p = MechParams.from_scene(scene)
    assert p.bead_mass == pytest.approx(84.455e-6)
    assert p.youngs_modulus_used == pytest.approx(25e6)  # stiffness_scaling 1e-3 by default
    assert p.Y_eff_real_bead_wall > 1000 * p.Y_eff_bead_wall * 0.5
    assert p.drum_radius == 0.06 and p.drum_speed == 0.6283 and p.time_step is None
    assert p.dt == pytest.approx(2.005e-5, rel=1e-3)
