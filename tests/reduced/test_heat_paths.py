"""The gas gap and wall radiation in the reduced model (`reduced.heat_paths`): each path
against its closed form or an independent integration of its formula, in the replay and in the
renewal modes; ledger and invariants with every path on; switched off, the results of before."""
import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from reduced import bead, gas_gap, heat_paths
from reduced import radiation as rad
from reduced.contacts import Environment
from reduced.ensemble import EnsembleSettings, run_ensemble
from reduced.gas_gap_table import build_table
from reduced.heat_paths import (GAP_CODE_BEYOND, GAP_CODE_MAX, LAYER_CAP, LAYER_CYLINDER,
                                LAYER_FREE, PathConstants)
from reduced.law import C_DRY, C_ICE
from reduced.network import (ContactNetwork, NearRuns, PairImpacts, PairRuns, PathFrames,
                             WallImpacts, WallRuns, check_network, network_from_text,
                             network_to_text)

from .conftest import M_D, T_SUB, T_W, small_environment

R_BEAD, R_DRUM, CUTOFF = 0.0025, 0.06, 5e-4
# the paper scene's vapour (scenes/paper_drum.toml defaults, scenes/README.md)
GAS = dict(conductivity=0.016, heat_capacity=1860.0, molar_mass=0.018015, pressure=50.0,
           accommodation=0.7)
T0 = 233.15


def table(roughness=0.0):
    return build_table(**GAS, roughness=roughness, cutoff=CUTOFF, bead_radius=R_BEAD,
                       drum_radius=R_DRUM, T_low=T0, T_high=T_W)


def constants(gas=True, c_wall=0.0, c_free=0.0, roughness=0.0):
    return PathConstants(table(roughness) if gas else None, c_wall, c_free,
                         c_wall > 0 or c_free > 0, T0, T_W)


def path_network(n_beads, n_frames, cyl=GAP_CODE_BEYOND, cap=GAP_CODE_BEYOND, layer=0,
                 near=(), g_wall=0.0):
    """Every frame alike: gap codes and layer flags per bead (scalars or arrays), near pairs
    (i, j, h, w) present in every frame, optionally a Hertz wall contact g_wall on every bead."""
    full = lambda v: np.ascontiguousarray(np.broadcast_to(  # noqa: E731
        np.asarray(v, np.uint8), (n_frames, n_beads)))
    z = np.zeros(0, np.int32)
    zf = np.zeros(0, np.float32)
    wb = np.arange(n_beads, dtype=np.int32) if g_wall > 0 else z
    ni = np.array([p[0] for p in near], np.int32)
    nj = np.array([p[1] for p in near], np.int32)
    near_runs = NearRuns(ni, nj, np.zeros(ni.size, np.int32), np.full(ni.size, n_frames, np.int32),
                         np.array([p[3] for p in near], np.float32),
                         np.array([p[2] for p in near], np.float32))
    return ContactNetwork(
        0.02, n_frames, n_beads,
        WallRuns(wb, np.zeros(wb.size, np.int32), np.full(wb.size, n_frames, np.int32),
                 np.full(wb.size, g_wall, np.float32)),
        WallRuns(z, z, z, zf), PairRuns(z, z, z, z, zf),
        paths=PathFrames(CUTOFF, full(cyl), full(cap), full(layer), near_runs))


def env_for(net, c, caps=False, wall=True):
    base = small_environment()
    return Environment(base.walls, base.pairs, network=net, heated_caps=caps,
                       paths=heat_paths.build(net, c, caps, wall))


def settings(**kw):
    base = dict(replicates=1, beads=1, batch=1, duration=200.0, every=1.0, limit=0.07,
                T_wall=T_W, lam_wall=16.0, T0=T0, X0=0.33, seed=5, force_mode="replay",
                drying=False, stop_when_dry=False)
    base.update(kw)
    return EnsembleSettings(**base)


def lens_wall(T_gas, h, k2):
    """The gas conductance from the formula itself (not the table)."""
    l = gas_gap.modified_mean_free_path(GAS["conductivity"], GAS["heat_capacity"],
                                        GAS["molar_mass"], GAS["pressure"], T_gas,
                                        GAS["accommodation"])
    return gas_gap.lens_conductance(GAS["conductivity"], h + l, R_BEAD, k2)


@pytest.mark.parametrize("mode", ["replay", "exact", "coarse"])
def test_gas_gap_to_the_wall_matches_the_lens_integral(law, mode):
    """One bead a fixed gap from the cylinder, no contact: it warms through the gas alone at
    the rate of `lens_conductance` at the gap's mean temperature (an independent integration
    of the formula; every mode: the replay per frame, the walk and the gamma draw per step)."""
    code = 102
    h = code * CUTOFF / GAP_CODE_MAX
    net = path_network(1, 500, cyl=code)
    st = settings(duration=600.0, every=600.0, force_mode=mode,
                  time_step=None if mode == "replay" else 0.5)
    res = run_ensemble(law, env_for(net, constants(), wall=False), st)
    assert res.mode == mode
    m_c = M_D * (law[C_DRY] + 0.33 * law[C_ICE])
    sol = solve_ivp(lambda t, T: [lens_wall(0.5 * (T[0] + T_W), h, -1.0 / R_DRUM)
                                  * (T_W - T[0]) / m_c], (0.0, 600.0), [T0], rtol=1e-11,
                    atol=1e-11)
    rise = sol.y[0, -1] - T0
    assert rise > 20.0  # a real test: the bead took up a good part of the 60 K
    # frozen coefficients per frame (0.02 s) or per step (0.5 s) and the table's 1e-7
    tol = 2e-6 if mode == "replay" else 2e-4
    assert res.T[0, 0] - T0 == pytest.approx(rise, rel=tol)
    assert res.energy_closure < 1e-12


def test_a_gap_beyond_the_cutoff_and_a_cold_cap_carry_no_gas(law):
    net = path_network(2, 100, cyl=np.array([GAP_CODE_BEYOND, GAP_CODE_BEYOND]),
                       cap=np.array([GAP_CODE_BEYOND, 0]))
    st = settings(beads=2, batch=2, duration=2.0, every=2.0)
    cold = run_ensemble(law, env_for(net, constants(), caps=False, wall=False), st)
    assert np.all(cold.T == T0)
    hot = run_ensemble(law, env_for(net, constants(), caps=True, wall=False), st)
    assert hot.T[0, 0] == T0 and hot.T[0, 1] > T0
    # on the flat cap: Schlünder's coefficient over the projected disc
    m_c = M_D * (law[C_DRY] + 0.33 * law[C_ICE])
    K = lens_wall(0.5 * (T0 + T_W), 0.0, 0.0)
    assert hot.T[0, 1] - T0 == pytest.approx((T_W - T0) * (1 - math.exp(-K * 2.0 / m_c)),
                                             rel=1e-3)


C_WALL = rad.SIGMA * rad.parallel_plate_emissivity(0.9, 0.9) * math.pi * R_BEAD ** 2 / 0.8
C_FREE = 0.4 * C_WALL


@pytest.mark.parametrize("flags, caps, c", [
    (LAYER_CYLINDER, False, C_WALL), (LAYER_CYLINDER | LAYER_FREE, False, C_WALL),
    (LAYER_CAP | LAYER_FREE, True, C_WALL), (LAYER_CAP | LAYER_FREE, False, C_FREE),
    (LAYER_FREE, True, C_FREE), (LAYER_CAP, False, 0.0), (0, True, 0.0)])
def test_radiation_to_a_bead_on_the_plateau_is_sigma_eps_A_times_Tw4_minus_T4(law, flags, caps,
                                                                              c):
    """A bead held at T_sub by sublimation takes exactly c (T_w^4 - T_sub^4) per second, c by
    its layer: the wall layer of the cylinder, of a cap only when the caps are heated, else
    the free surface, else (inside the bed) none; the ledger closes."""
    net = path_network(1, 200, layer=flags)
    st = settings(duration=10.0, every=10.0, T0=T_SUB, drying=True)
    res = run_ensemble(law, env_for(net, constants(False, C_WALL, C_FREE), caps=caps), st)
    assert res.T[0, 0] == T_SUB and res.X[0, 0] < 0.33 or c == 0.0
    assert res.wall_heat[0, 0] == pytest.approx(c * (T_W ** 4 - T_SUB ** 4) * 10.0, rel=1e-9,
                                                abs=1e-300)
    if c > 0:
        assert res.energy_closure < 1e-12


_I64 = np.zeros(2, np.int64)


def _replay_records(law, net, pe, n, T, X, heat, roles, near, impacts):
    """The replay kernel's records for one pass through `net` with the recorded roles `roles`
    (beads and roles alike), no bead-bead contacts and output rows of one row."""
    from reduced.kernel import N_OUT, Beads, Rows, Run
    from reduced.kernel_replay import Frames, ReplayPaths
    from reduced.pressure import no_law_steps
    from reduced.rng import spawn_states

    nb = net.n_beads
    nan = np.full((1, nb), np.nan)
    run = Run(law, T_W, 16.0, 0.02, 0.0, n, n, 0.07, nb, np.zeros(0), no_law_steps())
    beads = Beads(T, X, heat, nan.copy(), nan.copy(), spawn_states(1, 1), nan.copy(), nan.copy(),
                  np.zeros_like(T))
    rows = Rows(np.zeros((1, 1, N_OUT)), np.linspace(0, 0.33, 3), np.zeros((1, 1, 2)))
    frames = Frames(np.zeros((1, 1), np.int64), roles[None, :], roles[None, None, :],
                    np.zeros((net.n_frames, nb)), np.zeros(net.n_frames + 1, np.int64),
                    _I64[:0], _I64[:0], np.zeros(0))
    pf = net.paths
    paths = ReplayPaths(pe.pk, pe.G, pf.cyl_code, pf.cap_code, pf.layer)
    return run, beads, rows, frames, paths, near, impacts

def test_gas_between_beads_is_the_sphere_sphere_lens_and_conserves_heat(law):
    """Bead 0 on the cylinder through the gas, bead 1 only a near neighbour of it (gap h,
    inside the cut-off 60 % of the frames): the two-bead system integrated from the formulas.
    The replay kernel is called on one pass through the window with the recorded roles (the
    ensemble would give the two beads new roles at the window's end)."""
    from reduced.kernel_replay import ImpactFrames, NearFrames, make_replay

    h, w, n = 1.5e-4, 0.6, 45000
    net = path_network(2, n + 1, cyl=np.array([0, GAP_CODE_BEYOND], np.uint8),
                       near=[(0, 1, h, w)])
    pe = heat_paths.build(net, constants(), False, False)
    replay = make_replay(False, False, False, True, False, False)
    T = np.full((1, 2), T0)
    X = np.full((1, 2), 0.33)
    heat = np.zeros((1, 2))
    no_impacts = ImpactFrames(_I64, _I64[:0], np.zeros(0), _I64, _I64[:0], _I64[:0],
                              np.zeros(0))
    replay(*_replay_records(law, net, pe, n, T, X, heat, np.array([0, 1]),
                            NearFrames(*net.near_frames()), no_impacts))
    m_c = M_D * (law[C_DRY] + 0.33 * law[C_ICE])

    def rhs(t, T):
        qw = lens_wall(0.5 * (T[0] + T_W), 0.0, -1.0 / R_DRUM) * (T_W - T[0])
        qp = w * lens_wall(0.5 * (T[0] + T[1]), h, 1.0 / R_BEAD) * (T[0] - T[1])
        return [(qw - qp) / m_c, qp / m_c]

    sol = solve_ivp(rhs, (0.0, n * 0.02), [T0, T0], rtol=1e-11, atol=1e-11)
    assert sol.y[1, -1] - T0 > 10.0
    # operator splitting per 0.02 s frame (wall, then pairs) and frozen coefficients
    assert T[0] - T0 == pytest.approx(sol.y[:, -1] - T0, rel=5e-4)
    stored = m_c * (T[0] - T0).sum()
    assert stored == pytest.approx(heat.sum(), rel=1e-12)


def test_renewal_near_pairs_and_phi_keep_the_recorded_means():
    rng = np.random.default_rng(1)
    n_frames, n_beads = 400, 12
    near = [(i, j, float(rng.uniform(0, CUTOFF)), float(rng.uniform(0.2, 1.0)))
            for i in range(n_beads) for j in range(i + 1, n_beads) if rng.random() < 0.3]
    codes = rng.integers(0, 256, (n_frames, n_beads)).astype(np.uint8)
    net = path_network(n_beads, n_frames, cyl=codes, near=near)
    pe = heat_paths.build(net, constants(), False, True)
    weight = np.array([p[3] for p in near]) * n_frames
    Z = 2 * weight.sum() / (n_frames * n_beads)
    assert pe.near_coordination == pytest.approx(Z)
    assert pe.near_slots == math.ceil(Z)
    g = np.array([lens_wall(T_W, p[2], 1.0 / R_BEAD) for p in near])
    mean_g = (weight * g).sum() / weight.sum()
    assert pe.near_samples.mean() * pe.near_slots == pytest.approx(Z * mean_g, rel=1e-5)
    # the gas exposure at the reference temperature: the formula at every recorded gap
    E = heat_paths.E_GAS
    inside = codes != GAP_CODE_BEYOND
    hh = codes * CUTOFF / GAP_CODE_MAX
    expect = np.mean([[lens_wall(T_W, hh[f, b], -1 / R_DRUM) if inside[f, b] else 0.0
                       for b in range(n_beads)] for f in range(0, n_frames, 40)])
    sample = np.mean([[pe.cumulative[f + 1, b, E] - pe.cumulative[f, b, E]
                       for b in range(n_beads)] for f in range(0, n_frames, 40)]) / net.frame_dt
    assert sample == pytest.approx(expect, rel=1e-5)
    assert pe.phi_wall[-1] == pytest.approx(1.0) and pe.phi_pair[-1] == pytest.approx(1.0)
    # a colder gas has a shorter mean free path: more conductance
    assert np.all(np.diff(pe.phi_wall) < 0) and np.all(np.diff(pe.phi_pair) < 0)


def test_network_path_fields_round_trip_and_malformed_ones_are_refused():
    rng = np.random.default_rng(2)
    net = path_network(6, 50, cyl=rng.integers(0, 256, (50, 6)).astype(np.uint8),
                       layer=rng.integers(0, 8, (50, 6)).astype(np.uint8),
                       near=[(0, 1, 1e-4, 0.5), (2, 5, 0.0, 1.0)])
    check_network(net)
    back = network_from_text(network_to_text(net))
    assert back.gas_cutoff == CUTOFF
    for k in ("cyl_code", "cap_code", "layer"):
        assert np.array_equal(getattr(net.paths, k), getattr(back.paths, k)), k
    for k in ("i", "j", "f0", "f1", "w", "h"):
        assert np.array_equal(getattr(net.paths.near, k), getattr(back.paths.near, k)), k
    assert back.paths.cyl_code.dtype == np.uint8
    pf = net.paths
    with pytest.raises(ValueError, match="duty"):
        check_network(replace(net, paths=replace(pf, near=replace(
            pf.near, w=np.array([0.5, 1.5], np.float32)))))
    with pytest.raises(ValueError, match="one byte per frame"):
        check_network(replace(net, paths=replace(pf, layer=pf.layer[:-1])))
    with pytest.raises(ValueError, match="no gas-gap or radiation geometry"):
        heat_paths.build(replace(net, paths=None), constants(), False, True)


def _replay_once(law, net, pe, n, T_start, coll=True):
    """One pass of the replay kernel through `net` with the recorded roles (no wrap), from
    the bead temperatures T_start; returns (T, X, wall heat) of the beads."""
    from reduced.kernel_replay import ImpactFrames, NearFrames, make_replay

    nb = net.n_beads
    replay = make_replay(False, False, False, False, False, False, coll)
    T = np.array([T_start], float)
    X = np.full((1, nb), 0.33)
    heat = np.zeros((1, nb))
    no_near = NearFrames(_I64, _I64[:0], _I64[:0], np.zeros(0), np.zeros(0))
    impacts = ImpactFrames(*net.wall_impact_frames(False), *net.pair_impact_frames())
    replay(*_replay_records(law, net, pe, n, T, X, heat, np.arange(nb), no_near, impacts))
    return T[0], X[0], heat[0]


def _inverse_b(law, X=0.33):
    """1/sqrt(rho c k) of a bead from the law's numbers (S = 1)."""
    rho_c = M_D * (law[C_DRY] + X * law[C_ICE]) / (math.pi / 6 * 0.005 ** 3)
    return 1.0 / math.sqrt(rho_c * bead.conductivity(law, X))


def test_a_recorded_impact_delivers_sun_and_chen_s_heat_with_the_bead_s_effusivity(law):
    """Bead 0 hit by the wall at frame 2 (geometry g_w), then bead 0 hits bead 1 at frame 5
    (g_p): the wall impact is one exact exchange with H = g_w b_0, the pair impact one exact
    two-body exchange with H = g_p / (1/b_0 + 1/b_1); nothing else moves heat."""
    g_w, g_p = 4e-8, 3e-8
    net = replace(path_network(2, 10),
                  wall_impacts=WallImpacts(np.array([2], np.int32), np.array([0], np.int32),
                                           np.array([0], np.uint8), np.array([g_w], np.float32)),
                  pair_impacts=PairImpacts(np.array([5], np.int32), np.array([0], np.int32),
                                           np.array([1], np.int32), np.array([g_p], np.float32)))
    check_network(net)
    c = replace(constants(gas=False), collisional=True)
    pe = heat_paths.build(net, c, False, False)
    T, X, heat = _replay_once(law, net, pe, 9, [T0, T0])
    m_c = M_D * (law[C_DRY] + 0.33 * law[C_ICE])
    H_w = float(np.float32(g_w)) / _inverse_b(law)
    T0_after = T_W - (T_W - T0) * math.exp(-H_w / m_c)
    H_p = float(np.float32(g_p)) / (2.0 * _inverse_b(law))
    # two equal beads: the difference decays by exp(-2 H / (m c))
    d = (T0_after - T0) * math.exp(-2.0 * H_p / m_c)
    mean = 0.5 * (T0_after + T0)
    assert T[0] == pytest.approx(mean + 0.5 * d, rel=1e-12)
    assert T[1] == pytest.approx(mean - 0.5 * d, rel=1e-12)
    assert T0_after - T0 > 1e-3  # the impact did something measurable
    assert heat.sum() == pytest.approx(m_c * (T0_after - T0), rel=1e-12)
    # the sampler's geometry times b is the DEM's impact heat (one formula for both)
    from dem.thermal.collisional import impact_heat, wall_impact_geometry

    x = np.array([[0.0, -(R_DRUM - R_BEAD) - 1e-6, 0.0]])
    v = np.array([[0.0, -0.1, 0.0]])
    unit, t_soft = wall_impact_geometry(x, v, np.array([6e-5]), np.array([R_BEAD]), 0, 0,
                                        R_DRUM, 0.02, 1.5e10, 1.5e7)
    R_eff = R_BEAD * math.sqrt(R_DRUM / (R_DRUM - R_BEAD))
    assert unit / _inverse_b(law) == pytest.approx(
        impact_heat(0.1, 6e-5, R_eff, 1.5e10, _inverse_b(law)), rel=1e-3)  # v0 ~ v_n
    assert 1e-5 < t_soft < 1e-2


def test_renewal_impact_rates_are_the_recorded_ones():
    rng = np.random.default_rng(4)
    nf, nb, n = 300, 10, 500
    g = rng.uniform(1e-9, 5e-8, n).astype(np.float32)
    kind = rng.integers(0, 2, n).astype(np.uint8)
    net = replace(path_network(nb, nf),
                  wall_impacts=WallImpacts(rng.integers(0, nf, n).astype(np.int32),
                                           rng.integers(0, nb, n).astype(np.int32), kind, g),
                  pair_impacts=PairImpacts(np.arange(n, dtype=np.int32) % nf,
                                           np.zeros(n, np.int32), np.ones(n, np.int32), g))
    c = replace(constants(gas=False), collisional=True)
    window = nf * 0.02
    for caps in (False, True):
        pe = heat_paths.build(net, c, caps, False)
        keep = np.ones(n, bool) if caps else kind == 0
        assert pe.mu[heat_paths.E_IMPACT] == pytest.approx(
            g[keep].astype(float).sum() / (window * nb), rel=1e-6)
        assert pe.pair_impact_rate == pytest.approx(2 * g.astype(float).sum() / (window * nb),
                                                    rel=1e-6)
    with pytest.raises(ValueError, match="no impacts.*recalibrate"):
        heat_paths.build(path_network(nb, nf), c, False, False)

