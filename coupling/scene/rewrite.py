"""A scene file rewritten for a new place: the TOML document of a scene with `--set` values written
in and its statistics path made relative to where the new file will live, its comments and order
kept (tomlkit). `design --optimise` (the recipe scene) and `fit` (FITTED.toml) write theirs so."""
from __future__ import annotations

import os
from pathlib import Path


def scene_document(scene_path, sets, out):
    """The document of the scene file `scene_path` with the ``KEY=VALUE`` strings `sets` written
    in (``process.sublimation_temperature = "auto"`` as the key left out, which means the same)
    and `reduced.statistics` relative to the file `out`."""
    import tomlkit

    from coupling.scene.load import parse_override

    scene_path, out = Path(scene_path), Path(out)
    doc = tomlkit.parse(scene_path.read_text(encoding="utf-8"))
    for item in sets:
        key, value = parse_override(item)
        *parents, leaf = key.split(".")
        if key == "process.sublimation_temperature" and value == "auto":
            section(doc, parents).pop(leaf, None)
            continue
        section(doc, parents)[leaf] = value
    stats = (doc.get("reduced") or {}).get("statistics")
    if stats:
        target = (scene_path.parent / str(stats)).resolve()
        doc["reduced"]["statistics"] = os.path.relpath(target, out.resolve().parent)
    return doc


def section(doc, parents):
    """The table at the key path `parents` of `doc`, made where it is missing."""
    import tomlkit

    node = doc
    for p in parents:
        if p not in node:
            node[p] = tomlkit.table()
        node = node[p]
    return node
