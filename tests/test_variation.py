"""ERA5 versus synthetic differences (hab.winds.variation)."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from hab.winds.synthetic import cube_coords
from hab.winds.variation import (
    TABLE_COLUMNS,
    angular_difference_deg,
    interp_altitude,
    month_variation,
    snapshot_index,
)


@pytest.mark.parametrize(
    ("a", "b", "expected"),
    [
        ((1.0, 0.0), (2.0, 0.0), 0.0),
        ((1.0, 0.0), (0.0, 1.0), 90.0),
        ((1.0, 0.0), (0.0, -3.0), 90.0),
        ((1.0, 0.0), (-1.0, 0.0), 180.0),
        ((1.0, 0.0), (-1.0, -1e-9), 180.0),  # just past 180 deg of bearing: wraps to < 180
        ((np.cos(np.radians(179.0)), np.sin(np.radians(179.0))),
         (np.cos(np.radians(-179.0)), np.sin(np.radians(-179.0))), 2.0),  # across the +/-180 seam
        ((0.0, 5.0), (5.0, 5.0), 45.0),
        ((-3.0, -3.0), (3.0, 3.0), 180.0),
    ],
)
def test_angular_difference_hand_cases(a, b, expected):
    assert float(angular_difference_deg(*a, *b)) == pytest.approx(expected, abs=1e-6)


def test_angular_difference_is_symmetric_and_bounded():
    rng = np.random.default_rng(0)
    u1, v1, u2, v2 = rng.normal(size=(4, 1000)) * 10
    d = angular_difference_deg(u1, v1, u2, v2)
    np.testing.assert_allclose(d, angular_difference_deg(u2, v2, u1, v1))
    assert d.min() >= 0.0 and d.max() <= 180.0
    bearing = lambda u, v: np.degrees(np.arctan2(u, v))  # noqa: E731
    naive = np.abs((bearing(u1, v1) - bearing(u2, v2) + 180.0) % 360.0 - 180.0)
    np.testing.assert_allclose(d, naive, atol=1e-9)


def test_interp_altitude_linear_and_outside_mask():
    alt = np.array([15000.0, 15250.0, 15500.0])
    field = np.broadcast_to((alt / 1000.0)[None, :, None, None], (2, 3, 2, 2)).copy()
    target = np.array([15000.0, 15100.0, 15500.0, 14000.0, 16000.0])[None, :, None, None] * np.ones((2, 1, 2, 2))
    values, inside = interp_altitude(field, alt, target)
    np.testing.assert_allclose(values[:, :3], (target[:, :3] / 1000.0))
    assert inside[:, :3].all() and not inside[:, 3:].any()
    np.testing.assert_allclose(values[:, 3], 15.0)  # clamped, but masked out
    np.testing.assert_allclose(values[:, 4], 15.5)


def cubes(syn_uv, fc_uv, fc_alt):
    """A synthetic (2 times, 5 altitudes 15..16 km) and a forecast cube (2 levels) on a 2 x 3 grid."""
    real = pd.date_range("2023-01-17", periods=2, freq="12h")
    lat, lon = np.array([30.0, 30.25]), np.array([-110.0, -109.75, -109.5])
    attrs = {"source": "offline", "stations_used": json.dumps({}), "filled_from_previous": "[]",
             "timewarp_hours": 3.0, "config_hash": "x"}
    alt = 15000.0 + 250.0 * np.arange(5)
    shape = (2, 5, 2, 3)
    dims_s = ("time", "altitude", "latitude", "longitude")
    syn = xr.Dataset(
        {"u": (dims_s, np.full(shape, syn_uv[0], np.float32), {"units": "m s-1"}),
         "v": (dims_s, np.full(shape, syn_uv[1], np.float32), {"units": "m s-1"})},
        coords=cube_coords(real, 3.0, lat, lon) | {"altitude": ("altitude", alt, {"units": "m"})},
        attrs=attrs,
    )
    dims_f = ("time", "level", "latitude", "longitude")
    fshape = (2, 2, 2, 3)
    fc = xr.Dataset(
        {"u": (dims_f, np.full(fshape, fc_uv[0], np.float32), {"units": "m s-1"}),
         "v": (dims_f, np.full(fshape, fc_uv[1], np.float32), {"units": "m s-1"}),
         "altitude": (dims_f, np.asarray(fc_alt, np.float32), {"units": "m"})},
        coords=cube_coords(real, 3.0, lat, lon) | {"level": ("level", [100.0, 70.0], {"units": "hPa"})},
        attrs=attrs,
    )
    return syn, fc


def test_month_variation_counts_inside_points_and_drops_uncovered_levels():
    alt = np.empty((2, 2, 2, 3))
    alt[:, 0] = 14000.0  # 100 hPa entirely below the synthetic range: no row
    alt[:, 1] = 15500.0
    alt[0, 1, 0, 0] = 17000.0  # one point of 70 hPa above it
    syn, fc = cubes((10.0, 0.0), (0.0, 8.0), alt)
    table = month_variation("2023-01", syn, fc)
    assert list(table.columns) == list(TABLE_COLUMNS)
    assert table["level_hpa"].tolist() == [70.0]
    row = table.iloc[0]
    assert row["n"] == 11 and row["n_outside"] == 1
    assert row["mean_angle_deg"] == pytest.approx(90.0) and row["sd_angle_deg"] == pytest.approx(0.0)
    assert row["mean_speed_diff_ms"] == pytest.approx(2.0)  # synthetic 10 m/s, ERA5 8 m/s
    assert not table.isna().any().any()


def test_month_variation_mean_and_sd_over_points():
    alt = np.full((2, 2, 2, 3), 15500.0)
    syn, fc = cubes((10.0, 0.0), (10.0, 0.0), alt)
    fc["u"].values[1] = 0.0
    fc["v"].values[1] = -10.0  # second time: 90 deg apart, same speed
    table = month_variation("2023-01", syn, fc)
    assert table["mean_angle_deg"].tolist() == pytest.approx([45.0, 45.0])
    assert table["sd_angle_deg"].tolist() == pytest.approx([45.0, 45.0])  # population SD of {0, 90}
    assert table["n"].tolist() == [12, 12]


def test_cubes_on_different_grids_are_an_error():
    syn, fc = cubes((1.0, 0.0), (1.0, 0.0), np.full((2, 2, 2, 3), 15500.0))
    fc = fc.assign_coords(real_time=("time", fc["real_time"].values + np.timedelta64(1, "h")))
    with pytest.raises(ValueError, match="differ in 'real_time'"):
        month_variation("2023-01", syn, fc)


def test_snapshot_index_by_real_time():
    syn, _ = cubes((1.0, 0.0), (1.0, 0.0), np.full((2, 2, 2, 3), 15500.0))
    assert snapshot_index(syn, "2023-01-17T12:00") == 1
    with pytest.raises(ValueError, match="no snapshot at real time 2023-01-18"):
        snapshot_index(syn, "2023-01-18")


def test_figures_are_written_and_report_the_snapshot_stats(tmp_path):
    from hab.report.plots.winds import plot_level_maps, plot_model_variation

    alt = np.full((2, 2, 2, 3), 15500.0)
    syn, fc = cubes((10.0, 0.0), (0.0, 10.0), alt)
    stats = plot_level_maps(syn, fc, "2023-01-17T00:00", 70.0, tmp_path / "maps.png", stride=1)
    assert stats["mean_angle_deg"] == pytest.approx(90.0) and stats["n"] == 6
    assert (tmp_path / "maps.png").read_bytes()[:4] == b"\x89PNG"
    with pytest.raises(ValueError, match="no 50 hPa level"):
        plot_level_maps(syn, fc, "2023-01-17T00:00", 50.0, tmp_path / "none.png")
    plot_model_variation(month_variation("2023-01", syn, fc), tmp_path / "variation.png")
    assert (tmp_path / "variation.png").stat().st_size > 10_000
