"""Switched-off effects change nothing they should not; the compiled variants are distinct."""
import numpy as np

from dem.effects import Effects
from dem.fill import place, random_positions
from dem.params import MechParams
from dem.simulate import Simulation
from dem.step import make_step

P = MechParams(bead_radius=2.5e-3, dry_mass=63.5e-6, water_content=0.33, youngs_modulus=25e9,
               stiffness_scaling=1e-3, restitution=0.5, friction=0.5, rolling_friction=0.0,
               drum_speed=2.0)


def trajectory(params, effects, n_steps=3000):
    x = random_positions(params, 12, seed=11)
    v = np.random.default_rng(12).normal(0.0, 0.2, (12, 3))
    w = np.random.default_rng(13).normal(0.0, 50.0, (12, 3))
    sim = Simulation(params, effects, place(params, x, v, w))
    sim.touches = 0
    def count(s):
        s.touches += len(s.pair_contacts().i) + len(s.wall_contacts().i)
    sim.add_callback(count, every=5)
    sim.advance(n_steps)
    return sim


def test_rolling_friction_off_equals_on_with_zero_coefficient_bit_for_bit():
    """mu_r = 0 with the CDT torque compiled in gives exactly the trajectory of the variant
    without it (12 spinning beads in a turning drum with gravity, 3000 steps)."""
    a = trajectory(P, Effects(gravity=True, rolling_friction=True))
    b = trajectory(P, Effects(gravity=True, rolling_friction=False))
    assert a.touches > 10  # contact samples: the beads did collide
    for name in ("x", "v", "omega"):
        assert np.array_equal(getattr(a, name), getattr(b, name))


def test_rolling_friction_on_changes_the_spins():
    """...and mu_r = 0.01 does change them (so the test above can fail)."""
    a = trajectory(P.with_(rolling_friction=0.01), Effects(gravity=True, rolling_friction=True))
    b = trajectory(P.with_(rolling_friction=0.01), Effects(gravity=True, rolling_friction=False))
    assert not np.array_equal(a.omega, b.omega)


def test_gravity_off_leaves_a_free_bead_at_rest_and_on_makes_it_fall():
    p = P.with_(drum_speed=0.0)
    still = Simulation(p, Effects(gravity=False), place(p, [[0.0, 0.0, 0.0]]))
    still.advance(1000)
    assert np.array_equal(still.x, np.zeros((1, 3))) and np.array_equal(still.v, np.zeros((1, 3)))
    falling = Simulation(p, Effects(gravity=True), place(p, [[0.0, 0.0, 0.0]]))
    falling.advance(1000)
    t = falling.time
    # velocity Verlet is exact for a constant force
    assert np.isclose(falling.x[0, 1], -0.5 * p.gravity * t * t, rtol=1e-12)


def test_thermal_flags_do_not_touch_the_mechanics():
    """The thermal flags select the same compiled mechanical step and the same trajectory."""
    hot = Effects(wall_conduction=True, bead_conduction=True, drying=True, gas_conduction=True)
    assert make_step(hot) is make_step(Effects())
    a = trajectory(P, hot, 500)
    b = trajectory(P, Effects(), 500)
    assert np.array_equal(a.x, b.x)


def test_each_mechanical_combination_is_its_own_compiled_function():
    fns = {make_step(Effects(gravity=g, rolling_friction=r)) for g in (False, True) for r in (False, True)}
    assert len(fns) == 4
    assert len({f.__name__ for f in fns}) == 4


def test_effects_from_settings_duck_typed():
    class S:
        gravity, rolling_friction, wall_conduction, drying = False, True, True, False
    e = Effects.from_settings(S())
    assert e.mechanical_key == (False, True) and e.wall_conduction and not e.drying
    assert e.on() == ("rolling_friction", "wall_conduction")


def test_an_unstable_time_step_is_reported_not_silently_carried_on():
    p = P.with_(stiffness_scaling=1.0, drum_speed=0.0, time_step=1e-3)  # 25 GPa at 1 ms
    R = p.bead_radius
    sim = Simulation(p, Effects(gravity=False), place(p, [[0, 0, 0], [2 * R - 1e-5, 0, 0]]))
    import pytest
    with pytest.raises(FloatingPointError):
        sim.advance(100000)
