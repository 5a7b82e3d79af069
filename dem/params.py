"""Mechanical parameters of a DEM run: one frozen record in SI units.

`MechParams` holds the *numbers* of the contact law, the drum and the integrator. Which
sub-models are compiled in is decided separately by `dem.effects.Effects`; changing a number
here never recompiles anything (the kernel receives them packed in a float array, see
`MechParams.kernel_array`).

Frame (docs/scene-reference.md): drum axis = z, the drum spans z in [-L/2, L/2], centre at the origin,
gravity along -y, a positive `drum_speed` turns the drum counter-clockwise seen from +z.

Contact law (docs/model.md §2; the LIGGGHTS `model hertz tangential history
rolling_friction cdt` with its EDEM-style damping):

    1/Y* = (1 - nu_i^2)/E_i + (1 - nu_j^2)/E_j
    1/G* = 2 (2 - nu_i)(1 + nu_i)/E_i + 2 (2 - nu_j)(1 + nu_j)/E_j
    beta = ln e / sqrt(ln^2 e + pi^2)

The mechanics use the *used* (softened) bead modulus `E * stiffness_scaling`; walls keep
their own modulus. The real moduli stay available for conduction (docs/model.md §2).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from dem.contact.geometry import effective_modulus  # noqa: F401 (dem.params.effective_modulus)

#: cylinder contact radius model: the concave equivalent radius sqrt(R R') (default) or the
#: bead radius R (what LIGGGHTS uses for any wall, kept for like-for-like comparisons)
CYLINDER_RADIUS_MODELS = ("concave", "bead")

# Layout of the float array that the compiled kernels receive (`MechParams.kernel_array`).
K_DT = 0  # time step [s]
K_G = 1  # gravity magnitude [m/s^2] (applied only when effects.gravity)
K_Y_BB = 2  # used Y* bead-bead [Pa]
K_G_BB = 3  # used G* bead-bead [Pa]
K_Y_BW = 4  # used Y* bead-wall [Pa]
K_G_BW = 5  # used G* bead-wall [Pa]
K_BETA = 6  # damping ratio beta = ln e / sqrt(ln^2 e + pi^2) (<= 0)
K_MU = 7  # sliding friction coefficient
K_MU_R = 8  # rolling friction coefficient
K_R_DRUM = 9  # drum inner radius [m]
K_HALF_L = 10  # half drum length [m]
K_OMEGA = 11  # drum angular speed about +z [rad/s]
K_CYL_CONCAVE = 12  # 1.0: concave equivalent radius on the cylinder, 0.0: bead radius
K_SKIN = 13  # neighbour-list skin [m]
K_OMEGA_ROLL = 14  # wall angular speed subtracted in the wall rolling torque [rad/s]
K_FACETS = 15  # 0: smooth cylinder; n > 0: n flat facets turning with the drum (experiment)
K_T0 = 16  # time at step 0 [s] (drum angle of the facets)
K_STEP0 = 17  # steps done before this kernel call (set by Simulation before each call)
K_SIZE = 18


def effective_shear_modulus(E1: float, nu1: float, E2: float, nu2: float) -> float:
    """Mindlin effective shear modulus G* [Pa] as in LIGGGHTS/EDEM.

    1/G* = 2 (2 - nu1)(1 + nu1)/E1 + 2 (2 - nu2)(1 + nu2)/E2, i.e. (2 - nu)/G per body with
    G = E / (2 (1 + nu)).
    """
    return 1.0 / (2.0 * (2.0 - nu1) * (1.0 + nu1) / E1 + 2.0 * (2.0 - nu2) * (1.0 + nu2) / E2)


def damping_beta(restitution: float) -> float:
    """beta = ln e / sqrt(ln^2 e + pi^2) (<= 0; 0 for e = 1). EDEM/LIGGGHTS Hertz damping."""
    if not 0.0 < restitution <= 1.0:
        raise ValueError(f"restitution must be in (0, 1], got {restitution}")
    ln_e = math.log(restitution)
    return ln_e / math.sqrt(ln_e * ln_e + math.pi * math.pi)


@dataclass(frozen=True)
class MechParams:
    """Numbers of the mechanics, SI units. Build with `MechParams(...)` or `from_scene`.

    Attributes
    ----------
    bead_radius : R [m]
    dry_mass : m_d, dry mass of one bead [kg]
    water_content : X, dry-basis water content used for the *default* bead mass
        m = m_d (1 + X) [kg/kg]; a `BeadState` may carry per-bead masses instead.
    youngs_modulus, poisson_ratio : real bead modulus E [Pa] and nu
    stiffness_scaling : the mechanics use E * stiffness_scaling for the beads (walls keep theirs)
    wall_youngs_modulus, wall_poisson_ratio : drum material (cylinder and end caps) [Pa], [-]
    restitution : e, bead-bead and bead-wall
    friction : mu (Coulomb), bead-bead and bead-wall
    rolling_friction : mu_r (CDT), bead-bead and bead-wall (used only if effects.rolling_friction)
    drum_radius, drum_length : inner radius R_drum and length L [m]
    drum_speed : Omega [rad/s], + = counter-clockwise seen from +z
    gravity : g [m/s^2] along -y (applied only if effects.gravity)
    time_step : dt [s]; None = auto (`dem.timestep.auto_time_step`)
    rayleigh_fraction : auto dt <= this fraction of the Rayleigh time (0.2, as the anchor)
    hertz_fraction : auto dt <= this fraction of the Hertz collision time at `impact_speed`
    impact_speed : highest expected impact speed [m/s]; None = Omega R_drum + sqrt(2 g 2 R_drum)
        (a free fall across the drum diameter onto the moving wall)
    cylinder_radius : "concave" (R* = sqrt(R R'), R' = (1/R - 1/R_drum)^-1, the mechanics
        default: the same contact geometry as conduction) or "bead" (R* = R, as LIGGGHTS)
    neighbor_skin : Verlet skin [m]; None = 0.4 R (LIGGGHTS' anchor: 1 mm for R = 2.5 mm)
    cylinder_facets : 0 (default): the smooth analytic cylinder. n > 0: an experiment that
        mimics LIGGGHTS' triangle mesh: the cylinder is a regular n-gon prism with its
        vertices on R_drum (facet centres at R_drum cos(pi/n)), turning with the drum; a bead
        touches only the facet it overlaps most (flat: R* = R), keeping one history
    size_range : None (default): every bead has `bead_radius` and `dry_mass`. (R_min, R_max)
        [m]: a polydisperse bed, whose per-bead radii and masses the `BeadState` carries;
        `bead_radius` and `dry_mass` are then a reference bead of the beads' density (the
        number-mean radius), the automatic step is that of the smallest bead
        (`dem.timestep`) and the drum must be wider than the largest
    wall_rolling_relative : True (default): the CDT torque of a wall contact opposes the spin
        relative to the turning wall, omega_i - Omega z; False: LIGGGHTS 3.8's convention,
        omega_i alone (a bead carried round with the drum then feels a rolling torque)
    """

    bead_radius: float
    dry_mass: float
    water_content: float = 0.0
    youngs_modulus: float = 25e9
    poisson_ratio: float = 0.4
    stiffness_scaling: float = 1.0
    wall_youngs_modulus: float = 200e9
    wall_poisson_ratio: float = 0.3
    restitution: float = 0.5
    friction: float = 0.5
    rolling_friction: float = 0.01
    drum_radius: float = 0.06
    drum_length: float = 0.04
    drum_speed: float = 0.0
    gravity: float = 9.81
    time_step: float | None = None
    rayleigh_fraction: float = 0.2
    hertz_fraction: float = 0.1
    impact_speed: float | None = None
    cylinder_radius: str = "concave"
    neighbor_skin: float | None = None
    wall_rolling_relative: bool = True
    cylinder_facets: int = 0
    size_range: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        positive = ("bead_radius", "dry_mass", "youngs_modulus", "stiffness_scaling",
                    "wall_youngs_modulus", "drum_radius", "drum_length")
        for name in positive:
            if not getattr(self, name) > 0.0:
                raise ValueError(f"MechParams.{name} must be > 0, got {getattr(self, name)}")
        damping_beta(self.restitution)
        if self.friction < 0.0 or self.rolling_friction < 0.0 or self.water_content < 0.0:
            raise ValueError("friction, rolling_friction and water_content must be >= 0")
        if self.cylinder_radius not in CYLINDER_RADIUS_MODELS:
            raise ValueError(f"cylinder_radius must be one of {CYLINDER_RADIUS_MODELS}")
        if self.size_range is not None and not 0.0 < self.size_range[0] <= self.size_range[1]:
            raise ValueError(f"size_range must be (R_min, R_max) with 0 < R_min <= R_max, got "
                             f"{self.size_range}")
        if self.drum_radius <= 2.0 * self.largest_radius or self.drum_length <= 2.0 * self.largest_radius:
            raise ValueError("the drum must be wider and longer than one bead diameter")
        if self.time_step is not None and not self.time_step > 0.0:
            raise ValueError("time_step must be > 0 or None (auto)")

    # ---- construction -------------------------------------------------------------------
    @classmethod
    def from_scene(cls, scene, **overrides) -> "MechParams":
        """From a `coupling.scene.settings.Scene`-like object (duck-typed: dem does not import
        coupling): drum.*, beads.*, dem.time_step, dem.stiffness_scaling. Keyword overrides
        replace fields (e.g. `neighbor_skin=...`)."""
        d, b = scene.drum, scene.beads
        R, m_d, size_range = 0.5 * b.diameter, b.dry_mass, None
        if getattr(b, "size_distribution", None) is not None:  # the reference bead (above)
            m_d = b.dry_density * 4.0 / 3.0 * math.pi * R ** 3
            drawn = b.diameters()
            size_range = (0.5 * float(drawn.min()), 0.5 * float(drawn.max()))
        kw = dict(
            bead_radius=R, dry_mass=m_d, size_range=size_range,
            water_content=b.initial_water_content, youngs_modulus=b.youngs_modulus,
            poisson_ratio=b.poisson_ratio, stiffness_scaling=scene.dem.stiffness_scaling,
            wall_youngs_modulus=d.youngs_modulus, wall_poisson_ratio=d.poisson_ratio,
            restitution=b.restitution, friction=b.friction, rolling_friction=b.rolling_friction,
            drum_radius=0.5 * d.diameter, drum_length=d.length, drum_speed=d.speed,
            time_step=scene.dem.time_step,
        )
        kw.update(overrides)
        return cls(**kw)

    def with_(self, **changes) -> "MechParams":
        """A copy with some fields replaced (e.g. `drum_speed=0.0` for settling)."""
        return replace(self, **changes)

    # ---- derived quantities ---------------------------------------------------------------
    @property
    def bead_mass(self) -> float:
        """m = m_d (1 + X) [kg] (docs/model.md §1)."""
        return self.dry_mass * (1.0 + self.water_content)

    @property
    def smallest_radius(self) -> float:
        """R_min [m]: of the smallest bead (`bead_radius` when all are equal)."""
        return self.bead_radius if self.size_range is None else self.size_range[0]

    @property
    def largest_radius(self) -> float:
        """R_max [m]: of the largest bead (`bead_radius` when all are equal)."""
        return self.bead_radius if self.size_range is None else self.size_range[1]

    def bead_mass_of(self, radius):
        """m [kg] of beads of `radius` [m] at the reference bead's density (`size_range`)."""
        return self.bead_mass * (np.asarray(radius, np.float64) / self.bead_radius) ** 3

    @property
    def bead_inertia(self) -> float:
        """I = 2/5 m R^2 [kg m^2] (uniform sphere)."""
        return 0.4 * self.bead_mass * self.bead_radius ** 2

    @property
    def bead_density(self) -> float:
        """rho = m / (4/3 pi R^3) [kg/m^3]."""
        return self.bead_mass / (4.0 / 3.0 * math.pi * self.bead_radius ** 3)

    @property
    def youngs_modulus_used(self) -> float:
        """Bead modulus the mechanics use: E * stiffness_scaling [Pa]."""
        return self.youngs_modulus * self.stiffness_scaling

    @property
    def Y_eff_bead_bead(self) -> float:
        """Used Y* of a bead-bead contact [Pa]."""
        E, nu = self.youngs_modulus_used, self.poisson_ratio
        return effective_modulus(E, nu, E, nu)

    @property
    def Y_eff_bead_wall(self) -> float:
        """Used Y* of a bead-wall contact [Pa] (softened bead against the real wall)."""
        return effective_modulus(self.youngs_modulus_used, self.poisson_ratio,
                                 self.wall_youngs_modulus, self.wall_poisson_ratio)

    @property
    def G_eff_bead_bead(self) -> float:
        E, nu = self.youngs_modulus_used, self.poisson_ratio
        return effective_shear_modulus(E, nu, E, nu)

    @property
    def G_eff_bead_wall(self) -> float:
        return effective_shear_modulus(self.youngs_modulus_used, self.poisson_ratio,
                                       self.wall_youngs_modulus, self.wall_poisson_ratio)

    @property
    def Y_eff_real_bead_bead(self) -> float:
        """Real-modulus Y* of a bead-bead contact [Pa] (for conduction, docs/model.md §2)."""
        E, nu = self.youngs_modulus, self.poisson_ratio
        return effective_modulus(E, nu, E, nu)

    @property
    def Y_eff_real_bead_wall(self) -> float:
        """Real-modulus Y* of a bead-wall contact [Pa] (for conduction, docs/model.md §2)."""
        return effective_modulus(self.youngs_modulus, self.poisson_ratio,
                                 self.wall_youngs_modulus, self.wall_poisson_ratio)

    @property
    def beta(self) -> float:
        return damping_beta(self.restitution)

    @property
    def skin(self) -> float:
        """Neighbour-list skin [m]."""
        return 0.4 * self.bead_radius if self.neighbor_skin is None else self.neighbor_skin

    @property
    def dt(self) -> float:
        """The time step the run uses [s]: `time_step`, or the auto value when None."""
        if self.time_step is not None:
            return self.time_step
        from dem.timestep import auto_time_step
        return auto_time_step(self)

    def kernel_array(self) -> np.ndarray:
        """The numbers packed for the compiled step (indices K_* of this module)."""
        p = np.zeros(K_SIZE)
        p[K_DT] = self.dt
        p[K_G] = self.gravity
        p[K_Y_BB] = self.Y_eff_bead_bead
        p[K_G_BB] = self.G_eff_bead_bead
        p[K_Y_BW] = self.Y_eff_bead_wall
        p[K_G_BW] = self.G_eff_bead_wall
        p[K_BETA] = self.beta
        p[K_MU] = self.friction
        p[K_MU_R] = self.rolling_friction
        p[K_R_DRUM] = self.drum_radius
        p[K_HALF_L] = 0.5 * self.drum_length
        p[K_OMEGA] = self.drum_speed
        p[K_CYL_CONCAVE] = 1.0 if self.cylinder_radius == "concave" else 0.0
        p[K_SKIN] = self.skin
        p[K_OMEGA_ROLL] = self.drum_speed if self.wall_rolling_relative else 0.0
        p[K_FACETS] = float(self.cylinder_facets)
        return p
