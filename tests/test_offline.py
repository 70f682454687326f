"""The offline source: nature run, ERA5-like netCDF, UWyo CSV soundings."""

from __future__ import annotations

import io

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from hab.core.config import Region
from hab.core.geo import G0
from hab.core.months import month_times
from hab.score.algorithm import column_scores
from hab.sources import offline
from hab.sources.nature import R_DRY, NatureRun


def has_opposing_winds(u, v):
    """Whether each column (levels last) holds winds in two opposite 45-deg bins (the score's rule)."""
    return column_scores(u, v) > 0

MONTHS = ("2023-01", "2023-04", "2023-07", "2023-10")


@pytest.fixture(scope="module")
def small_cfg(cfg):
    """The default config on a small coarse region (fast ERA5 files)."""
    return cfg.with_("region", Region(lat_min=31.0, lat_max=35.0, lon_min=-112.0, lon_max=-106.0), "era5.grid_deg", 0.5)


SOUTHWEST_BOX = Region(lat_min=30.0, lat_max=45.0, lon_min=-125.0, lon_max=-100.0)


def _columns(nature: NatureRun, n: int = 800, seed: int = 0, box: Region = SOUTHWEST_BOX
             ) -> tuple[np.ndarray, np.ndarray]:
    """u, v (n, levels) of random columns 15-25 km (every 250 m of geopotential height) over `box`."""
    rng = np.random.default_rng(seed)
    lat = rng.uniform(box.lat_min, box.lat_max, n)[:, None]
    lon = rng.uniform(box.lon_min, box.lon_max, n)[:, None]
    t = rng.uniform(0, 28 * 86400, n)[:, None]
    z = np.arange(15000.0, 25001.0, 250.0)[None, :]
    _, st = nature.at_heights(z, lat, lon, t)
    return st.u, st.v


# --- nature run -------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def natures(cfg):
    return {m: offline.nature_run(cfg, m) for m in MONTHS}


def test_seasonality_of_opposing_winds(natures):
    """The calibrated climatology (docs/real-data.md): July, with its easterlies over the summer
    jet, has opposing winds in the flight layer most often; every month has them in a good share
    of its columns, as Tucson's real 2016-2019 soundings do (43-86 % of the columns per month)."""
    share = {m: has_opposing_winds(*_columns(nr)).mean() for m, nr in natures.items()}
    jan, apr, jul, octo = (share[m] for m in MONTHS)
    assert jul > 0.85 and jul > max(jan, apr, octo) + 0.1, share
    assert min(jan, apr, octo) > 0.3, share


def test_era5_view_has_few_but_some_opposing_winds_in_winter(cfg):
    """At the 7 ERA5 levels: July nearly always, the other months less often, but not never
    (the forecast score of later stages must find some diverse windows in every month)."""
    rng = np.random.default_rng(3)
    n = 600
    lat, lon, t = rng.uniform(30, 45, (n, 1)), rng.uniform(-125, -100, (n, 1)), rng.uniform(0, 28 * 86400, (n, 1))
    share = {}
    for month in MONTHS:
        era = offline.era5_view(cfg, month)
        zeta = era.climate.zeta_of_pressure(np.array(cfg.era5.pressure_levels_hpa, dtype=float))[None, :]
        share[month] = has_opposing_winds(*era.wind(zeta, lat, lon, t)).mean()
    assert all(0.01 < share[m] < share["2023-07"] for m in ("2023-01", "2023-04", "2023-10")), share
    assert share["2023-07"] > 0.8, share


def test_seasonal_mean_winds(natures):
    def mean_u(month, z_m):
        rng = np.random.default_rng(1)
        lat, lon, t = rng.uniform(30, 45, 500), rng.uniform(-125, -100, 500), rng.uniform(0, 28 * 86400, 500)
        _, st = natures[month].at_heights(np.full(500, z_m), lat, lon, t)
        return st.u.mean()

    # as Tucson's real 2016-2019 monthly means (resources/real/tucson), moved over the region:
    for month in ("2023-01", "2023-10"):
        assert 0 < mean_u(month, 20000) < 10 and mean_u(month, 28000) > 2  # weak lower stratosphere, westerlies aloft
    assert mean_u("2023-07", 24000) < -10  # summer stratospheric easterlies ...
    assert mean_u("2023-07", 16000) > 0  # ... over weak westerlies below
    assert mean_u("2023-01", 11500) > 20 and mean_u("2023-01", 11500) > mean_u("2023-07", 11500) + 10  # jet


@pytest.mark.parametrize("month", MONTHS)
def test_anomalies_have_realistic_size(natures, month):
    """Stratospheric variability of a few m/s (most in winter, least in summer)."""
    u, v = _columns(natures[month], n=400)
    sd = np.sqrt(0.5 * (u.var(axis=0) + v.var(axis=0)))
    assert np.all((sd > 2.0) & (sd < 10.5)) and 3.0 < np.median(sd) < 8.5, sd


def test_grid_and_point_evaluation_agree(natures):
    nr = natures["2023-04"]
    levels = np.array([150.0, 50.0, 20.0])
    lats, lons, ts = np.array([44.0, 37.5, 30.0]), np.array([-124.0, -111.0, -101.0]), np.array([0.0, 3600.0 * 37])
    grid = nr.on_pressure_grid(levels, lats, lons, ts)
    zeta = nr.climate.zeta_of_pressure(levels)[None, :, None, None]
    st = nr.state(zeta, lats[None, None, :, None], lons[None, None, None, :], ts[:, None, None, None])
    np.testing.assert_allclose(grid["u"], st.u, atol=1e-4)
    np.testing.assert_allclose(grid["v"], st.v, atol=1e-4)
    np.testing.assert_allclose(grid["height_m"], zeta + st.offset, atol=1e-3)


def test_nature_run_depends_on_seed(cfg):
    a = NatureRun.for_month(cfg.seed, "2023-07", cfg.region)
    b = NatureRun.for_month(cfg.seed + 1, "2023-07", cfg.region)
    args = (np.array([20000.0]), 35.0, -110.0, 0.0)
    assert a.wind(*args) == NatureRun.for_month(cfg.seed, "2023-07", cfg.region).wind(*args)
    assert a.wind(*args) != b.wind(*args)


# --- ERA5 ---------------------------------------------------------------------------------------
def test_era5_new_cds_layout(small_cfg, fixtures_dir, tmp_path):
    path = tmp_path / "2023-07.nc"
    offline.write_era5_month(small_cfg, "2023-07", path)
    ds = xr.open_dataset(path)
    ref = xr.open_dataset(fixtures_dir / "era5" / "ndrt_2020_weather_data_ERA5_new.nc")
    for name in ("u", "v", "z"):
        assert ds[name].dims == ("valid_time", "pressure_level", "latitude", "longitude")
        assert ds[name].dtype == np.float32
        for key in ("units", "long_name", "standard_name"):
            assert ds[name].attrs[key] == ref[name].attrs[key]
    assert {"number", "expver"} <= set(ds.coords)
    assert list(ds.pressure_level.values) == sorted(small_cfg.era5.pressure_levels_hpa, reverse=True)
    assert ds.pressure_level.attrs["units"] == "hPa"
    assert np.all(np.diff(ds.latitude.values) < 0) and np.all(np.diff(ds.longitude.values) > 0)
    assert ds.latitude.values[[0, -1]].tolist() == [35.0, 31.0]
    assert ds.longitude.values[[0, -1]].tolist() == [-112.0, -106.0]
    assert pd.DatetimeIndex(ds.valid_time.values).equals(month_times("2023-07", small_cfg.soundings.hours_utc))
    assert not list(tmp_path.glob(".*.tmp"))  # written atomically, no temporary left


def test_era5_byte_identical_and_seed_dependent(small_cfg, tmp_path):
    paths = [tmp_path / f"{i}.nc" for i in range(3)]
    offline.write_era5_month(small_cfg, "2023-01", paths[0])
    offline.write_era5_month(small_cfg, "2023-01", paths[1])
    offline.write_era5_month(small_cfg.with_("seed", small_cfg.seed + 1), "2023-01", paths[2])
    assert paths[0].read_bytes() == paths[1].read_bytes()
    assert paths[0].read_bytes() != paths[2].read_bytes()


def test_era5_read_by_canonical_reader(small_cfg, tmp_path):
    from hab.sources.era5 import open_canonical

    path = tmp_path / "2023-10.nc"
    offline.write_era5_month(small_cfg, "2023-10", path)
    ds = open_canonical(path, levels_hpa=small_cfg.era5.pressure_levels_hpa)
    assert ds.u.dims == ("time", "level", "latitude", "longitude")
    assert np.all(np.isfinite(ds.u.values)) and np.all(np.isfinite(ds.z.values))


@pytest.mark.parametrize("month", MONTHS)
def test_era5_geopotential_heights(small_cfg, month):
    ds = offline.era5_dataset(small_cfg, month)
    h = (ds.z / G0).mean(("valid_time", "latitude", "longitude"))
    assert 20000 < float(h.sel(pressure_level=50)) < 21000
    assert 16000 < float(h.sel(pressure_level=100)) < 17000
    assert 13500 < float(h.sel(pressure_level=150)) < 14500
    spread = (ds.z / G0).sel(pressure_level=50).std("latitude").mean()
    assert 1 < float(spread) < 200  # the jet's slope over a few degrees of latitude: metres to tens of metres


def test_era5_is_smoother_than_truth_but_close(cfg):
    truth, era = offline.nature_run(cfg, "2023-04"), offline.era5_view(cfg, "2023-04")
    rng = np.random.default_rng(2)
    n = 300
    lat, lon, t = rng.uniform(30, 45, (n, 1)), rng.uniform(-125, -100, (n, 1)), rng.uniform(0, 28 * 86400, (n, 1))
    zeta = np.arange(15000.0, 25001.0, 250.0)[None, :]
    a, b = truth.state(zeta, lat, lon, t), era.state(zeta, lat, lon, t)
    rms = np.sqrt(np.mean((a.u - b.u) ** 2 + (a.v - b.v) ** 2))
    assert 0.7 < rms < 7.0, rms  # the analysis error fitted to SLC's 2023 ERA5-radiosonde differences: 3.5 m/s a component
    assert np.corrcoef(a.u.ravel(), b.u.ravel())[0, 1] > 0.8
    curvature = lambda x: np.mean(np.diff(x, 2, axis=1) ** 2)  # noqa: E731
    assert curvature(b.u) + curvature(b.v) < 0.5 * (curvature(a.u) + curvature(a.v))


# --- soundings ----------------------------------------------------------------------------------
def _read(text: str) -> pd.DataFrame:
    return pd.read_csv(io.StringIO(text), skipinitialspace=True, keep_default_na=False, na_values=[""])


def test_sounding_text_deterministic_and_seed_dependent(cfg):
    st, t = cfg.station("TUS"), pd.Timestamp("2023-07-15 12:00")
    a = offline.sounding_csv_text(cfg, st, t)
    assert a is not None and a == offline.sounding_csv_text(cfg, st, t)
    assert a != offline.sounding_csv_text(cfg.with_("seed", cfg.seed + 1), st, t)
    assert a != offline.sounding_csv_text(cfg, st, t + pd.Timedelta(hours=12))


def test_sounding_text_has_the_service_format(cfg, fixtures_dir):
    fixture = (fixtures_dir / "uwyo-csv" / "extracted" / "wyoming_sounding_heights.csv").read_text()
    text = offline.sounding_csv_text(cfg, cfg.station("ABQ"), pd.Timestamp("2023-01-03 00:00"))
    assert text is not None and text.endswith("\n")
    assert text.splitlines()[0] == fixture.splitlines()[0] == offline.UWYO_CSV_HEADER
    for col in range(13):
        ours = {len(line.split(",")[col]) for line in text.splitlines()[1:]}
        theirs = {len(line.split(",")[col]) for line in fixture.splitlines()[1:]}
        if col in (1, 2):  # lat/lon: plain %.4f, width depends on the value
            assert all(w in (7, 8, 9) for w in ours)
        else:
            assert ours <= theirs, (col, ours, theirs)
    df = _read(text)
    assert list(df.columns) == offline.UWYO_CSV_HEADER.split(",")
    launch = pd.to_datetime(df["time"].iloc[0])
    assert pd.Timedelta(minutes=-90) <= launch - pd.Timestamp("2023-01-03 00:00") <= pd.Timedelta(minutes=-35)
    assert df["latitude"].iloc[0] == 35.04 and df["longitude"].iloc[0] == -106.62


def test_sounding_columns_are_consistent(cfg):
    df = _read(offline.sounding_csv_text(cfg, cfg.station("SLC"), pd.Timestamp("2023-04-20 12:00")))
    z, p = df["geopotential height_m"].to_numpy(float), df["pressure_hPa"].to_numpy(float)
    t_k = df["temperature_C"].to_numpy(float) + 273.15
    assert z[0] == cfg.station("SLC").elevation_m
    assert np.all(np.diff(z) > 0) and np.all(np.diff(p) <= 0)
    assert np.all(df["dew point temperature_C"] <= df["temperature_C"])
    # hypsometric: the thickness from the surface to each level is (R/g) * integral of T d(-ln p)
    lnp = np.log(p)
    thickness = -R_DRY / G0 * np.concatenate([[0.0], np.cumsum(0.5 * (t_k[1:] + t_k[:-1]) * np.diff(lnp))])
    far = (z - z[0]) > 2000
    np.testing.assert_allclose(thickness[far], (z - z[0])[far], rtol=0.01)
    ok = df["wind speed_m/s"].notna()
    assert ok.iloc[:-1].all() and (df["wind speed_m/s"][ok] < 90).all()
    assert df["wind direction_degree"][ok].between(0, 359).all()


def test_sounding_level_spacing_like_real_soundings(cfg):
    spacing, counts = [], []
    for day in range(1, 11):
        text = offline.sounding_csv_text(cfg, cfg.station("TUS"), pd.Timestamp(f"2023-10-{day:02d} 12:00"))
        if text is None:
            continue
        z = _read(text)["geopotential height_m"].to_numpy(float)
        band = z[(z > 15000) & (z < 25000)]
        if band.size > 1 and z[-1] > 25000:
            spacing.extend(np.diff(band))
            counts.append(band.size)
    assert 100 < np.median(spacing) < 400
    assert 20 < np.median(counts) < 80


def test_burst_heights_and_missing_ascents_at_configured_rates(cfg):
    times = month_times("2023-01", cfg.soundings.hours_utc)
    tops, missing = [], {}
    for sid in ("TUS", "ABQ", "OAK", "BOI", "VBG"):
        texts = [offline.sounding_csv_text(cfg, cfg.station(sid), t) for t in times]
        missing[sid] = sum(x is None for x in texts)
        tops += [int(x.splitlines()[-1].split(",")[4]) for x in texts if x is not None]
    n_default = 4 * len(times)
    rate = sum(missing[s] for s in ("TUS", "ABQ", "OAK", "BOI")) / n_default
    assert abs(rate - cfg.offline.missing_ascent_fraction) < 4 * np.sqrt(0.04 * 0.96 / n_default)
    vbg = missing["VBG"] / len(times)
    assert abs(vbg - cfg.offline.station_missing_fraction["VBG"]) < 0.2
    tops = np.array(tops)
    assert abs(tops.mean() - cfg.offline.burst_height_mean_m) < 800
    assert abs(tops.std() - cfg.offline.burst_height_sd_m) < 800
    assert 0.03 < np.mean(tops < 25000) < 0.3


def test_sounding_parsed_by_the_download_parser(cfg):
    from hab.sources.uwyo import parse_csv_text

    st = cfg.station("FGZ")
    t, text = next((t, x) for t in month_times("2023-07", (0, 12))
                   if (x := offline.sounding_csv_text(cfg, st, t)) is not None)
    df = parse_csv_text(text, st, t)
    assert len(df) == len(text.splitlines()) - 1
    assert (df["time"] == t).all()
    assert df["height_m"].is_monotonic_increasing
    upper = df[(df["height_m"] > 22000) & df["u_ms"].notna()]
    assert upper["u_ms"].mean() < 0  # July easterlies above 20 km
