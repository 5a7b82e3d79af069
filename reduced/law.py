"""The parameter record of the bead law (docs/model.md §1-2), packed for numba kernels.

A float64 array indexed by the constants below, so that kernels take one array argument and the
disk cache keeps one entry. Heat capacities and enthalpies are already divided by the thermal time
scaling `S` (docs/model.md §6); `S` is stored for reporting only.
"""
from __future__ import annotations

import numpy as np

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
N_PARAMS = 17


def make_law(
    *,
    T_sub: float,
    X_des: float,
    C_des: float,
    c_dry: float,
    c_ice: float,
    c_w: float,
    dh_sub: float,
    dh_vap: float,
    dh_des: float = 0.0,
    m_d: float,
    lam_dry: float,
    lam_ice: float,
    eps_dry: float,
    V_bead: float,
    rho_ice: float = 917.0,
    X_ini: float,
    drying: bool = True,
    S: float = 1.0,
) -> np.ndarray:
    """Pack the bead law's parameters (SI). Capacities and enthalpies are divided by `S`."""
    p = np.zeros(N_PARAMS)
    p[T_SUB] = T_sub
    p[X_DES] = X_des
    p[C_DES] = C_des
    p[C_DRY] = c_dry / S
    p[C_ICE] = c_ice / S
    p[C_W] = c_w / S
    p[DH_SUB] = dh_sub / S
    p[DH_TOT] = (dh_vap + dh_des) / S
    p[M_D] = m_d
    p[LAM_DRY] = lam_dry
    p[LAM_ICE] = lam_ice
    p[EPS_DRY] = eps_dry
    p[V_BEAD] = V_bead
    p[RHO_ICE] = rho_ice
    p[X_INI] = X_ini
    p[DRYING] = 1.0 if drying else 0.0
    p[SCALING] = S
    return p


def residual_water_content(X_des: float, C_des: float, T_sub: float, T_wall_max: float) -> float:
    """Lowest reachable water content X_res = X_eq(T_wall,max) (docs/model.md §1).

    With the wall not above T_sub nothing sublimates and the residual is not defined: returns nan.
    """
    if T_wall_max <= T_sub:
        return float("nan")
    return X_des - C_des * (T_wall_max - T_sub)
