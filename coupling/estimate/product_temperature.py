"""The `product_temperature` block of `estimate --json` (docs/outputs.md §2): the hottest a bead
got while it still held ice, when, against the product's limit (`material.collapse_temperature`,
or melting at 0 °C), and how many beads of a batch crossed it (`reduced.product`)."""
from __future__ import annotations

import math

import numpy as np

from reduced.sublimation import MELTING


def product_temperature(scene, icy_peak, icy_peak_time, S: float) -> dict:
    """The block from the (R, M) per-bead records [K, s simulated]; a batch is
    `beads.count` beads, so `beads_over_limit` is the mean count over the simulated batches."""
    m = scene.material
    limit = m.collapse_temperature if m.collapse_temperature is not None else MELTING
    peak = np.asarray(icy_peak, dtype=float).ravel()
    when = np.asarray(icy_peak_time, dtype=float).ravel() * S
    icy = np.isfinite(peak)
    if not icy.any():
        return {"max_icy_C": None, "time_s": None, "limit_C": limit - 273.15,
                "limit_source": _source(m), "beads_over_limit": 0,
                "beads_over_limit_fraction": 0.0, "margin_K": None}
    k = int(np.nanargmax(peak))
    over = float(np.mean(peak[icy] > limit)) * icy.sum() / peak.size
    return {
        "max_icy_C": float(peak[k]) - 273.15,
        "time_s": float(when[k]),
        "limit_C": limit - 273.15,
        "limit_source": _source(m),
        "beads_over_limit": int(round(over * scene.beads.count)),
        "beads_over_limit_fraction": over,
        "margin_K": limit - float(peak[k]),
        "max_icy_C_p50": float(np.nanmedian(peak)) - 273.15,
    }


def _source(material) -> str:
    return ("material.collapse_temperature" if material.collapse_temperature is not None
            else "melting (0 degC): no material.collapse_temperature")


def summary_line(block: dict | None) -> str | None:
    """One line for the summary."""
    if not block or block.get("max_icy_C") is None or not math.isfinite(block["max_icy_C"]):
        return None
    verdict = (f"{block['beads_over_limit']} beads of the batch over it"
               if block["beads_over_limit"] else f"margin {block['margin_K']:.1f} K")
    return (f"product temperature: hottest icy bead {block['max_icy_C']:.1f} degC at "
            f"{block['time_s'] / 60:.1f} min; limit {block['limit_C']:.1f} degC "
            f"({block['limit_source']}): {verdict}")
