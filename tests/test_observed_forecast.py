"""The observed forecast without ERA5: level heights from ascents, the synthetic and persistence modes,
and the real-winds month checks (too few days of ascents, a first ascent with no predecessor)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from hab.winds import observed_forecast as OF
from hab.winds.cube import validate_cube
from hab.winds.synthetic import cube_coords

ROOT = Path(__file__).resolve().parents[1]


def cfg():
    from tests.test_held_pages import tucson_config

    return tucson_config()


def truth_cube(nt: int = 6, filled_from_next: int = 0) -> xr.Dataset:
    """A horizontally uniform truth cube whose u is altitude / 1000 + 100 * time index, v = -u."""
    alt = np.arange(15000.0, 26250.0 + 1, 250.0)
    lat, lon = np.array([31.0, 31.25, 31.5]), np.array([-111.0, -110.75])
    real = pd.date_range("2019-07-01", periods=nt, freq="12h")
    u = (alt[None, :, None, None] / 1000.0 + 100.0 * np.arange(nt)[:, None, None, None]) * np.ones((1, 1, 3, 2))
    u = u.astype(np.float32)
    attrs = {"source": "real", "stations_used": "{}", "filled_from_previous": "[]", "timewarp_hours": 3.0,
             "config_hash": "x", "month": "2019-07",
             "filled_from_next": json.dumps([str(t) for t in real[:filled_from_next]])}
    return xr.Dataset({"u": (("time", "altitude", "latitude", "longitude"), u, {"units": "m s-1"}),
                       "v": (("time", "altitude", "latitude", "longitude"), -u, {"units": "m s-1"})},
                      coords=cube_coords(real, 3.0, lat, lon) | {"altitude": ("altitude", alt, {"units": "m"})},
                      attrs=attrs)


def heights(nt: int) -> np.ndarray:
    """(time, 7 levels) heights: 14 000 .. 27 000 m, each time 10 m higher than the one before."""
    return np.linspace(14000.0, 27000.0, 7)[None, :] + 10.0 * np.arange(nt)[:, None]


def test_pressure_heights_is_linear_in_log_pressure_and_nan_outside():
    h = np.arange(0.0, 30001.0, 500.0)
    p = 1000.0 * np.exp(-h / 7000.0)
    got = OF.pressure_heights(p, h, [150.0, 50.0, 5.0])
    assert got[0] == pytest.approx(7000.0 * np.log(1000.0 / 150.0))
    assert got[1] == pytest.approx(7000.0 * np.log(20.0))
    assert np.isnan(got[2])  # above the ascent's top


def test_fill_level_heights_takes_the_median_then_a_scale_height_above():
    hs = np.array([[100.0, 200.0, np.nan], [110.0, np.nan, np.nan], [120.0, 220.0, np.nan]])
    out = OF.fill_level_heights(hs, [100.0, 50.0, 20.0])
    assert out[1, 1] == pytest.approx(210.0)
    assert out[:, 2] == pytest.approx(210.0 + OF.SCALE_HEIGHT_M * np.log(50.0 / 20.0))


def test_synthetic_mode_is_the_truth_at_each_ascents_level_heights():
    truth, h = truth_cube(), heights(6)
    t, f = OF.observed_forecast(truth, h, cfg(), "synthetic")
    validate_cube(f, "forecast", "forecast")
    assert f.sizes["time"] == t.sizes["time"] == 6
    clamped = np.clip(h, 15000.0, 26250.0)
    want = clamped / 1000.0 + 100.0 * np.arange(6)[:, None]
    np.testing.assert_allclose(f["u"].values[:, :, 1, 1], want, rtol=1e-6)
    np.testing.assert_allclose(f["v"].values, -f["u"].values)
    np.testing.assert_allclose(f["altitude"].values[:, :, 0, 0], h)
    assert list(f["level"].values) == sorted(cfg().era5.pressure_levels_hpa, reverse=True)


def test_persistence_is_the_previous_ascent_and_skips_the_first_one():
    truth, h = truth_cube(), heights(6)
    t, f = OF.observed_forecast(truth, h, cfg(), "persistence")
    validate_cube(f, "forecast", "forecast")
    assert f.sizes["time"] == t.sizes["time"] == 5
    # both cubes start at the second ascent: the first has no predecessor in the month
    assert pd.Timestamp(t["real_time"].values[0]) == pd.Timestamp("2019-07-01T12:00")
    np.testing.assert_array_equal(t["real_time"].values, f["real_time"].values)
    np.testing.assert_array_equal(t["u"].values, truth["u"].values[1:])
    # the forecast at snapshot k is ascent k - 1 (its time index, its level heights): 12 h old
    clamped = np.clip(h[:-1], 15000.0, 26250.0)
    np.testing.assert_allclose(f["u"].values[:, :, 0, 0], clamped / 1000.0 + 100.0 * np.arange(5)[:, None], rtol=1e-6)
    np.testing.assert_allclose(f["altitude"].values[:, :, 0, 0], h[:-1])


def test_persistence_after_missing_first_ascents_skips_them_too():
    truth = truth_cube(6, filled_from_next=2)  # 00Z and 12Z of the 1st filled from the 2nd's 00Z
    t, f = OF.observed_forecast(truth, heights(6), cfg(), "persistence")
    assert f.sizes["time"] == 3
    assert pd.Timestamp(t["real_time"].values[0]) == pd.Timestamp("2019-07-02T12:00")
    np.testing.assert_allclose(f["u"].values[0, 3, 0, 0], np.clip(heights(6)[2, 3], 15000, 26250) / 1000 + 200.0,
                               rtol=1e-6)


def test_persistence_without_a_second_ascent_and_an_unknown_mode_are_errors():
    with pytest.raises(ValueError, match="needs an ascent after the month's first usable one"):
        OF.observed_forecast(truth_cube(1), heights(1), cfg(), "persistence")
    with pytest.raises(ValueError, match="unknown mode 'era5'"):
        OF.observed_forecast(truth_cube(), heights(6), cfg(), "era5")


def test_a_month_with_ascents_on_one_day_is_refused(tmp_path):
    from hab.sources.held_pages import import_month_page
    from hab.sources.soundings import read_manifest, write_manifest

    out = tmp_path / "2019-04"
    import_month_page(cfg(), ROOT / "resources/real/tucson/TUS_72274_2019-04.txt.gz", "2019-04", out)
    assert OF.check_ascent_days(out / "manifest.csv", "2019-04") >= 28
    m = read_manifest(out / "manifest.csv")
    m.loc[pd.to_datetime(m["time"]).dt.day > 1, "status"] = "missing"
    write_manifest(m, out / "manifest.csv")
    with pytest.raises(ValueError, match=r"manifest.csv: month 2019-04 has usable ascents on 1 day\(s\), fewer than the 2"):
        OF.check_ascent_days(out / "manifest.csv", "2019-04", 2)


def test_level_heights_from_real_ascents_rise_with_falling_pressure(tmp_path):
    from hab.core.months import month_times
    from hab.sources.held_pages import import_month_page

    out = tmp_path / "2019-07"
    import_month_page(cfg(), ROOT / "resources/real/tucson/TUS_72274_2019-07.txt.gz", "2019-07", out)
    levels = sorted(cfg().era5.pressure_levels_hpa, reverse=True)
    h = OF.level_heights(out / "manifest.csv", month_times("2019-07", [0, 12]), levels)
    assert h.shape == (62, 7) and np.isfinite(h).all()
    assert (np.diff(h, axis=1) > 0).all()
    assert 20000 < np.median(h[:, levels.index(50.0)]) < 21500  # 50 hPa in July over Tucson
