"""The drying end of a fitted scene with the parameters' uncertainty carried (the second interval
`estimate` reports on a scene with a [fit] table).

`fit.draws` parameter sets are drawn from the fit: the identifiable keys from the normal
distribution of their internal variables (ln of a log-scaled key) with the fit's covariance, a
key the data did not determine uniformly over its bounds (log-uniformly for a log-scaled key
with a positive lower bound); every draw is clipped to the bounds. Each set is re-estimated with
the reduced model at S = 1 with common random numbers (the scene's seed, two replicates), so the
spread of the drying ends is the parameters' and not the model's own scatter. The parameter
interval is the estimate +- 1.96 sd of those ends (a normal approximation: 16 draws do not give
quantiles), and the total interval adds the stochastic one in quadrature on each side.
"""
from __future__ import annotations

import math

import numpy as np

from coupling.fit.free import FreeKey, override, parse_free, scene_value

DRAW_REPLICATES = 2
OPEN = 1e299  # FITTED.toml writes an open bound as +-1e300
Z95 = 1.959963984540054


def held_keys(scene) -> list[str]:
    """Fitted keys whose value in the scene differs from the fit's (an edit, a --set): they are
    held at the scene's value and not drawn."""
    fit = scene.fit
    out = []
    for key, value in zip(fit.keys, fit.values):
        now = scene_value(scene, key)
        if not math.isclose(now, value, rel_tol=1e-6, abs_tol=1e-300):
            out.append(key)
    return out


def draw_sets(scene, n: int) -> tuple[list[FreeKey], np.ndarray, list[str]]:
    """(keys drawn, (n, k) SI values, notes)."""
    fit = scene.fit
    held = held_keys(scene)
    idx = [i for i, k in enumerate(fit.keys) if k not in held]
    notes = [f"parameter interval: {k} is held at the scene's value (it differs from the "
             f"fitted one)" for k in held]
    keys = [parse_free(scene, fit.keys[i], "fit.keys") for i in idx]
    rng = np.random.default_rng(np.random.SeedSequence([scene.beads.seed, 17]))
    values = np.empty((n, len(idx)))
    ident = [i for i in idx if fit.identifiable[i]]
    if ident:
        x = np.array([fit.values[i] for i in ident])
        logs = np.array([fit.scales[i] == "log" for i in ident])
        D = np.where(logs, x, 1.0)
        cov = np.array([[fit.covariance[i][j] for j in ident] for i in ident]) / np.outer(D, D)
        z0 = np.where(logs, np.log(x), x)
        z = rng.multivariate_normal(z0, cov, size=n, method="eigh")
        drawn = z.copy()
        drawn[:, logs] = np.exp(z[:, logs])
        for col, i in enumerate(ident):
            values[:, idx.index(i)] = np.clip(drawn[:, col], fit.lower[i], fit.upper[i])
    for i in idx:
        if fit.identifiable[i]:
            continue
        lo, hi = fit.lower[i], fit.upper[i]
        if abs(lo) >= OPEN or abs(hi) >= OPEN or (fit.scales[i] == "log" and not lo > 0):
            values[:, idx.index(i)] = fit.values[i]
            notes.append(f"parameter interval: {fit.keys[i]} was not identifiable and its bounds "
                         "are open: held at its value, NOT propagated (refit with bounds "
                         "--free KEY=LO:HI to carry it)")
            continue
        if fit.scales[i] == "log" and lo > 0:
            v = np.exp(rng.uniform(math.log(lo), math.log(hi), n))
        else:
            v = rng.uniform(lo, hi, n)
        values[:, idx.index(i)] = v
        notes.append(f"parameter interval: {fit.keys[i]} was not identifiable in the fit: drawn "
                     f"uniformly over its bounds [{lo:g}, {hi:g}] (SI)")
    return keys, values, notes


def propagate(scene, summary: dict, progress=None) -> dict:
    """The `parameter_uncertainty` block of `estimate --json` and the total intervals."""
    from dataclasses import replace

    from coupling.estimate.reduced_run import run_reduced
    from coupling.scene.load import load

    fit = scene.fit
    n = fit.draws
    keys, values, notes = draw_sets(scene, n)
    ends, primaries = [], []
    for k in range(n):
        sets = list(scene.overrides) + [override(fk, float(v)) for fk, v in zip(keys, values[k])]
        sc = load(scene.path, sets)
        sc = replace(sc, reduced=replace(sc.reduced, replicates=min(DRAW_REPLICATES,
                                                                       sc.reduced.replicates)))
        s = run_reduced(sc).summary
        ends.append(s["drying_end_s"])
        primaries.append(s["primary_drying_end_s"])
        if progress is not None:
            progress(k + 1, n)
    block = {
        "keys": [fk.key for fk in keys], "draws": n, "replicates_per_draw": DRAW_REPLICATES,
        "method": "re-estimated over parameter sets drawn from the fit's covariance "
                  "(identifiable keys) or over the bounds (the others); interval = estimate "
                  "+- 1.96 sd of the draws, total = that and the stochastic one in quadrature",
        "values": {fk.key: [float(v) for v in values[:, j]] for j, fk in enumerate(keys)},
        "drying_end_s": ends, "primary_drying_end_s": primaries, "notes": notes,
    }
    out = {"parameter_uncertainty": block}
    for name, runs in (("drying_end", ends), ("primary_drying_end", primaries)):
        centre = summary.get(f"{name}_s")
        finite = [t for t in runs if t is not None and math.isfinite(t)]
        block[f"{name}_sd_s"] = float(np.std(finite, ddof=1)) if len(finite) > 1 else None
        block[f"{name}_not_reached"] = len(runs) - len(finite)
        if centre is None or len(finite) < 2:
            out[f"{name}_total_ci_s"] = None
            continue
        half = Z95 * block[f"{name}_sd_s"]
        block[f"{name}_parameter_ci_s"] = [centre - half, centre + half]
        ci = summary.get(f"{name}_ci_s") or [centre, centre]
        lo = centre - math.hypot(centre - ci[0], half)
        hi = centre + math.hypot(ci[1] - centre, half)
        out[f"{name}_total_ci_s"] = [lo, hi]
        if len(finite) < len(runs):
            notes.append(f"{len(runs) - len(finite)} of {n} parameter sets did not reach the "
                         f"{name.replace('_', ' ')} within process.duration: the total interval "
                         "is a lower bound of the spread")
    return out
