"""The penetration model of Schlünder and Mollekopf (1984) for vacuum contact drying of an agitated
bed: the bed-average continuum estimate industry uses (docs/model.md §7; docs/sources.md §4).

The bed is one well-mixed state ``(T, X)`` that follows the bead law of docs/model.md §1 (heating,
sublimation at T_sub, then the hygroscopic period along the desorption isobar, Tsotsas and
Schlünder). Heat reaches it through the covered wall ``A_W`` with the coefficient

    1/alpha = 1/alpha_WP + 1/alpha_SB

* wall to first particle layer ``alpha_WP = alpha_contact + phi_A alpha_WP* + alpha_rad`` with the
  paths the scene switches on: the static Hertz contacts of the beads on the wall
  (``alpha_contact = sum_wall 2 lam_ij a / A_W``, docs/model.md §2), Schlünder's gas-gap coefficient
  (`reduced.gas_gap`) and the linearised radiation ``4 C_WS T_m^3`` (`reduced.radiation`);
* the bed: a packed bed at rest for the contact time ``t_R``, then perfectly mixed. Without a
  phase change ``alpha_bed = (2/sqrt(pi)) sqrt((rho c lam)_bed / t_R)``; while ice sublimates,
  the front moves as a one-phase Stefan problem and ``alpha_SB = alpha_bed / erf(zeta)``,
  ``sqrt(pi) zeta exp(zeta^2) erf(zeta) = 1/Ph``,
  ``Ph = rho_dry (X - X_des) dh_sub / ((rho c)_bed (T_W - T_sub))`` (the bed's current mean ice:
  after each mixing the bed is uniform again); on the isobar ``c`` is the apparent capacity.
  ``lam_bed = phi Z K_pair / (pi d)`` (the affine estimate of a packing of volume fraction
  ``phi`` with ``Z`` pair conductances ``K_pair`` per bead: Hertz ``2 lam a`` and/or the
  sphere-sphere gas lens), plus the bed's radiative conductivity when radiation is on. When no
  path conducts inside the bed the bed side is dropped (``alpha = alpha_WP``, the first layer of
  lumped beads as an ideal sink) and the result says so.

With radiation the free bed surface also receives ``sigma eps_s A_s (T_W^4 - T^4)`` from the
uncovered wall (`reduced.radiation`). Drying-rate balance ``N m_d dh/dt = Q`` with ``h`` the bed's
stored heat per kg dry (`reduced.bead.stored_heat`), integrated as one ODE in ``h`` whose state
``(T, X)`` is the bead law's heating path (`reduced.bead.absorb`); stage switches are events.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import simpson, solve_ivp
from scipy.optimize import brentq
from scipy.special import erf

from reduced import bead, gas_gap, radiation
from reduced.gas_gap import GasInputs
from reduced.radiation import RadiationInputs
from reduced.law import DH_SUB, M_D, T_SUB, V_BEAD, X_DES


@dataclass(frozen=True)
class BedParameters:
    law: np.ndarray  # reduced.law record (S = 1)
    beads: int  # N
    diameter: float  # d [m]
    packing: float  # phi, solid volume fraction of the bed
    wall_area: float  # A_W [m^2], covered wall
    T_wall: float  # [K]
    lam_wall: float  # [W/(m K)]
    wall_contact_radii: float  # sum over beads on the wall of their mean Hertz radius [m] (0: off)
    wall_fixed_conductance: float  # [W/K] constant contact model (instead of the radii)
    coordination: float  # Z, bead-bead contacts per bead
    pair_radius: float  # mean Hertz radius of a bead-bead contact [m] (0: off)
    contact_time: float  # t_R [s]
    gas: GasInputs | None = None
    radiation: RadiationInputs | None = None


def neumann_root(Ph: float) -> float:
    """zeta of ``sqrt(pi) zeta exp(zeta^2) erf(zeta) = 1/Ph`` (one-phase Stefan problem)."""
    if not Ph > 0.0:
        return math.inf
    target = -math.log(Ph)
    g = lambda z: math.log(math.sqrt(math.pi) * z * math.erf(z)) + z * z - target  # noqa: E731
    return brentq(g, 1e-12, 40.0, xtol=1e-15, rtol=1e-13)


def coefficients(par: BedParameters, T: float, X: float) -> dict:
    """Every coefficient of the model at the bed state (T, X) [SI]; ``Q_W`` the total heat flow
    into the bed, ``Q_wall`` through the covered wall, ``Q_free`` radiation to the free surface."""
    p = par.law
    st = bead.stage(p, T, X)
    T_W = par.T_wall
    lam_b = bead.conductivity(p, X)
    sf = bead.size_factor(p, X)
    lam_h = bead.harmonic_mean(lam_b, par.lam_wall)
    a_contact = (2.0 * lam_h * sf * par.wall_contact_radii + par.wall_fixed_conductance) / par.wall_area
    a_gas = a_rad = 0.0
    K_pair = 2.0 * lam_b * sf * par.pair_radius
    lam_bed_rad = 0.0
    g = par.gas
    if g is not None:
        l_wall = gas_gap.modified_mean_free_path(g.conductivity, g.heat_capacity, g.molar_mass,
                                                 g.pressure, 0.5 * (T_W + T), g.accommodation)
        a_gas = g.coverage * gas_gap.schlunder_coefficient(g.conductivity, par.diameter, l_wall,
                                                           g.roughness)
        l_bed = gas_gap.modified_mean_free_path(g.conductivity, g.heat_capacity, g.molar_mass,
                                                g.pressure, T, g.accommodation)
        r = 0.5 * par.diameter
        K_pair += gas_gap.lens_conductance(g.conductivity, l_bed, r, 1.0 / r, 0.0, g.roughness)
    rd = par.radiation
    Q_free = 0.0
    if rd is not None:
        a_rad = radiation.linearised_coefficient(T_W, T, rd.eps_wall, rd.eps_bed)
        lam_bed_rad = radiation.bed_radiative_conductivity(T, par.diameter, rd.eps_bed)
        eps_s = radiation.free_surface_emissivity(rd.eps_wall, rd.eps_bed, rd.free_surface_area,
                                                  rd.open_wall_area)
        Q_free = radiation.net_flow(eps_s, rd.free_surface_area, T_W, T)
    a_WP = a_contact + a_gas + a_rad
    lam_bed = par.packing * par.coordination * K_pair / (math.pi * par.diameter) + lam_bed_rad
    rho_dry = par.packing * p[M_D] / p[V_BEAD]  # dry mass per bed volume [kg/m^3]
    c = bead.apparent_capacity(p, X) if st == bead.DESORPTION else bead.sensible_capacity(p, X)
    rc = rho_dry * c
    a_bed = 2.0 / math.sqrt(math.pi) * math.sqrt(rc * lam_bed / par.contact_time)
    erf_zeta = 1.0
    if st == bead.SUBLIMATION and T_W > p[T_SUB]:
        Ph = rho_dry * (X - p[X_DES]) * p[DH_SUB] / (rc * (T_W - p[T_SUB]))
        erf_zeta = float(erf(neumann_root(Ph)))
    a_SB = a_bed / erf_zeta
    if a_SB > 0.0 and a_WP > 0.0:
        alpha = 1.0 / (1.0 / a_WP + 1.0 / a_SB)
    else:
        alpha = a_WP if lam_bed == 0.0 else 0.0
    Q_wall = par.wall_area * alpha * (T_W - T)
    depth = math.sqrt(math.pi * lam_bed / rc * par.contact_time) if rc > 0 else 0.0
    return {"stage": int(st), "alpha_contact": a_contact, "alpha_gas": a_gas, "alpha_rad": a_rad,
            "alpha_WP": a_WP, "lam_bed": lam_bed, "alpha_bed": a_bed, "erf_zeta": erf_zeta,
            "alpha_SB": a_SB, "alpha": alpha, "Q_wall": Q_wall, "Q_free": Q_free,
            "Q_W": Q_wall + Q_free, "penetration_depth": depth, "bed_side": lam_bed > 0.0}


@dataclass
class PenetrationResult:
    t: np.ndarray  # output times [s]
    T: np.ndarray  # bed temperature [K]
    X: np.ndarray  # bed water content [kg/kg]
    stage: np.ndarray  # stage code of the bed state
    heat: np.ndarray  # cumulative heat into the bed [J] (batch of N beads)
    flow: np.ndarray  # heat flow into the bed [W]
    heating_end_s: float | None  # the bed reaches T_sub
    primary_drying_end_s: float | None  # the bed mean loses its ice
    drying_end_s: float | None  # the bed mean reaches the limit
    energy_closure: float  # |int Q dt - N m_d (h(T,X) - h_0)| / N m_d (h - h_0)
    T0: float  # after any flash
    X0: float
    flashed: bool


def _path(p, T0, X0, h, drying):
    """The bed state after the heat h [J/kg dry] from (T0, X0) along the allowed path."""
    if not drying:
        return bead.absorb_sensible(p, T0, X0, h)
    if h >= 0.0:
        return bead.absorb(p, T0, X0, h)
    return bead.release(p, T0, X0, -h)


def _boundary_heats(p, T0, X0, limit):
    """Heats [J/kg dry] at which the bed reaches T_sub, loses its ice and reaches the limit
    (None when the path does not cross them)."""
    h0 = bead.stored_heat(p, T0, X0)
    T_sub, X_des = p[T_SUB], p[X_DES]
    ice = X0 > X_des
    h_sub = bead.stored_heat(p, T_sub, X0) - h0 if ice and T0 < T_sub else None
    h_ice = bead.stored_heat(p, T_sub, X_des) - h0 if ice else None
    h_lim = None
    if X0 > limit:
        T_lim = T_sub if limit > X_des else T_sub + bead.isobar_excess(p, limit)
        if math.isfinite(T_lim):
            h_lim = bead.stored_heat(p, T_lim, limit) - h0
    return h_sub, h_ice, h_lim


def simulate(par: BedParameters, T0: float, X0: float, limit: float, duration: float,
             every: float, drying: bool = True, rtol: float = 1e-10) -> PenetrationResult:
    """Integrate the bed's heat balance ``N m_d dh/dt = Q_W(T(h), X(h))`` from (T0, X0) until the
    bed mean reaches ``limit`` or ``duration``; rows every ``every`` s, at the stage switches
    (T_sub reached, ice gone, limit reached) and at the end."""
    p = par.law
    T0, X0, flashed = bead.flash(p, T0, X0) if drying else (T0, X0, False)
    mass = par.beads * p[M_D]
    rate = lambda h: coefficients(par, *_path(p, T0, X0, h, drying))["Q_W"] / mass  # noqa: E731
    h_sub, h_ice, h_lim = _boundary_heats(p, T0, X0, limit) if drying else (None, None, None)
    heating = rate(0.0) >= 0.0
    marks = sorted({h for h in (h_sub, h_ice, h_lim) if h is not None and h > 0.0}) if heating else []
    times: dict[float, float] = {0.0: 0.0} if X0 <= limit and drying else {}
    segments, t, h = [], 0.0, 0.0
    stop = h_lim if (h_lim is not None and heating) else None
    for target in marks + [None]:
        if t >= duration or (stop is not None and h >= stop):
            break
        events = []
        if target is not None:
            ev = lambda _t, y, tg=target: y[0] - tg  # noqa: E731
            ev.terminal, ev.direction = True, 1.0
            events = [ev]
        scale = max(abs(target or 0.0), abs(h), 1.0)
        sol = solve_ivp(lambda _t, y: [rate(y[0])], (t, duration), [h], method="DOP853",
                        rtol=rtol, atol=rtol * scale, events=events or None, dense_output=True)
        if not sol.success:
            raise RuntimeError(f"penetration model: the integrator failed ({sol.message})")
        t_end, h_end = float(sol.t[-1]), float(sol.y[0, -1])
        if events and sol.t_events[0].size:
            t_end, h_end = float(sol.t_events[0][0]), target
            times[target] = t_end
        segments.append((t, t_end, sol.sol))
        t, h = t_end, h_end
    end = t
    # rows every `every`, at the end, and at each stage switch (the bed mean has kinks there)
    grid = np.unique(np.concatenate([np.arange(0.0, end, every), [end],
                                     [v for v in times.values() if v <= end]]))
    hs = np.empty_like(grid)
    for k, tk in enumerate(grid):
        seg = next((s for s in segments if s[0] <= tk <= s[1]), None)
        hs[k] = 0.0 if seg is None else float(seg[2](tk)[0])
    states = [_path(p, T0, X0, hk, drying) for hk in hs]
    T = np.array([s[0] for s in states])
    X = np.array([s[1] for s in states])
    flow = np.array([coefficients(par, Tk, Xk)["Q_W"] for Tk, Xk in states])
    closure = _closure(par, segments, p, T0, X0, drying, mass)
    return PenetrationResult(
        t=grid, T=T, X=X, stage=np.array([bead.stage(p, a, b) for a, b in states], dtype=np.int8),
        heat=hs * mass, flow=flow,
        heating_end_s=times.get(h_sub) if h_sub is not None else (0.0 if drying else None),
        primary_drying_end_s=(times.get(h_ice) if h_ice is not None else (0.0 if drying else None)),
        drying_end_s=times.get(h_lim, times.get(0.0)) if drying else None,
        energy_closure=closure, T0=float(T0), X0=float(X0), flashed=bool(flashed))


def _closure(par, segments, p, T0, X0, drying, mass) -> float:
    """Energy ledger: the heat flow integrated in time (Simpson, per segment) against the heat
    the bed's state stores, ``N m_d (h(T, X) - h(T0, X0))``."""
    delivered, h_end = 0.0, 0.0
    for t_a, t_b, sol in segments:
        if t_b <= t_a:
            continue
        ts = np.linspace(t_a, t_b, 2001)
        hs = sol(ts)[0]
        q = [coefficients(par, *_path(p, T0, X0, hk, drying))["Q_W"] for hk in hs]
        delivered += simpson(q, x=ts)
        h_end = hs[-1]
    T1, X1 = _path(p, T0, X0, h_end, drying)
    stored = mass * (bead.stored_heat(p, T1, X1) - bead.stored_heat(p, T0, X0))
    return abs(delivered - stored) / abs(stored) if stored != 0.0 else 0.0
