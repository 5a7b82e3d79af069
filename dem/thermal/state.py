"""Structure-of-arrays thermal state of the DEM's beads (docs/model.md §1).

Per bead: temperature T [K], dry-basis water content X [kg/kg], the heat its wall contacts
delivered so far `wall_heat` [J, simulated units: the law's capacities are divided by S], and
the first times [s simulated] at which it reached the water-content limit (`drying_time`) and
lost its ice (`primary_time`), NaN until then. A run without thermal effects carries arrays of
length 0 (`ThermalState.empty()`), so signatures stay the same.

`path_heat` [J, simulated] splits the wall heat over the heat paths of `dem.thermal.paths`
(Hertz contact, gas gap, radiation to the wall layer, to the free surface, impacts); it stays
zero when a run has none of those paths (the wall heat is then all contact heat).

`T0`, `X0` are the beads' starting state (after any adiabatic flash), from which the stored heat
of the ledger is counted; `t_last` [s simulated] the time up to which the state is integrated.
"""
from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np

from reduced.product import initial_peak

_ARRAYS = ("T", "X", "wall_heat", "drying_time", "primary_time", "T0", "X0")
N_PATHS = 5  # dem.thermal.paths.PATH_NAMES


@dataclass
class ThermalState:
    T: np.ndarray
    X: np.ndarray
    wall_heat: np.ndarray
    drying_time: np.ndarray
    primary_time: np.ndarray
    T0: np.ndarray
    X0: np.ndarray
    t_last: float = 0.0
    updates: int = 0  # thermal updates done
    path_heat: np.ndarray = field(default_factory=lambda: np.zeros(N_PATHS))
    # the contacts of the last update (collisional conduction: a contact not among them is
    # new): sorted keys i n + j of touching pairs, and (n, 2) flags cylinder / cap
    touch_keys: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    touch_wall: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), np.int8))
    # each bead's highest temperature while it held ice [K] and when [s simulated]
    # (`reduced.product`; NaN: never icy)
    icy_peak: np.ndarray = field(default_factory=lambda: np.zeros(0))
    icy_peak_time: np.ndarray = field(default_factory=lambda: np.zeros(0))
    # a pressure that changes during the run (`reduced.pressure`): each bead's stored-heat
    # reference moves [J/kg dry, simulated] and the law row the beads are on (empty: none yet)
    heat_shift: np.ndarray = field(default_factory=lambda: np.zeros(0))
    law_row: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @classmethod
    def create(cls, n: int, T0: float, X0: float, *, limit: float, X_des: float,
               t0: float = 0.0) -> "ThermalState":
        """n beads at (T0, X0); a bead already at or below the limit (or without ice) counts
        from t0."""
        dry = np.full(n, t0 if X0 <= limit else np.nan)
        primary = np.full(n, t0 if X0 <= X_des else np.nan)
        peak, peak_time = initial_peak(float(T0), float(X0), X_des, n)
        if X0 > X_des:
            peak_time[:] = t0
        return cls(T=np.full(n, float(T0)), X=np.full(n, float(X0)), wall_heat=np.zeros(n),
                   drying_time=dry, primary_time=primary, T0=np.full(n, float(T0)),
                   X0=np.full(n, float(X0)), t_last=float(t0), icy_peak=peak,
                   icy_peak_time=peak_time)

    @classmethod
    def empty(cls) -> "ThermalState":
        z = np.zeros(0)
        return cls(*(z.copy() for _ in _ARRAYS))

    @property
    def n(self) -> int:
        return self.T.shape[0]

    def copy(self) -> "ThermalState":
        return ThermalState(**{f.name: (getattr(self, f.name).copy()
                                        if isinstance(getattr(self, f.name), np.ndarray)
                                        else getattr(self, f.name)) for f in fields(self)})

    def as_dict(self) -> dict:
        """Plain copies (keys `thermal.<field>`), for checkpoints."""
        d = {"thermal." + k: getattr(self, k).copy() for k in _ARRAYS}
        d["thermal.t_last"] = float(self.t_last)
        d["thermal.updates"] = int(self.updates)
        d["thermal.path_heat"] = self.path_heat.copy()
        d["thermal.touch_keys"] = self.touch_keys.copy()
        d["thermal.touch_wall"] = self.touch_wall.copy()
        d["thermal.icy_peak"] = self.icy_peak.copy()
        d["thermal.icy_peak_time"] = self.icy_peak_time.copy()
        d["thermal.heat_shift"] = self.heat_shift.copy()
        d["thermal.law_row"] = self.law_row.copy()
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "ThermalState":
        kw = {k: np.ascontiguousarray(np.array(d["thermal." + k], dtype=np.float64))
              for k in _ARRAYS}
        # checkpoints written before the heat paths existed carry no split: zeros
        ph = np.zeros(N_PATHS)
        old = np.array(d.get("thermal.path_heat", ph), dtype=np.float64)
        ph[:old.size] = old
        keys = np.array(d.get("thermal.touch_keys", np.zeros(0)), dtype=np.int64)
        wall = np.array(d.get("thermal.touch_wall", np.zeros((0, 2))), dtype=np.int8).reshape(-1, 2)
        # checkpoints written before the product-temperature record: unknown (NaN) so far
        n = kw["T"].shape[0]
        peak = np.array(d.get("thermal.icy_peak", np.full(n, np.nan)), dtype=np.float64)
        when = np.array(d.get("thermal.icy_peak_time", np.full(n, np.nan)), dtype=np.float64)
        # checkpoints written before pressure recipes: none
        shift = np.array(d.get("thermal.heat_shift", np.zeros(0)), dtype=np.float64)
        row = np.array(d.get("thermal.law_row", np.zeros(0)), dtype=np.float64)
        return cls(**kw, t_last=float(d["thermal.t_last"]), updates=int(d["thermal.updates"]),
                   path_heat=ph, touch_keys=keys, touch_wall=wall, icy_peak=peak,
                   icy_peak_time=when, heat_shift=shift, law_row=row)
