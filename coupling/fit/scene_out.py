"""FITTED.toml: the scene file with the fitted values, a comment on each naming the data, the fit
and the interval, and the [fit] table that `estimate` carries the parameter uncertainty from
(`coupling.fit.propagate`). The rest of the file — its comments, order and values — is kept as
written (tomlkit); the --set overrides of the fit are written in, so that the fitted scene runs
as the fit ran it."""
from __future__ import annotations

import math
import os
from pathlib import Path

from coupling.fit.solve import FitResult


def interval_text(fk, ci) -> str:
    if ci is None:
        return "not identifiable"
    unit = f" {fk.unit}" if fk.unit else ""
    return f"95 % [{fk.in_unit(ci[0]):.4g}, {fk.in_unit(ci[1]):.4g}]{unit}"


def write_fitted_scene(scene, result: FitResult, data_path, model: str, out, method: str,
                       draws: int) -> Path:
    """Write FITTED.toml (`out`) atomically; returns its path."""
    import tomlkit

    from coupling.output.tables import atomic_write_text
    from coupling.scene.rewrite import scene_document, section

    out = Path(out)
    doc = scene_document(scene.path, scene.overrides, out)
    data_name = os.path.relpath(Path(data_path).resolve(), out.resolve().parent)
    for i, fk in enumerate(result.free):
        *parents, leaf = fk.key.split(".")
        item = tomlkit.item(fk.toml_value(float(result.x[i])))
        item.comment(f"fitted to {data_name} ({model} model, {method}): "
                     + interval_text(fk, result.ci_x[i]))
        section(doc, parents)[leaf] = item
    if "fit" in doc:
        del doc["fit"]
    fit = tomlkit.table()
    fit.comment("written by lyodrum fit: values, bounds and covariance in SI units")
    fit["data"] = data_name
    fit["model"] = model
    fit["method"] = method
    fit["keys"] = [fk.key for fk in result.free]
    fit["values"] = [float(v) for v in result.x]
    fit["lower"] = [_finite(fk.lower, -1e300) for fk in result.free]
    fit["upper"] = [_finite(fk.upper, 1e300) for fk in result.free]
    fit["scales"] = [fk.scale for fk in result.free]
    fit["identifiable"] = [bool(v) for v in result.identifiable]
    fit["covariance"] = _covariance_rows(result)
    if result.chi2_per_dof is not None:
        fit["chi2_per_dof"] = float(result.chi2_per_dof)
    fit["draws"] = int(draws)
    doc["fit"] = fit
    atomic_write_text(out, tomlkit.dumps(doc))
    return out


def _finite(x: float, inf_as: float) -> float:
    return float(x) if math.isfinite(x) else math.copysign(abs(inf_as), x)


def _covariance_rows(result: FitResult) -> list:
    """The SI covariance; rows and columns of a key the data did not determine are 0 (the
    estimate draws such a key over its bounds instead)."""
    n = len(result.free)
    rows = []
    for i in range(n):
        row = []
        for j in range(n):
            v = result.cov_x[i, j]
            ok = result.identifiable[i] and result.identifiable[j] and math.isfinite(v)
            row.append(float(v) if ok else 0.0)
        rows.append(row)
    return rows
