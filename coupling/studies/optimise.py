"""`lyodrum design --optimise`: a wall-temperature recipe that dries the batch sooner than the best
constant wall while the hottest icy bead stays at or below the product's limit minus a margin
(docs/commands.md "Designing a cycle").

Why this shape. An icy bead never gets hotter than the wall that heats it, and with vapour
transport it heats most near the end of its ice, when its dried shell is thickest. So the wall can
run hot while the beads hold much ice, must come down to the limit (minus the margin) before the
first beads run out of it, and can go hot again once no bead holds ice (desorption has no product
limit here). The recipe is

    T_hot from 0 to t_switch, then T_safe = limit - margin (a 1 min ramp), held until the last
    bead's ice is gone (the estimate's primary end with a 2 % margin), then T_hot again,

with T_hot the hottest wall of the design grid. `t_switch` is the latest that keeps the batch
feasible, found by bisection (the peak grows with t_switch). The best constant wall is found by
bisection too, between T_safe (feasible: no bead passes its wall) and T_hot. Each evaluation is a
reduced-model estimate (S = 1) of the scene; the result is a scene file with the recipe, which
`lyodrum estimate` runs as it is.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

from coupling.errors import InputError

RAMP_S = 60.0  # [s] the drop to T_safe and the rise after the ice
BISECTIONS = 5  # steps of each bisection: t_switch to ~3 % of the primary end, T to ~1 K
PRIMARY_MARGIN = 1.02  # the wall rises again 2 % after the estimated last bead's ice-out


@dataclass
class Evaluation:
    label: str
    drying_end_s: float | None
    primary_end_s: float | None
    max_icy_C: float | None
    feasible: bool
    wall_time_s: float


def _evaluate(load, limit_K: float, replicates: int, label: str) -> Evaluation:
    """One reduced-model estimate of the scene `load()` returns."""
    import time

    from coupling.estimate.reduced_run import run_reduced

    t0 = time.perf_counter()
    sc = load()
    sc = replace(sc, reduced=replace(sc.reduced, replicates=replicates))
    s = run_reduced(sc).summary
    peak = s["product_temperature"]["max_icy_C"]
    ok = (s["drying_end_s"] is not None and (peak is None or peak + 273.15 <= limit_K + 1e-9))
    primary = s["primary_drying_end_ci_s"][1] if s["primary_drying_end_ci_s"] else \
        s["primary_drying_end_s"]
    return Evaluation(label, s["drying_end_s"], primary, peak, ok, time.perf_counter() - t0)


def recipe_rows(T_hot: float, T_safe: float, t_switch: float, t_primary: float | None,
                pressure: str) -> list[dict]:
    """The recipe's rows as scene values (times in s, temperatures in degC)."""
    rows = [(0.0, T_hot)]
    if t_switch > 0.0:
        rows.append((t_switch, T_hot))
    rows.append((t_switch + RAMP_S, T_safe))
    if t_primary is not None and t_primary > t_switch + RAMP_S:
        rows.append((t_primary, T_safe))
        rows.append((t_primary + RAMP_S, T_hot))
    return [{"time": f"{t:.6g} s", "wall_temperature": f"{T - 273.15:.6g} degC",
             "pressure": pressure} for t, T in rows]


def optimise(load_constant, load_recipe, pressure: str, T_hot: float, limit_K: float,
             margin_K: float, replicates: int, log=print) -> dict:
    """The best constant wall and the recipe (module docstring): `load_constant(T)` loads the
    scene with a constant wall at T [K], `load_recipe(rows)` with the recipe rows."""
    T_safe = limit_K - margin_K
    if not T_hot > T_safe:
        raise InputError("--optimise", (), f"the hottest wall of the grid ({T_hot - 273.15:.1f} "
                         f"degC) is not above the limit minus the margin ({T_safe - 273.15:.1f} "
                         "degC): nothing to optimise")
    target = T_safe  # feasibility: the hottest icy bead at or below limit - margin
    evals = []

    def constant(T):
        e = _evaluate(lambda: load_constant(T), target, replicates,
                      f"constant {T - 273.15:.2f} degC")
        evals.append(e)
        log(f"  {e.label}: drying end {_h(e.drying_end_s)}, hottest icy bead "
            f"{_c(e.max_icy_C)}, {'feasible' if e.feasible else 'infeasible'}")
        return e

    hot = constant(T_hot)
    if hot.feasible:
        best_constant, T_best = hot, T_hot
    else:
        lo, hi = T_safe, T_hot
        best_constant, T_best = None, T_safe
        for _ in range(BISECTIONS):
            mid = 0.5 * (lo + hi)
            e = constant(mid)
            if e.feasible:
                lo, best_constant, T_best = mid, e, mid
            else:
                hi = mid
        if best_constant is None:
            best_constant = constant(T_safe)
    # the recipe: hot until t_switch, safe until the ice is gone, hot again
    t_end = hot.primary_end_s or best_constant.primary_end_s
    if t_end is None:
        raise InputError("--optimise", (), "the batch keeps ice at the hottest wall within "
                         "process.duration: no recipe to shape (raise process.duration)")

    def with_recipe(t_switch, t_primary):
        rows = recipe_rows(T_hot, T_safe, t_switch, t_primary, pressure)
        e = _evaluate(lambda: load_recipe(rows), target, replicates,
                      f"recipe: hot until {t_switch / 60:.1f} min"
                      + (f", hot again from {t_primary / 60:.1f} min" if t_primary else ""))
        evals.append(e)
        log(f"  {e.label}: drying end {_h(e.drying_end_s)}, hottest icy bead "
            f"{_c(e.max_icy_C)}, {'feasible' if e.feasible else 'infeasible'}")
        return e, rows

    lo, hi = 0.0, float(t_end)
    best = None
    for _ in range(BISECTIONS):
        mid = 0.5 * (lo + hi)
        e, rows = with_recipe(mid, None)
        if e.feasible:
            lo, best = mid, (e, mid)
        else:
            hi = mid
    if best is None:
        e, rows = with_recipe(0.0, None)
        best = (e, 0.0)
    e0, t_switch = best
    # hot again once the last bead's ice is gone
    t_primary = (e0.primary_end_s or t_end) * PRIMARY_MARGIN
    final, rows = with_recipe(t_switch, t_primary)
    if not final.feasible:  # the rise came too soon for some bead: keep the safe tail
        final, rows = with_recipe(t_switch, None)
    gain = (None if final.drying_end_s is None or best_constant.drying_end_s is None
            else 1.0 - final.drying_end_s / best_constant.drying_end_s)
    return {
        "pressure": pressure, "limit_C": limit_K - 273.15, "margin_K": margin_K,
        "T_hot_C": T_hot - 273.15, "T_safe_C": T_safe - 273.15,
        "best_constant": {"wall_temperature_C": T_best - 273.15,
                          "drying_end_s": best_constant.drying_end_s,
                          "primary_drying_end_s": best_constant.primary_end_s,
                          "max_icy_C": best_constant.max_icy_C,
                          "feasible": best_constant.feasible},
        "recipe": {"rows": rows, "switch_s": t_switch, "drying_end_s": final.drying_end_s,
                   "primary_drying_end_s": final.primary_end_s, "max_icy_C": final.max_icy_C,
                   "feasible": final.feasible},
        "drying_end_gain": gain,
        "evaluations": len(evals), "replicates": replicates,
        "evaluation_wall_time_s": sum(e.wall_time_s for e in evals),
    }


def write_recipe_scene(scene_path, base_sets: list[str], rows: list[dict], out) -> Path:
    """The scene file with `base_sets` applied, without drum.wall_temperature and
    process.pressure, with the recipe rows and the statistics path relative to `out`."""
    import tomlkit

    from coupling.output.tables import atomic_write_text
    from coupling.scene.rewrite import scene_document, section

    out = Path(out)
    doc = scene_document(scene_path, base_sets, out)
    section(doc, ["drum"]).pop("wall_temperature", None)
    process = section(doc, ["process"])
    process.pop("pressure", None)
    table = tomlkit.aot()
    for r in rows:
        t = tomlkit.table()
        for k, v in r.items():
            t[k] = v
        table.append(t)
    process["recipe"] = table
    atomic_write_text(out, tomlkit.dumps(doc))
    return out


def _h(t):
    return "-" if t is None or not math.isfinite(t) else f"{t / 3600:.3f} h"


def _c(x):
    return "-" if x is None else f"{x:.1f} degC"
