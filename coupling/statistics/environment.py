"""The reduced model's contact environment of a scene: from its statistics file (checked against
the scene's mechanics and heat paths) or the constant contact model."""
from __future__ import annotations

import math
import sys

import numpy as np

from coupling.errors import InputError, printable
from coupling.scene.settings import Scene
from reduced.contacts import Environment, constant_environment, environment_from_statistics


def load_environment(scene: Scene, warn=None) -> tuple[Environment, dict]:
    """The reduced model's contact environment for a scene, and what it came from.

    Returns (environment, info) with info keys `model`, `statistics` (path or None),
    `provisional` (bool), `provenance` (dict). A statistics file whose mechanics differ from the
    scene is refused (InputError naming the keys) unless `reduced.allow_other_mechanics`; a
    cached calibration of the scene's mechanics (`coupling.statistics.cache`) stands in for a
    missing file or one of other mechanics, with a note in `notes`."""
    warn = warn or (lambda msg: print(printable(msg), file=sys.stderr))
    cm = scene.reduced.contacts
    if cm.model == "constant":
        if scene.beads.polydisperse:
            raise InputError(scene.path, "reduced.contacts.model", "the constant contact model "
                             "gives every bead one conductance; a size distribution needs "
                             'its statistics per size class (model = "statistics")')
        env = constant_environment(cm.wall_conductance, cm.wall_contact_fraction)
        return env, {"model": "constant", "statistics": None, "provisional": False,
                     "provenance": {}}
    path, stats, note = _statistics_or_cached(scene)
    env, info = environment_for(scene, stats, path, warn)
    if note:
        info["notes"] = [note] + info["notes"]
    return env, info


def _statistics_or_cached(scene):
    """(path, record, note): the scene's statistics file, or a cached calibration of the
    scene's mechanics (coupling.statistics.cache) when that file is missing or of other
    mechanics; `note` says which (None for the scene's own file)."""
    from coupling.statistics import cache as calibration_cache
    from coupling.scene.load import require_statistics
    from coupling.statistics.file import check_mechanics, read_statistics

    own = scene.reduced.statistics
    if own is not None and own.is_file():
        stats = read_statistics(own)  # a broken file: exit 2 naming it, not a silent swap
        differ = check_mechanics(stats, scene)
        if not differ:
            return own, stats, None
        why = f"{own} has other mechanics ({', '.join(differ)})"
    else:
        stats = None
        why = "the scene names none" if own is None else f"{own} does not exist"
    hit = calibration_cache.lookup(scene)
    if hit is not None:
        return hit[0], hit[1], f"contact statistics from the calibration cache: {hit[0]} ({why})"
    if stats is None:
        require_statistics(scene)  # raises: no file, and what to do
    return own, stats, None


def environment_for(scene: Scene, stats, path, warn=None) -> tuple[Environment, dict]:
    """The environment from a ContactStatistics record (read from `path`, or made in memory,
    e.g. by `validate`), after the same mechanics check as `load_environment`."""
    from coupling.statistics.file import check_mechanics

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
    from coupling.dem_run.heat_paths import reduced_path_constants

    paths = reduced_path_constants(scene)
    net = stats.network
    if paths is not None and paths.gas and net is not None and net.has_paths and not math.isclose(
            net.gas_cutoff, scene.process.gas.cutoff, rel_tol=1e-9, abs_tol=1e-12):
        raise InputError(scene.path, ("process.gas.cutoff",),
                         f"the contact statistics {path} recorded the near-wall gaps and near "
                         f"pairs up to {net.gas_cutoff * 1e3:g} mm, the scene asks for "
                         f"{scene.process.gas.cutoff * 1e3:g} mm: recalibrate with this cut-off")
    if scene.beads.polydisperse:  # before the heat paths' own checks: say why first
        _refuse_unsized_paths(scene)
    try:
        env = environment_from_statistics(stats, heated, paths, scene.effects.wall_conduction)
    except ValueError as e:
        raise InputError(path, ("reduced.statistics",), str(e)) from None
    if scene.beads.polydisperse:
        env = with_bead_sizes(scene, env, stats, path, heated)
    return env, {"model": "statistics", "statistics": str(path), "provisional": stats.provisional,
                 "provenance": dict(stats.provenance), "notes": short_window_notes(stats, path),
                 "record": stats}


def with_bead_sizes(scene: Scene, env: Environment, stats, path, heated: bool) -> Environment:
    """`env` with each bead's size (`reduced.contacts.BeadSizes`): its dry mass over the mean
    bead's (the law's) and its class's wall statistics from the file's `size_classes`.
    InputError (exit 2) for a file without them, or of another batch's classes, and for the
    heat paths the reduced model does not yet give per size."""
    import dataclasses

    from reduced.contacts import BeadSizes, renewal_or_empty

    _refuse_unsized_paths(scene)
    sc = stats.size_classes
    if sc is None:
        raise InputError(path, ("size_classes",), "the scene's beads have a size distribution, "
                         "the statistics hold one size (no statistics per size class): "
                         f"recalibrate (`lyodrum calibrate {scene.path} --out FILE`)")
    d = np.asarray(scene.beads.diameters(), float)
    cls = sc.class_of(d)
    counts = np.bincount(cls, minlength=len(sc.classes))
    if counts.size != len(sc.classes) or [c.beads for c in sc.classes] != counts.tolist():
        raise InputError(path, ("size_classes.classes",), "its size classes hold "
                         f"{[c.beads for c in sc.classes]} beads, the scene's batch "
                         f"{counts.tolist()}: recalibrate this scene")
    walls = tuple(
        (renewal_or_empty(c.wall),) + ((renewal_or_empty(c.caps),) if heated else ())
        for c in sc.classes)
    mass = np.asarray(scene.beads.dry_masses(), float) / scene.beads.dry_mass
    bed = stats.pairs.coordination_number * stats.pairs.mean_a_m
    t = np.array([c.pairs.coordination_number * c.pairs.mean_a_m / bed
                  if bed > 0 and c.pairs.coordination_number > 0 else 0.0 for c in sc.classes])
    return dataclasses.replace(env, sizes=BeadSizes(mass, cls.astype(np.int64), walls,
                                                    t[cls], np.log(d), exposure_exponent(sc)))


#: the exponent of the wall exposure rate in the diameter when the classes cannot give it:
#: Hertz under the bead's own weight, a ~ (F R)^(1/3) with F ~ d^3
HERTZ_WEIGHT_EXPONENT = 4.0 / 3.0


def exposure_exponent(sc) -> float:
    """alpha of phi_c <a>_c ~ d_c^alpha: the least-squares slope in log-log over the size
    classes with wall contact, weighted by their beads (`HERTZ_WEIGHT_EXPONENT` with fewer than
    two such classes). It carries each class's statistics to the sizes within it (model.md
    §11); a table's classes are of one size each, where it changes nothing."""
    rows = [(c.diameter_mean_m, c.wall.contact_fraction * c.wall.mean_a_m, c.beads)
            for c in sc.classes if c.wall.contact_fraction > 0 and np.isfinite(c.wall.mean_a_m)]
    if len(rows) < 2 or len({r[0] for r in rows}) < 2:
        return HERTZ_WEIGHT_EXPONENT
    x, y, w = (np.log([r[0] for r in rows]), np.log([r[1] for r in rows]),
               np.array([r[2] for r in rows], float))
    xm, ym = np.average(x, weights=w), np.average(y, weights=w)
    return float(np.sum(w * (x - xm) * (y - ym)) / np.sum(w * (x - xm) ** 2))


def _refuse_unsized_paths(scene: Scene) -> None:
    """The heat paths the reduced model does not yet give per size: InputError (exit 2)."""
    for key in ("radiation", "collisional_conduction"):
        if getattr(scene.effects, key):
            raise InputError(scene.path, f"effects.{key}", "not yet with a size distribution "
                             "in the reduced model (its exposures are not kept per size class; "
                             "docs/model.md §11): switch it off, or run `lyodrum dem`")


def short_window_notes(stats, path) -> list[str]:
    """The note an estimate carries when its calibration window was short (provenance
    `short_window`, written by `lyodrum calibrate`)."""
    p = stats.provenance or {}
    if not p.get("short_window"):
        return []
    from coupling.statistics.window_length import (ESTIMATE_WINDOW_REVOLUTIONS,
                                                   short_window_effect)

    rev = p.get("window_revolutions")
    return [f"short calibration: the statistics window of {path} is "
            f"{'?' if rev is None else f'{rev:.2g}'} drum revolutions "
            f"(< {ESTIMATE_WINDOW_REVOLUTIONS:g}): the bed's slow mixing is cut short and the "
            f"batch ends come out early ({short_window_effect(rev)}); recalibrate with the "
            "default --duration"]
