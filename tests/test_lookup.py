"""The fast wind readers against scipy's RegularGridInterpolator, and their bad-input errors."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr
from scipy.interpolate import RegularGridInterpolator

from hab.winds.lookup import ForecastWinds, SyntheticWinds


def _axes(rng: np.random.Generator, uniform: bool) -> tuple[np.ndarray, ...]:
    t = np.arange(5) * 10800.0
    z = 15000.0 + 250.0 * np.arange(7)
    y = np.array([30.0, 30.25, 30.6, 31.0, 31.1]) if not uniform else 30.0 + 0.25 * np.arange(5)
    x = -110.0 + 0.25 * np.arange(6)
    if not uniform:
        z = np.sort(15000.0 + rng.uniform(0, 2000, 7))
    return t, z, y, x


def _points(rng: np.random.Generator, axes: tuple[np.ndarray, ...], n: int = 2000, pad: float = 0.2) -> np.ndarray:
    cols = []
    for a in axes:
        span = a[-1] - a[0]
        cols.append(rng.uniform(a[0] - pad * span, a[-1] + pad * span, n))
    return np.stack(cols, axis=1)


def _clamped(p: np.ndarray, axes: tuple[np.ndarray, ...]) -> np.ndarray:
    return np.stack([np.clip(p[:, k], a[0], a[-1]) for k, a in enumerate(axes)], axis=1)


@pytest.mark.parametrize("uniform", [True, False])
def test_synthetic_matches_scipy_and_clamps(uniform: bool) -> None:
    rng = np.random.default_rng(1)
    axes = _axes(rng, uniform)
    shape = tuple(a.size for a in axes)
    u = rng.normal(0, 10, shape).astype(np.float32)
    v = rng.normal(0, 10, shape).astype(np.float32)
    w = SyntheticWinds(*axes, u, v)
    p = _points(rng, axes)
    got_u, got_v = w.wind(*p.T)
    ref_u = RegularGridInterpolator(axes, u.astype(np.float64))(_clamped(p, axes))
    ref_v = RegularGridInterpolator(axes, v.astype(np.float64))(_clamped(p, axes))
    np.testing.assert_allclose(got_u, ref_u, atol=1e-9)
    np.testing.assert_allclose(got_v, ref_v, atol=1e-9)
    nu, nv = w.wind_numpy(*p.T)
    np.testing.assert_allclose(nu, ref_u, atol=1e-9)
    np.testing.assert_allclose(nv, ref_v, atol=1e-9)
    # The views of the interleaved store are the input fields.
    np.testing.assert_array_equal(w.u, u)
    np.testing.assert_array_equal(w.v, v)


def test_grid_nodes_are_exact_and_scalars_broadcast() -> None:
    rng = np.random.default_rng(2)
    axes = _axes(rng, True)
    u = rng.normal(size=tuple(a.size for a in axes)).astype(np.float32)
    w = SyntheticWinds(*axes, u, -u)
    gu, gv = w.wind(axes[0][2], axes[1][3], axes[2][1], axes[3][4])
    assert gu.shape == (1,)
    assert gu[0] == pytest.approx(float(u[2, 3, 1, 4]), abs=1e-6)
    assert gv[0] == pytest.approx(-float(u[2, 3, 1, 4]), abs=1e-6)


def test_forecast_column_matches_scipy() -> None:
    rng = np.random.default_rng(3)
    t, _, y, x = _axes(rng, False)
    lev = np.array([150.0, 100.0, 70.0, 50.0])
    shape = (t.size, lev.size, y.size, x.size)
    u, v = rng.normal(0, 10, shape), rng.normal(0, 10, shape)
    alt = 15000 + 2000 * np.arange(4)[None, :, None, None] + rng.normal(0, 80, shape)
    f = ForecastWinds(t, lev, y, x, u, v, alt)
    p = _points(rng, (t, y, x))
    cu, cv, ca = f.column(*p.T)
    assert cu.shape == (p.shape[0], lev.size)
    pc = _clamped(p, (t, y, x))
    for got, field in ((cu, u), (cv, v), (ca, alt)):
        ref = np.stack([RegularGridInterpolator((t, y, x), field[:, k].astype(np.float32).astype(np.float64))(pc)
                        for k in range(lev.size)], axis=1)
        np.testing.assert_allclose(got, ref, atol=1e-7 * np.abs(ref).max())
    for got, ref in zip(f.column_numpy(*p.T), (cu, cv, ca), strict=True):
        np.testing.assert_allclose(got, ref, atol=1e-9 * np.abs(ref).max())


def test_single_time_axis_and_nan_position() -> None:
    z, y, x = 15000.0 + 250 * np.arange(3), np.array([30.0, 31.0]), np.array([-110.0, -109.0])
    u = np.arange(12, dtype=np.float32).reshape(1, 3, 2, 2)
    w = SyntheticWinds([0.0], z, y, x, u, u)
    a, _ = w.wind([0.0, 1e6], [15000.0, 15000.0], [30.0, 30.0], [-110.0, -110.0])
    np.testing.assert_array_equal(a, [0.0, 0.0])
    a, _ = w.wind([np.nan], [np.nan], [np.nan], [np.nan])  # clamped to the first node, not out of bounds
    assert a[0] == 0.0


def test_bad_inputs_name_the_field() -> None:
    t, z, y, x = np.arange(2.0), np.arange(3.0), np.arange(2.0), np.arange(2.0)
    good = np.zeros((2, 3, 2, 2), dtype=np.float32)
    bad = good.copy()
    bad[1, 2, 0, 1] = np.nan
    with pytest.raises(ValueError, match="'v' has 1 non-finite"):
        SyntheticWinds(t, z, y, x, good, bad, source="cube.zarr")
    with pytest.raises(ValueError, match="shape"):
        SyntheticWinds(t, z, y, x, good[:, :2], good)
    with pytest.raises(ValueError, match="ascending"):
        SyntheticWinds(t[::-1], z, y, x, good, good)


def _dataset(start: str = "2023-07-01") -> xr.Dataset:
    time = np.datetime64(start, "ns") + np.arange(3) * np.timedelta64(3, "h")
    real = np.datetime64(start, "ns") + np.arange(3) * np.timedelta64(12, "h")
    shape = (3, 4, 2, 3)
    data = np.arange(np.prod(shape), dtype=np.float32).reshape(shape)
    return xr.Dataset(
        {"u": (("time", "altitude", "latitude", "longitude"), data),
         "v": (("time", "altitude", "latitude", "longitude"), -data)},
        coords={"time": time, "real_time": ("time", real), "altitude": 15000.0 + 250 * np.arange(4),
                "latitude": [30.0, 30.25], "longitude": [-110.0, -109.75, -109.5]},
    )


def test_from_zarr_roundtrip(tmp_path) -> None:  # noqa: ANN001
    ds = _dataset()
    path = tmp_path / "2023-07.zarr"
    ds.transpose("time", "latitude", "longitude", "altitude").to_zarr(path)
    w = SyntheticWinds.from_zarr(path)
    assert w.start_time == np.datetime64("2023-07-01T00:00", "ns")
    np.testing.assert_array_equal(w.t_s, [0.0, 10800.0, 21600.0])
    np.testing.assert_array_equal(w.real_time, ds["real_time"].values)
    np.testing.assert_array_equal(w.u, ds["u"].values)
    with pytest.raises(FileNotFoundError, match="missing.zarr"):
        SyntheticWinds.from_zarr(tmp_path / "missing.zarr")
    with pytest.raises(ValueError, match="altitude"):
        ForecastWinds.from_dataset(ds.rename(altitude="level"), source="fc.zarr")


def test_piecewise_constant_time_reads_the_snapshot_in_effect() -> None:
    from hab.sim import dynamics  # noqa: F401  (the kernels inline the lookups: keep them compiled together)
    from hab.winds.lookup import set_time_interpolation

    t = np.array([0.0, 10800.0, 21600.0])
    z = np.array([15000.0, 16000.0])
    y = np.array([30.0, 31.0])
    x = np.array([-110.0, -109.0])
    # u is 0, 10, 20 m/s at the three snapshots, everywhere in space
    u = np.broadcast_to(np.array([0.0, 10.0, 20.0])[:, None, None, None], (3, 2, 2, 2)).astype(np.float32)
    w = SyntheticWinds(t, z, y, x, u, -u)
    times = np.array([0.0, 5400.0, 10799.0, 10800.0, 16200.0, 21600.0, 30000.0])
    lin, _ = w.wind(times, 15500.0, 30.5, -109.5)
    np.testing.assert_allclose(lin, [0, 5, 10799 / 1080, 10, 15, 20, 20], atol=1e-4)
    set_time_interpolation(w, "previous")
    prev, vprev = w.wind(times, 15500.0, 30.5, -109.5)
    np.testing.assert_allclose(prev, [0, 0, 0, 10, 10, 20, 20], atol=1e-6)
    np.testing.assert_allclose(vprev, -prev, atol=1e-6)
    # the forecast column too
    lev = np.array([100.0, 50.0])
    alt = np.broadcast_to(np.array([16000.0, 20000.0])[None, :, None, None], (3, 2, 2, 2))
    uf = np.broadcast_to(np.array([0.0, 10.0, 20.0])[:, None, None, None], (3, 2, 2, 2))
    f = ForecastWinds(t, lev, y, x, uf, uf, alt)
    set_time_interpolation(f, "previous")
    cu, _, ca = f.column(np.array([5400.0, 16200.0]), 30.5, -109.5)
    np.testing.assert_allclose(cu, [[0, 0], [10, 10]], atol=1e-6)
    np.testing.assert_allclose(ca, [[16000, 20000], [16000, 20000]], atol=1e-3)
    set_time_interpolation(w, "linear")
    np.testing.assert_allclose(w.wind(times, 15500.0, 30.5, -109.5)[0], lin, atol=1e-6)
    with pytest.raises(ValueError, match="unknown time interpolation"):
        set_time_interpolation(w, "cubic")
