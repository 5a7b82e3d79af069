"""The design space's grids, feasibility and fastest point (coupling/studies/design.py)."""
import math

import numpy as np
import pandas as pd
import pytest

from coupling.errors import InputError
from coupling.scene import units as U
from coupling.studies import design as D


def test_a_grid_takes_one_unit_for_the_list_or_one_per_value():
    assert D.parse_grid("--wall-temperature", ["0,10,20,30", "degC"], U.TEMPERATURE) == \
        ["0 degC", "10 degC", "20 degC", "30 degC"]
    assert D.parse_grid("--pressure", ["0.1 mbar,0.5 mbar"], U.PRESSURE) == \
        ["0.1 mbar", "0.5 mbar"]
    assert D.parse_grid("--pressure", ["0.1,", "0.5", "mbar"], U.PRESSURE) == \
        ["0.1 mbar", "0.5 mbar"]


@pytest.mark.parametrize("tokens, kind, reason", [
    (["10", "degC"], U.TEMPERATURE, "one point"),
    (["10 degC,300 K"], U.TEMPERATURE, "mixed units"),
    (["10,10", "degC"], U.TEMPERATURE, "given twice"),
    (["0.1,0.5", "mm"], U.PRESSURE, "a pressure"),
    (["0.1,,0.5", "mbar"], U.PRESSURE, "empty value"),
    (["nan,0.5", "mbar"], U.PRESSURE, "0.5"),
])
def test_bad_grids_are_refused_naming_the_option(tokens, kind, reason):
    with pytest.raises(InputError) as e:
        D.parse_grid("--opt", tokens, kind)
    assert e.value.file == "--opt" and reason in str(e.value)


def rows(**columns):
    n = len(next(iter(columns.values())))
    base = {"drum.wall_temperature": [f"{10 * i} degC" for i in range(n)],
            "process.pressure": ["0.5 mbar"] * n, "status": ["ok"] * n, "error": [None] * n,
            "drying_end_s": [3600.0 * (n - i) for i in range(n)],
            "product_temperature.beads_over_limit": [0] * n,
            "product_temperature.limit_C": [0.0] * n,
            "product_temperature.max_icy_C": [-20.0] * n,
            "process_quantities.vapour_flow_peak_kg_per_h": [0.01] * n}
    base.update(columns)
    return pd.DataFrame(base)


KEYS = ["drum.wall_temperature", "process.pressure"]


def test_a_point_is_feasible_only_without_beads_over_the_limit_and_within_the_condenser():
    r = rows(**{"product_temperature.beads_over_limit": [0, 3, 0, 0],
                "process_quantities.vapour_flow_peak_kg_per_h": [0.01, 0.01, 0.05, 0.01],
                "status": ["ok", "ok", "ok", "failed"],
                "error": [None, None, None, "scene.toml: drum.wall_temperature: bad"]})
    t = D.design_table(r, KEYS, max_vapour_flow=0.02 / 3600)  # 0.02 kg/h
    assert list(t["feasible"]) == [True, False, False, False]
    assert "3 beads over 0.0 degC" in t["infeasible_reason"][1]
    assert "vapour flow 0.05 kg/h over process.max_vapour_flow 0.02 kg/h" in \
        t["infeasible_reason"][2]
    assert t["infeasible_reason"][3].startswith("failed: scene.toml")
    assert t["drying_end_h"][0] == pytest.approx(4.0)
    # without a condenser limit the vapour flow is not a criterion
    assert list(D.design_table(r, KEYS, None)["feasible"]) == [True, False, True, False]
    # a point that never dried is infeasible, and the missing CI columns are NaN, not errors
    t = D.design_table(rows(drying_end_s=[math.nan, 7200.0]), KEYS, None)
    assert list(t["feasible"]) == [False, True] and np.isnan(t["drying_end_ci_low_h"]).all()


def test_the_fastest_feasible_point_is_the_earliest_drying_end_among_the_feasible():
    r = rows(**{"product_temperature.beads_over_limit": [0, 0, 2, 0]})
    t = D.design_table(r, KEYS, None)
    best = D.fastest_feasible(t, KEYS)
    # drying ends 4, 3, 2, 1 h: the 1 h point is feasible
    assert best["drum.wall_temperature"] == "30 degC" and best["drying_end_h"] == 1.0
    t.loc[3, "feasible"] = False
    assert D.fastest_feasible(t, KEYS)["drum.wall_temperature"] == "10 degC"
    t["feasible"] = False
    assert D.fastest_feasible(t, KEYS) is None
