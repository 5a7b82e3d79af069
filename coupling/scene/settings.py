"""The validated, immutable settings of a scene, in SI units (temperatures in K).

`coupling.scene.load.load()` builds these from a TOML file; every other part of the project reads
them (or the smaller parameter records derived from them). Field names are the scene keys of
docs/scene-reference.md; units are SI: m, s, kg, K, Pa, W, J, rad/s.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from coupling.scene.size_distribution import SizeDistribution, sample_diameters
from dem.effects import Effects  # the one record of switches

#: a scene's switches where it says nothing: the paper's effects (contact conduction and drying)
#: on, the heat paths beyond the paper off (the DEM's own defaults are mechanics only)
SCENE_EFFECTS = Effects(wall_conduction=True, bead_conduction=True, drying=True)


@dataclass(frozen=True)
class Drum:
    diameter: float  # [m]
    length: float  # [m]
    speed: float  # [rad/s], positive: counter-clockwise seen from +z
    wall_temperature: float  # [K]
    end_caps: str = "adiabatic"  # or "heated"
    youngs_modulus: float = 200e9  # [Pa]
    poisson_ratio: float = 0.3
    conductivity: float = 16.0  # [W/(m K)]
    emissivity: float = 0.85  # wall, for effects.radiation (docs/sources.md §4.1)

    @property
    def radius(self) -> float:
        return 0.5 * self.diameter


@dataclass(frozen=True)
class Placement:
    position: tuple[float, float, float]  # [m]
    velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)  # [m/s]


@dataclass(frozen=True)
class RecipeRow:
    """One node of a [[process.recipe]]: from `time` on, linear to the next node (the last held)."""

    time: float  # [s] process time
    wall_temperature: float  # [K]
    pressure: float  # [Pa]


@dataclass(frozen=True)
class Beads:
    count: int
    diameter: float  # [m]
    dry_mass: float  # [kg]
    initial_temperature: float  # [K]
    initial_water_content: float  # [kg/kg dry basis]
    youngs_modulus: float = 25e9  # [Pa]
    poisson_ratio: float = 0.4
    restitution: float = 0.5
    friction: float = 0.5
    rolling_friction: float = 0.01
    seed: int = 1
    at: tuple[Placement, ...] = ()
    # a polydisperse batch (issue 19): the distribution its sizes are drawn from, and the dry
    # density that gives each bead its dry mass; `diameter` and `dry_mass` then hold the drawn
    # batch's number-mean diameter and mean dry mass (`size_distribution.sample_diameters`)
    size_distribution: SizeDistribution | None = None
    dry_density: float | None = None  # [kg/m3]

    @property
    def radius(self) -> float:
        return 0.5 * self.diameter

    @property
    def polydisperse(self) -> bool:
        return self.size_distribution is not None

    def diameters(self):
        """Each bead's diameter [m] (N,), read-only: drawn from the distribution with `seed`,
        or all `diameter`."""
        if self.size_distribution is None:
            return np.full(self.count, self.diameter)
        return sample_diameters(self.size_distribution, self.count, self.seed)

    def dry_masses(self):
        """Each bead's dry mass [kg] (N,): its volume at `dry_density`, or all `dry_mass`."""
        if self.size_distribution is None:
            return np.full(self.count, self.dry_mass)
        d = self.diameters()
        return self.dry_density * (np.pi / 6.0) * d * d * d


@dataclass(frozen=True)
class Material:
    porosity: float
    dry_conductivity: float  # [W/(m K)]
    dry_heat_capacity: float  # [J/(kg K)]
    desorption_threshold: float  # X_des [kg/kg]
    desorption_slope: float  # C_des [1/K]
    ice_conductivity: float = 2.4  # [W/(m K)]
    ice_heat_capacity: float = 1950.0  # [J/(kg K)]
    water_heat_capacity: float = 4180.0  # [J/(kg K)]
    sublimation_enthalpy: float = 2.83e6  # [J/kg]
    vaporization_enthalpy: float = 2.45e6  # [J/kg]
    desorption_enthalpy: float = 0.0  # [J/kg], added to the vaporisation enthalpy on the isobar
    ice_density: float = 917.0  # [kg/m3]
    emissivity: float = 0.9  # bead surface, for effects.radiation
    pore_diameter: float = 1e-6  # [m] dried-shell pores, for effects.vapour_transport
    tortuosity: float = 2.0  # of the dried shell, for effects.vapour_transport
    collapse_temperature: float | None = None  # [K] product limit while icy; melting always counts


@dataclass(frozen=True)
class Gas:
    """The vapour in the drum and the gap-conduction parameters ([process.gas], used by
    effects.gas_conduction; reduced.gas_gap). Defaults and sources: scenes/README.md."""

    accommodation: float = 0.7  # thermal accommodation coefficient gamma
    roughness: float = 0.0  # [m] surface roughness delta added to the gap
    conductivity: float = 0.016  # [W/(m K)] vapour at the drum conditions
    heat_capacity: float = 1860.0  # [J/(kg K)] vapour c_p
    molar_mass: float = 0.018015  # [kg/mol]
    coverage: float = 0.8  # phi_A: fraction of the covered wall under the beads
    cutoff: float = 0.5e-3  # [m] surface gap beyond which a pair carries no gap conduction


@dataclass(frozen=True)
class Process:
    pressure: float  # [Pa]
    duration: float  # [s] the most process time a run simulates
    water_content_limit: float  # [kg/kg]
    sublimation_temperature: float  # [K] (stated, or computed from the pressure)
    sublimation_temperature_source: str = "scene"  # or the correlation used
    max_vapour_flow: float | None = None  # [kg/s] condenser / pump capacity, for `design`
    # [[process.recipe]] nodes (coupling.scene.recipe); empty: drum.wall_temperature held. With
    # a recipe, drum.wall_temperature holds the recipe's highest wall temperature and pressure
    # its (one) pressure, for what needs one number
    recipe: tuple[RecipeRow, ...] = ()
    gas: Gas = field(default_factory=Gas)

    def __post_init__(self):
        if isinstance(self.gas, dict):  # the loader passes the [process.gas] table's values
            object.__setattr__(self, "gas", Gas(**self.gas))


@dataclass(frozen=True)
class Dem:
    time_step: float | None = None  # [s]; None = auto
    stiffness_scaling: float = 0.001
    thermal_time_scaling: float = 1.0


@dataclass(frozen=True)
class ContactModel:
    model: str = "statistics"  # "statistics" (from reduced.statistics) or "constant"
    wall_conductance: float = 1e-3  # [W/K] (constant model)
    wall_contact_fraction: float = 1.0  # (constant model)


@dataclass(frozen=True)
class Reduced:
    beads: int  # ensemble size per replicate (default: beads.count)
    replicates: int = 8
    statistics: Path | None = None  # resolved relative to the scene file
    allow_other_mechanics: bool = False
    contacts: ContactModel = field(default_factory=ContactModel)
    time_step: float | None = None  # [s] fast-solver macro step; None = auto


@dataclass(frozen=True)
class Indicators:
    temperature_rise: float = 1.0  # [K] above T_sub
    heating_rate_rise: float = 0.1  # fraction of the initial heating-rate peak
    drying_rate_fall: float = 0.5  # fraction of the maximum drying rate
    wall_heat_flow_fall: float = 0.5  # fraction of the plateau wall heat flow


@dataclass(frozen=True)
class Fit:
    """The [fit] table `lyodrum fit` writes: the fitted keys (SI values and bounds), how each
    was scaled in the fit, whether the data determined it, and the covariance (SI units)."""

    keys: tuple[str, ...] = ()
    values: tuple[float, ...] = ()
    lower: tuple[float, ...] = ()
    upper: tuple[float, ...] = ()
    scales: tuple[str, ...] = ()
    identifiable: tuple[bool, ...] = ()
    covariance: tuple[tuple[float, ...], ...] = ()
    data: str = ""
    model: str = "reduced"
    method: str = ""
    chi2_per_dof: float | None = None
    draws: int = 16  # parameter sets `estimate` re-estimates over (0: none)


@dataclass(frozen=True)
class Scene:
    path: Path  # the scene file (for messages and relative paths)
    name: str
    description: str
    drum: Drum
    beads: Beads
    material: Material
    process: Process
    effects: Effects
    dem: Dem
    reduced: Reduced
    indicators: Indicators
    digest: str = ""  # sha256 of the resolved settings (provenance, checkpoints)
    overrides: tuple[str, ...] = ()  # the --set KEY=VALUE strings applied
    notes: tuple[str, ...] = ()  # the loader's warnings (one line each), for stderr and JSON
    fit: Fit | None = None  # the [fit] table of a fitted scene (`lyodrum fit`)

    @cached_property
    def resolved(self):
        """The bead law, mechanics, heat-path inputs and bed geometry derived from this scene
        (`coupling.scene.resolved`), each computed once."""
        from coupling.scene.resolved import Resolved

        return Resolved(self)
