"""ERA5 against radiosonde from direction tables (hab.score.era5_check)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from hab.core.config import load_config
from hab.score import era5_check as ec
from hab.sources.radiowinds import DirectionTable


def test_standard_heights_of_the_forecast_levels() -> None:
    # US Standard Atmosphere 1976: 100 hPa at 16.18 km, 50 hPa at 20.58 km, 20 hPa at 26.48 km
    h = ec.standard_height_m([100.0, 50.0, 20.0])
    np.testing.assert_allclose(h, [16180, 20576, 26481], atol=15)
    with pytest.raises(ValueError, match="outside"):
        ec.standard_height_m([0.5])


def test_wrapped_difference_and_bins() -> None:
    np.testing.assert_allclose(ec.wrapped_difference_deg([350, 10, 90], [10, 350, 270]), [20, 20, 180])
    rs = DirectionTable("X", "radiosonde", "x", pd.DatetimeIndex([]), np.array([15000.0, 15500.0, 16000.0]),
                        np.zeros((0, 3)))
    np.testing.assert_array_equal(ec.rs_bin_index(rs, np.array([14400.0, 14600.0, 15000.0, 15001.0, 16100.0])),
                                  [-1, 0, 0, 1, -1])
    d = ec.bin_directions(np.array([14600.0, 14700.0, 15200.0]), np.array([350.0, 10.0, 90.0]), rs.heights_m)
    np.testing.assert_allclose(d[:2], [0.0, 90.0], atol=1e-9)
    assert np.isnan(d[2])


def test_direction_score_counts_opposing_directions() -> None:
    cols = np.array([[90.0, 90.0, 270.0, 270.0], [90.0, 95.0, 100.0, 85.0]])
    np.testing.assert_allclose(ec.direction_score(cols, 8), [1.0, 0.0])


def _table(kind, heights, values, times):
    return DirectionTable("SLC", kind, kind, pd.DatetimeIndex(times), np.asarray(heights, float),
                          np.asarray(values, float))


def test_month_comparison_on_hand_made_tables() -> None:
    cfg = load_config()
    times = ["2023-01-01 00:00", "2023-01-01 12:00", "2023-01-02 00:00"]
    rs_h = np.arange(15500.0, 28001.0, 500.0)
    # radiosonde: westerly (from 270) below 20.5 km, easterly (from 90) above; ERA5 the same but 30 deg off
    rs = _table("radiosonde", rs_h, np.tile(np.where(rs_h < 20500, 270.0, 90.0), (3, 1)), times)
    e_h = np.array([15100.0, 16200.0, 18400.0, 20600.0, 23900.0, 26500.0, 28400.0])
    era5 = _table("era5", e_h, np.tile(np.where(e_h < 20500, 300.0, 120.0), (3, 1)), times[:2] + ["2023-01-03 00:00"])
    out = ec.month_comparison(rs, era5, cfg, ec.forecast_columns(era5, cfg)).set_index(["statistic", "band"])
    assert out.loc[("angle_mean", "15-18km"), "value"] == pytest.approx(30.0)
    assert out.loc[("angle_mean", "15-18km"), "n"] == 2 * 2  # two shared times, two ERA5 heights in the band
    assert out.loc[("angle_sd", "18-22km"), "value"] == pytest.approx(0.0)
    assert out.loc[("score_zero_era5", "flight layer"), "value"] == 0.0
    assert out.loc[("score_zero_radiosonde", "flight layer"), "value"] == 0.0
    assert out.loc[("score_zero_radiosonde", "flight layer"), "n"] == 2


def test_tolerance_is_the_real_median_month_to_month_change() -> None:
    rows = []
    for m, real, off in (("2023-01", 40.0, 45.0), ("2023-02", 50.0, 70.0), ("2023-03", 44.0, 44.0)):
        rows += [{"source": "real", "station": "SLC", "month": m, "statistic": "angle_mean", "band": "50hPa",
                  "value": real, "n": 10},
                 {"source": "offline", "station": "SLC", "month": m, "statistic": "angle_mean", "band": "50hPa",
                  "value": off, "n": 10}]
    out = ec.tolerance_check(pd.DataFrame(rows))
    assert out["tolerance"].tolist() == [8.0] * 3  # median of |50 - 40|, |44 - 50|
    assert out["within"].tolist() == [True, False, True]
