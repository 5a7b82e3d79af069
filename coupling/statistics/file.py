"""The versioned JSON file of a `ContactStatistics` record (docs/model.md §6, docs/outputs.md §4).

A statistics file is what `lyodrum calibrate` writes and the reduced model reads. It records the
mechanical settings it came from (`mechanics`: scene keys -> SI values); `check_mechanics` names
the scene keys whose mechanics differ, so that a scene with other mechanics can be refused
(exit 2) or, with `reduced.allow_other_mechanics`, warned about.

Format: one JSON object with `schema_version` (== `reduced.statistics_record.SCHEMA_VERSION`),
every field of the record; non-finite floats are written as `null` and read back as NaN (strict
JSON has no NaN). An array of more than `PACK_ABOVE` numbers is a packed object (lossless,
`reduced.packing.pack_floats`), a shorter one a list of numbers; the reader takes either in
every version. The optional `network` (the window's recorded contacts, `reduced.network`) is
packed streams beside its sizes (`reduced.network.network_to_text`). Version 1 files (lists of
numbers, the network as an npz in base64) read unchanged.
"""
from __future__ import annotations

import dataclasses
import json
import math
import os
import tempfile
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from coupling.errors import InputError
from reduced import network_streams
from reduced.network import NetworkError, network_from_text, network_to_text, rounded
from reduced.packing import PackingError, pack_floats, unpack_floats
from reduced.statistics_record import (
    READABLE_VERSIONS,
    SCHEMA_VERSION,
    SIZED_SCHEMA_VERSION,
    ContactStatistics,
    EpisodeStatistics,
    PairStatistics,
    SizeClass,
    SizeClasses,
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


#: a size distribution's drawn batch, as a digest of its diameters: recorded (and compared)
#: only for a polydisperse scene, so that one-size files and their checks are unchanged
SIZES_KEY = "beads.size_distribution"


def sizes_digest(diameters) -> str:
    """A digest of a batch's drawn diameters [m] (their float64 bytes, in bead order)."""
    import hashlib

    return "sha256:" + hashlib.sha256(np.asarray(diameters, np.float64).tobytes()).hexdigest()[:16]


def mechanics_of(scene) -> dict:
    """The mechanical settings of a scene, keyed by scene key (SI values); a polydisperse
    scene adds `SIZES_KEY` (its drawn batch: the mean diameter and dry mass alone do not fix
    it).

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
    if scene.beads.polydisperse:
        out[SIZES_KEY] = sizes_digest(scene.beads.diameters())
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
    differ = [k for k in MECHANICS_KEYS if k not in theirs or not _same(here[k], theirs[k], rtol)]
    # one size against a distribution, or another drawn batch: the beads differ
    if here.get(SIZES_KEY) != theirs.get(SIZES_KEY) and "beads.diameter" not in differ:
        differ.append("beads.diameter")
    return differ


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


#: arrays longer than this are packed (a JSON float costs ~19 characters, a packed one ~1-8
#: bytes); shorter ones stay readable lists
PACK_ABOVE = 64


def _floats(a: np.ndarray):
    """A record's array as the file keeps it (a list of numbers, or packed when long)."""
    a = np.asarray(a, float)
    return pack_floats(a) if a.size > PACK_ABOVE and np.isfinite(a).all() else a


def _episodes_to_dict(e: EpisodeStatistics) -> dict:
    return {
        "episode_s": _floats(e.episode_s),
        "episode_a_m": _floats(e.episode_a_m),
        "gap_s": _floats(e.gap_s),
        "contact_fraction": e.contact_fraction,
        "mean_a_m": e.mean_a_m,
        "force_percentiles_N": e.force_percentiles_N,
        "exposure_variance_rate": e.exposure_variance_rate,
        "exposure_lag_s": e.exposure_lag_s,
    }


def _pairs_to_dict(p: PairStatistics) -> dict:
    return {
        "coordination_number": p.coordination_number,
        "mean_a_m": p.mean_a_m,
        "a_m": _floats(p.a_m),
        "lifetime_s": _floats(p.lifetime_s),
        "force_percentiles_N": p.force_percentiles_N,
    }


def _size_classes_to_dict(sc: SizeClasses) -> dict:
    return {
        "rule": sc.rule,
        "bounds_m": np.asarray(sc.bounds_m, float),
        "segregation": sc.segregation,
        "classes": [{
            "diameter_lo_m": c.diameter_lo_m, "diameter_hi_m": c.diameter_hi_m,
            "diameter_mean_m": c.diameter_mean_m, "beads": c.beads,
            "wall": _episodes_to_dict(c.wall),
            "caps": None if c.caps is None else _episodes_to_dict(c.caps),
            "pairs": _pairs_to_dict(c.pairs),
            "sampling_errors": c.sampling_errors,
        } for c in sc.classes],
    }


def statistics_to_dict(stats: ContactStatistics) -> dict:
    """The JSON object of a record (before `_clean`): version 2, or 3 with statistics per
    size class (the key `size_classes` last; a one-size record has none)."""
    sized = stats.size_classes is not None
    out = {
        "schema_version": SIZED_SCHEMA_VERSION if sized else SCHEMA_VERSION,
        "wall": _episodes_to_dict(stats.wall),
        "caps": None if stats.caps is None else _episodes_to_dict(stats.caps),
        "pairs": _pairs_to_dict(stats.pairs),
        "bridging_s": stats.bridging_s,
        "sampling_interval_s": stats.sampling_interval_s,
        "window_s": stats.window_s,
        "warmup_s": stats.warmup_s,
        "mechanics": stats.mechanics,
        "provenance": stats.provenance,
        "sampling_errors": stats.sampling_errors,
        "network": None if stats.network is None else network_to_text(stats.network),
    }
    if sized:
        out["size_classes"] = _size_classes_to_dict(stats.size_classes)
    return _clean(out)


#: the most numbers a packed array may hold (10^8: ~1000 times the paper bed's longest list)
MAX_ARRAY = 1e8

#: the most bead-bead contacts per bead a file may state (the kissing number of equal spheres
#: is 12; a soft bed's overlaps allow a few more)
MAX_COORDINATION = 20.0


class _Reader:
    """Field access that validates every value on read (type, finiteness, sign, range, shape)
    and raises InputError naming the file and the key on anything malformed."""

    def __init__(self, path):
        self.path = path
        self.bead_radius = None  # [m] from the mechanics, bounds every contact radius

    def fail(self, key, reason):
        raise InputError(self.path, key, reason)

    def get(self, obj, key, prefix, kind=dict):
        full = f"{prefix}{key}"
        if not isinstance(obj, dict) or key not in obj:
            self.fail(full, "missing")
        value = obj[key]
        if kind is float:
            return self.number(obj, key, prefix, nullable=True)
        if kind is np.ndarray:
            return self.array(obj, key, prefix)
        if not isinstance(value, kind):
            self.fail(full, f"expected {kind.__name__}, got {type(value).__name__}")
        return value

    def number(self, obj, key, prefix, *, lo=-math.inf, lo_open=False, hi=math.inf,
               nullable=False, optional=False) -> float | None:
        """A finite number in [lo, hi] (lo excluded when `lo_open`); null is NaN when
        `nullable`; a missing key is None when `optional`."""
        full = f"{prefix}{key}"
        if not isinstance(obj, dict) or key not in obj:
            if optional:
                return None
            self.fail(full, "missing")
        value = obj[key]
        if value is None:
            if optional:
                return None
            if nullable:
                return math.nan
            self.fail(full, "expected a number, got null")
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(full, f"expected a number, got {_shown(value)}")
        x = float(value)
        if not math.isfinite(x):
            self.fail(full, f"expected a finite number, got {_shown(value)}")
        if x < lo or (lo_open and x == lo) or x > hi:
            self.fail(full, f"{x:g} is out of range: {_range_text(lo, lo_open, hi)}")
        return x

    def array(self, obj, key, prefix, *, lo=-math.inf, lo_open=False, hi=math.inf) -> np.ndarray:
        """A flat list of finite numbers, each in [lo, hi] (lo excluded when `lo_open`)."""
        full = f"{prefix}{key}"
        if not isinstance(obj, dict) or key not in obj:
            self.fail(full, "missing")
        value = obj[key]
        if isinstance(value, dict):
            try:
                arr = unpack_floats(value, max_items=MAX_ARRAY)
            except PackingError as e:
                self.fail(full, f"not a packed array of numbers: {e.reason}")
        elif not isinstance(value, list) or not all(
                isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
            self.fail(full, "expected a flat list of numbers")
        else:
            arr = np.array(value, dtype=float)
        bad = ~np.isfinite(arr)
        if bad.any():
            self.fail(full, f"entry {int(np.argmax(bad))} is not a finite number")
        out = (arr < lo) | (arr <= lo if lo_open else False) | (arr > hi)
        if np.any(out):
            k = int(np.argmax(out))
            self.fail(full, f"entry {k} = {arr[k]:g} is out of range: {_range_text(lo, lo_open, hi)}")
        return arr

    def floats(self, obj, key, prefix, lo=-math.inf):
        """An object of numbers (null: NaN), each at least `lo`."""
        d = self.get(obj, key, prefix, dict)
        return {str(k): self.number(d, k, f"{prefix}{key}.", lo=lo, nullable=True) for k in d}

    def radius(self, obj, key, prefix, nullable=False):
        """A contact radius: >= 0 and below the bead radius."""
        return self.number(obj, key, prefix, lo=0.0, hi=self.bead_radius or math.inf,
                           nullable=nullable)

    def network(self, obj):
        """The optional recorded contact network (files written before it existed lack it)."""
        if obj is None:
            return None
        if not isinstance(obj, dict):
            self.fail("network", "expected an object")
        try:
            return network_from_text(obj)
        except NetworkError as e:
            self.fail(f"network.{e.field}" if e.field else "network", e.reason)
        except ValueError as e:
            self.fail("network", str(e))

    def episodes(self, obj, prefix) -> EpisodeStatistics:
        radius_hi = self.bead_radius or math.inf
        fraction = self.number(obj, "contact_fraction", prefix, lo=0.0, hi=1.0)
        e = EpisodeStatistics(
            episode_s=self.array(obj, "episode_s", prefix, lo=0.0, lo_open=True),
            episode_a_m=self.array(obj, "episode_a_m", prefix, lo=0.0, hi=radius_hi),
            gap_s=self.array(obj, "gap_s", prefix, lo=0.0, lo_open=True),
            contact_fraction=fraction,
            # no contact at all: no mean radius (null)
            mean_a_m=self.radius(obj, "mean_a_m", prefix, nullable=fraction == 0.0),
            force_percentiles_N=self.floats(obj, "force_percentiles_N", prefix, lo=0.0),
            exposure_variance_rate=self.number(obj, "exposure_variance_rate", prefix, lo=0.0,
                                               optional=True),
            exposure_lag_s=self.number(obj, "exposure_lag_s", prefix, lo=0.0, lo_open=True,
                                       optional=True),
        )
        if e.episode_s.shape != e.episode_a_m.shape:
            self.fail((f"{prefix}episode_s", f"{prefix}episode_a_m"),
                      f"lengths differ ({e.episode_s.size} vs {e.episode_a_m.size})")
        return e

    def pairs(self, pairs, prefix) -> PairStatistics:
        coordination = self.number(pairs, "coordination_number", prefix, lo=0.0,
                                   hi=MAX_COORDINATION)
        return PairStatistics(
            coordination_number=coordination,
            mean_a_m=self.radius(pairs, "mean_a_m", prefix, nullable=coordination == 0.0),
            a_m=self.array(pairs, "a_m", prefix, lo=0.0, hi=self.bead_radius or math.inf),
            lifetime_s=self.array(pairs, "lifetime_s", prefix, lo=0.0, lo_open=True),
            force_percentiles_N=self.floats(pairs, "force_percentiles_N", prefix, lo=0.0),
        )

    def size_classes(self, obj) -> SizeClasses | None:
        """The optional statistics per size class (version 3; a one-size file has none)."""
        if obj is None:
            return None
        if not isinstance(obj, dict):
            self.fail("size_classes", "expected an object")
        pre = "size_classes."
        rule = self.get(obj, "rule", pre, str)
        bounds = self.array(obj, "bounds_m", pre, lo=0.0, lo_open=True)
        if np.any(np.diff(bounds) <= 0.0):
            self.fail(pre + "bounds_m", "the class edges must increase")
        seg = self.get(obj, "segregation", pre, dict)
        items = self.get(obj, "classes", pre, list)
        if len(items) != bounds.size + 1:
            self.fail(pre + "classes", f"{len(items)} classes for {bounds.size} edges "
                      f"(expected {bounds.size + 1})")
        # a class's contact radii are bounded by its own largest bead, not the mean one
        mean_radius = self.bead_radius
        classes = []
        for k, c in enumerate(items):
            p = f"{pre}classes[{k}]."
            if not isinstance(c, dict):
                self.fail(p[:-1], "expected an object")
            hi = self.number(c, "diameter_hi_m", p, lo=0.0, lo_open=True)
            self.bead_radius = 0.5 * hi
            caps = c.get("caps")
            top = hi * (1.0 + 1e-12)  # a mean of equal sizes may round above them
            classes.append(SizeClass(
                diameter_lo_m=self.number(c, "diameter_lo_m", p, lo=0.0, lo_open=True, hi=top),
                diameter_hi_m=hi,
                diameter_mean_m=self.number(c, "diameter_mean_m", p, lo=0.0, lo_open=True,
                                            hi=top),
                beads=int(self.number(c, "beads", p, lo=1.0)),
                wall=self.episodes(self.get(c, "wall", p), p + "wall."),
                caps=None if caps is None else self.episodes(self.get(c, "caps", p), p + "caps."),
                pairs=self.pairs(self.get(c, "pairs", p), p + "pairs."),
                sampling_errors=self.floats(c, "sampling_errors", p, lo=0.0)))
        self.bead_radius = mean_radius
        return SizeClasses(rule, bounds, tuple(classes), seg)

    def mechanics(self, obj) -> dict:
        """The mechanics it came from: known keys hold true/false or a finite number."""
        m = self.get(obj, "mechanics", "", dict)
        for key, value in m.items():
            if not isinstance(key, str):
                self.fail("mechanics", "keys must be scene keys")
            if key.startswith("effects."):
                if not isinstance(value, bool):
                    self.fail(f"mechanics.{key}", f"expected true or false, got {_shown(value)}")
            elif key in MECHANICS_KEYS:
                lo_open = key not in ("beads.initial_water_content", "beads.friction",
                                      "beads.rolling_friction", "beads.poisson_ratio",
                                      "drum.poisson_ratio", "drum.speed")
                self.number(m, key, "mechanics.", lo=-math.inf if key == "drum.speed" else 0.0,
                            lo_open=lo_open)
        d = m.get("beads.diameter")
        if isinstance(d, (int, float)) and not isinstance(d, bool):
            self.bead_radius = 0.5 * float(d)
        return m

    def provenance(self, obj) -> dict:
        p = self.get(obj, "provenance", "", dict)
        if "provisional" in p and not isinstance(p["provisional"], bool):
            self.fail("provenance.provisional", f"expected true or false, got {_shown(p['provisional'])}")
        dem = p.get("dem")
        if dem is not None:
            if not isinstance(dem, dict):
                self.fail("provenance.dem", "expected an object")
            self.number(dem, "particle_steps_per_s", "provenance.dem.", lo=0.0, lo_open=True,
                        optional=True)
        self.number(p, "wall_time_s", "provenance.", lo=0.0, optional=True)
        return p


def _shown(value) -> str:
    text = json.dumps(value) if isinstance(value, (str, bool)) or value is None else repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _range_text(lo, lo_open, hi) -> str:
    if hi == math.inf:
        return f"must be {'above' if lo_open else 'at least'} {lo:g}"
    if lo == -math.inf:
        return f"must be at most {hi:g}"
    return f"must be in {'(' if lo_open else '['}{lo:g}, {hi:g}]"


def statistics_from_dict(obj, path="") -> ContactStatistics:
    """Rebuild a record from its JSON object, validating every field; InputError(path, key,
    reason) when anything is malformed or out of range."""
    r = _Reader(path)
    if not isinstance(obj, dict):
        r.fail((), "expected a JSON object")
    version = obj.get("schema_version")
    if version not in READABLE_VERSIONS or isinstance(version, bool):
        r.fail("schema_version", f"is {_shown(version)}, this lyodrum reads versions "
               f"{', '.join(map(str, READABLE_VERSIONS))} (recalibrate with `lyodrum calibrate`)")
    mechanics = r.mechanics(obj)  # first: the bead radius bounds the contact radii
    caps = obj.get("caps", None)
    sized = r.size_classes(obj.get("size_classes"))
    if sized is not None:
        # the whole bed's largest contacts are its largest beads'
        r.bead_radius = 0.5 * max(c.diameter_hi_m for c in sized.classes)
    stats = ContactStatistics(
        wall=r.episodes(r.get(obj, "wall", ""), "wall."),
        caps=None if caps is None else r.episodes(r.get(obj, "caps", ""), "caps."),
        pairs=r.pairs(r.get(obj, "pairs", ""), "pairs."),
        bridging_s=r.number(obj, "bridging_s", "", lo=0.0),
        # 0: not sampled (the geometric estimate of coupling.statistics.provisional)
        sampling_interval_s=r.number(obj, "sampling_interval_s", "", lo=0.0),
        window_s=r.number(obj, "window_s", "", lo=0.0),
        warmup_s=r.number(obj, "warmup_s", "", lo=0.0),
        mechanics=mechanics,
        provenance=r.provenance(obj),
        sampling_errors=r.floats(obj, "sampling_errors", "", lo=0.0),
        schema_version=SCHEMA_VERSION,
        network=r.network(obj.get("network")),
        size_classes=sized,
    )
    _check_network_consistency(r, stats)
    return stats


def _check_network_consistency(r: _Reader, stats: ContactStatistics) -> None:
    """The recorded network is of the window the record describes: its sampling interval and
    (when the mechanics state it) its bead count."""
    net = stats.network
    if net is None:
        return
    if not math.isclose(net.frame_dt, stats.sampling_interval_s, rel_tol=1e-9):
        r.fail(("network.frame_dt_s", "sampling_interval_s"),
               f"{net.frame_dt:g} s differs from the sampling interval {stats.sampling_interval_s:g} s")
    count = stats.mechanics.get("beads.count")
    if isinstance(count, (int, float)) and not isinstance(count, bool) and net.n_beads != count:
        r.fail(("network.n_beads", "mechanics.beads.count"),
               f"{net.n_beads} beads recorded, the mechanics state {count:g}")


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
    except RecursionError:
        raise InputError(path, (), "not a statistics file: JSON nested too deep") from None
    return statistics_from_dict(obj, path)


def main(argv=None) -> int:
    """`python -m coupling.statistics.file OLD NEW`: rewrite a statistics file in the current
    encoding: the same record, with the network's members that a calibration rounds
    (`reduced.network.rounded`) rounded. Exit 2 with one line when OLD is not a statistics
    file."""
    import argparse
    import sys

    ap = argparse.ArgumentParser(prog="python -m coupling.statistics.file",
                                 description="rewrite a contact statistics file in the current "
                                             "encoding")
    ap.add_argument("old", type=Path)
    ap.add_argument("new", type=Path)
    a = ap.parse_args(argv)
    try:
        stats = read_statistics(a.old)
    except InputError as e:
        print(e, file=sys.stderr)
        return 2
    if stats.network is not None:
        stats = dataclasses.replace(stats, network=rounded(stats.network))
    when = datetime.now(timezone.utc).isoformat(timespec="seconds")
    note = (f"{when}: rewritten in schema version {SCHEMA_VERSION} by `python -m "
            f"coupling.statistics.file`; network members rounded to mantissa bits "
            f"{network_streams.MANTISSA_BITS} as a calibration rounds them, the rest unchanged")
    stats = dataclasses.replace(stats, provenance={**stats.provenance, "recoded": note})
    write_statistics(stats, a.new)
    print(f"{a.new}: {a.new.stat().st_size / 1e6:.2f} MB (was {a.old.stat().st_size / 1e6:.2f} MB)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
