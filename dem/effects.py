"""Which sub-models a DEM run compiles in: ints and bools only.

`dem.step.make_step(effects)` captures the *mechanical* flags as compile-time constants, so
numba removes the code of a switched-off effect; coefficients (mu_r, g, ...) stay run-time
numbers in `MechParams`. The thermal flags select the separate thermal update
(`dem.thermal.conduction.make_thermal_update`, attached by `coupling.dem_run.thermal`), compiled for
exactly the thermal terms a scene asks for; they do not enter the mechanical step's key, so
switching them does not recompile the mechanics. `gas_conduction`, `radiation` and
`collisional_conduction` switch on the paths of `dem.thermal.paths` in the same update (with
all three off their branches are compiled out, so nothing of them is computed).
"""
from __future__ import annotations

from dataclasses import dataclass, fields

#: the flags that change the compiled mechanics (the key of `make_step`)
MECHANICAL = ("gravity", "rolling_friction")


@dataclass(frozen=True)
class Effects:
    """Switches of the DEM (docs/scene-reference.md `[effects]`).

    Attributes
    ----------
    gravity : body force -m g along -y
    rolling_friction : CDT rolling-resistance torque (dem.contact.rolling_cdt)
    wall_conduction, bead_conduction, drying, gas_conduction, radiation,
    collisional_conduction : thermal effects, simulated by dem.thermal (the last three by
        dem.thermal.paths)
    vapour_transport : sublimation limited by the vapour's flow through the dried shell
        (reduced.vapour), a switch of the bead law shared by both models
    """

    gravity: bool = True
    rolling_friction: bool = True
    wall_conduction: bool = False
    bead_conduction: bool = False
    drying: bool = False
    gas_conduction: bool = False
    radiation: bool = False
    collisional_conduction: bool = False
    vapour_transport: bool = False

    def __post_init__(self) -> None:
        for f in fields(self):
            if not isinstance(getattr(self, f.name), bool):
                raise TypeError(f"Effects.{f.name} must be a bool")

    @classmethod
    def from_settings(cls, effects) -> "Effects":
        """From an `Effects`-like object (duck-typed); missing flags stay at their defaults."""
        kw = {f.name: bool(getattr(effects, f.name)) for f in fields(cls) if hasattr(effects, f.name)}
        return cls(**kw)

    @property
    def mechanical_key(self) -> tuple[bool, ...]:
        """The flags that select the compiled mechanics, in `MECHANICAL` order."""
        return tuple(getattr(self, name) for name in MECHANICAL)

    def on(self) -> tuple[str, ...]:
        """Names of the effects that are switched on, in declaration order."""
        return tuple(f.name for f in fields(self) if getattr(self, f.name))

    @property
    def extra_paths(self) -> bool:
        """Any heat path beyond the paper's contact conduction (`dem.thermal.paths`)."""
        return self.gas_conduction or self.radiation or self.collisional_conduction
