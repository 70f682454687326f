"""The synthetic cube (hab.winds.synthetic) and its Zarr store (hab.winds.cube), from small
canonical months written with the raw stage's own writers."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from hab.core.config import Region, Station
from hab.sources.soundings import canonical_frame, write_canonical, write_manifest
from hab.winds.binning import altitude_levels, bin_ascent
from hab.winds.cube import CubeLayoutError, open_cube, write_cube
from hab.winds.synthetic import build_synthetic_cube, fill_missing_snapshots, warped_times

MONTH = "2023-02"
STATIONS = (
    Station("TUS", 72274, "Tucson", 32.23, -110.96, 751.0),
    Station("ABQ", 72365, "Albuquerque", 35.04, -106.62, 1619.0),
    Station("VEF", 72388, "Las Vegas", 36.05, -115.18, 697.0),
)


@pytest.fixture
def small_cfg(cfg):
    """Three stations, a 6 x 10 deg region, three days of February (00Z and 12Z)."""
    return cfg.with_("region", Region(31.0, 37.0, -116.0, -106.0), "stations", STATIONS,
                     "winds.altitude_min_m", 15000.0, "winds.altitude_max_m", 17000.0)


def profile(station_index: int, time_index: int, top_m: float = 30000.0):
    """A deterministic ascent: heights every ~180 m to `top_m`; wind depends on station and time."""
    h = np.arange(800.0, top_m, 183.0)
    speed = 5.0 + station_index * 3.0 + time_index * 0.5 + h / 2000.0
    direction = (40.0 * station_index + 15.0 * time_index + h / 100.0) % 360.0
    return h, speed, direction


def write_month(root, times, stations, make=profile, skip=()):
    """Canonical CSVs and manifest of a month; `skip` holds (station id, time index) not flown."""
    month_dir = root / MONTH
    rows = []
    for ti, t in enumerate(times):
        for si, st in enumerate(stations):
            stem = t.strftime("%Y%m%d%H")
            if (st.id, ti) in skip:
                path = month_dir / st.id / f"{stem}.missing"
                path.parent.mkdir(parents=True, exist_ok=True)
                path.write_text("no data\n")
                rows.append(dict(station=st.id, wmo=st.wmo, time=t, status="missing", rows=0,
                                 top_height_m=np.nan, file=f"{st.id}/{stem}.missing"))
                continue
            h, speed, direction = make(si, ti)
            levels = pd.DataFrame({"pressure_hpa": 1013.0 * np.exp(-h / 7000.0), "height_m": h,
                                   "temperature_c": -50.0, "dewpoint_c": np.nan,
                                   "direction_deg": direction, "speed": speed})
            df = canonical_frame(levels, station=st.id, wmo=st.wmo, latitude=st.lat, longitude=st.lon,
                                 time=t, launch_time=None, speed_unit="m/s", source=f"test {st.id} {stem}")
            write_canonical(df, month_dir / st.id / f"{stem}.csv")
            rows.append(dict(station=st.id, wmo=st.wmo, time=t, status="ok", rows=len(df),
                             top_height_m=float(h[-1]), file=f"{st.id}/{stem}.csv"))
    manifest = month_dir / "manifest.csv"
    write_manifest(pd.DataFrame(rows), manifest)
    return manifest


def month_times(cfg, n_days=3):
    from hab.core.months import month_times as all_times

    return all_times(MONTH, cfg.soundings.hours_utc)[: 2 * n_days]


@pytest.fixture
def restricted(monkeypatch):
    """Build over the first three days only (the month axis is monkeypatched for speed)."""
    import hab.winds.synthetic as synthetic

    def few(month, hours):
        from hab.core.months import month_times as all_times

        return all_times(month, hours)[:6]

    monkeypatch.setattr(synthetic, "month_times", few)


def test_time_warp_and_real_time(small_cfg, tmp_path, restricted):
    times = month_times(small_cfg)
    ds = build_synthetic_cube(write_month(tmp_path, times, STATIONS), MONTH, small_cfg, progress=False)
    assert ds.sizes == {"time": 6, "altitude": 9, "latitude": 25, "longitude": 41}
    np.testing.assert_array_equal(ds["real_time"].values, times.values)
    expected = pd.Timestamp("2023-02-01") + pd.to_timedelta(3 * np.arange(6), unit="h")
    np.testing.assert_array_equal(ds["time"].values, expected.values)
    assert ds.attrs["timewarp_hours"] == 3.0
    assert json.loads(ds.attrs["filled_from_previous"]) == []
    assert json.loads(ds.attrs["stations_used"])["2023-02-01T12:00:00"] == ["TUS", "ABQ", "VEF"]
    assert ds.attrs["config_hash"] == small_cfg.hash("source", "seed", "region", "stations", "soundings",
                                                     "offline", "winds")
    assert ds["u"].dtype == np.float32 and ds["u"].attrs["units"] == "m s-1"
    assert ds["altitude"].attrs["units"] == "m"


def test_warped_times_spacing():
    real = pd.date_range("2023-07-01", periods=4, freq="12h")
    warped = warped_times(real, 3.0)
    assert list(warped) == list(pd.date_range("2023-07-01", periods=4, freq="3h"))


def test_station_cell_takes_station_value_before_smoothing(small_cfg, tmp_path, restricted):
    cfg = small_cfg.with_("winds.smoothing_sigma_km", 0.0)
    times = month_times(cfg)
    ds = build_synthetic_cube(write_month(tmp_path, times, STATIONS), MONTH, cfg, progress=False)
    levels = altitude_levels(cfg.winds)
    from hab.core.geo import wind_components

    for si, st in enumerate(STATIONS):
        h, speed, direction = profile(si, 4)
        u, v = wind_components(speed, direction)
        ub, vb = bin_ascent(h, u, v, levels)
        cell = ds.isel(time=4).sel(latitude=st.lat, longitude=st.lon, method="nearest")
        np.testing.assert_allclose(cell["u"].values, ub, atol=1e-4)  # float32 and 6-digit CSV
        np.testing.assert_allclose(cell["v"].values, vb, atol=1e-4)


def test_the_built_cube_is_the_unsmoothed_cube_gaussian_filtered(small_cfg, tmp_path, restricted):
    """Smoothing is applied, with the configured width: the default build equals scipy's Gaussian
    filter of the sigma-0 build, snapshot by snapshot and level by level, sigma in cells worked out
    by hand (60 km over 0.25 deg cells, longitude cells shortened by cos of the mean latitude)."""
    from scipy.ndimage import gaussian_filter

    month = write_month(tmp_path, month_times(small_cfg), STATIONS)
    raw_cfg = small_cfg.with_("winds.smoothing_sigma_km", 0.0)
    raw = build_synthetic_cube(month, MONTH, raw_cfg, progress=False)
    smooth = build_synthetic_cube(month, MONTH, small_cfg, progress=False)
    assert small_cfg.winds.smoothing_sigma_km == 60.0 and small_cfg.winds.grid_deg == 0.25
    km_per_cell = 0.25 * 2 * np.pi * 6371.0 / 360.0  # 27.8 km
    sigma = (60.0 / km_per_cell, 60.0 / (km_per_cell * np.cos(np.radians(34.0))))  # region 31-37 N
    for name in ("u", "v"):
        before = raw[name].values.astype(np.float64)
        expected = gaussian_filter(before, sigma=(0, 0, *sigma), mode="nearest")
        got = smooth[name].values
        assert np.abs(got - before).max() > 1.0  # the nearest-station field has steps of m/s
        np.testing.assert_allclose(got, expected, atol=2e-3)


def test_smoothing_changes_fields_but_not_a_constant_wind(small_cfg, tmp_path, restricted):
    def constant(si, ti):
        h = np.arange(800.0, 30000.0, 183.0)
        return h, np.full(h.size, 12.0), np.full(h.size, 270.0)

    ds = build_synthetic_cube(write_month(tmp_path, month_times(small_cfg), STATIONS, make=constant), MONTH,
                              small_cfg, progress=False)
    np.testing.assert_allclose(ds["u"].values, 12.0, atol=1e-3)  # from the west: u = +12
    np.testing.assert_allclose(ds["v"].values, 0.0, atol=1e-3)


def test_missing_time_repeats_previous_and_is_recorded(small_cfg, tmp_path, restricted):
    times = month_times(small_cfg)
    skip = {(st.id, ti) for st in STATIONS for ti in (0, 3)}  # no ascent at all at times 0 and 3
    skip |= {("VEF", 1)}
    ds = build_synthetic_cube(write_month(tmp_path, times, STATIONS, skip=skip), MONTH, small_cfg,
                              progress=False)
    assert json.loads(ds.attrs["filled_from_previous"]) == ["2023-02-02T12:00:00"]
    assert json.loads(ds.attrs["filled_from_next"]) == ["2023-02-01T00:00:00"]
    np.testing.assert_array_equal(ds["u"].values[3], ds["u"].values[2])
    np.testing.assert_array_equal(ds["v"].values[0], ds["v"].values[1])
    assert not np.array_equal(ds["u"].values[2], ds["u"].values[1])
    used = json.loads(ds.attrs["stations_used"])
    assert used["2023-02-01T12:00:00"] == ["TUS", "ABQ"] and used["2023-02-02T12:00:00"] == []
    assert np.isfinite(ds["u"].values).all()


def test_fill_missing_snapshots_rules():
    src, prev, nxt = fill_missing_snapshots(np.array([False, True, False, False, True]))
    assert src.tolist() == [1, 1, 1, 1, 4] and prev == [2, 3] and nxt == [0]
    with pytest.raises(ValueError, match="no time"):
        fill_missing_snapshots(np.zeros(3, bool))


def test_station_with_every_level_missing_is_not_used(small_cfg, tmp_path, restricted):
    def low_burst_for_vef(si, ti):
        return profile(si, ti, top_m=12000.0 if si == 2 else 30000.0)

    ds = build_synthetic_cube(write_month(tmp_path, month_times(small_cfg), STATIONS, make=low_burst_for_vef),
                              MONTH, small_cfg, progress=False)
    used = json.loads(ds.attrs["stations_used"])
    assert all(v == ["TUS", "ABQ"] for v in used.values())
    assert np.isfinite(ds["u"].values).all()


def test_levels_above_every_ascent_take_the_highest_level_and_are_recorded(small_cfg, tmp_path, restricted):
    def low(si, ti):
        return profile(si, ti, top_m=16100.0)  # tops at 16 089 m: bins 16 250.. 17 000 m are above all

    cfg = small_cfg.with_("winds.smoothing_sigma_km", 0.0)
    ds = build_synthetic_cube(write_month(tmp_path, month_times(cfg), STATIONS, make=low), MONTH, cfg,
                              progress=False)
    ext = json.loads(ds.attrs["levels_extrapolated"])
    assert ext["2023-02-01T00:00:00"] == [16250.0, 16500.0, 16750.0, 17000.0]
    top = ds["u"].sel(altitude=16000.0).values
    for a in (16250.0, 17000.0):
        np.testing.assert_array_equal(ds["u"].sel(altitude=a).values, top)


def test_month_without_usable_ascent_is_an_error_naming_the_manifest(small_cfg, tmp_path, restricted):
    def low(si, ti):
        return profile(si, ti, top_m=9000.0)

    manifest = write_month(tmp_path, month_times(small_cfg), STATIONS, make=low)
    with pytest.raises(ValueError, match=r"manifest\.csv: no usable ascent"):
        build_synthetic_cube(manifest, MONTH, small_cfg, progress=False)


def test_unknown_station_in_manifest_is_an_error(small_cfg, tmp_path, restricted):
    other = (*STATIONS, Station("XXX", 1, "nowhere", 33.0, -110.0))
    manifest = write_month(tmp_path, month_times(small_cfg)[:1], other)
    with pytest.raises(ValueError, match="XXX.*not in the config"):
        build_synthetic_cube(manifest, MONTH, small_cfg, progress=False)


def test_zarr_round_trip_and_layout(small_cfg, tmp_path, restricted):
    ds = build_synthetic_cube(write_month(tmp_path, month_times(small_cfg), STATIONS), MONTH, small_cfg,
                              progress=False)
    store = tmp_path / "out" / f"{MONTH}.zarr"
    write_cube(ds, store)
    assert (store / "zarr.json").exists()
    assert not [p for p in store.parent.iterdir() if p.name.startswith(".")]  # no temp left behind
    back = open_cube(store, kind="synthetic")
    xr.testing.assert_identical(back, ds)
    assert back["u"].dims == ("time", "altitude", "latitude", "longitude")
    assert xr.open_zarr(store).u.encoding["chunks"] == (1, 9, 25, 41)  # one chunk per time step
    with pytest.raises(CubeLayoutError, match="is a synthetic cube, expected a forecast"):
        open_cube(store, kind="forecast")
    write_cube(ds.isel(time=slice(0, 2)), store)  # replacing an existing store
    assert open_cube(store).sizes["time"] == 2


def test_write_refuses_nan_and_open_names_missing_parts(small_cfg, tmp_path, restricted):
    ds = build_synthetic_cube(write_month(tmp_path, month_times(small_cfg), STATIONS), MONTH, small_cfg,
                              progress=False)
    bad = ds.copy(deep=True)
    bad["u"].values[0, 0, 0, 0] = np.nan
    with pytest.raises(ValueError, match=r"1 non-finite value\(s\) in 'u'"):
        write_cube(bad, tmp_path / "bad.zarr")
    assert not (tmp_path / "bad.zarr").exists()
    broken = tmp_path / "broken.zarr"
    ds.drop_vars("v").to_zarr(broken, consolidated=False)
    with pytest.raises(CubeLayoutError, match=r"broken\.zarr: missing variable 'v'"):
        open_cube(broken)
    no_real = tmp_path / "no_real.zarr"
    ds.drop_vars("real_time").to_zarr(no_real, consolidated=False)
    with pytest.raises(CubeLayoutError, match="missing coordinate 'real_time'"):
        open_cube(no_real)
    with pytest.raises(FileNotFoundError, match="nowhere.zarr"):
        open_cube(tmp_path / "nowhere.zarr")


def test_cube_is_cf_described_and_written_as_compressed_zarr_v3(small_cfg, tmp_path, restricted):
    import json as _json

    ds = build_synthetic_cube(write_month(tmp_path, month_times(small_cfg), STATIONS), MONTH, small_cfg,
                              progress=False)
    assert ds.attrs["Conventions"].startswith("CF-")
    for name in ds.variables:  # every data variable and coordinate says what it is
        assert ds[name].attrs.get("standard_name") and ds[name].attrs.get("long_name"), name
    assert {ds[c].attrs["axis"] for c in ("time", "altitude", "latitude", "longitude")} == {"T", "Z", "Y", "X"}
    assert ds["time"].attrs["warped"] == 1 and "warped" in ds["time"].attrs["comment"]
    assert "axis" not in ds["real_time"].attrs  # the real time is an auxiliary coordinate
    store = tmp_path / "cf.zarr"
    write_cube(ds, store)
    meta = _json.loads((store / "u" / "zarr.json").read_text())
    assert meta["zarr_format"] == 3
    blosc = [c for c in meta["codecs"] if c["name"] == "blosc"]
    assert blosc and blosc[0]["configuration"]["cname"] == "zstd" and blosc[0]["configuration"]["shuffle"] == "shuffle"
    back = open_cube(store)
    for name in ("u", "v"):  # lossless: the same bits
        np.testing.assert_array_equal(back[name].values.view(np.uint32), ds[name].values.view(np.uint32))
    assert back["time"].attrs["warped"] == 1 and back.attrs["Conventions"] == ds.attrs["Conventions"]
