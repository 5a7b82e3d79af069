"""One contact's force as the step assembles it (`dem.step.contact_force`): the Hertz normal
force along n plus the Mindlin spring with k_t = 8 G* sqrt(R* delta), from the moduli of
`dem.params` (1/E* = sum (1 - nu^2)/E, 1/G* = sum 2 (2 - nu)(1 + nu)/E)."""
import math

import numpy as np
import pytest

from dem.contact.normal_hertz import hertz_normal
from dem.effects import Effects
from dem.params import effective_modulus, effective_shear_modulus
from dem.step import contact_force

E, NU = 25e6, 0.4           # the paper bead softened by stiffness_scaling 1e-3
E_W, NU_W = 200e9, 0.3      # steel wall
R_EFF = 2.5e-3
M_EFF = 63.5e-6 * 1.33
BETA = math.log(0.5) / math.sqrt(math.log(0.5) ** 2 + math.pi ** 2)
MU, DT = 0.5, 1e-6


def test_effective_moduli_are_the_hertz_and_mindlin_combinations():
    assert effective_modulus(E, NU, E_W, NU_W) == pytest.approx(
        1.0 / ((1 - NU ** 2) / E + (1 - NU_W ** 2) / E_W), rel=1e-14)
    assert effective_shear_modulus(E, NU, E_W, NU_W) == pytest.approx(
        1.0 / (2 * (2 - NU) * (1 + NU) / E + 2 * (2 - NU_W) * (1 + NU_W) / E_W), rel=1e-14)
    # two equal beads: E* = E / (2 (1 - nu^2)), G* = G / (2 (2 - nu)) with G = E / (2 (1 + nu))
    assert effective_modulus(E, NU, E, NU) == pytest.approx(E / (2 * (1 - NU ** 2)), rel=1e-14)
    assert effective_shear_modulus(E, NU, E, NU) == pytest.approx(
        E / (2 * (1 + NU)) / (2 * (2 - NU)), rel=1e-14)


def test_contact_force_is_hertz_along_n_plus_the_mindlin_spring():
    Y = effective_modulus(E, NU, E_W, NU_W)
    G = effective_shear_modulus(E, NU, E_W, NU_W)
    delta = 2e-5
    n = np.array([0.0, 0.6, 0.8])
    t = np.array([1.0, 0.0, 0.0])  # a tangent
    v_n, v_t = -0.01, 1e-3
    vc = v_n * n + v_t * t
    out = contact_force(delta, tuple(n), tuple(vc), Y, G, R_EFF, M_EFF, BETA, 10.0, (0.0, 0.0, 0.0),
                        DT)
    F, Ft, F_el, xi = np.array(out[:3]), np.array(out[3:6]), out[6], np.array(out[7:])
    F_n = hertz_normal(delta, v_n, Y, R_EFF, M_EFF, BETA)[0]
    assert F_el == pytest.approx(4 / 3 * Y * math.sqrt(R_EFF) * delta ** 1.5, rel=1e-14)
    np.testing.assert_allclose(F - Ft, F_n * n, rtol=1e-13)
    np.testing.assert_allclose(xi, v_t * DT * t, rtol=1e-14)
    k_t = 8.0 * G * math.sqrt(R_EFF * delta)
    gamma_t = -2.0 * math.sqrt(5.0 / 6.0) * BETA * math.sqrt(k_t * M_EFF)
    np.testing.assert_allclose(Ft, -(k_t * v_t * DT + gamma_t * v_t) * t, rtol=1e-13)
    # a small friction coefficient caps it at mu F_n
    out = contact_force(delta, tuple(n), tuple(vc), Y, G, R_EFF, M_EFF, BETA, 1e-6, (0.0, 0.0, 0.0),
                        DT)
    assert np.linalg.norm(out[3:6]) == pytest.approx(1e-6 * abs(F_n), rel=1e-14)


def test_zero_step_evaluates_without_advancing_the_history():
    Y = effective_modulus(E, NU, E, NU)
    G = effective_shear_modulus(E, NU, E, NU)
    xi0 = (1e-7, 0.0, 0.0)
    out = contact_force(1e-5, (0.0, 0.0, 1.0), (0.3, 0.0, 0.0), Y, G, R_EFF, M_EFF, BETA, MU,
                        tuple(xi0), 0.0)
    assert out[7:] == pytest.approx(xi0, rel=1e-15)


def test_the_threaded_step_is_the_serial_step_bit_for_bit():
    """Every pair and every bead is computed by one thread, and each bead sums its pairs in
    the serial order: on 1 and on 2 threads the parallel kernel gives the serial run's bits
    (a turning bed of 60 beads, 800 steps: rebuilds, live histories, wall contacts)."""
    import numba

    from dem.fill import fill_and_settle
    from dem.params import MechParams
    from dem.simulate import Simulation

    p = MechParams(bead_radius=2.5e-3, dry_mass=63.5e-6, water_content=0.33,
                   youngs_modulus=25e9, stiffness_scaling=1e-3, drum_speed=0.6283185307179586)
    bed = fill_and_settle(p, Effects(), 60, seed=2)
    serial = Simulation(p, Effects(), bed.beads, bed.contacts, parallel=False)
    serial.advance(800)
    assert serial.contacts.builds > 2 and np.any(serial.contacts.wall_delta > 0)
    before = numba.get_num_threads()
    try:
        for threads in sorted({1, min(2, numba.config.NUMBA_NUM_THREADS)}):
            numba.set_num_threads(threads)
            par = Simulation(p, Effects(), bed.beads, bed.contacts, parallel=True)
            par.advance(800)
            for name in ("x", "v", "omega"):
                assert np.array_equal(getattr(serial, name), getattr(par, name)), (threads, name)
            # what observers read as well: the contact forces and overlaps (a threaded loop
            # once lost its writes to the 1-D pair arrays while the positions stayed right)
            for name in ("pair_xi", "pair_F_n", "pair_delta", "wall_F_n", "wall_delta"):
                assert np.array_equal(getattr(serial.contacts, name),
                                      getattr(par.contacts, name)), (threads, name)
            assert np.any(par.contacts.pair_F_n > 0)
    finally:
        numba.set_num_threads(before)


def test_the_threaded_step_builds_a_first_list_as_the_serial_step():
    """A bed that starts without a list (a fresh fill: x_ref NaN, no pairs): the set-up builds
    it inside the chunk. With the prange loops inside the driver, numba handed them the stale
    empty arrays after that first rebuild and the heap broke ("free(): invalid pointer", from
    ~200 beads, on 1 thread as on 2); the loops are separate kernels now. 300 freshly placed
    beads, set-up and 300 steps: the serial run's bits."""
    import numba

    from dem.fill import place, random_positions
    from dem.params import MechParams
    from dem.simulate import Simulation

    p = MechParams(bead_radius=2.5e-3, dry_mass=63.5e-6, water_content=0.33,
                   youngs_modulus=25e9, stiffness_scaling=1e-3, drum_speed=0.0)
    x = random_positions(p, 300, 4)
    serial = Simulation(p, Effects(), place(p, x), parallel=False)
    serial.advance(300)
    assert serial.contacts.builds >= 1 and serial.contacts.pair_i.size > 0
    before = numba.get_num_threads()
    try:
        for threads in sorted({1, min(2, numba.config.NUMBA_NUM_THREADS)}):
            numba.set_num_threads(threads)
            par = Simulation(p, Effects(), place(p, x), parallel=True)
            par.advance(300)
            for name in ("x", "v", "omega"):
                assert np.array_equal(getattr(serial, name), getattr(par, name)), (threads, name)
            for name in ("pair_i", "pair_j", "pair_F_n", "pair_delta", "wall_F_n"):
                assert np.array_equal(getattr(serial.contacts, name),
                                      getattr(par.contacts, name)), (threads, name)
    finally:
        numba.set_num_threads(before)
