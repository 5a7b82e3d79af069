"""The versioned JSON file of a `ContactStatistics` record (docs/model.md §6, docs/outputs.md §4).

A statistics file is what `lyodrum calibrate` writes and the reduced model reads. It records the
mechanical settings it came from (`mechanics`: scene keys -> SI values); `check_mechanics` names
the scene keys whose mechanics differ, so that a scene with other mechanics can be refused
(exit 2) or, with `reduced.allow_other_mechanics`, warned about.

Format: one JSON object with `schema_version` (== `reduced.statistics_record.SCHEMA_VERSION`),
every field of the record, arrays as lists of floats; non-finite floats are written as `null`
and read back as NaN (strict JSON has no NaN). The optional `network` (the window's recorded
contacts, `reduced.network`) is one compressed npz, base64-encoded, beside its sizes.
"""
from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np

from coupling.errors import InputError
from reduced.network import network_from_text, network_to_text
from reduced.statistics_record import (
    SCHEMA_VERSION,
    ContactStatistics,
    EpisodeStatistics,
    PairStatistics,
)

#: Scene keys that fix the contact mechanics, hence the statistics (docs/outputs.md §1
#: "Statistics files"). Values are SI (m, kg, rad/s, Pa) or dimensionless; effects are bools.
MECHANICS_KEYS = (
    "beads.count",
    "beads.diameter",
    "beads.dry_mass",
    "beads.initial_water_content",
    "beads.friction",
    "beads.rolling_friction",
    "beads.restitution",
    "beads.youngs_modulus",
    "beads.poisson_ratio",
    "drum.diameter",
    "drum.length",
    "drum.speed",
    "drum.youngs_modulus",
    "drum.poisson_ratio",
    "dem.stiffness_scaling",
    "effects.gravity",
    "effects.rolling_friction",
)

# read once at import (reading it means setting it, which is not thread-safe later)
_UMASK = os.umask(0o022)
os.umask(_UMASK)

#: Relative tolerance of `check_mechanics` (values round-trip through TOML units and JSON).
MECHANICS_RTOL = 1e-6


def mechanics_of(scene) -> dict:
    """The mechanical settings of a scene, keyed by scene key (SI values).

    Parameters
    ----------
    scene : coupling.scene.settings.Scene
    """
    out = {}
    for key in MECHANICS_KEYS:
        section, name = key.split(".")
        value = getattr(getattr(scene, section), name)
        if isinstance(value, bool):
            out[key] = bool(value)
        elif isinstance(value, (int, np.integer)):
            out[key] = int(value)
        else:
            out[key] = float(value)
    return out


def _same(a, b, rtol: float) -> bool:
    if isinstance(a, bool) or isinstance(b, bool):
        return bool(a) == bool(b)
    try:
        fa, fb = float(a), float(b)
    except (TypeError, ValueError):
        return a == b
    return math.isclose(fa, fb, rel_tol=rtol, abs_tol=1e-300)


def check_mechanics(stats: ContactStatistics, scene, rtol: float = MECHANICS_RTOL) -> list[str]:
    """Scene keys whose mechanics differ from those the statistics came from.

    A key that the file does not record counts as differing (it cannot be vouched for).

    Returns
    -------
    list[str]
        The differing keys in `MECHANICS_KEYS` order; empty when the mechanics agree.
    """
    here = mechanics_of(scene)
    theirs = stats.mechanics or {}
    return [k for k in MECHANICS_KEYS if k not in theirs or not _same(here[k], theirs[k], rtol)]


# --------------------------------------------------------------------------- serialisation
def _clean(x):
    """JSON-ready copy: arrays -> lists, numpy scalars -> Python, non-finite -> None."""
    if isinstance(x, dict):
        return {str(k): _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, np.ndarray):
        return [_clean(v) for v in x.tolist()]
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        x = float(x)
        return x if math.isfinite(x) else None
    if isinstance(x, Path):
        return str(x)
    return x


def _optional_float(obj, key):
    """An optional number (files of schema 1 written before it existed lack it)."""
    v = obj.get(key) if isinstance(obj, dict) else None
    return None if v is None else float(v)


def _episodes_to_dict(e: EpisodeStatistics) -> dict:
    return {
        "episode_s": e.episode_s,
        "episode_a_m": e.episode_a_m,
        "gap_s": e.gap_s,
        "contact_fraction": e.contact_fraction,
        "mean_a_m": e.mean_a_m,
        "force_percentiles_N": e.force_percentiles_N,
        "exposure_variance_rate": e.exposure_variance_rate,
        "exposure_lag_s": e.exposure_lag_s,
    }


def statistics_to_dict(stats: ContactStatistics) -> dict:
    """The JSON object of a record (before `_clean`)."""
    p = stats.pairs
    return _clean({
        "schema_version": SCHEMA_VERSION,
        "wall": _episodes_to_dict(stats.wall),
        "caps": None if stats.caps is None else _episodes_to_dict(stats.caps),
        "pairs": {
            "coordination_number": p.coordination_number,
            "mean_a_m": p.mean_a_m,
            "a_m": p.a_m,
            "lifetime_s": p.lifetime_s,
            "force_percentiles_N": p.force_percentiles_N,
        },
        "bridging_s": stats.bridging_s,
        "sampling_interval_s": stats.sampling_interval_s,
        "window_s": stats.window_s,
        "warmup_s": stats.warmup_s,
        "mechanics": stats.mechanics,
        "provenance": stats.provenance,
        "sampling_errors": stats.sampling_errors,
        "network": None if stats.network is None else network_to_text(stats.network),
    })


class _Reader:
    """Field access with an InputError naming the file and the key on anything malformed."""

    def __init__(self, path):
        self.path = path

    def fail(self, key, reason):
        raise InputError(self.path, key, reason)

    def get(self, obj, key, prefix, kind=dict):
        full = f"{prefix}{key}"
        if not isinstance(obj, dict) or key not in obj:
            self.fail(full, "missing")
        value = obj[key]
        if kind is float:
            if value is None:
                return float("nan")
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                self.fail(full, f"expected a number, got {value!r:.40}")
            return float(value)
        if kind is np.ndarray:
            if not isinstance(value, list):
                self.fail(full, "expected a list of numbers")
            try:
                arr = np.array([np.nan if v is None else v for v in value], dtype=float)
            except (TypeError, ValueError):
                self.fail(full, "expected a list of numbers")
            if arr.ndim != 1:
                self.fail(full, "expected a flat list of numbers")
            return arr
        if not isinstance(value, kind):
            self.fail(full, f"expected {kind.__name__}, got {type(value).__name__}")
        return value

    def floats(self, obj, key, prefix):
        d = self.get(obj, key, prefix, dict)
        return {str(k): self.get(d, k, f"{prefix}{key}.", float) for k in d}

    def network(self, obj):
        """The optional recorded contact network (files written before it existed lack it)."""
        if obj is None:
            return None
        if not isinstance(obj, dict):
            self.fail("network", "expected an object")
        try:
            return network_from_text(obj)
        except ValueError as e:
            self.fail("network", str(e))

    def episodes(self, obj, prefix) -> EpisodeStatistics:
        e = EpisodeStatistics(
            episode_s=self.get(obj, "episode_s", prefix, np.ndarray),
            episode_a_m=self.get(obj, "episode_a_m", prefix, np.ndarray),
            gap_s=self.get(obj, "gap_s", prefix, np.ndarray),
            contact_fraction=self.get(obj, "contact_fraction", prefix, float),
            mean_a_m=self.get(obj, "mean_a_m", prefix, float),
            force_percentiles_N=self.floats(obj, "force_percentiles_N", prefix),
            exposure_variance_rate=_optional_float(obj, "exposure_variance_rate"),
            exposure_lag_s=_optional_float(obj, "exposure_lag_s"),
        )
        if e.episode_s.shape != e.episode_a_m.shape:
            self.fail((f"{prefix}episode_s", f"{prefix}episode_a_m"),
                      f"lengths differ ({e.episode_s.size} vs {e.episode_a_m.size})")
        return e


def statistics_from_dict(obj, path="") -> ContactStatistics:
    """Rebuild a record from its JSON object; InputError(path, key, reason) when malformed."""
    r = _Reader(path)
    if not isinstance(obj, dict):
        r.fail((), "expected a JSON object")
    version = obj.get("schema_version")
    if version != SCHEMA_VERSION:
        r.fail("schema_version", f"is {version!r}, this lyodrum reads version {SCHEMA_VERSION}"
               " (recalibrate with `lyodrum calibrate`)")
    caps = obj.get("caps", None)
    pairs = r.get(obj, "pairs", "")
    return ContactStatistics(
        wall=r.episodes(r.get(obj, "wall", ""), "wall."),
        caps=None if caps is None else r.episodes(r.get(obj, "caps", ""), "caps."),
        pairs=PairStatistics(
            coordination_number=r.get(pairs, "coordination_number", "pairs.", float),
            mean_a_m=r.get(pairs, "mean_a_m", "pairs.", float),
            a_m=r.get(pairs, "a_m", "pairs.", np.ndarray),
            lifetime_s=r.get(pairs, "lifetime_s", "pairs.", np.ndarray),
            force_percentiles_N=r.floats(pairs, "force_percentiles_N", "pairs."),
        ),
        bridging_s=r.get(obj, "bridging_s", "", float),
        sampling_interval_s=r.get(obj, "sampling_interval_s", "", float),
        window_s=r.get(obj, "window_s", "", float),
        warmup_s=r.get(obj, "warmup_s", "", float),
        mechanics=r.get(obj, "mechanics", "", dict),
        provenance=r.get(obj, "provenance", "", dict),
        sampling_errors=r.floats(obj, "sampling_errors", ""),
        schema_version=SCHEMA_VERSION,
        network=r.network(obj.get("network")),
    )


def atomic_write_text(path, text: str) -> None:
    """Write `text` to `path` atomically (temporary file in the same folder, then rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp makes it private; this is an ordinary output
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_statistics(stats: ContactStatistics, path) -> Path:
    """Write a record as versioned JSON, atomically. Returns the path."""
    text = json.dumps(statistics_to_dict(stats), indent=1, allow_nan=False)
    atomic_write_text(path, text + "\n")
    return Path(path)


def read_statistics(path) -> ContactStatistics:
    """Read a statistics file.

    Raises
    ------
    InputError
        The file is missing or unreadable, not JSON, of another schema version, or malformed
        (the message names the key).
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(path, (), "no such contact statistics file (make one with "
                         "`lyodrum calibrate SCENE --out FILE`)") from None
    except (OSError, UnicodeDecodeError) as e:
        raise InputError(path, (), f"cannot read the statistics file: {e}") from None
    try:
        obj = json.loads(text)
    except json.JSONDecodeError as e:
        raise InputError(path, (), f"not a valid JSON statistics file ({e})") from None
    return statistics_from_dict(obj, path)
