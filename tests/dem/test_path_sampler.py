"""`dem.observers.PathSampler`: the geometry the gas gap and radiation act on, and the impacts
with their sampling weights."""
import math
from types import SimpleNamespace

import numpy as np
import pytest

from dem.observers import PathSampler
from dem.thermal.collisional import impact_duration, impact_heat
from dem.thermal.path_geometry import LAYER_CAP, LAYER_CYLINDER, LAYER_FREE, gap_code

R, R_DRUM, L = 0.0025, 0.06, 0.04
Y, Y_SOFT = 1.5e10, 1.5e7


def sim(x, v, wall_F, pairs=()):
    n = x.shape[0]
    pi = np.array([p[0] for p in pairs], np.int64)
    pj = np.array([p[1] for p in pairs], np.int64)
    pF = np.array([p[2] for p in pairs], float)
    return SimpleNamespace(
        beads=SimpleNamespace(x=x, v=v, mass=np.full(n, 6e-5), radius=np.full(n, R)),
        contacts=SimpleNamespace(wall_F_n=np.asarray(wall_F, float), pair_i=pi, pair_j=pj,
                                 pair_F_n=pF),
        params=SimpleNamespace(drum_radius=R_DRUM, drum_length=L), time=0.0)


def test_gap_codes_layers_and_near_pairs():
    h = 1e-4
    x = np.array([[0.0, -(R_DRUM - R - h), 0.0],  # 0.1 mm above the bottom of the cylinder
                  [0.0, 0.0, L / 2 - R + 1e-7],  # on an end cap (overlapping)
                  [0.0, 0.0, 0.0],  # the drum's centre
                  [2 * R + 3e-4, 0.0, 0.0]])  # 0.3 mm from bead 2
    s = PathSampler(0.02, 5e-4)
    s(sim(x, np.zeros_like(x), np.zeros((4, 2))))
    p = s.samples()
    assert p.cyl_code[0, 0] == gap_code(h, 5e-4) == round(h / 5e-4 * 254)
    assert p.cyl_code[0, 1:].tolist() == [255] * 3 and p.cap_code[0, 1] == 0
    assert p.flags[0, 0] & LAYER_CYLINDER and p.flags[0, 1] & LAYER_CAP
    assert not p.flags[0, 2] & (LAYER_CYLINDER | LAYER_CAP)
    assert p.flags[0, 3] & LAYER_FREE  # nothing above it
    assert list(zip(p.near_i, p.near_j)) == [(2, 3)]
    assert p.near_h[0] == pytest.approx(3e-4)


def test_an_arrival_that_stays_weighs_1_a_bounce_weighs_dt_over_its_duration():
    x = np.array([[0.0, -(R_DRUM - R) - 1e-6, 0.0], [0.02, -(R_DRUM - R) * 0.99, 0.0]])
    x[1, 0] = math.sqrt((R_DRUM - R + 1e-6) ** 2 - x[1, 1] ** 2)  # also on the cylinder
    v = np.array([[0.0, -0.1, 0.0], [0.0, 0.0, 0.0]])
    v[1, :2] = 0.1 * x[1, :2] / np.hypot(*x[1, :2])  # moving outwards at 0.1 m/s
    s = PathSampler(0.02, 5e-4, moduli=(Y, Y_SOFT, Y, Y_SOFT))
    s(sim(x, v, [[0, 0], [0, 0]]))  # nobody touches
    s(sim(x, v, [[1, 0], [1, 0]]))  # both arrive
    s(sim(x, v, [[1, 0], [0, 0]]))  # bead 0 stays, bead 1 bounced off
    f, bead, kind, g = s.samples().wall_impacts
    assert f.tolist() == [1, 1] and bead.tolist() == [0, 1] and kind.tolist() == [0, 0]
    R_eff = R * math.sqrt(R_DRUM / (R_DRUM - R))
    v0 = math.sqrt(0.1 ** 2 + 16 / 15 * Y_SOFT * math.sqrt(R_eff) * 1e-6 ** 2.5 / 6e-5)
    H = impact_heat(v0, 6e-5, R_eff, Y, 1.0)
    assert g[0] == pytest.approx(H, rel=1e-6)
    t_soft = impact_duration(v0, 6e-5, R_eff, Y_SOFT)
    assert 0.02 / t_soft > 5  # the weight matters
    assert g[1] == pytest.approx(H * 0.02 / t_soft, rel=1e-6)
