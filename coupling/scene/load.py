"""Scene files: TOML with units -> validated, immutable `coupling.scene.settings.Scene` (SI, K).

`load(path, overrides)` reads the file, applies the ``--set KEY=VALUE`` overrides to the raw
table, reads every key with its unit (`coupling.scene.schema`), fills the defaults and checks
what no single key can (beads that fit the drum, placements, a reachable water-content limit,
docs/model.md §1 "Residual and limits"). Any problem raises `InputError(file, keys, reason)`, before
any work starts (docs/scene-reference.md.
"""
from __future__ import annotations

import dataclasses
import difflib
import hashlib
import json
import math
import tomllib
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from coupling.scene import recipe as recipe_mod
from coupling.scene import settings as S
from coupling.errors import InputError
from coupling.sizes import check_grid
from coupling.scene.size_distribution import SizeDistribution, sample_diameters
from coupling.scene.schema import PLACEMENT, RECIPE, SCHEMA, Key, TableArray, all_keys
from reduced.sublimation import MELTING, sublimation_temperature
from coupling.scene.units import BadValue, parse_duration  # noqa: F401  (parse_duration is public here)

RANDOM_CLOSE_PACKING = 0.64  # the densest a random bed of equal spheres gets
#: dry bead densities a scene may state [kg/m3]: freeze-dried beads of cellulose, sugars or
#: proteins are a few hundred to ~1500 kg/m3 (the paper's 970)
DRY_DENSITY_RANGE = (200.0, 3000.0)
#: liquid water [kg/m3]: a bead saturated with water and then frozen holds at most its pore
#: volume of liquid; its ice is ~9 % more voluminous (the paper's 0.33 kg/kg fills 1.03 x the
#: pores as ice, 0.94 x as water)
WATER_DENSITY = 1000.0
#: a stated sublimation temperature further than this from the pressure's equilibrium warns [K]
SUBLIMATION_TOLERANCE_K = 0.5
_SECTIONS = ("drum", "beads", "material", "process", "effects", "dem", "reduced", "indicators")
_ALL_KEYS = all_keys()


def load(path: str | Path, overrides: Sequence[str] = ()) -> S.Scene:
    """Read, override, validate and resolve the scene file ``path``.

    Parameters
    ----------
    path
        The TOML scene file; relative paths inside it (``reduced.statistics``) are taken
        relative to its directory.
    overrides
        ``"KEY=VALUE"`` strings, applied in order to the raw table before validation; VALUE is
        read as a TOML value, or else as a string (so ``"drum.speed=3 rpm"`` works).
    """
    return _resolve(Path(path), _read_toml(Path(path)), overrides)


def loads(text: str, path: str | Path = "scene.toml", overrides: Sequence[str] = ()) -> S.Scene:
    """As `load`, from TOML ``text``; ``path`` names it in messages and anchors relative paths."""
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(path, (), f"TOML syntax error: {exc}") from None
    except RecursionError:
        raise InputError(path, (), _TOO_DEEP) from None
    return _resolve(Path(path), raw, overrides)


_TOO_DEEP = "TOML nested too deep (arrays or tables inside each other hundreds of levels deep)"


def _resolve(path: Path, raw: dict, overrides: Sequence[str]) -> S.Scene:
    file = str(path)
    overridden = set()
    overrides = tuple(overrides or ())
    for item in overrides:
        key, value = parse_override(item)
        check_key(file, key, "--set")
        _assign(raw, key, value, file)
        overridden.add(key)
    values = _read_table(raw, SCHEMA, "", file, overridden)
    _apply_recipe(values, file)
    _require(values, SCHEMA, "", file)
    scene = _build(path, values, raw, overrides)
    stated = ("sublimation_temperature" in values["process"]
              and values["process"]["sublimation_temperature"] is not None)
    _check_scene(scene, file, stated_sublimation=stated)
    notes = tuple(n for n in [_sublimation_note(scene)] if n) if stated else ()
    return dataclasses.replace(scene, digest=_digest(scene, raw), notes=notes)


def require_statistics(scene: S.Scene) -> Path:
    """The contact statistics file the scene names, for the commands that need one."""
    file, stats = str(scene.path), scene.reduced.statistics
    if stats is None and scene.beads.polydisperse:  # the constant model is of one size
        raise InputError(file, "reduced.statistics", "no statistics file given: a size "
                         "distribution needs its statistics per size class; make them with "
                         f'"lyodrum calibrate {file} --out FILE" and set reduced.statistics')
    if stats is None:
        raise InputError(file, "reduced.statistics", 'no statistics file given: set reduced.statistics '
                         '(written by "lyodrum calibrate") or use [reduced.contacts] model = "constant"')
    if not stats.is_file():
        what = "is not a file" if stats.exists() else "does not exist"
        shipped = shipped_statistics(stats)
        if shipped is not None:
            raise InputError(file, "reduced.statistics", f'statistics file "{stats}" {what} '
                             f'beside the scene; the shipped "{shipped}" has that name: copy it '
                             f'there or set reduced.statistics = "{shipped}"')
        raise InputError(file, "reduced.statistics", f'statistics file "{stats}" {what} '
                         f'(make one with "lyodrum calibrate {file} --out {stats}")')
    return stats


#: the scenes that come with lyodrum, and their statistics files
SHIPPED_SCENES = Path(__file__).resolve().parents[2] / "scenes"


def shipped_statistics(stats: Path) -> Path | None:
    """The shipped statistics file of the same name as `stats` (a copied scene that took its
    relative file name along), or None."""
    candidate = SHIPPED_SCENES / stats.name
    if candidate.is_file() and candidate.resolve() != Path(stats).resolve():
        return candidate
    return None


def parse_override(item: str) -> tuple[str, object]:
    """Split ``KEY=VALUE`` and read VALUE as TOML (number, bool, array, quoted string), else text."""
    if not isinstance(item, str) or "=" not in item:
        raise InputError("--set", (), f'expected KEY=VALUE, got "{item}"')
    key, text = (part.strip() for part in item.split("=", 1))
    if not key:
        raise InputError("--set", (), f'no key before "=" in "{item}"')
    if not text:
        raise InputError("--set", key, f'no value after "=" in "{item}"')
    try:
        return key, tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return key, text
    except RecursionError:
        raise InputError("--set", key, _TOO_DEEP) from None


def check_key(file: str, key: str, origin: str = "--set") -> None:
    """Refuse a key path that is not a settable scene key (``origin`` names where it came from)."""
    node = SCHEMA
    for part in key.split("."):
        node = node.get(part) if isinstance(node, dict) else None
        if node is None:
            raise InputError(file, key, f"unknown key in {origin}{_suggest(key)}")
    if isinstance(node, dict):
        raise InputError(file, key, f"{origin} of a whole section: set one of its keys, "
                         f"e.g. {key}.{next(iter(node))}")


def check_overrides(path: str | Path, overrides: Sequence[str]) -> list[tuple[str, object]]:
    """Syntax and key checks of ``--set`` items without loading (for `sweep`'s value lists)."""
    pairs = [parse_override(item) for item in overrides]
    for key, _ in pairs:
        check_key(str(path), key)
    return pairs


def sweep_axes(path: str | Path, items: Sequence[str]) -> list[tuple[str, tuple[str, ...]]]:
    """The axes of a sweep grid from ``--set KEY=V1,V2,...`` items: ``[(key, (v1, v2, ...))]``.

    Values split at top-level commas (not inside brackets, braces or quotes, so a TOML array is
    one value); each point then loads ``load(path, [f"{key}={v}", ...])``. Keys are checked
    here; values only when their point loads (a bad value fails that point alone).
    """
    axes: list[tuple[str, tuple[str, ...]]] = []
    for item in items:
        if not isinstance(item, str) or "=" not in item:
            raise InputError("--set", (), f'expected KEY=V1,V2,..., got "{item}"')
        key, text = (part.strip() for part in item.split("=", 1))
        if not key:
            raise InputError("--set", (), f'no key before "=" in "{item}"')
        check_key(str(path), key)
        if any(key == k for k, _ in axes):
            raise InputError("--set", key, "the same key is swept twice")
        values = tuple(v.strip() for v in _split_top_level(text))
        if not values or any(not v for v in values):
            raise InputError("--set", key, f'empty value in "{item}"')
        axes.append((key, values))
    check_grid(axes)  # before anything builds the grid
    return axes


def _split_top_level(text: str) -> list[str]:
    parts, depth, quote, start = [], 0, "", 0
    for i, ch in enumerate(text):
        if quote:
            quote = "" if ch == quote else quote
        elif ch in "\"'":
            quote = ch
        elif ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        elif ch == "," and depth == 0:
            parts.append(text[start:i])
            start = i + 1
    parts.append(text[start:])
    return parts


# --- reading ------------------------------------------------------------------------------

def _read_toml(path: Path) -> dict:
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise InputError(path, (), "no such scene file") from None
    except IsADirectoryError:
        raise InputError(path, (), "is a directory, not a scene file") from None
    except PermissionError:
        raise InputError(path, (), "cannot read the scene file: permission denied") from None
    except UnicodeDecodeError:
        raise InputError(path, (), "not a text (UTF-8) file") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(path, (), f"TOML syntax error: {exc}") from None
    except RecursionError:
        raise InputError(path, (), _TOO_DEEP) from None
    except OSError as exc:
        raise InputError(path, (), f"cannot read the scene file: {exc.strerror or exc}") from None


def _assign(raw: dict, key: str, value, file: str) -> None:
    *parents, leaf = key.split(".")
    table, where = raw, []
    for part in parents:
        where.append(part)
        table = table.setdefault(part, {})
        if not isinstance(table, dict):
            raise InputError(file, ".".join(where), f"expected a table [{'.'.join(where)}], got {table!r}")
    table[leaf] = value


def _suggest(key: str, candidates: Sequence[str] = _ALL_KEYS) -> str:
    leaf = key.rsplit(".", 1)[-1]  # a key put in the wrong section: name where it belongs
    close = [c for c in candidates if c.rsplit(".", 1)[-1] == leaf and c != key][:1]
    close = close or difflib.get_close_matches(key, candidates, n=1, cutoff=0.6)
    return f' (did you mean "{close[0]}"?)' if close else ""


def _read_table(raw: dict, schema: dict, prefix: str, file: str, overridden: set) -> dict:
    """Read every key of ``raw`` with its reader; unknown keys and wrong shapes are errors."""
    out = {}
    for name, value in raw.items():
        key = prefix + name
        node = schema.get(name)
        if node is None:
            what = "section" if isinstance(value, dict) else "key"
            candidates = (all_keys(schema, prefix) if schema in (PLACEMENT, RECIPE.schema)
                          else _ALL_KEYS)
            raise InputError(file, key, f"unknown {what}{_suggest(key, candidates)}")
        if isinstance(node, dict):
            if not isinstance(value, dict):
                raise InputError(file, key, f"expected a table [{key}], got {value!r}")
            out[name] = _read_table(value, node, key + ".", file, overridden)
        elif isinstance(node, TableArray):
            entries = _read_entries(value, node, key, file, overridden)
            out[name] = (tuple(S.Placement(**e) for e in entries) if node.schema is PLACEMENT
                         else tuple(S.RecipeRow(**e) for e in entries))
        else:
            try:
                out[name] = node.read(value)
            except BadValue as exc:
                note = " (from --set)" if key in overridden else ""
                sub = getattr(exc, "subkey", None)  # an entry of a table value
                raise InputError(file, f"{key}.{sub}" if sub else key, f"{exc}{note}") from None
    for name, node in schema.items():  # absent sections read as empty, so defaults apply
        if isinstance(node, dict) and name not in out:
            out[name] = _read_table({}, node, prefix + name + ".", file, overridden)
    return out


def _read_entries(value, node: TableArray, key: str, file: str, overridden: set) -> list[dict]:
    """The entries of an array of tables, each read and checked with the node's schema."""
    if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
        raise InputError(file, key, f"expected an array of tables: {node.example}")
    entries = []
    for i, entry in enumerate(value):
        where = f"{key}[{i}]."
        fields = _read_table(entry, node.schema, where, file, overridden)
        _require(fields, node.schema, where, file)
        entries.append(fields)
    return entries


def _apply_recipe(values: dict, file: str) -> None:
    """A [[process.recipe]] replaces drum.wall_temperature and process.pressure: check its rows
    and set those two from it (the highest wall temperature, the pressure at time 0), for what
    needs one number (coupling.scene.recipe). A pressure that changes from row to row is
    followed by the models (reduced.pressure); a pinned sublimation temperature cannot follow
    it."""
    rows = values["process"].get("recipe")
    if not rows:
        return
    given = [f"{sec}.{name}" for sec, name in (("drum", "wall_temperature"), ("process", "pressure"))
             if name in values[sec]]
    if given:
        raise InputError(file, ("process.recipe", *given),
                         "a recipe gives the wall temperature and the pressure over time: remove "
                         + " and ".join(given))
    if rows[0].time != 0.0:
        raise InputError(file, "process.recipe[0].time",
                         f"the recipe starts at time 0 (its first row is at {rows[0].time:g} s)")
    for i in range(1, len(rows)):
        if not rows[i].time > rows[i - 1].time:
            raise InputError(file, f"process.recipe[{i}].time",
                             f"times must increase: {rows[i].time:g} s after {rows[i - 1].time:g} s")
    for i, r in enumerate(rows):
        try:
            sublimation_temperature(r.pressure)
        except ValueError as exc:
            raise InputError(file, f"process.recipe[{i}].pressure", str(exc)) from None
    changed = [i for i, r in enumerate(rows) if r.pressure != rows[0].pressure]
    if changed and values["process"].get("sublimation_temperature") is not None:
        raise InputError(file, ("process.sublimation_temperature",
                                f"process.recipe[{changed[0]}].pressure"),
                         "the recipe's pressure changes, and a pinned sublimation temperature "
                         "cannot follow it: remove the key (or set it to \"auto\") so that T_sub "
                         "follows the pressure")
    values["drum"]["wall_temperature"] = max(r.wall_temperature for r in rows)
    values["process"]["pressure"] = rows[0].pressure


def _require(values: dict, schema: dict, prefix: str, file: str) -> None:
    missing = [prefix + n for n, k in schema.items() if isinstance(k, Key) and k.required and n not in values]
    if missing:
        example = "; ".join(f"{m.rsplit('.', 1)[-1]} = {schema[m.rsplit('.', 1)[-1]].example}" for m in missing)
        raise InputError(file, missing, f"missing required key{'s' if len(missing) > 1 else ''} (e.g. {example})")
    for name, node in schema.items():
        if isinstance(node, dict):
            _require(values[name], node, prefix + name + ".", file)


# --- building and cross-checks ------------------------------------------------------------

def _build(path: Path, v: dict, raw: dict, overrides: tuple[str, ...]) -> S.Scene:
    process = dict(v["process"])
    t_sub = process.pop("sublimation_temperature", None)
    if t_sub is None:
        try:
            t_sub = sublimation_temperature(process["pressure"])
        except ValueError as exc:
            raise InputError(path, "process.pressure", f"{exc}; state process.sublimation_temperature") from None
        source = f"IAPWS R14-08 at {process['pressure']:g} Pa"
    else:
        source = "scene"
    reduced = dict(v["reduced"])
    reduced.setdefault("beads", v["beads"]["count"])
    stats = reduced.pop("statistics", None)
    if stats is not None and not stats.strip():
        raise InputError(path, "reduced.statistics", 'empty file name (leave the key out for "none")')
    reduced["statistics"] = None if stats is None else path.parent / stats
    reduced["contacts"] = S.ContactModel(**reduced["contacts"])
    return S.Scene(
        path=path, name=v.get("name", path.stem), description=v.get("description", ""),
        drum=S.Drum(**v["drum"]), beads=_beads(v["beads"], str(path)), material=S.Material(**v["material"]),
        process=S.Process(**process, sublimation_temperature=t_sub, sublimation_temperature_source=source),
        effects=dataclasses.replace(S.SCENE_EFFECTS, **v["effects"]), dem=S.Dem(**v["dem"]), reduced=S.Reduced(**reduced),
        indicators=S.Indicators(**v["indicators"]), overrides=overrides,
        fit=_fit_table(v["fit"], str(path)),
    )


#: the most beads a size distribution is drawn for at load (its checks need the drawn sizes)
MAX_DRAWN_BEADS = 10**7


def _beads(values: dict, file: str) -> S.Beads:
    """The [beads] table: one size with its dry mass (or dry density), or a size distribution
    with its dry density, whose drawn batch gives `diameter` and `dry_mass` their means."""
    values = dict(values)
    dist = values.get("diameter")
    mass, density = values.get("dry_mass"), values.get("dry_density")
    if not isinstance(dist, SizeDistribution):
        if mass is None and density is None:
            raise InputError(file, "beads.dry_mass", 'missing required key (e.g. dry_mass = '
                             '"63.5 mg"; or dry_density = "970 kg/m^3")')
        if mass is not None and density is not None:
            raise InputError(file, ("beads.dry_mass", "beads.dry_density"),
                             "give one of them: the dry density gives the dry mass")
        if mass is None:
            d = values["diameter"]
            values["dry_mass"] = density * math.pi / 6 * d * d * d
        return S.Beads(**values)
    if mass is not None:
        raise InputError(file, ("beads.dry_mass", "beads.diameter"),
                         "a size distribution gives each bead its dry mass from its volume: "
                         "remove beads.dry_mass and state beads.dry_density")
    if density is None:
        raise InputError(file, ("beads.dry_density", "beads.diameter"),
                         'a size distribution needs beads.dry_density (e.g. "970 kg/m^3"): '
                         "each bead's dry mass follows its volume")
    if values["count"] > MAX_DRAWN_BEADS:
        raise InputError(file, ("beads.count", "beads.diameter"),
                         f"a size distribution is drawn for at most {MAX_DRAWN_BEADS:.0e} beads")
    values["size_distribution"] = dist
    d = sample_diameters(dist, values["count"], values.get("seed", S.Beads.seed))
    values["diameter"] = float(d.mean())
    values["dry_mass"] = float(density * math.pi / 6 * np.mean(d * d * d))
    return S.Beads(**values)


def _fit_table(values: dict, file: str) -> S.Fit | None:
    """The [fit] table, checked for consistency (`lyodrum fit` writes it; an edit can break it)."""
    if not values:
        return None
    fit = S.Fit(**values)
    n = len(fit.keys)
    for name in ("values", "lower", "upper", "scales", "identifiable"):
        if len(getattr(fit, name)) != n:
            raise InputError(file, ("fit.keys", f"fit.{name}"),
                             f"fit.{name} has {len(getattr(fit, name))} entries for {n} keys")
    for i, key in enumerate(fit.keys):
        if key not in _ALL_KEYS:
            raise InputError(file, "fit.keys", f"entry {i}: unknown key {key!r}{_suggest(key)}")
        if fit.keys.index(key) != i:
            raise InputError(file, "fit.keys", f"{key} is given twice")
        if not fit.lower[i] <= fit.values[i] <= fit.upper[i]:
            raise InputError(file, ("fit.values", "fit.lower", "fit.upper"),
                             f"entry {i} ({key}): the value {fit.values[i]:g} is outside its bounds "
                             f"[{fit.lower[i]:g}, {fit.upper[i]:g}]")
        if fit.scales[i] == "log" and not fit.values[i] > 0:
            raise InputError(file, ("fit.scales", "fit.values"),
                             f"entry {i} ({key}): a log scale needs a positive value")
    cov = fit.covariance
    if len(cov) != n or any(len(row) != n for row in cov):
        raise InputError(file, "fit.covariance", f"expected {n} rows of {n} numbers (one per key)")
    for i in range(n):
        if cov[i][i] < 0:
            raise InputError(file, "fit.covariance", f"entry [{i}][{i}] (a variance) is negative")
        for j in range(i):
            if not math.isclose(cov[i][j], cov[j][i], rel_tol=1e-6, abs_tol=1e-300):
                raise InputError(file, "fit.covariance", f"not symmetric: [{i}][{j}] = "
                                 f"{cov[i][j]:g}, [{j}][{i}] = {cov[j][i]:g}")
    return fit


def _check_scene(sc: S.Scene, file: str, stated_sublimation: bool) -> None:
    d, drum, b = sc.beads.diameter, sc.drum, sc.beads
    if b.polydisperse:  # the largest bead drawn must fit, and the batch's volume
        drawn = b.diameters()
        d = float(drawn.max())
    for size, key in ((drum.diameter, "drum.diameter"), (drum.length, "drum.length")):
        if d >= size:
            raise InputError(file, ("beads.diameter", key), f"a bead of {d * 1e3:g} mm cannot fit a drum "
                             f"{key.split('.')[1]} of {size * 1e3:g} mm")
    # products, not powers: a float power raises OverflowError where a product gives inf
    beads_volume = b.count * math.pi * d * d * d / 6
    if b.polydisperse:
        beads_volume = float(np.sum(math.pi / 6 * drawn * drawn * drawn))
    drum_volume = math.pi * drum.radius * drum.radius * drum.length
    if beads_volume > RANDOM_CLOSE_PACKING * drum_volume:
        raise InputError(file, ("beads.count", "beads.diameter", "drum.diameter", "drum.length"),
                         f"{b.count} beads of {'up to ' if b.polydisperse else ''}{d * 1e3:g} mm ({beads_volume * 1e6:.4g} cm3) cannot fit the drum: "
                         f"its {drum_volume * 1e6:.4g} cm3 hold at most "
                         f"{RANDOM_CLOSE_PACKING * drum_volume * 1e6:.4g} cm3 of beads at random close "
                         f"packing ({RANDOM_CLOSE_PACKING})")
    _check_bead_matter(sc, file)
    if b.polydisperse:
        one_size = [k for k in ("gas_conduction", "vapour_transport") if getattr(sc.effects, k)]
        if one_size:
            raise InputError(file, ("beads.diameter", *(f"effects.{k}" for k in one_size)),
                             "the gas gap's table and the vapour transport take one bead size so "
                             "far: switch them off with a size distribution (issue 19)")
    if b.at:
        _check_placements(sc, file)
    if sc.reduced.beads < b.count:
        raise InputError(file, ("reduced.beads", "beads.count"),
                         f"an ensemble of {sc.reduced.beads} beads per replicate cannot represent a "
                         f"batch of {b.count} (reduced.beads must be at least beads.count)")
    _check_limit(sc, file, stated_sublimation)
    _check_gas(sc, file)
    t_c = sc.material.collapse_temperature
    if t_c is not None and t_c > MELTING:
        raise InputError(file, "material.collapse_temperature",
                         f"{t_c - 273.15:.4g} degC is above 0 degC: an icy bead melts first (leave "
                         "the key out to take melting as the limit)")
    if sc.effects.vapour_transport and stated_sublimation:
        raise InputError(file, ("process.sublimation_temperature", "effects.vapour_transport"),
                         "a pinned sublimation temperature cannot be used with vapour transport: "
                         "the pressure drives the sublimation then (remove the key, or set it to "
                         '"auto")')


def _check_gas(sc: S.Scene, file: str) -> None:
    """The gas gap's modified mean free path needs 2 c_p > R/M (`reduced.gas_gap`)."""
    if not sc.effects.gas_conduction:
        return
    from reduced.gas_gap import R_GAS

    g = sc.process.gas
    if not 2.0 * g.heat_capacity > R_GAS / g.molar_mass:
        raise InputError(file, ("process.gas.heat_capacity", "process.gas.molar_mass"),
                         f"the vapour heat capacity must exceed R/(2M) = "
                         f"{R_GAS / (2 * g.molar_mass):.4g} J/(kg K)")


def _check_bead_matter(sc: S.Scene, file: str) -> None:
    """A bead that can exist: a dry density in `DRY_DENSITY_RANGE`, and water that fits its
    pores (as liquid: see `WATER_DENSITY`)."""
    b, m = sc.beads, sc.material
    volume = math.pi * b.diameter * b.diameter * b.diameter / 6
    density = b.dry_mass / volume
    if b.polydisperse:  # the mean bead: every bead has this density, so its water fits alike
        density = b.dry_density
        volume = b.dry_mass / density
    lo, hi = DRY_DENSITY_RANGE
    if not lo <= density <= hi:
        if b.polydisperse:
            raise InputError(file, "beads.dry_density", f"{density:.4g} kg/m3 is outside "
                             f"{lo:g}-{hi:g} kg/m3 (the paper's 63.5 mg in 5 mm is 970 kg/m3)")
        raise InputError(file, ("beads.dry_mass", "beads.diameter"),
                         f"{_mass(b.dry_mass)} in a bead of {b.diameter * 1e3:.4g} mm is a dry "
                         f"density of {density:.4g} kg/m3, outside {lo:g}-{hi:g} kg/m3 (check the "
                         "mass unit: the paper's 63.5 mg in 5 mm is 970 kg/m3)")
    water = b.dry_mass * b.initial_water_content
    pores = m.porosity * volume
    if water / WATER_DENSITY > pores:
        raise InputError(file, ("beads.initial_water_content", "beads.dry_mass", "beads.diameter",
                                "material.porosity"),
                         f"the beads' water ({b.initial_water_content:g} x {_mass(b.dry_mass)} "
                         f"= {_mass(water)}: {water / WATER_DENSITY * 1e9:.4g} mm3 as liquid, "
                         f"{water / m.ice_density * 1e9:.4g} mm3 as ice) does not fit their pores "
                         f"({m.porosity:g} x {volume * 1e9:.4g} mm3 = {pores * 1e9:.4g} mm3): at most "
                         f"{pores * WATER_DENSITY / b.dry_mass:.4g} kg/kg")


def _mass(kg: float) -> str:
    return f"{kg * 1e6:.4g} mg" if kg < 1e-3 else f"{kg:.4g} kg"


def _sublimation_note(sc: S.Scene) -> str | None:
    """A pinned T_sub away from the equilibrium at the scene's pressure: the pressure then
    changes nothing (issue 18), which the user should hear of."""
    p, t = sc.process.pressure, sc.process.sublimation_temperature
    try:
        eq = sublimation_temperature(p)
    except ValueError:
        return (f"process.sublimation_temperature = {t - 273.15:.2f} degC is stated while "
                f"process.pressure = {p:g} Pa has no sublimation equilibrium (IAPWS R14-08): the "
                "pressure does not change the run")
    if abs(t - eq) <= SUBLIMATION_TOLERANCE_K:
        return None
    return (f"process.sublimation_temperature = {t - 273.15:.2f} degC is pinned {abs(t - eq):.2g} K "
            f"from the equilibrium at process.pressure = {p:g} Pa ({eq - 273.15:.2f} degC, "
            "IAPWS R14-08): the pressure does not change the run (remove the key, or set it to "
            '"auto", to follow the pressure)')


def _check_placements(sc: S.Scene, file: str) -> None:
    b, drum = sc.beads, sc.drum
    if len(b.at) != b.count:
        raise InputError(file, ("beads.at", "beads.count"),
                         f"{len(b.at)} [[beads.at]] placements for beads.count = {b.count}: "
                         "there must be one per bead")
    tol = 1e-9 * drum.diameter
    sizes = b.diameters()  # bead i of the placements has the i-th drawn size
    cell_size = float(sizes.max())
    cells: dict[tuple[int, int, int], list[int]] = {}
    for i, p in enumerate(b.at):
        x, y, z = p.position
        r = 0.5 * float(sizes[i])
        if math.hypot(x, y) + r > drum.radius + tol or abs(z) + r > 0.5 * drum.length + tol:
            raise InputError(file, f"beads.at[{i}].position", "the bead is not inside the drum (axis z, "
                             f"|z| <= L/2, centre at the origin; bead radius {r * 1e3:g} mm)")
        cell = (math.floor(x / cell_size), math.floor(y / cell_size), math.floor(z / cell_size))
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                for dz in (-1, 0, 1):
                    for j in cells.get((cell[0] + dx, cell[1] + dy, cell[2] + dz), ()):
                        gap = math.dist(p.position, b.at[j].position)
                        contact = 0.5 * float(sizes[i] + sizes[j])
                        if gap < contact * (1 - 1e-9):
                            what = ("the bead diameter" if not b.polydisperse
                                    else "the sum of their radii")
                            raise InputError(file, (f"beads.at[{j}].position", f"beads.at[{i}].position"),
                                             f"beads {j} and {i} overlap: centres {gap * 1e3:.4g} mm apart, "
                                             f"less than {what} {contact * 1e3:g} mm")
        cells.setdefault(cell, []).append(i)


def _largest_superheat(sc: S.Scene) -> float:
    """The largest T_wall - T_sub of the run [K]: with a changing pressure both follow the
    recipe (sampled finely between its rows: water once desorbed never returns, so the lowest
    residual the run passes is what beads can reach)."""
    pressure = recipe_mod.pressure_schedule(sc)
    if pressure is None:
        return sc.drum.wall_temperature - sc.process.sublimation_temperature
    times = pressure[0]
    t = np.unique(np.concatenate([np.linspace(a, b, 65) for a, b in zip(times[:-1], times[1:])]))
    return float(np.max(recipe_mod.wall_at(sc, t) - recipe_mod.sublimation_temperature_at(sc, t)))


def _check_limit(sc: S.Scene, file: str, stated_sublimation: bool) -> None:
    """docs/model.md §1 "Residual and limits": refuse a limit the residual makes unreachable."""
    m, p = sc.material, sc.process
    superheat = _largest_superheat(sc)
    if not sc.effects.drying or not superheat > 0.0:
        return  # nothing dries (a cold wall is not an error: the run reports "not dry")
    t_key = "process.sublimation_temperature" if stated_sublimation else "process.pressure"
    if recipe_mod.pressure_schedule(sc) is not None:
        t_key = "process.recipe"
    keys = ("process.water_content_limit", "material.desorption_threshold", "material.desorption_slope")
    lim, x_des, c_des = p.water_content_limit, m.desorption_threshold, m.desorption_slope
    if c_des > 0:
        dt = superheat
        residual = x_des - c_des * dt
        if lim <= residual:
            raise InputError(file, keys + ("drum.wall_temperature", t_key),
                             f"the limit {lim:g} can never be met: it is at or below the residual "
                             f"X_des - C_des (T_wall - T_sub) = {x_des:g} - {c_des:g}/K x {dt:.4g} K = "
                             f"{residual:.4g}, which beads only approach")
    elif lim < x_des:
        raise InputError(file, keys, f"the limit {lim:g} can never be met: with desorption_slope = 0 the "
                         f"beads keep X_des = {x_des:g} once their ice is gone")


def _digest(sc: S.Scene, raw: dict) -> str:
    """sha256 of the resolved physical and numerical settings (not the name, description, path)."""
    data = {name: dataclasses.asdict(getattr(sc, name)) for name in _SECTIONS}
    # the statistics file as written in the scene: the digest must not depend on the cwd
    data["reduced"]["statistics"] = raw.get("reduced", {}).get("statistics")
    for key in ("size_distribution", "dry_density"):  # one size: the digest of before issue 19
        if data["beads"][key] is None:
            del data["beads"][key]
    text = json.dumps(data, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()
