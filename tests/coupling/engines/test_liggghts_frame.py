"""The deck's frame (axis +y from 0 to L, gravity -z) against lyodrum's (axis +z centred,
gravity -y): a proper rotation, the same turning sense, the same rising side."""
import numpy as np

from coupling.engines.liggghts_frame import (AXIS, GRAVITY, ROTATION, to_engine, to_lyodrum,
                                             velocity_to_lyodrum)

L = 0.04


def rot(axis, angle):
    """Right-handed rotation matrix about a unit axis."""
    a = np.asarray(axis, float)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def test_a_rotation_not_a_mirror():
    assert np.allclose(ROTATION @ ROTATION.T, np.eye(3))
    assert np.isclose(np.linalg.det(ROTATION), 1.0)


def test_axis_gravity_and_caps_map_onto_lyodrums():
    assert np.allclose(velocity_to_lyodrum(np.array([AXIS])), [[0, 0, 1]])
    assert np.allclose(velocity_to_lyodrum(np.array([GRAVITY])), [[0, -1, 0]])
    caps = to_lyodrum(np.array([[0.0, 0.0, 0.0], [0.0, L, 0.0]]), L)
    assert np.allclose(caps[:, 2], [-L / 2, L / 2])
    # the anchor's rising side (-x for its +y rotation) is lyodrum's (+x for counter-clockwise)
    assert np.allclose(to_lyodrum(np.array([[-0.03, 0.01, -0.05]]), L), [[0.03, -0.05, -0.01]])


def test_round_trip():
    x = np.random.default_rng(1).normal(size=(20, 3))
    assert np.allclose(to_engine(to_lyodrum(x, L), L), x)
    assert np.allclose(to_lyodrum(to_engine(x, L), L), x)


def test_turning_about_the_deck_axis_turns_counter_clockwise_about_lyodrums_z():
    x = np.array([[0.05, 0.01, -0.02], [-0.01, 0.03, 0.04]])
    turned = x @ rot(AXIS, 0.3).T
    mapped = to_lyodrum(x, L)
    assert np.allclose(to_lyodrum(turned, L), mapped @ rot((0, 0, 1), 0.3).T)
