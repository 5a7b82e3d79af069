"""The LIGGGHTS deck of a scene carries the scene's resolved mechanics (the numbers lyodrum's
own calibration runs with), its digest, and a drum mesh within half a sagitta of R_drum."""
import math
import re

import numpy as np
import pytest

from coupling.engines import liggghts_input as li
from coupling.scene.load import load
from coupling.statistics.calibrate import SAMPLE_S, calibration_mechanics
from tests.common import PAPER


def deck_for(sets=()):
    scene = load(PAPER, list(sets))
    params, effects = calibration_mechanics(scene)
    steps = round(SAMPLE_S / params.dt)
    return scene, params, li.deck_text(scene, params, effects, 1.0, steps), steps


def numbers(text, pattern):
    m = re.search(pattern, text, re.M)
    assert m, pattern
    return [float(v) for v in m.group(1).split()]


def test_the_deck_holds_the_resolved_mechanics():
    scene, p, text, steps = deck_for()
    assert numbers(text, r"youngsModulus peratomtype (.*)$") == [
        p.youngs_modulus_used, p.wall_youngs_modulus, p.wall_youngs_modulus]
    assert p.youngs_modulus_used == pytest.approx(25e6)  # the paper scene's softened beads
    assert numbers(text, r"poissonsRatio peratomtype (.*)$") == [
        p.poisson_ratio, p.wall_poisson_ratio, p.wall_poisson_ratio]
    assert numbers(text, r"coefficientRestitution peratomtypepair 3 (.*)$") == [p.restitution] * 9
    assert numbers(text, r"coefficientFriction peratomtypepair 3 (.*)$") == [p.friction] * 9
    assert numbers(text, r"coefficientRollingFriction peratomtypepair 3 (.*)$") == [
        p.rolling_friction] * 9
    assert numbers(text, r"^timestep (.*)$") == [p.dt]
    assert numbers(text, r"density constant (\S+)") == [p.bead_density]
    assert numbers(text, r"radius constant (\S+)") == [p.bead_radius]
    assert numbers(text, r"gravity (\S+) vector") == [p.gravity]
    assert numbers(text, r"particles_in_region (\d+)") == [scene.beads.count]
    assert numbers(text, r"^neighbor\s+(\S+) bin") == [p.skin]
    assert "pair_style gran model hertz tangential history rolling_friction cdt" in text
    period = numbers(text, r"mesh cyl\s+rotate origin 0. 0. 0. axis 0 1 0 period (\S+)")
    assert period == [pytest.approx(2 * math.pi / p.drum_speed, rel=1e-12)]
    assert numbers(text, r"^dump da all custom (\d+)") == [steps]
    runs = [int(r) for r in re.findall(r"^run (\d+)\s*$", text, re.M)]
    assert runs == [round(li.SETTLE_S / p.dt), round(1.0 / p.dt)]


def test_the_scene_digest_is_in_the_deck_three_times():
    scene, _, text, _ = deck_for()
    assert f"# lyodrum scene digest {scene.digest}" in text
    assert f"variable  scene_digest index {scene.digest}" in text
    assert 'print "LYODRUM_SCENE_DIGEST ${scene_digest}"' in text
    other, _, text2, _ = deck_for(["beads.seed=2"])
    assert other.digest != scene.digest and other.digest in text2 and scene.digest not in text2


def test_reverse_rotation_no_rolling_friction_no_gravity():
    _, p, text, _ = deck_for(["drum.speed=-6 rpm", "effects.rolling_friction=false",
                              "effects.gravity=false"])
    assert "axis 0 -1 0" in text and "axis 0 1 0" not in text
    assert "rolling_friction" not in text.split("coefficientRollingFriction")[1]
    assert "fix gravi" not in text
    _, _, still, _ = deck_for(["drum.speed=0 rpm"])
    assert "move/mesh" not in still


def test_mesh_facets_lie_within_half_a_sagitta_of_the_drum():
    R, L, n = 0.06, 0.04, li.MESH_SEGMENTS
    cyl, caps = li.mesh_texts(R, L)
    v = np.array([[float(t) for t in line.split()[1:]] for line in cyl.splitlines()
                  if line.strip().startswith("vertex")])
    rho = np.hypot(v[:, 0], v[:, 2])
    sagitta = li.vertex_radius(R, n) * (1 - math.cos(math.pi / n))
    assert np.allclose(rho, li.vertex_radius(R, n))
    assert li.vertex_radius(R, n) - sagitta / 2 == pytest.approx(R, rel=1e-12)
    assert v[:, 1].min() == 0.0 and v[:, 1].max() == pytest.approx(L)
    assert cyl.count("endfacet") == 2 * n * round(L / 0.01)
    assert caps.count("endfacet") == 2 * n


def test_seeds_are_distinct_primes_above_10000():
    for seed in (0, 1, 2, 99999):
        s = li.deck_seeds(seed)
        assert len(set(s)) == 3 and min(s) > 10000
        assert all(all(k % d for d in range(2, int(math.isqrt(k)) + 1)) for k in s)
    assert li.deck_seeds(1) != li.deck_seeds(2)
