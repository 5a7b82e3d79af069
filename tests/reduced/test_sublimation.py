"""IAPWS R14-08 sublimation pressure of ice Ih and its inverse (`reduced.sublimation`) against
tabulated values, its triple point and its range."""
import pytest

from reduced.sublimation import sublimation_pressure, sublimation_temperature


@pytest.mark.parametrize("pressure, celsius", [(50, -27.34), (40, -29.51), (30, -32.25), (20, -36.02),
                                               (10, -42.19), (5, -48.05), (1, -60.58), (53.33, -26.70)])
def test_iapws_inverse_matches_tabulated(pressure, celsius):
    t = sublimation_temperature(pressure)
    assert t - 273.15 == pytest.approx(celsius, abs=0.006)
    assert sublimation_pressure(t) == pytest.approx(pressure, rel=1e-9)


def test_iapws_forward_table_and_range():
    for celsius, pa in [(-40, 12.84), (-30, 38.01), (-20, 103.24), (-10, 259.87), (0, 611.15)]:
        assert sublimation_pressure(celsius + 273.15) == pytest.approx(pa, abs=0.006)
    assert sublimation_pressure(273.16) == pytest.approx(611.657, rel=1e-12)  # triple point
    with pytest.raises(ValueError):
        sublimation_temperature(700.0)
