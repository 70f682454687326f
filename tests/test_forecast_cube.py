"""The forecast cube (hab.winds.forecast) from the real ERA5 fixture (new CDS layout)."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from hab.core.config import Region
from hab.sources.era5 import open_canonical
from hab.winds.cube import open_cube, write_cube
from hab.winds.forecast import build_forecast_cube, forecast_cube, geopotential_altitude_m
from hab.winds.horizontal import grid_axes
from hab.winds.synthetic import cube_coords

REAL = pd.Timestamp("2020-02-23T16:00:00")


@pytest.fixture(scope="module")
def era5_file(fixtures_dir):
    return fixtures_dir / "era5" / "ndrt_2020_weather_data_ERA5_new.nc"


@pytest.fixture
def ndrt_cfg(cfg):
    """A region inside the fixture (30..45 N, -100..-80 E)."""
    return cfg.with_("region", Region(35.0, 40.0, -90.0, -80.0))


def fake_synthetic(cfg, real_times) -> xr.Dataset:
    lat, lon = grid_axes(cfg.region, cfg.winds.grid_deg)
    alt = 15000.0 + 250.0 * np.arange(46)
    shape = (len(real_times), alt.size, lat.size, lon.size)
    coords = cube_coords(pd.DatetimeIndex(real_times), 3.0, lat, lon) | {"altitude": ("altitude", alt, {"units": "m"})}
    dims = ("time", "altitude", "latitude", "longitude")
    return xr.Dataset(
        {"u": (dims, np.ones(shape, np.float32), {"units": "m s-1"}),
         "v": (dims, np.zeros(shape, np.float32), {"units": "m s-1"})},
        coords=coords,
        attrs={"source": "real", "stations_used": json.dumps({}), "filled_from_previous": "[]",
               "timewarp_hours": 3.0, "config_hash": "abc", "month": "2020-02"},
    )


def test_altitude_of_levels_from_real_geopotential(era5_file, ndrt_cfg):
    era5 = open_canonical(era5_file, levels_hpa=list(ndrt_cfg.era5.pressure_levels_hpa))
    fc = forecast_cube(era5, fake_synthetic(ndrt_cfg, [REAL]), ndrt_cfg)
    assert fc["u"].dims == ("time", "level", "latitude", "longitude")
    assert fc["level"].values.tolist() == [150.0, 125.0, 100.0, 70.0, 50.0, 30.0, 20.0]
    assert fc["altitude"].dtype == np.float32 and fc["altitude"].attrs["units"] == "m"
    alt50 = fc["altitude"].sel(level=50.0).values
    assert 20000.0 < alt50.min() and alt50.max() < 21000.0  # 50 hPa ~ 20.5 km in February
    assert float(alt50.mean()) == pytest.approx(20500.0, abs=300.0)
    # The altitude increases with decreasing pressure at every point.
    assert (np.diff(fc["altitude"].values, axis=1) > 0).all()
    # Independent read of the raw file: the new layout's names, descending latitude.
    with xr.open_dataset(era5_file) as raw:
        point = raw.sel(valid_time=REAL, pressure_level=50.0, latitude=37.5, longitude=-85.0)
        z, u = float(point["z"]), float(point["u"])
    cell = fc.sel(level=50.0, latitude=37.5, longitude=-85.0).isel(time=0)
    assert float(cell["altitude"]) == pytest.approx(z / 9.80665, rel=1e-6)
    assert float(cell["u"]) == pytest.approx(u, rel=1e-6)


def test_times_follow_the_synthetic_cube_and_its_warp(era5_file, ndrt_cfg):
    era5 = open_canonical(era5_file)
    two = xr.concat([era5, era5.assign_coords(time=era5["time"] + np.timedelta64(12, "h"))], dim="time")
    syn = fake_synthetic(ndrt_cfg, [REAL, REAL + pd.Timedelta(hours=12)])
    fc = forecast_cube(two, syn, ndrt_cfg)
    np.testing.assert_array_equal(fc["time"].values, syn["time"].values)
    np.testing.assert_array_equal(fc["real_time"].values, syn["real_time"].values)
    assert fc["time"].values[1] - fc["time"].values[0] == np.timedelta64(3, "h")
    assert fc.attrs["synthetic_config_hash"] == "abc"
    assert fc.attrs["config_hash"] == ndrt_cfg.hash("source", "seed", "region", "stations", "soundings",
                                                    "offline", "winds", "era5")


def test_missing_time_and_grid_are_errors(era5_file, ndrt_cfg):
    era5 = open_canonical(era5_file)
    with pytest.raises(ValueError, match=r"ERA5 lacks 1 time\(s\).*2020-02-24T04:00:00"):
        forecast_cube(era5, fake_synthetic(ndrt_cfg, [REAL + pd.Timedelta(hours=12)]), ndrt_cfg)
    outside = ndrt_cfg.with_("region", Region(25.0, 30.0, -90.0, -80.0))
    with pytest.raises(ValueError, match=r"latitude\(s\) \[25.0"):
        forecast_cube(era5, fake_synthetic(outside, [REAL]), outside)
    few = era5.sel(level=[100.0, 50.0])
    with pytest.raises(ValueError, match=r"lacks pressure level\(s\) \[150, 125, 70, 30, 20\]"):
        forecast_cube(few, fake_synthetic(ndrt_cfg, [REAL]), ndrt_cfg)


def test_build_and_zarr_round_trip(era5_file, ndrt_cfg, tmp_path):
    syn_path = tmp_path / "synthetic.zarr"
    write_cube(fake_synthetic(ndrt_cfg, [REAL]), syn_path)
    fc = build_forecast_cube(era5_file, syn_path, ndrt_cfg)
    out = tmp_path / "forecast.zarr"
    write_cube(fc, out)
    back = open_cube(out, kind="forecast")
    xr.testing.assert_identical(back, fc)
    assert np.allclose(back["altitude"].values, geopotential_altitude_m(
        open_canonical(era5_file)["z"].sel(level=fc["level"].values, latitude=fc["latitude"].values,
                                           longitude=fc["longitude"].values).values))


def test_forecast_cube_is_cf_described(era5_file, ndrt_cfg):
    era5 = open_canonical(era5_file)
    fc = forecast_cube(era5, fake_synthetic(ndrt_cfg, [REAL]), ndrt_cfg, where="fixture")
    assert fc.attrs["Conventions"].startswith("CF-")
    for name in ("u", "v", "altitude", "level", "time", "real_time", "latitude", "longitude"):
        assert fc[name].attrs.get("standard_name") and fc[name].attrs.get("long_name"), name
    assert fc["level"].attrs["axis"] == "Z" and fc["level"].attrs["positive"] == "down"
    assert fc["altitude"].attrs["standard_name"] == "geopotential_height"
