"""Nearest-station fields (hab.winds.horizontal) and Gaussian smoothing (hab.winds.smoothing)."""

from __future__ import annotations

import numpy as np
import pytest

from hab.core.config import Region
from hab.core.geo import haversine_km
from hab.winds.horizontal import grid_axes, nearest_fields
from hab.winds.smoothing import sigma_cells, smooth_fields


def test_grid_axes_of_the_default_region(cfg):
    lat, lon = grid_axes(cfg.region, cfg.winds.grid_deg)
    assert lat.size == 61 and lon.size == 101
    assert lat[0] == 30.0 and lat[-1] == 45.0 and lon[0] == -125.0 and lon[-1] == -100.0


def test_grid_axes_reject_a_span_that_is_not_a_multiple():
    with pytest.raises(ValueError, match="latitude"):
        grid_axes(Region(30.0, 30.3, 0.0, 1.0), 0.25)
    with pytest.raises(ValueError, match=r"region longitude span 1.0 deg is not a multiple of grid_deg = 0.3"):
        grid_axes(Region(30.0, 30.6, 10.0, 11.0), 0.3)


def test_one_station_fills_the_grid_and_none_is_an_error():
    lat, lon = np.array([30.0, 31.0]), np.array([-110.0, -109.0])
    out = nearest_fields(np.array([[[4.0, -2.0]]]), [30.5], [-109.5], lat, lon)  # 1 station, 1 level, (u, v)
    assert out.shape == (1, 2, 2, 2)
    np.testing.assert_array_equal(out[0, 0], 4.0)
    np.testing.assert_array_equal(out[0, 1], -2.0)
    with pytest.raises(ValueError, match="no stations"):
        nearest_fields(np.zeros((0, 1, 2)), [], [], lat, lon)


def test_an_order_for_other_stations_is_an_error_naming_both_counts():
    from hab.winds.horizontal import nearest_from_order, station_order

    lat, lon = np.array([30.0, 31.0]), np.array([-110.0])
    order = station_order([30.0, 31.0, 32.0], [-110.0, -110.0, -110.0], lat, lon)
    with pytest.raises(ValueError, match="station order is for 3 stations, values for 2"):
        nearest_from_order(np.zeros((2, 1)), order, (2, 1))


def test_station_cell_takes_station_value_and_others_the_great_circle_nearest(cfg):
    lat, lon = grid_axes(cfg.region, cfg.winds.grid_deg)
    st_lat = np.array([s.lat for s in cfg.stations])
    st_lon = np.array([s.lon for s in cfg.stations])
    rng = np.random.default_rng(3)
    values = rng.normal(size=(st_lat.size, 4, 2))
    values[5, 2, :] = np.nan  # station 5 has no value at level 2
    out = nearest_fields(values, st_lat, st_lon, lat, lon)
    assert out.shape == (4, 2, lat.size, lon.size)
    # A grid cell at (rounded) station location takes that station's value.
    for i, (a, b) in enumerate(zip(st_lat, st_lon, strict=True)):
        y, x = int(np.argmin(abs(lat - a))), int(np.argmin(abs(lon - b)))
        for level in (0, 1, 3):
            np.testing.assert_array_equal(out[level, :, y, x], values[i, level])
    # Brute force with haversine distances at a sample of cells, with station 5 left out at level 2.
    glat, glon = np.meshgrid(lat, lon, indexing="ij")
    for y, x in [(0, 0), (10, 77), (30, 50), (60, 100), (44, 12)]:
        d = haversine_km(glat[y, x], glon[y, x], st_lat, st_lon)
        np.testing.assert_array_equal(out[0, :, y, x], values[np.argmin(d), 0])
        d[5] = np.inf
        np.testing.assert_array_equal(out[2, :, y, x], values[np.argmin(d), 2])


def test_spherical_not_planar_distance():
    """At 60 N a degree of longitude is half a degree of latitude: the sphere decides."""
    st_lat = np.array([60.0, 61.5])
    st_lon = np.array([1.8, 0.0])
    values = np.array([[[1.0]], [[2.0]]])
    out = nearest_fields(values, st_lat, st_lon, np.array([60.0]), np.array([0.0]))
    # Degree-space distance would pick the second (1.5 deg vs 1.8 deg); on the sphere 1.8 deg of
    # longitude at 60 N is ~100 km against ~167 km.
    assert out[0, 0, 0, 0] == 1.0


def test_level_without_any_station_is_an_error():
    values = np.full((2, 2, 2), np.nan)
    values[:, 0] = 1.0
    with pytest.raises(ValueError, match=r"level index\(es\) \[1\]"):
        nearest_fields(values, [30.0, 31.0], [-110.0, -111.0], np.array([30.0]), np.array([-110.0]))


def test_sigma_cells_at_mean_latitude():
    sy, sx = sigma_cells(60.0, 0.25, 37.5)
    assert sy == pytest.approx(60.0 / 27.798, rel=1e-3)
    assert sx == pytest.approx(sy / np.cos(np.radians(37.5)))


def test_smoothing_keeps_a_constant_field_constant():
    f = np.full((3, 2, 61, 101), 7.25)
    out = smooth_fields(f, sigma_cells(60.0, 0.25, 37.5))
    np.testing.assert_allclose(out, 7.25, rtol=0, atol=1e-12)


def test_smoothing_works_per_level_and_preserves_the_mean_of_a_step():
    f = np.zeros((2, 41, 41))
    f[0, :, 20:] = 10.0  # a step at level 0 only
    out = smooth_fields(f, (2.0, 3.0))
    np.testing.assert_array_equal(out[1], 0.0)  # no leaking across levels
    assert 0.0 < out[0, 20, 19] < 5.0 < out[0, 20, 20] < 10.0
    assert out[0, 20, 0] == pytest.approx(0.0, abs=1e-6) and out[0, 20, 40] == pytest.approx(10.0, abs=1e-6)
    # the step lies 20 cells from either edge (> 4 sigma), so nothing is lost at the borders: every
    # row keeps its mean (210 / 41 m/s), and the field's total
    np.testing.assert_allclose(out[0].mean(axis=1), 10.0 * 21 / 41, rtol=1e-9)
    assert out[0].sum() == pytest.approx(f[0].sum(), rel=1e-9)


def test_smoothing_rejects_nan():
    f = np.zeros((5, 5))
    f[2, 2] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        smooth_fields(f, (1.0, 1.0))
