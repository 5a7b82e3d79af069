"""The scene reference, generated from the schema so that it cannot drift from what the loader
accepts: ``python -m coupling.scene.reference > docs/scene-reference.md``.

What a key holds (its kind, SI unit and range) is read from its reader in
`coupling.scene.schema`; its default from the dataclasses of `coupling.scene.settings`; its
meaning and source from `MEANING` below. `tests/coupling/test_scene_reference.py` fails when a
schema key has no meaning here, when this table names a key the schema does not have, or when
the committed docs/scene-reference.md differs from what this module prints.
"""
from __future__ import annotations

import dataclasses
import inspect
import math
import sys

from coupling.scene import settings as S
from coupling.scene.schema import SCHEMA, TableArray
from coupling.scene import schema as schema_mod

# the dataclass that holds each section's defaults
SECTIONS = {
    "drum": S.Drum, "beads": S.Beads, "beads.at": S.Placement, "process.recipe": S.RecipeRow,
    "material": S.Material,
    "process": S.Process, "process.gas": S.Gas, "effects": S.Effects, "dem": S.Dem,
    "reduced": S.Reduced, "reduced.contacts": S.ContactModel, "indicators": S.Indicators,
    "fit": S.Fit,
}

# defaults the loader derives (no dataclass default), as the user sees them
DERIVED = {
    "name": "the file's name without `.toml`",
    "description": '`""`',
    "process.sublimation_temperature": '`"auto"`: from `process.pressure` (IAPWS R14-08)',
    "reduced.beads": "`beads.count` (one batch per replicate)",
    "reduced.statistics": "none (an error only when the contact model needs it)",
    "dem.time_step": '`"auto"`: from the Rayleigh time of the softened beads',
    "reduced.time_step": '`"auto"`: a fraction of a bead\'s thermal time constant',
    "material.collapse_temperature": "none: melting at 0 degC is the limit",
    "process.max_vapour_flow": "none: no limit",
    "beads.dry_mass": "required with one bead size, unless `beads.dry_density` is given; "
                      "refused with a size distribution",
    "beads.dry_density": "none (`beads.dry_mass` gives the mass)",
}

_PAPER = "paper, Tables 1-2 (docs/model.md §3)"
_ANCHOR = "the LIGGGHTS 3.8 reference case (benchmarks/README.md)"

#: key -> (meaning, source of the default or of the paper scene's value)
MEANING: dict[str, tuple[str, str]] = {
    "name": ("name of the scene in outputs", ""),
    "description": ("one line on what the scene is", ""),
    "drum": ("the drum: horizontal cylinder, axis z, centre at the origin", ""),
    "drum.diameter": ("inner diameter", _PAPER),
    "drum.length": ("inner length (the drum spans z in [-L/2, L/2])", _PAPER),
    "drum.speed": ("rotation speed; positive turns counter-clockwise seen from +z; 0 rpm allowed",
                   _PAPER),
    "drum.wall_temperature": ("temperature of the hot peripheral wall (fixed); not with a "
                              "[[process.recipe]], which gives it over time", _PAPER),
    "drum.end_caps": ('end caps "adiabatic" or "heated" (at the wall temperature)',
                      "paper heats the peripheral wall only"),
    "drum.youngs_modulus": ("Young's modulus of the wall material", "steel (docs/model.md §3)"),
    "drum.poisson_ratio": ("Poisson's ratio of the wall material", "steel"),
    "drum.conductivity": ("thermal conductivity of the wall material (harmonic mean with the bead's)",
                          "stainless steel (docs/model.md §3)"),
    "drum.emissivity": ("wall emissivity, for effects.radiation",
                        "oxidised or blasted steel (docs/sources.md §4.1); polished stainless "
                        "steel is ~0.1-0.3"),
    "beads": ("the beads: frozen spheres of one size or of a size distribution", ""),
    "beads.count": ("beads in one batch (the drum's fill)", _PAPER),
    "beads.diameter": ("bead diameter, or the distribution each bead's diameter is drawn from "
                       "with `beads.seed` (`min`/`max` truncate by rejection; a table is drawn as "
                       "exact counts); a distribution needs `beads.dry_density`, and is run by "
                       "`lyodrum dem`, `calibrate` (statistics per size class), `estimate` and "
                       "`validate` so far (docs/model.md, \"Size distributions\")", _PAPER),
    "beads.dry_mass": ("dry mass of one bead m_d (mechanical mass m_d (1 + X))",
                       "paper prints 63.5 ug; mg is meant (docs/sources.md §0)"),
    "beads.dry_density": ("dry density of the beads: each bead's dry mass is its volume times "
                          "this; required with a size distribution, else instead of "
                          "`beads.dry_mass`", "paper: 63.5 mg in 5 mm is 970 kg/m3"),
    "beads.initial_temperature": ("temperature of every bead at t = 0", _PAPER),
    "beads.initial_water_content": ("dry-basis water content X at t = 0 [kg/kg]", _PAPER),
    "beads.youngs_modulus": ("real Young's modulus; conduction always uses it "
                             "(the mechanics use it times dem.stiffness_scaling)", _PAPER),
    "beads.poisson_ratio": ("Poisson's ratio of the beads", _PAPER),
    "beads.restitution": ("normal restitution coefficient, bead-bead and bead-wall", _ANCHOR),
    "beads.friction": ("sliding friction coefficient, bead-bead and bead-wall", _ANCHOR),
    "beads.rolling_friction": ("rolling friction coefficient (CDT model)", _ANCHOR),
    "beads.seed": ("seed of every random choice; replicate r uses its own spawned stream", ""),
    "beads.at": ("[[beads.at]] explicit placements instead of random filling and settling; "
                 "t = 0 is the placement", ""),
    "beads.at.position": ("centre of one bead [x, y, z]", ""),
    "beads.at.velocity": ("its velocity at t = 0 [vx, vy, vz]", ""),
    "material": ("bead thermophysics, dry basis (docs/model.md §1-2)", ""),
    "material.porosity": ("dry porosity eps_dry (the ice volume fraction is capped by it)", _PAPER),
    "material.dry_conductivity": ("conductivity of the dry matter lambda_dry", _PAPER),
    "material.dry_heat_capacity": ("heat capacity of the dry matter c_dry", _PAPER),
    "material.desorption_threshold": ("X_des: ice is present while X > X_des [kg/kg]", _PAPER),
    "material.desorption_slope": ("C_des, slope of the desorption isobar X_eq(T) = X_des - C_des (T - T_sub)",
                                  _PAPER),
    "material.ice_conductivity": ("conductivity of ice lambda_ice",
                                  "9.828 exp(-0.0057 T/K) = 2.41 at -26.7 degC (docs/sources.md §7)"),
    "material.ice_heat_capacity": ("heat capacity of ice c_ice",
                                   "Murphy & Koop 2005: 1.81-1.96 kJ/(kg K) over -40..-20 degC "
                                   "(docs/sources.md §7)"),
    "material.water_heat_capacity": ("heat capacity of bound water c_w (after the ice is gone)",
                                     "liquid water near 20 degC"),
    "material.sublimation_enthalpy": ("sublimation enthalpy dh_sub",
                                      "Murphy & Koop 2005: 2.834-2.839 MJ/kg over -40..0 degC "
                                      "(docs/sources.md §7)"),
    "material.vaporization_enthalpy": ("vaporisation enthalpy on the desorption isobar",
                                       "IAPWS-95: 2.4535 MJ/kg at 20 degC (docs/sources.md §7)"),
    "material.desorption_enthalpy": ("added to the vaporisation enthalpy on the isobar",
                                     "neglected (docs/model.md §1)"),
    "material.ice_density": ("ice density, for the ice volume fraction (docs/model.md §2)",
                             "ice Ih near 0 degC"),
    "material.emissivity": ("bead surface emissivity, for effects.radiation",
                            "organic powders and ice, ~0.9-0.97 in the thermal infrared [M]"),
    "material.pore_diameter": ("mean pore diameter d_pore of the dried shell, for "
                               "effects.vapour_transport (Knudsen flow, docs/model.md §9)",
                               "MCC-like pellets: mercury-porosimetry medians ~0.1-2 um; freeze-"
                               "dried cakes 1-100 um (docs/sources.md §11) [M]"),
    "material.collapse_temperature": ("the highest temperature an icy bead may reach (collapse, "
                                      "T_c); melting at 0 degC always counts and a limit above it "
                                      "is refused (docs/model.md §9)",
                                      "product-specific: none (0 degC, melting)"),
    "material.tortuosity": ("tortuosity tau of the dried shell (>= 1), for "
                            "effects.vapour_transport", "Bruggeman eps^-1/2 = 1.7 at eps = 0.34; "
                            "~2 for sphere packings (docs/sources.md §11) [M]"),
    "process": ("the process: pressure, duration, limit", ""),
    "process.pressure": ("drum (vapour) pressure; not with a [[process.recipe]], which gives it",
                         _PAPER),
    "process.sublimation_temperature": ('T_sub, or "auto" to compute it from the pressure',
                                        "paper scene states -26.7 degC (= 53.3 Pa); 50 Pa gives "
                                        "-27.34 degC (docs/sources.md §7)"),
    "process.duration": ("the most process time a run simulates", ""),
    "process.water_content_limit": ('"dry" means every bead at or below it [kg/kg]; must be '
                                    "above the reachable residual (docs/model.md §1)", _PAPER),
    "process.max_vapour_flow": ("the most vapour the condenser and pump take (a batch's peak "
                                "vapour flow above it makes a design point infeasible)",
                                "plant-specific: none"),
    "process.recipe": ("[[process.recipe]] rows: the wall temperature and the pressure over "
                       "process time, linear between rows, the last held; instead of "
                       "drum.wall_temperature and process.pressure (docs/model.md §10)", ""),
    "process.recipe.time": ("process time of the row; the first row at 0, then increasing", ""),
    "process.recipe.wall_temperature": ("wall temperature at that time", ""),
    "process.recipe.pressure": ("chamber pressure at that time; when it changes from row to "
                                "row, T_sub, the desorption isobar, the gas gap and vapour "
                                "transport follow it (process.sublimation_temperature must then "
                                "be left out or \"auto\")", ""),
    "process.gas": ("the vapour in the gap, for effects.gas_conduction (docs/model.md §5)", ""),
    "process.gas.accommodation": ("thermal accommodation coefficient gamma",
                                  "typical 0.6-0.9 for water vapour; Schlünder 1984 example "
                                  "(docs/sources.md §4.1) [M]"),
    "process.gas.roughness": ("surface roughness delta added to every gap",
                              "smooth beads (docs/sources.md §4.1)"),
    "process.gas.conductivity": ("vapour conductivity at the drum conditions",
                                 "water vapour near 250-270 K (docs/sources.md §4.1; IAPWS R15-11 "
                                 "gives 0.0153 at 250 K, 0.0166 at 270 K) [M]"),
    "process.gas.heat_capacity": ("vapour c_p (must exceed R/(2M); checked when the effect runs)",
                                  "ideal-gas water vapour near 250-270 K (docs/sources.md §4.1) [M]"),
    "process.gas.molar_mass": ("molar mass of the gas", "water"),
    "process.gas.coverage": ("phi_A: fraction of the covered wall under the beads",
                             "Schlünder's factor for monodisperse spheres (docs/sources.md §4.1) [M]"),
    "process.gas.cutoff": ("surface gap beyond which a pair carries no gap conduction; a statistics "
                           "file is tied to the cut-off it was calibrated with",
                           "numerical choice (0.1 bead diameters): the gap conductance at 0.5 mm is "
                           "still ~0.6 of the touching value; state it when comparing"),
    "effects": ("which physics is simulated; kernels contain nothing else", ""),
    "effects.gravity": ("body force -m g along -y", "paper"),
    "effects.rolling_friction": ("rolling-resistance torque", "paper"),
    "effects.wall_conduction": ("static Hertz conduction bead-wall (docs/model.md §2)", "paper"),
    "effects.bead_conduction": ("static Hertz conduction bead-bead (docs/model.md §2)", "paper"),
    "effects.drying": ("false: heat transfer only, water content frozen (docs/model.md §1)", "paper"),
    "effects.gas_conduction": ("rarefied-gas gap conduction (docs/model.md §5)", "beyond the paper: off"),
    "effects.radiation": ("radiation from the hot wall (docs/model.md §5)", "beyond the paper: off"),
    "effects.collisional_conduction": ("heat of short impacts, Sun & Chen (docs/model.md §5)",
                                       "beyond the paper: off"),
    "effects.vapour_transport": ("sublimation limited by the vapour's Knudsen flow through the "
                                 "dried shell; needs the pressure-derived T_sub "
                                 "(docs/model.md §9)", "beyond the paper: off"),
    "dem": ("numerical settings of the full DEM", ""),
    "dem.time_step": ('"auto" or a duration', ""),
    "dem.stiffness_scaling": ("E used by the mechanics = E times this; conduction uses the real E",
                              "25 MPa mechanics, as " + _ANCHOR),
    "dem.thermal_time_scaling": ("S > 1 divides heat capacities and enthalpies: a validation "
                                 "speed-up (docs/model.md §6)", "1: the real process"),
    "reduced": ("settings of the reduced model (`estimate`)", ""),
    "reduced.beads": ("ensemble size per replicate (more than beads.count: the per-bead "
                      "distribution's expected maximum, docs/model.md §6)", ""),
    "reduced.replicates": ("independent replicates, for the confidence interval", ""),
    "reduced.statistics": ("contact statistics file from `lyodrum calibrate`, relative to the scene", ""),
    "reduced.allow_other_mechanics": ("true: use a statistics file of other mechanics, with a warning", ""),
    "reduced.time_step": ('"auto" or the fast solver\'s macro step', ""),
    "reduced.contacts": ("the contact model", ""),
    "reduced.contacts.model": ('"statistics" (from reduced.statistics) or "constant": every bead\'s '
                               "wall heat flow is f K (T_wall - T)", ""),
    "reduced.contacts.wall_conductance": ("K of the constant model", ""),
    "reduced.contacts.wall_contact_fraction": ("f of the constant model", ""),
    "indicators": ("thresholds of the monitoring signals (docs/outputs.md §2)", ""),
    "indicators.temperature_rise": ("T_mean above T_sub + this, after the plateau", ""),
    "indicators.heating_rate_rise": ("fraction of the heating-rate peak during initial heating", ""),
    "indicators.drying_rate_fall": ("fraction of the maximum drying rate", ""),
    "indicators.wall_heat_flow_fall": ("fraction of the plateau wall heat flow", ""),
    "fit": ("written by `lyodrum fit` (docs/commands.md \"Fitting to pilot data\"): what the fitted "
            "values rest on; `estimate` carries their uncertainty into a second interval", ""),
    "fit.data": ("the measurements the fit used, relative to the scene", ""),
    "fit.model": ('"reduced" or "penetration": the model fitted', ""),
    "fit.method": ("how the values and intervals were found", ""),
    "fit.keys": ("the fitted scene keys", ""),
    "fit.values": ("their fitted values, SI units (the scene's keys hold the same values)", ""),
    "fit.lower": ("their lower bounds in the fit, SI", ""),
    "fit.upper": ("their upper bounds in the fit, SI", ""),
    "fit.scales": ('"log" (fitted in ln of the value) or "linear", per key', ""),
    "fit.identifiable": ("per key: did the data determine it (false: drawn over its bounds)", ""),
    "fit.covariance": ("the fitted values' covariance, SI units (rows and columns in the order "
                       "of fit.keys; 0 for a key not identifiable)", ""),
    "fit.chi2_per_dof": ("the fit's chi2 per degree of freedom", ""),
    "fit.draws": ("parameter sets `estimate` re-estimates over for the parameter interval (0: none)",
                  "16"),
}

# SI unit -> (display unit, factor to divide by), for defaults written as a user would
_DISPLAY = {"Pa": ((1e9, "GPa"), (1e6, "MPa"), (1.0, "Pa")), "m": ((1e-3, "mm"),),
            "kg/mol": ((1e-3, "g/mol"),), "J/kg": ((1e6, "MJ/kg"), (1.0, "J/kg"))}


def _interval(lo, hi, lo_open, hi_open) -> str:
    if lo == -math.inf and hi == math.inf:
        return "any"
    if hi == math.inf:
        return f"{'>' if lo_open else '>='} {lo:g}"
    return f"{'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"


def describe(read) -> tuple[str, str, str]:
    """(kind, SI unit, range) of a key's reader from `coupling.scene.schema`."""
    name = getattr(read, "__qualname__", "")
    free = inspect.getclosurevars(read).nonlocals if hasattr(read, "__code__") else {}
    if name.startswith("number."):
        return "number", "-", _interval(free["lo"], free["hi"], free["lo_open"], free["hi_open"])
    if name.startswith("integer."):
        return "whole number", "-", f">= {free['minimum']}"
    if name.startswith("choice."):
        return "choice", "-", " or ".join(f'"{o}"' for o in free["options"])
    if name.startswith("quantity."):
        k = free["kind"]
        rng = "> 0" if free["positive"] else ">= 0" if free["nonnegative"] else "any"
        return f"{k.name}, e.g. {k.example}", k.si, rng
    if name.startswith("text."):
        return "string", "-", f"at most {free['max_length']} characters"
    if name.startswith("array_of."):
        return "array", "-", "one entry per fitted key"
    if name.startswith("vector."):
        k = free["kind"]
        return f"three of {k.name}", k.si, "any"
    fixed = {
        schema_mod.boolean: ("true or false", "-", ""),
        schema_mod.diameter: ('a length, e.g. "5 mm"; or a size distribution: '
                              '`{ distribution = "normal"` or `"lognormal", mean, sd, min, max }` '
                              '(of the diameter itself), or `{ sizes = [...], fractions = [...] }` '
                              "(number fractions summing to 1)", "m", "> 0"),
        schema_mod.temperature: ('a temperature, e.g. "20 degC"', "K", "above 0 K"),
        schema_mod.auto_or_duration: ('"auto" or a duration', "s", "> 0"),
        schema_mod.sublimation_temperature: ('"auto" or a temperature', "K", "above 0 K"),
    }
    if read in fixed:
        return fixed[read]
    raise ValueError(f"no description for the reader {name or read!r}: add it to "
                     "coupling.scene.reference.describe")


def _show(value, si: str) -> str:
    if isinstance(value, bool):
        return f"`{str(value).lower()}`"
    if isinstance(value, str):
        return f'`"{value}"`'
    if isinstance(value, int):
        return f"`{value}`"
    if isinstance(value, float):
        if si in ("-", ""):
            return f"`{value:g}`"
        options = _DISPLAY.get(si, ((1.0, si),))
        factor, unit = next((o for o in options if abs(value) >= o[0]), options[-1])
        return f'`"{value / factor:g} {unit}"`'
    if value == ():
        return "none"
    if isinstance(value, tuple):
        return "`[" + ", ".join(_show(v, si).strip("`") for v in value) + "]`"
    return f"`{value}`"


def default(path: str, si: str) -> str:
    """The default of an optional key as the user would write it; '' for a required key."""
    if path in DERIVED:
        return DERIVED[path]
    section, _, leaf = path.rpartition(".")
    if section == "effects":  # a scene's switches default to the paper's, not the DEM's own
        return _show(getattr(S.SCENE_EFFECTS, leaf), si)
    cls = SECTIONS.get(section)
    if cls is None:
        return ""
    for f in dataclasses.fields(cls):
        if f.name == leaf:
            if f.default is not dataclasses.MISSING:
                return _show(f.default, si)
            return ""
    return ""


def rows(schema: dict = SCHEMA, prefix: str = ""):
    """(path, Key or section marker) for every key, depth first in schema order."""
    for name, node in schema.items():
        path = prefix + name
        if isinstance(node, dict):
            yield path, None
            yield from rows(node, path + ".")
        elif isinstance(node, TableArray):
            yield path, None
            yield from rows(node.schema, path + ".")
        else:
            yield path, node


HEADER = """\
# Scene reference

<!-- generated by `python -m coupling.scene.reference > docs/scene-reference.md`
     from coupling/scene/schema.py (what a key holds), coupling/scene/settings.py (defaults)
     and coupling/scene/reference.py (meaning and source); do not edit by hand -->

A scene is one TOML file. Every dimensioned value is a string with its unit (`"120 mm"`,
`"6 rpm"`, `"20 degC"`, `"0.5 mbar"`, `"63.5 mg"`, `"2.83 MJ/kg"`); a dimensionless value is a
plain number. A value with a wrong or missing unit, an unknown key (the nearest valid key is
suggested), an out-of-range or inconsistent value (beads that cannot fit, a limit below the
reachable residual water content) is rejected before any work starts: exit status 2 and one
line naming the file, the key (every key involved, when several clash) and the reason.

Every command takes `--set KEY=VALUE` (repeatable) to override a value for one run; the value
is read as the TOML value would be (a number, `true`/`false`, or else a string, so units work
unquoted: `--set 'drum.speed=3 rpm'`).

Frame: the drum axis is the z axis, the drum spans `z` in `[-L/2, L/2]`, its centre is the
origin, gravity points to `-y`. Mechanics: `dem.stiffness_scaling` softens the beads' modulus
only (walls keep theirs); friction, rolling friction and restitution hold for bead-bead and
bead-wall contacts alike (cylinder and end caps).

Columns: **kind** what the loader accepts (with an example); **SI** the unit it is converted to;
**range** the values accepted; **default** the value when the key is absent (**required** when
there is none); **source** where the default, or the paper scene's value, comes from
([M]: from the literature, not checked against the original; docs/sources.md).
Example scenes: `scenes/` (scenes/README.md).
"""


def render() -> str:
    out = [HEADER, "## Top level", "", "| key | meaning | kind | SI | range | default | source |",
           "|---|---|---|---|---|---|---|"]
    for path, node in rows():
        if node is None:
            meaning = MEANING.get(path, ("", ""))[0]
            out += ["", f"## `[{path}]`" + (f": {meaning}" if meaning else ""), "",
                    "| key | meaning | kind | SI | range | default | source |",
                    "|---|---|---|---|---|---|---|"]
            continue
        kind, si, rng = describe(node.read)
        if path not in MEANING:
            raise KeyError(f"scene key {path} has no meaning in coupling.scene.reference.MEANING")
        meaning, source = MEANING[path]
        dflt = "**required**" if node.required else default(path, si)
        cell = lambda s: s.replace("|", "\\|")
        out.append(f"| `{path}` | {cell(meaning)} | {cell(kind)} | {si} | {cell(rng)} | "
                   f"{cell(dflt)} | {cell(source)} |")
    return "\n".join(out) + "\n"


if __name__ == "__main__":
    sys.stdout.write(render())
