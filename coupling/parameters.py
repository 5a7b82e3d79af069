"""Scene -> the SI parameter records the solvers take (bead law, reduced-model environment)."""
from __future__ import annotations

import math
import sys

from coupling.errors import InputError, printable
from coupling.settings import Scene
from reduced.contacts import Environment, constant_environment, environment_from_statistics
from reduced.law import make_law, residual_water_content


def bead_volume(scene: Scene) -> float:
    return math.pi / 6.0 * scene.beads.diameter**3


def law_from_scene(scene: Scene, S: float | None = None):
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
        S=scene.dem.thermal_time_scaling if S is None else S)


def residual(scene: Scene) -> float:
    m = scene.material
    return residual_water_content(m.desorption_threshold, m.desorption_slope,
                                  scene.process.sublimation_temperature, scene.drum.wall_temperature)


def load_environment(scene: Scene, warn=None) -> tuple[Environment, dict]:
    """The reduced model's contact environment for a scene, and what it came from.

    Returns (environment, info) with info keys `model`, `statistics` (path or None),
    `provisional` (bool), `provenance` (dict). A statistics file whose mechanics differ from the
    scene is refused (InputError naming the keys) unless `reduced.allow_other_mechanics`."""
    from coupling.scene import require_statistics
    from coupling.statistics_file import check_mechanics, read_statistics

    warn = warn or (lambda msg: print(printable(msg), file=sys.stderr))
    cm = scene.reduced.contacts
    if cm.model == "constant":
        env = constant_environment(cm.wall_conductance, cm.wall_contact_fraction)
        return env, {"model": "constant", "statistics": None, "provisional": False,
                     "provenance": {}}
    path = require_statistics(scene)
    return environment_for(scene, read_statistics(path), path, warn)


def environment_for(scene: Scene, stats, path, warn=None) -> tuple[Environment, dict]:
    """The environment from a ContactStatistics record (read from `path`, or made in memory,
    e.g. by `validate`), after the same mechanics check as `load_environment`."""
    from coupling.statistics_file import check_mechanics

    warn = warn or (lambda msg: print(printable(msg), file=sys.stderr))
    differ = check_mechanics(stats, scene)
    if differ:
        msg = (f"the contact statistics {path} come from other mechanics "
               f"({', '.join(differ)} differ)")
        if not scene.reduced.allow_other_mechanics:
            raise InputError(scene.path, tuple(differ),
                             msg + "; recalibrate or set reduced.allow_other_mechanics = true")
        warn("warning: " + msg)
    heated = scene.drum.end_caps == "heated"
    from coupling.dem_heat_paths import reduced_path_constants

    paths = reduced_path_constants(scene)
    net = stats.network
    if paths is not None and paths.gas and net is not None and net.has_paths and not math.isclose(
            net.gas_cutoff, scene.process.gas.cutoff, rel_tol=1e-9, abs_tol=1e-12):
        raise InputError(scene.path, ("process.gas.cutoff",),
                         f"the contact statistics {path} recorded the near-wall gaps and near "
                         f"pairs up to {net.gas_cutoff * 1e3:g} mm, the scene asks for "
                         f"{scene.process.gas.cutoff * 1e3:g} mm: recalibrate with this cut-off")
    try:
        env = environment_from_statistics(stats, heated, paths, scene.effects.wall_conduction)
    except ValueError as e:
        raise InputError(path, ("reduced.statistics",), str(e)) from None
    return env, {"model": "statistics", "statistics": str(path), "provisional": stats.provisional,
                 "provenance": dict(stats.provenance)}
