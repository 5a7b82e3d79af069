"""The thermal DEM's heat paths beyond the paper from a scene (docs/model.md §5): the gas
gap (`effects.gas_conduction`, `[process.gas]`), wall radiation (`effects.radiation`,
`drum.emissivity`, `material.emissivity`) and collisional conduction
(`effects.collisional_conduction`, the real and the used moduli), set up for
`dem.thermal.paths`, and their part of a run's summary. Used by
`coupling.dem_run.thermal.setup_thermal` and `summary`.
"""
from __future__ import annotations

import numpy as np

from coupling.scene.bed import bead_volume, bed_half_angle
from coupling.scene.recipe import pressure_range, wall_range


def heat_paths(scene, sim, params, T0: float):
    """(ThermalPaths, PathsInfo) of the scene's gas gap, radiation and collisional conduction,
    (None, None) when all are off (docs/model.md §5; `dem.thermal.paths`). The gas-gap table covers every temperature
    between the beads' start `T0` and the wall; the radiation's free surface is the chord of
    the bed segment of the scene's filling degree (as the penetration model's)."""
    e = scene.effects
    if not e.extra_paths:
        return None, None
    from dem.thermal.paths_setup import build_paths

    R = float(sim.beads.radius[0]) if sim.n else 0.5 * scene.beads.diameter
    if scene.beads.polydisperse:
        # the law's mean bead, whose cell the kernel scales to each bead's cross-section (the
        # loader refuses the gas gap, whose table is one bead radius)
        R = (0.75 * bead_volume(scene) / np.pi) ** (1.0 / 3.0)
    elif sim.n and not np.all(sim.beads.radius == R):
        raise ValueError("the gas-gap table and the radiation cell assume equal beads")
    gas, rad = path_inputs(scene, params.drum_radius)
    T_lo_w, T_w = wall_range(scene)  # the tables span every temperature the run meets
    coll = ((params.Y_eff_bead_bead, params.Y_eff_bead_wall) if e.collisional_conduction
            else None)
    return build_paths(bead_radius=R, drum_radius=params.drum_radius,
                       drum_length=scene.drum.length, T_low=min(T0, T_lo_w), T_high=max(T0, T_w),
                       gas=gas, radiation=rad, collisional=coll,
                       pressure_range=pressure_range(scene))


def path_inputs(scene, drum_radius: float):
    """(GasInputs | None, RadiationInputs | None) of the scene's gas gap and radiation, SI
    (`dem.thermal.paths_setup`); InputError for vapour properties the formula cannot take."""
    from reduced import radiation
    from reduced.gas_gap import GasInputs
    from reduced.radiation import RadiationInputs

    e, d, g = scene.effects, scene.drum, scene.process.gas
    gas = rad = None
    if e.gas_conduction:  # 2 c_p > R/M checked by the loader
        gas = GasInputs(g.conductivity, g.heat_capacity, g.molar_mass, scene.process.pressure,
                        g.accommodation, g.roughness, g.cutoff, g.coverage)
    if e.radiation:
        bed = scene.resolved.bed
        eps = bed.half_angle if bed.filling_degree <= 1.0 else bed_half_angle(1.0)
        A_s, A_o = radiation.free_surface_areas(drum_radius, d.length, eps)
        rad = RadiationInputs(d.emissivity, scene.material.emissivity, g.coverage, A_s, A_o)
    return gas, rad


def reduced_path_constants(scene):
    """The reduced model's `reduced.heat_paths.PathConstants` of the scene (None when it asks
    for none of the gas gap, radiation and collisional conduction): the DEM's table and
    coefficients (one formula)."""
    from dem.thermal.paths_setup import gas_table, radiation_coefficients
    from reduced.heat_paths import PathConstants

    e = scene.effects
    if not e.extra_paths:
        return None
    R, R_drum = 0.5 * scene.beads.diameter, scene.drum.radius
    gas, rad = path_inputs(scene, R_drum)
    T0, (T_lo_w, T_w) = scene.beads.initial_temperature, wall_range(scene)
    T_low, T_high = min(T0, T_lo_w), max(T0, T_w)
    pr = pressure_range(scene)
    table = None if gas is None else gas_table(gas, R, R_drum, T_low, T_high, pr)
    c_wall = c_free = 0.0
    if rad is not None:
        c_wall, c_free, _ = radiation_coefficients(rad, R)
    return PathConstants(table, c_wall, c_free, rad is not None, T_low, T_high,
                         e.collisional_conduction, pr if table is not None else None,
                         scene.process.pressure)


def paths_summary(run) -> dict:
    """The wall heat by path [J, process time] and the models of the gas gap and radiation."""
    from dem.thermal.paths import PATH_NAMES

    st = run.coupling.state
    out = {"wall_heat_by_path_J": None, "gas_gap": None, "radiation": None, "collisional": None}
    info = run.paths_info
    if info is None:
        return out
    out["wall_heat_by_path_J"] = {k: float(v) * run.S for k, v in zip(PATH_NAMES, st.path_heat)}
    if info.table is not None:
        t = info.table
        out["gas_gap"] = {
            "model": "gap-lens integral per bead-wall and bead-bead pair whose surfaces are "
                     "within the cut-off (reduced.gas_gap.lens_conductance, tabulated in "
                     "h + l + delta), Knudsen-corrected by the modified mean free path at the "
                     "gap's mean temperature",
            "cutoff_m": t.cutoff, "mean_free_path_m": t.l_ref, "at_temperature_K": t.T_ref,
            "table_interpolation_error": t.error}
    if info.cell_area is not None:
        out["radiation"] = {
            "model": "grey bodies (reduced.radiation): beads with their centre within one "
                     "diameter of a heated wall face it as parallel plates over pi R^2 / "
                     "phi_A; unshadowed beads of the free surface take pi R^2 / phi_A of the "
                     "free surface's enclosure exchange; other beads none",
            "eps_wall_layer": info.eps_wall_layer, "eps_free_surface": info.eps_free_surface,
            "cell_area_m2": info.cell_area, "wall_layer_gap_m": info.wall_layer_gap}
    if run.coupling.paths is not None and run.coupling.paths.collisional:
        out["collisional"] = {
            "model": "a contact (bead-wall or bead-bead) touching at an update but not at the "
                     "previous one is an impact: Sun & Chen's heat C pi a_max^2 sqrt(t_c) / "
                     "(1/b_i + 1/b_j) with the REAL modulus at the impact speed from the "
                     "contact's elastic energy balance, weighted max(1, dt_th / t_c,soft) for "
                     "the sampling, instead of its static Hertz conductance in that update; "
                     "isothermal wall (dem.thermal.collisional)"}
    return out
