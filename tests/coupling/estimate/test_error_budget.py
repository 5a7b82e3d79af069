"""The summary's uncertainty lines (issue 18, item 2): the drying end to the digits its numerical
error leaves meaningful, and one line for what each figure covers."""
from coupling.estimate.error_budget import COVERS
from coupling.output.summary_text import estimate_summary, significant_decimals


def _result(**budget):
    b = {"stochastic_ci_s": [461845.5, 462180.9], "total_s": 1850.1, "covers": dict(COVERS),
         "time_step": {"s": 474.0, "source": "study"},
         "calibration_window": {"s": 1376.1, "source": "sampling errors; a lower bound: ..."}}
    b.update(budget)
    return {"name": "paper-drum", "model": "reduced", "replicates": 8, "beads": 4000,
            "batch_beads": 500, "water_content_limit": 0.07, "drying_end_s": 462013.2,
            "drying_end_ci_s": [461845.5, 462180.9], "error_budget": b}


def test_significant_decimals():
    assert significant_decimals(1850.1, 3600.0) == 1  # 0.51 h
    assert significant_decimals(60.0, 3600.0) == 2  # 0.017 h
    assert significant_decimals(31.8, 60.0) == 1  # 0.53 min
    assert significant_decimals(120.0, 60.0) == 0  # 2 min


def test_the_drying_end_is_rounded_to_its_numerical_error_beside_the_stochastic_interval():
    lines = estimate_summary(_result()).splitlines()
    assert lines[1] == ("drying end (every bead X <= 0.07): 128.3 h +/- 0.5 h numerical, "
                        "stochastic 95 % CI 128.290 h .. 128.384 h")
    assert lines[2] == "  stochastic 95 % CI: " + COVERS["stochastic"]
    assert lines[3] == "  time step: +/- 0.1 h, " + COVERS["time_step"]
    assert lines[4] == ("  calibration window: +/- 0.4 h, " + COVERS["calibration_window"]
                        + "; a lower bound (the bed's memory outlasts a sub-window)")


def test_a_figure_that_is_not_there_says_why_instead_of_zero():
    r = _result(total_s=474.0, calibration_window={
        "s": 0.0, "source": "none: a fixed wall conductance (no calibration)"})
    lines = estimate_summary(r).splitlines()
    assert lines[1].startswith("drying end (every bead X <= 0.07): 128.3 h +/- 0.1 h numerical")
    assert lines[4] == "  calibration window: none: a fixed wall conductance (no calibration)"
