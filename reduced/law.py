"""The parameter record of the bead law (docs/model.md §1-2), packed for numba kernels.

A float64 array indexed by the constants below, so that kernels take one array argument and the
disk cache keeps one entry. Heat capacities and enthalpies are already divided by the thermal time
scaling `S` (docs/model.md §6); `S` is stored for reporting only.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from reduced.sublimation import sublimation_pressure

T_SUB = 0  # [K] ice/vapour equilibrium temperature at the drum pressure
X_DES = 1  # [kg/kg] desorption threshold: ice present while X > X_DES
C_DES = 2  # [1/K] slope of the desorption isobar X_eq(T) = X_des - C_des (T - T_sub)
C_DRY = 3  # [J/(kg K)] dry-matter heat capacity (/S)
C_ICE = 4  # [J/(kg K)] ice (/S)
C_W = 5  # [J/(kg K)] liquid/bound water (/S)
DH_SUB = 6  # [J/kg] sublimation enthalpy (/S)
DH_TOT = 7  # [J/kg] vaporisation (+ desorption) enthalpy on the isobar (/S)
M_D = 8  # [kg] dry mass of one bead
LAM_DRY = 9  # [W/(m K)] dry-matter conductivity
LAM_ICE = 10  # [W/(m K)] ice conductivity
EPS_DRY = 11  # dry porosity
V_BEAD = 12  # [m3] bead volume
RHO_ICE = 13  # [kg/m3]
X_INI = 14  # [kg/kg] initial water content (reference mass for contact sizes)
DRYING = 15  # 1.0: drying on; 0.0: water content frozen, sensible heat only
SCALING = 16  # thermal time scaling S (informational)
VAPOUR = 17  # 1.0: vapour transport through the dried shell (reduced.vapour); 0.0: heat-limited
VT_COEF = 18  # [kg m K^0.5/(s Pa)] M 4 pi (eps/tau)(d_pore/3) sqrt(8/(pi M R_g)) (x S)
R_BEAD = 19  # [m] bead radius
P_C = 20  # [Pa] chamber pressure as p_sat(T_sub): no vapour leaves a bead at T_sub
N_PARAMS = 21

R_GAS = 8.314462618  # [J/(mol K)]
M_WATER = 0.018015  # [kg/mol]


@dataclass(frozen=True, kw_only=True)
class BeadLaw:
    """The bead law's physical parameters (SI), as a scene resolves them."""

    T_sub: float  # [K]
    X_des: float  # [kg/kg]
    C_des: float  # [1/K]
    c_dry: float  # [J/(kg K)]
    c_ice: float  # [J/(kg K)]
    c_w: float  # [J/(kg K)]
    dh_sub: float  # [J/kg]
    dh_vap: float  # [J/kg]
    dh_des: float = 0.0  # [J/kg] added to dh_vap below X_des
    m_d: float  # [kg]
    lam_dry: float  # [W/(m K)]
    lam_ice: float  # [W/(m K)]
    eps_dry: float
    V_bead: float  # [m3]
    rho_ice: float = 917.0  # [kg/m3]
    X_ini: float  # [kg/kg]
    drying: bool = True
    S: float = 1.0
    vapour_transport: bool = False
    pore_diameter: float = 1e-6  # [m] (vapour transport only)
    tortuosity: float = 2.0  # (vapour transport only)

    def transport_coefficient(self) -> float:
        """M 4 pi (eps/tau)(d_pore/3) sqrt(8/(pi M R_g)): mdot = coef (p_sat - p_c)/(sqrt(T) rho)
        (reduced.vapour), in real time."""
        M = M_WATER
        return (M * 4.0 * math.pi * (self.eps_dry / self.tortuosity) * (self.pore_diameter / 3.0)
                * math.sqrt(8.0 / (math.pi * M * R_GAS)))

    def packed(self) -> np.ndarray:
        """The kernels' array; capacities and enthalpies divided by `S`."""
        S = self.S
        p = np.zeros(N_PARAMS)
        p[T_SUB] = self.T_sub
        p[X_DES] = self.X_des
        p[C_DES] = self.C_des
        p[C_DRY] = self.c_dry / S
        p[C_ICE] = self.c_ice / S
        p[C_W] = self.c_w / S
        p[DH_SUB] = self.dh_sub / S
        p[DH_TOT] = (self.dh_vap + self.dh_des) / S
        p[M_D] = self.m_d
        p[LAM_DRY] = self.lam_dry
        p[LAM_ICE] = self.lam_ice
        p[EPS_DRY] = self.eps_dry
        p[V_BEAD] = self.V_bead
        p[RHO_ICE] = self.rho_ice
        p[X_INI] = self.X_ini
        p[DRYING] = 1.0 if self.drying else 0.0
        p[SCALING] = S
        p[R_BEAD] = (3.0 * self.V_bead / (4.0 * math.pi)) ** (1.0 / 3.0)
        if self.vapour_transport:
            # the thermal time scaling divides capacities and enthalpies by S, so the mass flow
            # that carries the same heat is S times larger: the transport's share is kept
            p[VAPOUR] = 1.0
            p[VT_COEF] = self.transport_coefficient() * S
            p[P_C] = sublimation_pressure(self.T_sub)
        return p


def make_law(**parameters) -> np.ndarray:
    """The packed law of `BeadLaw(**parameters)` (an unknown or missing name is a TypeError)."""
    return BeadLaw(**parameters).packed()


def residual_water_content(X_des: float, C_des: float, T_sub: float, T_wall_max: float) -> float:
    """Lowest reachable water content X_res = X_eq(T_wall,max) (docs/model.md §1).

    With the wall not above T_sub nothing sublimates and the residual is not defined: returns nan.
    """
    if T_wall_max <= T_sub:
        return float("nan")
    return X_des - C_des * (T_wall_max - T_sub)
