"""The gas gap and wall radiation in the reduced model (docs/model.md §5): the scene's
constants packed for the kernels, and every bead's exposures from the calibration window's
recorded geometry (the path fields of `reduced.network.ContactNetwork`).

The paths are the thermal DEM's (`dem.thermal.paths`), one definition for both models:

* gas to the wall: ``G_cyl(h + l(T_m) + delta)`` while the bead's surface is within the cut-off
  of the cylinder (``G_cap`` for a heated end cap), ``T_m = (T + T_wall)/2``
  (`reduced.gas_gap_table`);
* radiation: ``c_wall (T_w^2 + T^2)(T_w + T)`` in the wall layer (the centre within one
  diameter of the cylinder or a heated cap), else ``c_free (...)`` on the free surface;
* gas between beads: ``G_pair(h + l(T_ij) + delta)`` for the pairs whose surfaces are within
  the cut-off.

The replay (`reduced.kernel_replay`) applies them frame by frame to the recorded gaps, flags and
near pairs. The renewal modes (`reduced.kernel`: a batch of another size than the recorded bed,
or steps spanning many wall cycles) see a bead's four wall exposures over a step, per recorded
bead and frame: ``A = 2a`` (the contact geometry), ``B`` the gas conductance at the reference
mean free path ``l(T_ref)`` [W/K], ``W`` and ``F`` the wall-layer and free-surface indicators. A
step's conductance is ``(c_A A + phi(T_m) B + c_W W + c_F F) / dt`` with the coefficients frozen
at the step's start: ``c_A = lam_iw s``, radiation's ``c (T_w^2 + T^2)(T_w + T)`` exactly, and
``phi(T_m) = <G(h + l(T_m) + delta)> / <G(h + l(T_ref) + delta)>`` over the recorded near-wall
gaps (exact for the mean; within a few per cent for any one gap, since l ~ 0.3 mm dominates
the 0-0.5 mm gaps at 0.5 mbar).

* walk (steps shorter than a few wall cycles): each bead plays one recorded bead's series from
  a random frame and takes a new role at the window's end; its step's exposures are differences
  of the series' cumulative sums;
* coarse (steps spanning many cycles): one gamma draw of the step's combined exposure
  ``c . E`` with mean ``c . mu dt`` and variance ``c' Sigma c dt``, ``mu`` the DEM's mean rates
  and ``Sigma`` their covariance rates at a lag of a third of the window (as the contact's
  `exposure_variance_rate`): one draw keeps the correlation of the paths (a bead near the wall
  gets all of them at once);
* bead-bead gas: `near_slots` random matchings like the contacts' (`reduced.contacts`), ``Z_g``
  the mean number of near partners per bead, conductance samples ``G_pair(h + l(T_ref) +
  delta) w Z_g / n_slots`` (w the run's duty inside the cut-off) times ``phi_pair(T_ij)``, and
  the mean near-run length as the lifetime.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from reduced.gas_gap_table import (ROW_CAP, ROW_CYLINDER, ROW_PAIR, GasGapTable,
                                   mean_free_path, table_conductance)
from reduced.network import ContactNetwork

# layout of the packed constants `pk`
PK_L_REF, PK_T_REF, PK_ROUGH, PK_LN_L0, PK_D_LN_L, PK_CUTOFF = 0, 1, 2, 3, 4, 5
PK_RAD_WALL, PK_RAD_FREE = 6, 7  # [W/K^4]
PK_PHI_T0, PK_PHI_DT = 8, 9  # [K] first node and spacing of the phi tables (gas temperature)
# a pressure that changes during the run (reduced.pressure): the pressure l_ref is at [Pa], and
# the first node and spacing of the phi tables' pressure axis (ln p)
PK_P_REF, PK_P_LN0, PK_P_DLN = 10, 11, 12
PK_SIZE = 13

#: exposures of the renewal modes
E_CONTACT, E_GAS, E_WALL_LAYER, E_FREE, E_IMPACT = 0, 1, 2, 3, 4
N_EXPOSURES = 5
#: layer flag bits (`dem.thermal.path_geometry`; kept here so that reduced does not import dem)
LAYER_CYLINDER, LAYER_CAP, LAYER_FREE = 1, 2, 4
GAP_CODE_MAX, GAP_CODE_BEYOND = 254, 255
PHI_NODES = 33
PRESSURE_NODES = 17  # phi tables along ln p when the pressure changes during the run
MAX_NEAR_SAMPLES = 20000


@dataclass(frozen=True)
class PathConstants:
    """The scene's gas gap and radiation in SI (None / 0 for a path that is off)."""

    table: GasGapTable | None  # gas_conduction
    rad_wall: float = 0.0  # [W/K^4] sigma eps_WS A_cell of a wall-layer bead (radiation)
    rad_free: float = 0.0  # [W/K^4] sigma eps_s A_cell of a free-surface bead
    radiation: bool = False
    T_low: float = 200.0  # [K] the beads' temperatures stay in [T_low, T_high]
    T_high: float = 300.0
    collisional: bool = False  # collisional_conduction: the recorded impacts
    # a pressure that changes during the run (reduced.pressure): its lowest and highest [Pa];
    # the table's l_ref is at `table_pressure`. None: one pressure throughout
    pressure_range: tuple[float, float] | None = None
    table_pressure: float = 0.0

    @property
    def gas(self) -> bool:
        return self.table is not None


@dataclass(frozen=True)
class PathEnvironment:
    """What the kernels need of the paths, flat arrays (module docstring)."""

    constants: PathConstants
    pk: np.ndarray  # (PK_SIZE,)
    G: np.ndarray  # (3, nodes) gas table, or zeros
    phi_wall: np.ndarray  # (PHI_NODES,) phi of the wall's gas over the gas temperature
    phi_pair: np.ndarray  # (PHI_NODES,) the same for the near pairs
    mu: np.ndarray  # (5,) mean exposure rates (A [m], B [W/K], W, F [-], I [m^2 s^-1/2])
    sigma: np.ndarray  # (5, 5) their covariance rates [.. s]
    cumulative: np.ndarray  # (n_frames + 1, n_beads, 5) cumulative exposures [.. s]
    frame_dt: float
    near_slots: int
    near_samples: np.ndarray  # [W/K] at l(T_ref), times Z_g / near_slots
    near_lifetime_s: float
    near_coordination: float
    pair_impact_rate: float = 0.0  # [m^2 s^-1/2] bead-bead impact geometry per bead and second
    # (n_p, PHI_NODES) phi along the pressure nodes of `pk` (PK_P_LN0, PK_P_DLN) when the
    # pressure changes during the run; else (1, PHI_NODES), phi_wall and phi_pair themselves
    phi_wall_p: np.ndarray | None = None
    phi_pair_p: np.ndarray | None = None

    def __post_init__(self):
        if self.phi_wall_p is None:
            object.__setattr__(self, "phi_wall_p", np.ascontiguousarray(self.phi_wall[None, :]))
        if self.phi_pair_p is None:
            object.__setattr__(self, "phi_pair_p", np.ascontiguousarray(self.phi_pair[None, :]))

    def mean_conductance(self, lam_size_wall: float) -> float:
        """Mean wall conductance of a bead [W/K] at its fastest (the wall's temperature for the
        gas and radiation, `lam_size_wall` = lam_iw s for the contact)."""
        Tw = self.constants.T_high
        fr = 4.0 * Tw ** 3
        return (lam_size_wall * self.mu[E_CONTACT] + self.phi_wall_p.max() * self.mu[E_GAS]
                + self.constants.rad_wall * fr * self.mu[E_WALL_LAYER]
                + self.constants.rad_free * fr * self.mu[E_FREE])


def pack(c: PathConstants) -> tuple[np.ndarray, np.ndarray]:
    pk = np.zeros(PK_SIZE)
    G = np.zeros((3, 2))
    if c.table is not None:
        t = c.table
        pk[PK_L_REF], pk[PK_T_REF], pk[PK_ROUGH] = t.l_ref, t.T_ref, t.roughness
        pk[PK_LN_L0], pk[PK_D_LN_L], pk[PK_CUTOFF] = t.ln_L0, t.d_ln_L, t.cutoff
        G = np.ascontiguousarray(t.G)
    else:
        pk[PK_T_REF], pk[PK_D_LN_L] = 1.0, 1.0
    pk[PK_RAD_WALL], pk[PK_RAD_FREE] = c.rad_wall, c.rad_free
    pk[PK_PHI_T0] = c.T_low
    pk[PK_PHI_DT] = max(c.T_high - c.T_low, 1e-9) / (PHI_NODES - 1)
    pk[PK_P_REF] = c.table_pressure
    if c.pressure_range is not None:
        lo, hi = c.pressure_range
        pk[PK_P_LN0] = math.log(lo)
        pk[PK_P_DLN] = max(math.log(hi / lo), 1e-12) / (PRESSURE_NODES - 1)
    return pk, G


def pressure_nodes(pk: np.ndarray) -> np.ndarray:
    """The pressures [Pa] of the phi tables' nodes (`PathConstants.pressure_range`)."""
    return np.exp(pk[PK_P_LN0] + pk[PK_P_DLN] * np.arange(PRESSURE_NODES))


def pk_at_pressure(pk: np.ndarray, pressure: float) -> np.ndarray:
    """A copy of `pk` whose mean free path is that at `pressure` [Pa] (l ~ 1/p)."""
    out = np.array(pk, dtype=float)
    scale_mean_free_path(pk, out, pressure)
    return out


def _gas(G, row, pk, h, T_gas):
    """`gas_conductance` of every gap in the array h [m] at one gas temperature [W/K]."""
    h = np.asarray(h, float)
    return _gas_many(G, row, pk, h.ravel(), float(T_gas)).reshape(h.shape)


@njit(cache=True)
def _gas_many(G, row, pk, h, T_gas):
    out = np.empty(h.shape[0])
    for k in range(h.shape[0]):
        out[k] = gas_conductance(G, row, pk, h[k], T_gas)
    return out


def build(net: ContactNetwork, c: PathConstants, heated_caps: bool, wall: bool
          ) -> PathEnvironment:
    """The path environment of a scene from a network with the path geometry (ValueError when
    the network has none)."""
    if not net.has_paths:
        raise ValueError("the statistics hold no gas-gap or radiation geometry")
    if c.collisional and not net.has_impacts:
        raise ValueError("the statistics hold no impacts (made before lyodrum recorded them): "
                         "recalibrate (`lyodrum calibrate`) for collisional conduction")
    pk, G = pack(c)
    nf, nb = net.n_frames, net.n_beads
    E = np.zeros((nf, nb, N_EXPOSURES))
    if wall:
        E[:, :, E_CONTACT] = net.wall_frames(heated_caps)
    T_nodes = c.T_low + pk[PK_PHI_DT] * np.arange(PHI_NODES)
    phi_wall = np.ones(PHI_NODES)
    phi_pair = np.ones(PHI_NODES)
    near = (0, np.zeros(1), 1.0, 0.0)
    phi_wall_p = phi_pair_p = None
    if c.gas:
        cut = c.table.cutoff
        parts = ([(net.paths.cyl_code, ROW_CYLINDER)]
                 + ([(net.paths.cap_code, ROW_CAP)] if heated_caps else []))
        counts = []
        for codes, row in parts:
            inside = codes != GAP_CODE_BEYOND
            h = codes.astype(float) * (cut / GAP_CODE_MAX)
            E[:, :, E_GAS] += np.where(inside, _gas(G, row, pk, h, c.table.T_ref), 0.0)
            counts.append((np.bincount(codes[inside].ravel(), minlength=GAP_CODE_MAX + 1), row))
        h_codes = np.arange(GAP_CODE_MAX + 1) * (cut / GAP_CODE_MAX)
        ref = sum((n * _gas(G, row, pk, h_codes, c.table.T_ref)).sum() for n, row in counts)
        if ref > 0:
            phi_wall = _wall_phi(G, counts, pk, h_codes, ref, T_nodes)
        near = _near_pairs(net, G, pk, c.table.T_ref, T_nodes)
        phi_pair = near[4]
        if c.pressure_range is not None:
            # the same ratios to the reference exposure B (at the table's pressure), with the
            # mean free path of each pressure node
            phi_wall_p = np.empty((PRESSURE_NODES, PHI_NODES))
            phi_pair_p = np.empty((PRESSURE_NODES, PHI_NODES))
            for q, pressure in enumerate(pressure_nodes(pk)):
                pq = pk_at_pressure(pk, pressure)
                phi_wall_p[q] = _wall_phi(G, counts, pq, h_codes, ref, T_nodes) if ref > 0 else 1.0
                phi_pair_p[q] = _near_phi(net, G, pk, pq, c.table.T_ref, T_nodes)
    if c.radiation:
        lay = net.paths.layer
        wl = (lay & LAYER_CYLINDER) != 0
        if heated_caps:
            wl |= (lay & LAYER_CAP) != 0
        E[:, :, E_WALL_LAYER] = wl
        E[:, :, E_FREE] = (~wl) & ((lay & LAYER_FREE) != 0)
    dt = net.frame_dt
    pair_rate = 0.0
    if c.collisional:
        w = net.wall_impacts
        keep = np.ones(w.frame.size, bool) if heated_caps else w.kind == 0
        np.add.at(E[:, :, E_IMPACT], (w.frame[keep], w.bead[keep]), w.g[keep].astype(float) / dt)
        pair_rate = 2.0 * float(net.pair_impacts.g.astype(float).sum()) / (net.window_s * nb)
    mu = E.mean(axis=(0, 1))
    C = np.zeros((nf + 1, nb, N_EXPOSURES))
    np.cumsum(E * dt, axis=0, out=C[1:])
    sigma = _covariance_rate(C, dt)
    return PathEnvironment(c, pk, G, phi_wall, phi_pair, mu, sigma, C, dt, near[0], near[1],
                           near[2], near[3], pair_rate, phi_wall_p, phi_pair_p)


def _covariance_rate(C, dt, lag_fraction=1.0 / 3.0):
    """Cov[exposures over a lag] / lag across beads and start times (`coupling.statistics.calibration.
    exposure_variance_rate` for the contact): zeros when the window is too short."""
    n = C.shape[0] - 1
    L = int(n * lag_fraction)
    if L < 2 or n - L < 2:
        return np.zeros((N_EXPOSURES, N_EXPOSURES))
    inc = (C[L:] - C[:-L]).reshape(-1, N_EXPOSURES)
    return np.atleast_2d(np.cov(inc, rowvar=False, bias=True)) / (L * dt)


def _near_pairs(net, G, pk, T_ref, T_nodes):
    """(slots, samples, lifetime, Z_g, phi_pair) of the bead-bead gas (module docstring)."""
    near = net.paths.near
    length = (near.f1 - near.f0).astype(float)
    weight = near.w * length  # frames inside the cut-off
    if weight.sum() <= 0.0:
        return 0, np.zeros(1), 1.0, 0.0, np.ones(T_nodes.size)
    h = near.h.astype(float)
    g_ref = _gas(G, ROW_PAIR, pk, h, T_ref)
    Z = 2.0 * weight.sum() / (net.n_frames * net.n_beads)
    slots = max(1, int(math.ceil(Z - 1e-9)))
    rng = np.random.default_rng(12345)  # a fixed thinning: the samples are part of the model
    pick = rng.choice(h.size, size=min(MAX_NEAR_SAMPLES, h.size), p=weight / weight.sum())
    # the time-weighted mean conductance of a near pair, kept exactly by the thinned samples
    g_mean = (weight * g_ref).sum() / weight.sum()
    samples = g_ref[pick] * (g_mean / g_ref[pick].mean()) * (Z / slots)
    lifetime = float(length.mean() * net.frame_dt)
    return slots, samples, lifetime, Z, _near_phi(net, G, pk, pk, T_ref, T_nodes)


def _wall_phi(G, counts, pk, h_codes, ref, T_nodes):
    """phi_wall over the gas temperature nodes: the recorded gaps' conductance (`counts`: how
    often each gap code was seen, per wall row) with the mean free path of `pk`, against `ref`."""
    return np.array([sum((n * _gas(G, row, pk, h_codes, T)).sum() for n, row in counts) / ref
                     for T in T_nodes])


def _near_phi(net, G, pk_ref, pk, T_ref, T_nodes):
    """phi_pair over the gas temperature nodes: the near pairs' time-weighted mean conductance
    with the mean free path of `pk` against that of `pk_ref` at T_ref (ones without pairs)."""
    near = net.paths.near
    weight = near.w * (near.f1 - near.f0).astype(float)
    h = near.h.astype(float)
    ref = (weight * _gas(G, ROW_PAIR, pk_ref, h, T_ref)).sum()
    if not ref > 0.0:
        return np.ones(T_nodes.size)
    return np.array([(weight * _gas(G, ROW_PAIR, pk, h, T)).sum() / ref for T in T_nodes])


@njit(cache=True)
def phi_at(phi, pk, T_gas):
    """phi at the gas temperature T_gas by linear interpolation (clipped to the table)."""
    u = (T_gas - pk[PK_PHI_T0]) / pk[PK_PHI_DT]
    n = phi.shape[0]
    if u <= 0.0:
        return phi[0]
    if u >= n - 1:
        return phi[n - 1]
    k = int(u)
    f = u - k
    return phi[k] * (1.0 - f) + phi[k + 1] * f


@njit(cache=True)
def phi_at_pressure(phi, pk, T_gas, pressure):
    """phi (n_p, PHI_NODES) at the gas temperature and pressure: linear in T, linear in ln p
    between the pressure nodes (clipped); one row: `phi_at` of it, the pressure unused."""
    n = phi.shape[0]
    if n == 1:
        return phi_at(phi[0], pk, T_gas)
    u = (math.log(pressure) - pk[PK_P_LN0]) / pk[PK_P_DLN]
    if u <= 0.0:
        return phi_at(phi[0], pk, T_gas)
    if u >= n - 1:
        return phi_at(phi[n - 1], pk, T_gas)
    k = int(u)
    f = u - k
    return phi_at(phi[k], pk, T_gas) * (1.0 - f) + phi_at(phi[k + 1], pk, T_gas) * f


@njit(cache=True)
def scale_mean_free_path(pk, out, pressure):
    """`out` = `pk` with the mean free path at `pressure` [Pa]: l ~ 1/p at constant gas
    properties (`reduced.gas_gap.modified_mean_free_path`)."""
    out[:] = pk
    out[PK_L_REF] = pk[PK_L_REF] * pk[PK_P_REF] / pressure


@njit(cache=True)
def radiation_factor(T_wall, T):
    """(T_w^2 + T^2)(T_w + T) [K^3]: K_rad = c times it (`dem.thermal.radiation_view`)."""
    return (T_wall * T_wall + T * T) * (T_wall + T)


@njit(cache=True)
def gas_conductance(G, row, pk, h, T_gas):
    """The gas conductance [W/K] of a gap h [m] of geometry `row` at the gas temperature: the
    table of `reduced.gas_gap_table` at h + l(T_gas) + delta."""
    return table_conductance(G, row, pk[PK_LN_L0], pk[PK_D_LN_L],
                             h + mean_free_path(pk[PK_L_REF], pk[PK_T_REF], T_gas)
                             + pk[PK_ROUGH])


@njit(cache=True)
def wall_gas(G, pk, code, row, T_gas):
    """The gas conductance [W/K] of a coded gap at the gas temperature (0 beyond the cut-off)."""
    if code == GAP_CODE_BEYOND:
        return 0.0
    return gas_conductance(G, row, pk, code * pk[PK_CUTOFF] / GAP_CODE_MAX, T_gas)


@njit(cache=True)
def pair_gas(G, pk, h, T_gas):
    """The gas conductance [W/K] of a bead pair a gap h [m] apart."""
    return gas_conductance(G, ROW_PAIR, pk, h, T_gas)
