"""What the models need of a scene, derived once: the bead law, the DEM's mechanics and
effects, the heat-path inputs and the bed's geometry (`Scene.resolved`).

Everything here is SI and derived only from the validated scene; its consistency checks are
the loader's (`coupling.scene.load`), so nothing derived here can fail on bad input mid-run.
A scene changed with `dataclasses.replace` (another S, another step) is another object and
resolves afresh.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

from coupling.scene.bed import PACKING, bead_volume, bed_half_angle
from reduced.law import make_law


def law_from_scene(scene, S: float | None = None):
    """The packed bead law (reduced.law) of a scene, at thermal time scaling S (default: the
    scene's `dem.thermal_time_scaling`; the reduced estimate always passes S = 1)."""
    m, b, pr = scene.material, scene.beads, scene.process
    return make_law(
        T_sub=pr.sublimation_temperature, X_des=m.desorption_threshold, C_des=m.desorption_slope,
        c_dry=m.dry_heat_capacity, c_ice=m.ice_heat_capacity, c_w=m.water_heat_capacity,
        dh_sub=m.sublimation_enthalpy, dh_vap=m.vaporization_enthalpy, dh_des=m.desorption_enthalpy,
        m_d=b.dry_mass, lam_dry=m.dry_conductivity, lam_ice=m.ice_conductivity,
        eps_dry=m.porosity, V_bead=bead_volume(scene), rho_ice=m.ice_density,
        X_ini=b.initial_water_content, drying=scene.effects.drying,
        S=scene.dem.thermal_time_scaling if S is None else S,
        vapour_transport=scene.effects.drying and scene.effects.vapour_transport,
        pore_diameter=m.pore_diameter, tortuosity=m.tortuosity)


@dataclass(frozen=True)
class BedGeometry:
    """The rolling bed as a segment of the drum's cross-section (`coupling.scene.bed`)."""

    bead_volume: float  # V_bead [m^3]
    filling_degree: float  # f = N V_bead / (PACKING pi R^2 L)
    half_angle: float  # eps [rad], (eps - sin eps cos eps) / pi = f


def bed_geometry(scene) -> BedGeometry:
    d = scene.drum
    R, L, N = d.radius, d.length, scene.beads.count
    V = bead_volume(scene)
    f = N * V / (PACKING * math.pi * R * R * L)
    return BedGeometry(V, f, bed_half_angle(f))


class Resolved:
    """The derived records of one scene (module docstring); each is computed on first use."""

    def __init__(self, scene):
        self.scene = scene

    def law(self, S: float | None = None):
        """The packed bead law (`reduced.law`) at thermal time scaling S (default: the scene's
        `dem.thermal_time_scaling`)."""
        return law_from_scene(self.scene, S)

    @cached_property
    def mechanics(self):
        """(MechParams, dem Effects) of the scene's own switches."""
        from coupling.dem_run.setup import mechanics

        return mechanics(self.scene)

    @cached_property
    def bed(self) -> BedGeometry:
        return bed_geometry(self.scene)

    @property
    def covered_wall_area(self) -> float:
        """[m^2] the heated wall under the bed: the cylinder's ``2 eps R L`` and, with heated
        end caps, both caps' segments ``2 f pi R^2`` (f capped at a full drum)."""
        d, bed = self.scene.drum, self.bed
        R, L = d.radius, d.length
        f = min(bed.filling_degree, 1.0)
        eps = bed.half_angle if bed.filling_degree <= 1.0 else bed_half_angle(1.0)
        heated = d.end_caps == "heated"
        return 2.0 * eps * R * L + (2.0 * f * math.pi * R * R if heated else 0.0)

    @property
    def extra_heat_paths(self) -> bool:
        """Any of the gas gap, radiation and collisional conduction on."""
        return self.scene.effects.extra_paths

    @cached_property
    def path_inputs(self):
        """(GasInputs | None, RadiationInputs | None) of the scene, SI."""
        from coupling.dem_run.heat_paths import path_inputs

        return path_inputs(self.scene, self.scene.drum.radius)
