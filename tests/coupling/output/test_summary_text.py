"""The human-readable estimate summary: the figures it must show, and its notes."""
from coupling.output.summary_text import estimate_summary, format_duration


def _result(**kw):
    r = {
        "name": "paper-drum", "model": "reduced", "replicates": 8, "beads": 4000, "batch_beads": 500,
        "water_content_limit": 0.07, "drying_end_s": 561322.0, "drying_end_ci_s": [540000.0, 580000.0],
        "method": "max over each simulated batch", "primary_drying_end_s": 388609.0,
        "drying_time_quantiles_s": {"p50": 216000.0, "p90": 324000.0, "p99": 468000.0, "max": 561322.0},
        "indicators": {
            "temperature_rise": {"time_s": 91188.0, "lag_s": -297421.0, "threshold": 1.0},
            "heating_rate_rise": {"time_s": None, "lag_s": None, "threshold": 0.1},
            "drying_rate_fall": {"time_s": 400000.0, "lag_s": 11391.0, "threshold": 0.5},
            "wall_heat_flow_fall": {"time_s": 176823.0, "lag_s": -211786.0, "threshold": 0.5},
        },
        "energy_closure": 3.2e-13, "wall_time_s": 2.345,
    }
    r.update(kw)
    return r


def test_format_duration():
    assert format_duration(561322.0) == "155.9 h (561,322 s)"
    assert format_duration(3737.2) == "62.3 min (3,737 s)"
    assert format_duration(12.34) == "12.3 s"
    assert format_duration(11391.0, signed=True) == "+3.2 h (+11,391 s)"
    assert format_duration(-297421.0, signed=True) == "-82.6 h (-297,421 s)"
    assert format_duration(None) == "-"


def test_summary_shows_the_figures():
    text = estimate_summary(_result())
    lines = text.splitlines()
    assert lines[0] == "lyodrum estimate: paper-drum (reduced model; 8 replicates x 500 beads; batch of 500)"
    assert lines[1] == ("drying end (every bead X <= 0.07): 155.9 h (561,322 s), "
                        "95 % CI 150.0 h .. 161.1 h (540,000 .. 580,000 s)")
    assert lines[2] == "  method: max over each simulated batch"
    assert lines[3] == "primary drying end (last bead ice-free): 107.9 h (388,609 s)"
    assert lines[4] == "per-bead drying time: p50 60.0 h, p90 90.0 h, p99 130.0 h, max 155.9 h"
    ind = {ln.split()[0]: ln for ln in lines[6:10]}
    # a negative lag in words: the signal comes before the true end
    assert ind["temperature_rise"].endswith("at 25.3 h, 82.6 h before the true end "
                                            "(lag -297,421 s)")
    assert ind["heating_rate_rise"].endswith("not reached")
    assert ind["drying_rate_fall"].endswith("3.2 h after the true end (lag +11,391 s)")
    assert "T_mean > T_sub + 1 K" in ind["temperature_rise"]
    assert lines[10] == "energy closure 3.20e-13 (relative), wall time 2.3 s"
    assert len(lines) == 11  # no notes
    assert text.isascii()


def test_not_dry_reason_wet_beads_and_notes():
    r = _result(drying_end_s=None, drying_end_ci_s=None, wet_beads=37,
                reason="the wall (-30.0 degC) is not above T_sub (-26.7 degC)",
                drying_time_quantiles_s={"p50": 1000.0, "p90": None, "p99": None, "max": None},
                contact_statistics={"provisional": True, "method": "geometric estimate of the rolling bed",
                                    "file": "paper_drum.stats.json"},
                notes=["3 beads started above T_sub and flashed onto the plateau"])
    lines = estimate_summary(r).splitlines()
    assert lines[1] == ("drying end (every bead X <= 0.07): NOT REACHED (37 beads still wet): "
                        "the wall (-30.0 degC) is not above T_sub (-26.7 degC)")
    assert "p90 not dry" in lines[3] and "max not dry" in lines[3]
    assert lines[-2] == ("note: contact statistics are PROVISIONAL (paper_drum.stats.json): "
                         "geometric estimate of the rolling bed")
    assert lines[-1] == "note: 3 beads started above T_sub and flashed onto the plateau"


def test_one_replicate_says_there_is_no_interval():
    r = _result(replicates=1, beads=500, drying_end_ci_s=None, primary_drying_end_s=None)
    lines = estimate_summary(r).splitlines()
    assert lines[1].endswith("(561,322 s), no confidence interval (one replicate)")
    assert "primary drying end (last bead ice-free): NOT REACHED" in lines[3]


def test_a_narrow_interval_gets_enough_decimals():
    r = _result(drying_end_s=299397.0, drying_end_ci_s=[299348.0, 299447.0])
    line = estimate_summary(r).splitlines()[1]
    assert line.endswith(": 83.166 h (299,397 s), 95 % CI 83.152 h .. 83.180 h (299,348 .. 299,447 s)")


def test_an_interrupted_run_says_so_for_the_primary_drying_end_too():
    r = _result(drying_end_s=None, drying_end_ci_s=None, primary_drying_end_s=None,
                reason="interrupted before every bead was dry", interrupted=True)
    lines = estimate_summary(r).splitlines()
    assert lines[2] == ("primary drying end (last bead ice-free): NOT REACHED: interrupted "
                        "before every bead was ice-free")
    done = _result(primary_drying_end_s=None, interrupted=False)
    assert "NOT REACHED: not reached within the duration" in estimate_summary(done)
