"""The Forecast Score: hand-computed columns, bins, invariances, windows, sampling and tables."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from hab.core.geo import haversine_km
from hab.score.algorithm import column_scores, direction_bins, direction_toward_deg, window_scores
from hab.score.tables import (
    mean_table,
    read_scores,
    run_score_month,
    run_tables,
    sample_windows,
    score_month,
    write_scores,
    zero_table,
)
from hab.winds.cube import write_cube


def winds(directions_deg, speed_ms=10.0):
    """(u, v) of winds blowing toward `directions_deg` (NaN direction -> NaN wind)."""
    d = np.radians(np.asarray(directions_deg, dtype=float))
    s = np.broadcast_to(np.asarray(speed_ms, dtype=float), d.shape)
    return s * np.sin(d), s * np.cos(d)


def brute_column(u, v, n_bins=8, min_speed_ms=0.0) -> float:
    """T_opposing / L of one column, level by level in plain Python (the reference)."""
    width = 360.0 / n_bins
    bins = []
    for ui, vi in zip(u, v):
        if not (math.isfinite(ui) and math.isfinite(vi)) or math.hypot(ui, vi) < min_speed_ms:
            bins.append(None)
            continue
        d = math.degrees(math.atan2(ui, vi)) % 360.0
        bins.append(int((d + width / 2) // width) % n_bins)
    occupied = {b for b in bins if b is not None}
    if all(not (math.isfinite(a) and math.isfinite(b)) for a, b in zip(u, v)):
        return float("nan")
    return sum(1 for b in bins if b is not None and (b + n_bins // 2) % n_bins in occupied) / len(u)


# ---- one column -----------------------------------------------------------------------------


def test_all_winds_one_way_score_zero():
    assert column_scores(*winds([10, 15, 20, 5, 0, 12, 18])) == 0.0


def test_one_opposing_pair_among_seven_levels():
    assert column_scores(*winds([0, 180, 45, 50, 60, 70, 80])) == pytest.approx(2 / 7)


def test_three_levels_in_one_bin_and_one_opposite():
    # three toward E (one bin), one toward W, three others without an opposite
    assert column_scores(*winds([90, 80, 100, 270, 0, 10, 20])) == pytest.approx(4 / 7)


def test_bin_edges_exact_angles():
    d = [22.5, 22.499999, -22.5, -22.500001, 337.5, 337.499999, 360.0, 359.99, 382.5, 67.5, 0.0]
    assert direction_bins(d, 8).tolist() == [1, 0, 0, 7, 0, 7, 0, 0, 1, 2, 0]
    assert direction_bins([np.nan], 8).tolist() == [-1]
    assert direction_bins([44.9, 45.0, 134.9, 135.0], 4).tolist() == [0, 1, 1, 2]


def test_bin_edges_from_winds():
    # NE starts at 22.5 deg: 22.5 opposes 202.5 (SW) ...
    assert column_scores(*winds([22.5, 202.5])) == 1.0
    # ... but 22.4 is north, whose opposite (south) ends below 202.5
    assert column_scores(*winds([22.4, 202.5])) == 0.0
    assert direction_toward_deg(*winds([22.5, 337.5, 360.0])).tolist() == [22.5, 337.5, 0.0]


def test_wrap_at_360():
    # 350 and 10 deg are both north: they oppose south (157.5 .. 202.5), not each other
    assert column_scores(*winds([350, 10, 170])) == 1.0
    assert column_scores(*winds([350, 200])) == 1.0
    assert column_scores(*winds([350, 10, 155])) == 0.0
    assert column_scores(*winds([-10, 170])) == 1.0


def random_columns(rng, shape, n_levels):
    """Directions kept 2.5 deg or more away from bin edges, random speeds 1-40 m/s."""
    centre = rng.integers(0, 8, size=(*shape, n_levels)) * 45.0
    d = centre + rng.uniform(-20.0, 20.0, size=centre.shape)
    return d, rng.uniform(1.0, 40.0, size=d.shape)


def test_invariant_under_rotation_by_multiples_of_45_deg():
    rng = np.random.default_rng(1)
    d, s = random_columns(rng, (500,), 7)
    ref = column_scores(*winds(d, s))
    assert 0.0 < ref.mean() < 1.0 and len(np.unique(ref)) > 3
    for k in range(1, 9):
        np.testing.assert_array_equal(column_scores(*winds(d + 45.0 * k, s)), ref)
    np.testing.assert_array_equal(column_scores(*winds(d - 135.0, s)), ref)


def test_invariant_under_scaling_speeds():
    rng = np.random.default_rng(2)
    d, s = random_columns(rng, (500,), 10)
    ref = column_scores(*winds(d, s))
    for factor in (1e-3, 0.5, 7.0, 1e4):
        np.testing.assert_array_equal(column_scores(*winds(d, s * factor)), ref)


def test_matches_level_by_level_reference():
    rng = np.random.default_rng(3)
    u, v = rng.normal(size=(2, 300, 9)) * 10
    u[rng.random(u.shape) < 0.1] = np.nan
    for n_bins, min_speed in ((8, 0.0), (8, 6.0), (4, 0.0), (16, 2.0)):
        got = column_scores(u, v, n_bins, min_speed)
        want = [brute_column(a, b, n_bins, min_speed) for a, b in zip(u, v)]
        np.testing.assert_allclose(got, want)


def test_missing_levels_count_for_nothing_but_stay_in_the_denominator():
    u, v = winds([0, 180, np.nan, np.nan, 45, np.nan, 90])
    assert column_scores(u, v) == pytest.approx(2 / 7)
    # a level missing only v does not count, nor does it make its opposite count
    u, v = winds([0, 180, 90])
    v[1] = np.nan
    assert column_scores(u, v) == 0.0
    # a column without any data has no score
    assert np.isnan(column_scores(*winds([np.nan] * 4)))
    # shape: (..., L) -> (...)
    assert column_scores(*winds(np.zeros((3, 5, 7)))).shape == (3, 5)


def test_min_speed():
    u, v = winds([0, 180, 45], [10.0, 0.5, 10.0])
    assert column_scores(u, v) == pytest.approx(2 / 3)
    assert column_scores(u, v, min_speed_ms=1.0) == 0.0
    assert column_scores(u, v, min_speed_ms=0.5) == pytest.approx(2 / 3)
    assert column_scores(*winds([0, 180, 45], 0.2), min_speed_ms=1.0) == 0.0


def test_bad_input():
    with pytest.raises(ValueError, match="n_bins"):
        column_scores(*winds([0, 180]), n_bins=7)
    with pytest.raises(ValueError, match="shapes"):
        column_scores(np.zeros(3), np.zeros(4))


# ---- windows of a cube ----------------------------------------------------------------------


def make_cube(rng, vertical="altitude", n_levels=6, n_times=20, step_h=3.0, nan_fraction=0.05):
    """A small cube in the documented layout, random winds (some missing), 0.25 deg grid."""
    times = pd.Timestamp("2023-07-01") + pd.to_timedelta(np.arange(n_times) * step_h, "h")
    real = pd.Timestamp("2023-07-01") + pd.to_timedelta(np.arange(n_times) * 12.0, "h")
    lat = np.arange(30.0, 33.01, 0.25)
    lon = np.arange(-112.0, -108.99, 0.25)
    shape = (n_times, n_levels, lat.size, lon.size)
    u = rng.normal(size=shape).astype("float32") * 10
    v = rng.normal(size=shape).astype("float32") * 10
    u[rng.random(shape) < nan_fraction] = np.nan
    dims = ("time", vertical, "latitude", "longitude")
    data = {"u": (dims, u, {"units": "m s-1"}), "v": (dims, v, {"units": "m s-1"})}
    if vertical == "altitude":
        vert = (vertical, np.arange(n_levels) * 250.0 + 15000.0, {"units": "m"})
    else:
        vert = (vertical, np.linspace(150.0, 20.0, n_levels), {"units": "hPa"})
        alt = np.broadcast_to(np.linspace(14000.0, 26000.0, n_levels)[None, :, None, None], shape)
        data["altitude"] = (dims, alt.astype("float32"), {"units": "m"})
    attrs = {"source": "offline", "stations_used": "{}", "filled_from_previous": "[]", "timewarp_hours": step_h,
             "config_hash": "test"}
    return xr.Dataset(
        data,
        coords={
            "time": times,
            "real_time": ("time", real),
            vertical: vert,
            "latitude": ("latitude", lat, {"units": "degrees_north"}),
            "longitude": ("longitude", lon, {"units": "degrees_east"}),
        },
        attrs=attrs,
    )


def brute_window(ds, lat, lon, start, hours, n_bins=8, min_speed=0.0):
    i = int(np.argmin(np.abs(ds.latitude.values - lat)))
    j = int(np.argmin(np.abs(ds.longitude.values - lon)))
    end = start + np.timedelta64(int(hours * 3600), "s")
    scores = []
    for k, t in enumerate(ds.time.values):
        if start <= t <= end:
            col_u = ds.u.values[k, :, i, j].astype(float)
            col_v = ds.v.values[k, :, i, j].astype(float)
            s = brute_column(col_u, col_v, n_bins, min_speed)
            if not math.isnan(s):
                scores.append(s)
    return sum(scores) / len(scores)


def test_window_scores_match_brute_force_loop(cfg):
    rng = np.random.default_rng(4)
    ds = make_cube(rng)
    n = 60
    lat = rng.uniform(29.9, 33.1, n)
    lon = rng.uniform(-112.1, -108.9, n)
    t0 = ds.time.values[0]
    start = t0 + (rng.uniform(0, 30, n) * 3600).astype("timedelta64[s]")
    # windows starting and ending exactly on snapshots (both ends are included)
    start[:5] = ds.time.values[[0, 3, 5, 7, 10]]
    got = window_scores(ds, lat, lon, start, 20.0, cfg.score)
    want = [brute_window(ds, a, b, s, 20.0) for a, b, s in zip(lat, lon, start)]
    np.testing.assert_allclose(got, want, rtol=1e-12)
    # same with the forecast layout, another window and a minimum speed
    ds = make_cube(rng, vertical="level", n_levels=7)
    score_cfg = cfg.score.with_("min_speed_ms", 8.0)
    got = window_scores(ds, lat, lon, start, 7.0, score_cfg)
    want = [brute_window(ds, a, b, s, 7.0, min_speed=8.0) for a, b, s in zip(lat, lon, start)]
    np.testing.assert_allclose(got, want, rtol=1e-12)


def test_window_includes_both_ends(cfg):
    rng = np.random.default_rng(5)
    ds = make_cube(rng, nan_fraction=0.0)
    one = window_scores(ds, 31.0, -110.0, ds.time.values[2], 0.0, cfg.score)
    direct = column_scores(ds.u.values[2, :, 4, 8], ds.v.values[2, :, 4, 8])
    assert one[0] == direct
    three = window_scores(ds, 31.0, -110.0, ds.time.values[2], 6.0, cfg.score)
    cols = column_scores(ds.u.values[2:5, :, 4, 8], ds.v.values[2:5, :, 4, 8])
    assert three[0] == pytest.approx(cols.mean())


def test_window_scores_reject_windows_outside_the_cube(cfg):
    ds = make_cube(np.random.default_rng(6))
    t = ds.time.values
    with pytest.raises(ValueError, match="time axis"):
        window_scores(ds, 31.0, -110.0, t[-3], 20.0, cfg.score)
    with pytest.raises(ValueError, match="time axis"):
        window_scores(ds, 31.0, -110.0, t[0] - np.timedelta64(1, "h"), 2.0, cfg.score)
    with pytest.raises(ValueError, match="no snapshot"):
        window_scores(ds, 31.0, -110.0, t[0] + np.timedelta64(1, "h"), 1.0, cfg.score)
    with pytest.raises(ValueError, match="latitude"):
        window_scores(ds, 35.0, -110.0, t[0], 3.0, cfg.score)
    with pytest.raises(ValueError, match="longitude"):
        window_scores(ds, 31.0, -100.0, t[0], 3.0, cfg.score)


# ---- sampling -------------------------------------------------------------------------------


def region_cfg(cfg, **score):
    return cfg.with_({"region": {"lat_min": 30.0, "lat_max": 33.0, "lon_min": -112.0, "lon_max": -109.0},
                      "score": score})


def test_samples_stay_inside_region_edges_and_time(cfg):
    ds = make_cube(np.random.default_rng(7))
    c = region_cfg(cfg, edge_km=75.0, window_hours=20.0)
    df = sample_windows(ds, 3000, c, np.random.default_rng(8))
    assert list(df.columns) == ["lat", "lon", "start_time"] and len(df) == 3000
    r = c.region
    # brute force: distance to many points along each edge of the region
    edge = np.linspace(0.0, 1.0, 601)
    edge_lat = np.concatenate([r.lat_min + 0 * edge, r.lat_max + 0 * edge, r.lat_min + 3 * edge, r.lat_min + 3 * edge])
    edge_lon = np.concatenate([r.lon_min + 3 * edge, r.lon_min + 3 * edge, r.lon_min + 0 * edge, r.lon_max + 0 * edge])
    d = haversine_km(df.lat.values[:, None], df.lon.values[:, None], edge_lat[None], edge_lon[None]).min(axis=1)
    assert d.min() >= 75.0 - 0.01
    assert d.min() < 78.0  # the samples do reach close to the margin
    t = ds.time.values
    assert (df.start_time.values >= t[0]).all()
    assert (df.start_time.values + np.timedelta64(20, "h") <= t[-1]).all()
    span = (t[-1] - t[0] - np.timedelta64(20, "h")) / np.timedelta64(1, "h")
    hours = (df.start_time.values - t[0]) / np.timedelta64(1, "h")
    assert hours.max() > 0.95 * span and hours.min() < 0.05 * span
    # every sample is a valid window of the cube
    assert np.isfinite(window_scores(ds, df.lat, df.lon, df.start_time.values, 20.0, c.score)).all()


def test_sampling_is_reproducible_and_region_is_clipped_to_the_grid(cfg):
    ds = make_cube(np.random.default_rng(9))
    a = sample_windows(ds, 200, cfg, np.random.default_rng(10))
    b = sample_windows(ds, 200, cfg, np.random.default_rng(10))
    pd.testing.assert_frame_equal(a, b)
    # the default region is larger than the grid: samples keep inside the grid too
    assert a.lat.between(30.0, 33.0).all() and a.lon.between(-112.0, -109.0).all()


def test_sampling_errors(cfg):
    ds = make_cube(np.random.default_rng(11), n_times=5)
    with pytest.raises(ValueError, match="shorter than a window"):
        sample_windows(ds, 10, region_cfg(cfg, window_hours=20.0), np.random.default_rng(0))
    with pytest.raises(ValueError, match="too small"):
        sample_windows(ds, 10, region_cfg(cfg, edge_km=200.0, window_hours=1.0), np.random.default_rng(0))


# ---- a month, tables and files ---------------------------------------------------------------


def test_score_month_scores_both_cubes_at_the_same_windows(cfg):
    rng = np.random.default_rng(12)
    forecast = make_cube(rng, vertical="level", n_levels=7)
    synthetic = make_cube(rng, vertical="altitude", n_levels=20)
    c = region_cfg(cfg, samples=300)
    df = score_month(forecast, synthetic, c, np.random.default_rng(13))
    assert list(df.columns) == ["lat", "lon", "start_time", "fs_forecast", "fs_synthetic"]
    assert len(df) == 300
    args = (df.lat, df.lon, df.start_time.values, 20.0, c.score)
    np.testing.assert_array_equal(df.fs_forecast, window_scores(forecast, *args))
    np.testing.assert_array_equal(df.fs_synthetic, window_scores(synthetic, *args))
    shifted = synthetic.assign_coords(time=synthetic.time + np.timedelta64(1, "h"))
    with pytest.raises(ValueError, match="different time axes"):
        score_month(forecast, shifted, c, np.random.default_rng(13))


def test_tables():
    scores = {
        "2023-01": pd.DataFrame(
            {"fs_forecast": [0.0, 0.0, 0.2, 0.4, 0.6], "fs_synthetic": [0.0, 0.5, 0.0, 0.6, 1.0]}
        ),
        "2023-07": pd.DataFrame({"fs_forecast": [0.5, 0.5], "fs_synthetic": [0.75, 0.25]}),
    }
    zero = zero_table(scores)
    assert zero.month.tolist() == ["2023-01", "2023-07"]
    np.testing.assert_allclose(zero.forecast_zero_pct, [40.0, 0.0])
    np.testing.assert_allclose(zero.synthetic_zero_pct, [40.0, 0.0])
    mean = mean_table(scores).set_index("month")
    jan = mean.loc["2023-01"]
    assert jan.forecast_n == 3 and jan.forecast_mean == pytest.approx(0.4)
    assert jan.forecast_sd == pytest.approx(0.2)
    assert jan.synthetic_n == 3 and jan.synthetic_mean == pytest.approx(0.7)
    # the difference is synthetic - forecast over the samples where both are above 0
    assert jan.difference_n == 2 and jan.difference_mean == pytest.approx((0.2 + 0.4) / 2)
    assert jan.difference_sd == pytest.approx(np.std([0.2, 0.4], ddof=1))
    assert jan.difference_of_means == pytest.approx(0.3)
    assert mean.loc["2023-07"].difference_mean == pytest.approx(0.0)


def test_files_round_trip_and_stage(cfg, tmp_path):
    rng = np.random.default_rng(14)
    forecast = make_cube(rng, vertical="level", n_levels=7, nan_fraction=0.0)
    synthetic = make_cube(rng, vertical="altitude", n_levels=12, nan_fraction=0.0)
    write_cube(forecast, tmp_path / "f.zarr")
    write_cube(synthetic, tmp_path / "s.zarr")
    c = region_cfg(cfg, samples=150)
    out = tmp_path / "score" / "2023-07.csv"
    df = run_score_month(tmp_path / "f.zarr", tmp_path / "s.zarr", out, c, "2023-07")
    back = read_scores(out)
    assert list(back.columns) == ["lat", "lon", "start_time", "fs_forecast", "fs_synthetic"]
    np.testing.assert_array_equal(back.start_time.values, df.start_time.values)
    np.testing.assert_allclose(back.fs_forecast, df.fs_forecast, atol=1e-6)
    # same seed and month -> same samples
    again = run_score_month(tmp_path / "f.zarr", tmp_path / "s.zarr", tmp_path / "again.csv", c, "2023-07")
    pd.testing.assert_frame_equal(df, again)
    run_tables({"2023-07": out}, tmp_path / "zero.csv", tmp_path / "mean.csv")
    assert pd.read_csv(tmp_path / "zero.csv").samples.tolist() == [150]
    assert pd.read_csv(tmp_path / "mean.csv").month.tolist() == ["2023-07"]
    with pytest.raises(FileNotFoundError):
        run_score_month(tmp_path / "nope.zarr", tmp_path / "s.zarr", out, c, "2023-07")
    with pytest.raises(ValueError, match="lacks columns"):
        write_scores(df.drop(columns="fs_synthetic"), tmp_path / "bad.csv")
    assert not (tmp_path / "bad.csv").exists()


def test_filtered_histogram_and_figure(tmp_path):
    from hab.report.plots.score import filtered_histogram, plot_distributions

    pct, edges = filtered_histogram([0.0, 0.0, 0.02, 0.5, 1.0, np.nan], n_bins=10)
    assert edges[0] == 0.0 and edges[-1] == 1.0 and len(pct) == 10
    assert pct.sum() == pytest.approx(100.0)
    np.testing.assert_allclose(pct[[0, 5, 9]], [100 / 3] * 3)  # 1.0 lies in the last (closed) bin
    assert filtered_histogram([0.0, 0.0])[0].sum() == 0.0
    rng = np.random.default_rng(15)
    scores = {
        m: pd.DataFrame({"fs_forecast": rng.choice([0, 2 / 7, 4 / 7], 50), "fs_synthetic": rng.random(50)})
        for m in ("2023-01", "2023-07")
    }
    scores["2023-10"] = pd.DataFrame({"fs_forecast": np.zeros(20), "fs_synthetic": np.zeros(20)})
    plot_distributions(scores, tmp_path / "fig.png")
    assert (tmp_path / "fig.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def _column_cube(step_h: float, columns: list[tuple[list[float], list[float]]]):
    """A 7-level forecast-layout cube whose every grid column at snapshot k is `columns[k]` (u, v)."""
    n = len(columns)
    times = pd.Timestamp("2023-07-01") + pd.to_timedelta(np.arange(n) * step_h, "h")
    lat, lon = np.array([30.0, 30.25]), np.array([-110.0, -109.75])
    u = np.empty((n, 7, 2, 2), "float32")
    v = np.empty_like(u)
    for k, (cu, cv) in enumerate(columns):
        u[k] = np.asarray(cu, "float32")[:, None, None]
        v[k] = np.asarray(cv, "float32")[:, None, None]
    dims = ("time", "level", "latitude", "longitude")
    return xr.Dataset({"u": (dims, u), "v": (dims, v)},
                      coords={"time": times, "level": np.linspace(150.0, 20.0, 7), "latitude": lat, "longitude": lon})


def test_four_lookups_differ_from_every_snapshot(cfg):
    from hab.score.algorithm import episode_scores, lookup_scores

    east = ([5.0] * 7, [0.0] * 7)                      # all one way: score 0
    pair = ([5.0, -5.0] + [5.0] * 5, [0.0] * 7)         # one level opposing the six others: all 7 count
    # 3 h snapshots, as the cubes' warped time: 0 h pair, then 3..18 h all east, 21 h pair
    ds = _column_cube(3.0, [pair, east, east, east, east, east, east, pair, east])
    start = ds.time.values[0]
    every = episode_scores(ds, 30.0, -110.0, start, 20.0, cfg.score)
    # every snapshot at 0, 3, ..., 18 h (the one in effect at the end, 18 h): 1 of 7 scores 1
    assert every[0] == pytest.approx(1 / 7)
    authors = cfg.score.with_("lookup_hours", (0.0, 6.0, 12.0, 18.0))
    four = episode_scores(ds, 30.0, -110.0, start, 20.0, authors)
    # lookups at 0, 6, 12, 18 h: one of four finds 7 opposing levels -> 7 / (7 x 4)
    assert four[0] == pytest.approx(7 / 28)
    assert four[0] != pytest.approx(every[0])
    # a lookup between snapshots takes the one in effect (here 19.5 h -> 18 h, 22 h -> 21 h)
    assert lookup_scores(ds, 30.0, -110.0, start, [19.5], cfg.score)[0] == 0.0
    assert lookup_scores(ds, 30.0, -110.0, start, [22.0], cfg.score)[0] == pytest.approx(1.0)
    # an episode starting between snapshots is scored from the snapshot in effect at its start
    late = episode_scores(ds, 30.0, -110.0, start + np.timedelta64(90, "m"), 1.0, cfg.score)
    assert late[0] == pytest.approx(1.0)


def test_table4_filter_on_the_forecast_score():
    df = pd.DataFrame({"fs_forecast": [0.0, 0.2, 0.4, 0.0], "fs_synthetic": [0.5, 0.3, 0.7, 0.0]})
    each = mean_table({"m": df}, "each").iloc[0]
    fc = mean_table({"m": df}, "forecast").iloc[0]
    assert each["synthetic_n"] == 3 and each["synthetic_mean"] == pytest.approx(0.5)
    assert fc["synthetic_n"] == 2 and fc["synthetic_mean"] == pytest.approx(0.5)
    assert fc["difference_mean"] == pytest.approx(0.2)
    with pytest.raises(ValueError, match="unknown table filter"):
        mean_table({"m": df}, "both")


# ---- the nearest grid point, bad columns, 64 bins, empty lookups ----------------------------


def test_nearest_index_on_ascending_and_descending_axes():
    from hab.score.algorithm import nearest_index

    up = [30.0, 30.25, 30.5, 30.75]
    assert nearest_index(up, [30.0, 30.1, 30.13, 30.74, 30.8, 29.9], "latitude").tolist() == [0, 0, 1, 3, 3, 0]
    # ERA5's latitudes descend: indices are into the axis as given
    down = up[::-1]
    assert nearest_index(down, [30.0, 30.1, 30.13, 30.74, 30.8, 29.9], "latitude").tolist() == [3, 3, 2, 0, 0, 3]
    assert nearest_index([31.0, 30.0], [30.9, 30.2, 29.6], "latitude").tolist() == [0, 1, 1]  # two points, descending
    assert nearest_index([30.0, 31.0], [30.9, 30.2], "latitude").tolist() == [1, 0]
    assert nearest_index([30.0], [30.0], "latitude").tolist() == [0]
    with pytest.raises(ValueError, match=r"2 latitude value\(s\) outside the grid \[30.0, 30.75\], e.g. 31.0"):
        nearest_index(down, [31.0, 30.2, 29.0], "latitude")


def test_a_column_needs_a_level_axis():
    with pytest.raises(ValueError, match="at least one level"):
        column_scores(1.0, 2.0)
    with pytest.raises(ValueError, match="at least one level"):
        column_scores(np.zeros((3, 0)), np.zeros((3, 0)))


def test_sixty_four_bins_match_the_level_by_level_reference():
    rng = np.random.default_rng(16)
    u, v = rng.normal(size=(2, 200, 9)) * 10
    got = column_scores(u, v, 64)
    np.testing.assert_allclose(got, [brute_column(a, b, 64) for a, b in zip(u, v)])
    assert got.max() > 0.0  # some columns do hold opposing pairs at 5.6 deg bins
    # 64 bins: 0 deg opposes 180 deg, not 185.625 deg
    assert column_scores(*winds([0.0, 180.0]), 64) == 1.0 and column_scores(*winds([0.0, 186.0]), 64) == 0.0


def test_a_window_error_names_the_first_window_outside(cfg):
    ds = make_cube(np.random.default_rng(6))
    t = ds.time.values
    starts = np.array([t[-2], t[0], t[-1]])
    with pytest.raises(ValueError, match=rf"2 window\(s\) of 20.0 h .* e.g. one starting {t[-2]}"):
        window_scores(ds, 31.0, -110.0, starts, 20.0, cfg.score)


def test_lookups_without_any_data_have_no_score(cfg):
    from hab.score.algorithm import lookup_scores

    gone = ([np.nan] * 7, [np.nan] * 7)
    pair = ([5.0, -5.0] + [5.0] * 5, [0.0] * 7)
    ds = _column_cube(3.0, [gone, gone, pair, gone])
    start = ds.time.values[0]
    both = lookup_scores(ds, [30.0, 30.0], [-110.0, -110.0], [start, start + np.timedelta64(6, "h")], [0.0, 3.0],
                         cfg.score)
    # the first episode's lookups (0 h, 3 h) find no data; the second's (6 h, 9 h) one column of 7 counting
    assert np.isnan(both[0]) and both[1] == pytest.approx(1.0)
