"""Gaussian smoothing of the wind fields: sigma in cells by hand, the filter against scipy field by field."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.ndimage import gaussian_filter

from hab.winds.smoothing import sigma_cells, smooth_fields

KM_PER_CELL = 0.5 * 2 * np.pi * 6371.0 / 360.0  # a 0.5 deg cell of latitude, 55.6 km


def test_sigma_cells_by_hand():
    sy, sx = sigma_cells(100.0, 0.5, 60.0)
    assert sy == pytest.approx(100.0 / KM_PER_CELL, rel=1e-4)
    assert sx == pytest.approx(100.0 / (KM_PER_CELL * 0.5), rel=1e-4)  # cos 60 = 1/2: twice as many cells
    assert sigma_cells(0.0, 0.5, 60.0) == (0.0, 0.0)  # zero is allowed: no smoothing
    with pytest.raises(ValueError, match=r"sigma must be >= 0 km, got -1.0"):
        sigma_cells(-1.0, 0.5, 60.0)


def test_each_2d_field_is_filtered_on_its_own_with_the_axes_sigmas():
    rng = np.random.default_rng(0)
    f = rng.normal(size=(2, 3, 17, 23))
    out = smooth_fields(f, (1.5, 2.5))
    for i in range(2):
        for j in range(3):
            expected = gaussian_filter(f[i, j], sigma=(1.5, 2.5), mode="nearest")  # lat axis, lon axis
            np.testing.assert_allclose(out[i, j], expected, rtol=0, atol=1e-12)
    assert out.dtype == np.float64 and out.shape == f.shape


def test_one_axis_alone_is_smoothed():
    rng = np.random.default_rng(1)
    f = rng.normal(size=(9, 11))
    for sigma in ((0.0, 1.0), (1.0, 0.0), (0.0, 2.0), (2.0, 0.0)):
        out = smooth_fields(f, sigma)
        np.testing.assert_allclose(out, gaussian_filter(f, sigma=sigma, mode="nearest"), atol=1e-12)
        assert not np.allclose(out, f)


def test_sigma_zero_returns_an_equal_copy():
    f = np.arange(12.0).reshape(3, 4)
    out = smooth_fields(f, (0.0, 0.0))
    np.testing.assert_array_equal(out, f)
    out[0, 0] = -1.0
    assert f[0, 0] == 0.0


def test_a_single_field_and_bad_input():
    f = np.zeros((5, 5))
    f[2, 2] = 1.0
    out = smooth_fields(f, (1.0, 1.0))  # a 2-D field is one field
    np.testing.assert_allclose(out, gaussian_filter(f, 1.0, mode="nearest"), atol=1e-15)
    with pytest.raises(ValueError, match="at least two"):
        smooth_fields(np.zeros(5), (1.0, 1.0))
    with pytest.raises(ValueError, match="NaN or inf"):
        smooth_fields(np.full((3, 3), np.inf), (1.0, 1.0))
