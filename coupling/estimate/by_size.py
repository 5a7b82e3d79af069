"""The drying end per size class of a polydisperse batch (docs/outputs.md §2 `size_classes`,
docs/model.md §11): each class's last bead, as the batch's end is its last bead's."""
from __future__ import annotations

import numpy as np
import pandas as pd

from coupling.estimate.batch import batch_end, drying_time_quantiles


def with_diameters(beads: pd.DataFrame, diameters, M: int) -> pd.DataFrame:
    """The per-bead table with each bead's `diameter_m` (bead k of a replicate is the batch's
    bead `k mod batch`; docs/outputs.md §9)."""
    d = np.asarray(diameters, float)
    return beads.assign(diameter_m=np.tile(d[np.arange(M) % d.size], beads.shape[0] // M))


def class_ends(beads: pd.DataFrame, sizes, size_classes, M: int) -> list[dict]:
    """Per size class: its diameters, beads per batch, its wall-contact fraction (calibrated),
    the drying and primary drying end of its beads of a batch (the mean over the simulated
    batches of their last bead, with the 95 % interval) and its per-bead quantiles [s]."""
    cls = np.tile(sizes.tiled(M)[1], beads.shape[0] // M)
    out = []
    for c, info in enumerate(size_classes.classes):
        g = beads[cls == c]
        n_batch = int((sizes.bead_class == c).sum())
        if n_batch == 0 or g.empty:
            continue
        end = batch_end(g, n_batch, "drying_time_s")
        primary = batch_end(g, n_batch, "primary_time_s")
        out.append({
            "class": c,
            "diameter_lo_m": info.diameter_lo_m, "diameter_hi_m": info.diameter_hi_m,
            "diameter_mean_m": info.diameter_mean_m, "beads_per_batch": n_batch,
            "wall_contact_fraction": info.wall.contact_fraction,
            "drying_end_s": end["estimate_s"], "drying_end_ci_s": end["ci_s"],
            "primary_drying_end_s": primary["estimate_s"],
            "primary_drying_end_ci_s": primary["ci_s"],
            "wet_beads": end["wet_beads"],
            "drying_time_quantiles_s": drying_time_quantiles(g, "drying_time_s"),
        })
    return out


def compared_class_ends(dem_beads: pd.DataFrame, reduced_classes: list[dict], size_classes,
                        batch_diameters) -> list[dict]:
    """Per size class, the DEM's drying and primary drying end of its beads of a batch (the
    mean over the seeds, `replicate`) beside the reduced model's (`class_ends`), with the
    relative errors and the DEM mean's relative standard error (`validate --json`)."""
    from coupling.studies.compare import relative_error, relative_standard_error

    cls = size_classes.class_of(dem_beads["diameter_m"].to_numpy(float))
    counts = np.bincount(size_classes.class_of(batch_diameters),
                         minlength=len(size_classes.classes))
    out = []
    for red in reduced_classes:
        c = red["class"]
        g = dem_beads[cls == c]
        row = {k: red[k] for k in ("class", "diameter_lo_m", "diameter_hi_m", "diameter_mean_m",
                                   "beads_per_batch", "wall_contact_fraction")}
        for col, key in (("drying_time_s", "drying_end"), ("primary_time_s",
                                                           "primary_drying_end")):
            end = batch_end(g, int(counts[c]), col)
            row[f"{key}_s"] = {"dem": end["estimate_s"], "reduced": red[f"{key}_s"]}
            row[f"{key}_rel_error"] = relative_error(red[f"{key}_s"], end["estimate_s"])
            row[f"{key}_dem_rel_se"] = relative_standard_error(end)
        out.append(row)
    return out
