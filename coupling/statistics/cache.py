"""A cache of calibrations keyed by the mechanics, so that a scene that differs from a calibrated
one only in its thermal or process keys (wall temperature, pressure, effects, the indicators)
never pays for a DEM run twice.

Key: a digest of what decides "same mechanics" (`statistics_file.check_mechanics`: the values of
`MECHANICS_KEYS`) plus the gas-gap cut-off the calibration sampled its near pairs and wall gaps
at (`parameters.environment_for` refuses another) and the statistics schema version. One file
per key, ``<digest>.stats.json``; a shorter calibration never replaces a longer one.

Where: ``$LYODRUM_CACHE_DIR`` when set, else ``$XDG_CACHE_HOME/lyodrum/calibrations``, else
``~/.cache/lyodrum/calibrations``. `lyodrum calibrate` and `sweep --calibrate` store into it;
`estimate`, `sweep` and `validate` look in it when the scene's own statistics file is missing or
of other mechanics. A cache that cannot be written is skipped with a warning, never an error.
"""
from __future__ import annotations

import hashlib
import json
import math
import os
from pathlib import Path

from coupling.errors import InputError
from coupling.statistics.file import (MECHANICS_KEYS, SIZES_KEY, check_mechanics, mechanics_of,
                                      read_statistics, write_statistics)
from reduced.statistics_record import CONTENT_VERSION

ENV_VAR = "LYODRUM_CACHE_DIR"
#: relative slack on a run's length: the DEM ends on a whole step (55 s -> 54.9999997 s)
TOLERANCE = 1e-6
SUFFIX = ".stats.json"


def cache_dir() -> Path:
    """The calibration cache folder (module docstring); not created here."""
    explicit = os.environ.get(ENV_VAR)
    if explicit:
        return Path(explicit).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "lyodrum" / "calibrations"


def _canonical(value):
    # 9 significant digits: values converted from TOML units agree to ~1e-15, and
    # `check_mechanics` (rtol 1e-6) confirms every hit anyway
    if isinstance(value, bool):
        return value
    if isinstance(value, int):
        return value
    return float(f"{float(value):.9g}")


def mechanics_digest(scene) -> str:
    """The cache key of a scene's calibration (module docstring)."""
    mech = mechanics_of(scene)
    key = {"schema_version": CONTENT_VERSION,
           "mechanics": {k: _canonical(mech[k]) for k in MECHANICS_KEYS},
           "gas_cutoff_m": _canonical(scene.process.gas.cutoff)}
    if SIZES_KEY in mech:  # a polydisperse batch (a one-size key stays what it was)
        key["sizes"] = mech[SIZES_KEY]
    text = json.dumps(key, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:24]


def path_for(scene) -> Path:
    return cache_dir() / f"{mechanics_digest(scene)}{SUFFIX}"


def simulated_s(stats) -> float:
    """Simulated seconds of the DEM run a record came from (0 when not a DEM calibration)."""
    dem = (stats.provenance or {}).get("dem") or {}
    value = dem.get("simulated_s")
    return float(value) if isinstance(value, (int, float)) else 0.0


def matches(stats, scene) -> bool:
    """A DEM calibration (not provisional) of the scene's mechanics and gas cut-off."""
    if stats.provisional or check_mechanics(stats, scene):
        return False
    net = stats.network
    if net is not None and net.has_paths and not math.isclose(
            net.gas_cutoff, scene.process.gas.cutoff, rel_tol=1e-9, abs_tol=1e-12):
        return False
    return True


def lookup(scene, min_simulated_s: float = 0.0):
    """(path, record) of a cached calibration of the scene's mechanics whose DEM run simulated at
    least `min_simulated_s`, or None."""
    path = path_for(scene)
    if not path.is_file():
        return None
    try:
        stats = read_statistics(path)
    except InputError:  # a file of another schema or a broken one: not a match
        return None
    if not matches(stats, scene) or simulated_s(stats) < min_simulated_s * (1.0 - TOLERANCE):
        return None
    return path, stats


def store(stats, scene, warn=None) -> Path | None:
    """Keep `stats` (a DEM calibration of `scene`) in the cache unless a calibration at least as
    long is there. Returns the cached path, or None when the cache cannot be written."""
    if stats.provisional or check_mechanics(stats, scene):
        return None
    path = path_for(scene)
    try:
        if path.is_file():
            try:
                old = read_statistics(path)
                if matches(old, scene) and simulated_s(old) >= simulated_s(stats):
                    return path
            except InputError:
                pass  # replaced below
        write_statistics(stats, path)
    except OSError as exc:
        if warn is not None:
            warn(f"warning: calibration cache {cache_dir()} not written ({exc.strerror or exc}); "
                 f"set {ENV_VAR} to a writable folder")
        return None
    return path
