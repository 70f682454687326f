"""Fast readers of the wind cubes for the simulator: contiguous float32 arrays plus axes.

`SyntheticWinds` holds a synthetic cube `(time, altitude, latitude, longitude)` and interpolates
u, v (m/s) at N positions, quadrilinearly, clamped at the edges of every axis.
`ForecastWinds` holds a forecast cube `(time, level, latitude, longitude)` and gives the whole
wind column (u, v, altitude of each level) at N positions, trilinearly in (time, lat, lon).

Time is seconds since the cube's first (warped) time (`start_time`). The interpolation kernels
are numba functions (`cache=True`); the simulator's fused step kernel calls the scalar ones
(`synthetic_uv_at`, `forecast_column_at`) directly. An axis with equal spacing is located by
arithmetic, any other ascending axis by binary search. A position that is NaN is clamped to
the axis' first value rather than read out of bounds.

numba's cache is keyed by the sources of each kernel module and of what it imports
(`hab.core.jit`), so the simulator's kernels that inline these are recompiled when this file changes.

Why one module of ~420 lines: the numba kernels that the simulator inlines, and the two reader
classes that own their parameter arrays, must agree on one packed layout (`prm`); keeping them in
one file keeps that layout in one place (and the cache keys that depend on it to one file).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr
from numpy.typing import ArrayLike, NDArray

from hab.core.jit import cached_njit

__all__ = [
    "ForecastWinds",
    "SyntheticWinds",
    "axis_params",
    "forecast_column_at",
    "interp_numpy",
    "synthetic_uv_at",
]


def _check_axis(values: ArrayLike, name: str, where: str) -> NDArray[np.float64]:
    a = np.ascontiguousarray(values, dtype=np.float64)
    if a.ndim != 1 or a.size == 0:
        raise ValueError(f"{where}: axis {name!r} must be a non-empty 1-D array, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{where}: axis {name!r} has non-finite values")
    if a.size > 1 and not np.all(np.diff(a) > 0):
        raise ValueError(f"{where}: axis {name!r} must be strictly ascending")
    return a


def _check_field(values: ArrayLike, name: str, shape: tuple[int, ...], where: str) -> NDArray[np.float32]:
    a = np.ascontiguousarray(values, dtype=np.float32)
    if a.shape != shape:
        raise ValueError(f"{where}: field {name!r} has shape {a.shape}, expected {shape} from its axes")
    bad = ~np.isfinite(a)
    if bad.any():
        raise ValueError(f"{where}: field {name!r} has {int(bad.sum())} non-finite values (first at index "
                         f"{tuple(int(i) for i in np.argwhere(bad)[0])}); the cube must be complete")
    return a


def axis_params(axes: list[NDArray[np.float64]]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The axes for the kernels: all of them concatenated, and per axis a row
    `(first value, 1/spacing, offset in the concatenation, length, step)`, the spacing term 0
    where the axis is not equally spaced (located by binary search); `step` 1 makes the axis
    piecewise constant (the point at or below is read with full weight), 0 linear (the default)."""
    prm = np.zeros((len(axes), 5), dtype=np.float64)
    off = 0
    for k, a in enumerate(axes):
        prm[k, 0] = a[0]
        prm[k, 2] = off
        prm[k, 3] = a.size
        off += a.size
        d = np.diff(a)
        if np.allclose(d, d[0], rtol=1e-9, atol=0.0):
            prm[k, 1] = 1.0 / d[0]
    return np.ascontiguousarray(np.concatenate(axes)), prm


# fastmath without "nnan"/"ninf": the NaN guards of `_locate` must survive.
FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}


@cached_njit(inline="always", fastmath=FASTMATH)
def _locate(x: float, ax: NDArray, prm: NDArray, k: int) -> tuple[int, float]:
    """Lower bracketing index i (the upper is i + 1) on axis k and the weight of the upper one,
    clamped at both ends. The axis has at least 2 points (the readers pad a single-point axis).
    """
    n = int(prm[k, 3])
    inv = prm[k, 1]
    if inv > 0.0:
        f = (x - prm[k, 0]) * inv
    else:
        off = int(prm[k, 2])
        axis = ax[off:off + n]
        if not (x > axis[0]):
            return 0, 0.0
        if x >= axis[n - 1]:
            return n - 2, 1.0
        j = np.searchsorted(axis, x, side="right") - 1
        f = j + (x - axis[j]) / (axis[j + 1] - axis[j])
    if not (f > 0.0):  # also NaN
        return 0, 0.0
    if f >= n - 1:
        return n - 2, 1.0
    i = int(f)
    if prm[k, 4] > 0.0:  # piecewise constant: the point at or below
        return i, 0.0
    return i, f - i


@cached_njit(inline="always", fastmath=FASTMATH)
def synthetic_uv_at(uv, ax, prm, t, z, y, x):  # noqa: ANN001, ANN201
    """(u, v) in m/s at one position (s, m, deg, deg) of a synthetic cube, quadrilinear.

    `uv` is the cube as (time, altitude, lat, lon, [u, v]) float32: the two lon neighbours of
    both components are 16 contiguous bytes, so a lookup touches 8 cache lines.
    """
    it, wt = _locate(t, ax, prm, 0)
    iz, wz = _locate(z, ax, prm, 1)
    iy, wy = _locate(y, ax, prm, 2)
    ix, wx = _locate(x, ax, prm, 3)
    su = 0.0
    sv = 0.0
    for a in range(2):
        wa = (1.0 - wt) if a == 0 else wt
        for b in range(2):
            wb = wa * ((1.0 - wz) if b == 0 else wz)
            for c in range(2):
                wc = wb * ((1.0 - wy) if c == 0 else wy)
                w0 = wc * (1.0 - wx)
                w1 = wc * wx
                cell = uv[it + a, iz + b, iy + c]
                su += w0 * cell[ix, 0] + w1 * cell[ix + 1, 0]
                sv += w0 * cell[ix, 1] + w1 * cell[ix + 1, 1]
    return su, sv


@cached_njit(inline="always", fastmath=FASTMATH)
def forecast_column_at(packed, ax, prm, t, y, x, col, row):  # noqa: ANN001, ANN201
    """Write the wind column at one position (s, deg, deg) into `col[:, row]`, col being (3, N, L):
    u (m/s), v (m/s), altitude (m) of each level.

    `packed` is the forecast as (time, lat, lon, level, [u, v, altitude]) float32, so that the
    eight corners are eight contiguous reads.
    """
    it, wt = _locate(t, ax, prm, 0)
    iy, wy = _locate(y, ax, prm, 1)
    ix, wx = _locate(x, ax, prm, 2)
    a0, a1 = 1.0 - wt, wt
    b0, b1 = 1.0 - wy, wy
    c0, c1 = 1.0 - wx, wx
    w000, w001, w010, w011 = a0 * b0 * c0, a0 * b0 * c1, a0 * b1 * c0, a0 * b1 * c1
    w100, w101, w110, w111 = a1 * b0 * c0, a1 * b0 * c1, a1 * b1 * c0, a1 * b1 * c1
    p000, p001 = packed[it, iy, ix], packed[it, iy, ix + 1]
    p010, p011 = packed[it, iy + 1, ix], packed[it, iy + 1, ix + 1]
    p100, p101 = packed[it + 1, iy, ix], packed[it + 1, iy, ix + 1]
    p110, p111 = packed[it + 1, iy + 1, ix], packed[it + 1, iy + 1, ix + 1]
    for k in range(packed.shape[3]):
        for j in range(3):
            col[j, row, k] = (w000 * p000[k, j] + w001 * p001[k, j] + w010 * p010[k, j] + w011 * p011[k, j]
                              + w100 * p100[k, j] + w101 * p101[k, j] + w110 * p110[k, j] + w111 * p111[k, j])


@cached_njit()
def _synthetic_many(uv, ax, prm, t, z, y, x, out_u, out_v):  # noqa: ANN001, ANN202
    for i in range(t.shape[0]):
        out_u[i], out_v[i] = synthetic_uv_at(uv, ax, prm, t[i], z[i], y[i], x[i])


@cached_njit()
def _column_many(packed, ax, prm, t, y, x, col):  # noqa: ANN001, ANN202
    for i in range(t.shape[0]):
        forecast_column_at(packed, ax, prm, t[i], y[i], x[i], col, i)


def _pad_axes(axes: list[NDArray[np.float64]], field: NDArray) -> tuple[tuple[NDArray[np.float64], ...], NDArray]:
    """Axes of >= 2 points for the kernels: a single-point axis gets a copy 1 unit above, its data repeated.

    The axes are the leading dims of `field`, in order.
    """
    out = []
    for k, a in enumerate(axes):
        if a.size == 1:
            a = np.array([a[0], a[0] + 1.0])
            field = np.repeat(field, 2, axis=k)
        out.append(a)
    return tuple(out), np.ascontiguousarray(field)


def interp_numpy(axes: list[NDArray[np.float64]], fields: list[NDArray], coords: list[NDArray]) -> list[NDArray]:
    """Multilinear interpolation of `fields` on `axes` at `coords` (one 1-D array per axis), clamped.

    Plain vectorised numpy: the baseline the numba kernels are measured against (benchmarks/).
    Trailing dims of a field beyond the axes are kept: a (T, L, Y, X) field with axes (t, -, y, x)
    is not supported; pass the axes in the field's leading order.
    """
    idx, wts = [], []
    for a, c in zip(axes, coords, strict=True):
        if a.size == 1:
            i0 = np.zeros(c.shape, dtype=np.intp)
            idx.append((i0, i0))
            wts.append(np.zeros(c.shape))
            continue
        cc = np.clip(c, a[0], a[-1])
        i = np.clip(np.searchsorted(a, cc, side="right") - 1, 0, a.size - 2)
        idx.append((i, i + 1))
        wts.append((cc - a[i]) / (a[i + 1] - a[i]))
    outs = []
    d = len(axes)
    for f in fields:
        acc = 0.0
        for corner in range(2**d):
            w = 1.0
            sel = []
            for k in range(d):
                bit = (corner >> (d - 1 - k)) & 1
                sel.append(idx[k][bit])
                w = w * (wts[k] if bit else 1.0 - wts[k])
            val = f[tuple(sel)]
            acc = acc + (w[(...,) + (None,) * (val.ndim - 1)] if np.ndim(w) else w) * val
        outs.append(acc)
    return outs


def _flat(a: ArrayLike) -> NDArray[np.float64]:
    return np.ascontiguousarray(a, dtype=np.float64).reshape(-1)


def _time_axis(ds: xr.Dataset, where: str) -> tuple[NDArray[np.float64], np.datetime64, NDArray | None]:
    time = ds["time"].values
    if not np.issubdtype(time.dtype, np.datetime64):
        raise ValueError(f"{where}: coordinate 'time' must be datetime64, got {time.dtype}")
    start = time[0]
    t_s = (time - start) / np.timedelta64(1, "s")
    real = ds["real_time"].values if "real_time" in ds.coords or "real_time" in ds else None
    return t_s.astype(np.float64), start, real


def _require(ds: xr.Dataset, names: tuple[str, ...], dims: tuple[str, ...], where: str) -> None:
    missing = [n for n in names if n not in ds]
    if missing:
        raise ValueError(f"{where}: missing variable(s) {missing}")
    for d in dims:
        if d not in ds.dims:
            raise ValueError(f"{where}: missing dimension {d!r} (has {list(ds.dims)})")


def _open_zarr(path: str | Path) -> xr.Dataset:
    """The store at `path` in memory, through the cube reader's check that no chunk is missing."""
    from hab.winds.cube import read_store

    return read_store(path)


class SyntheticWinds:
    """A synthetic wind cube in memory: u, v (m/s) on (time s, altitude m, lat deg, lon deg)."""

    def __init__(
        self,
        t_s: ArrayLike,
        alt_m: ArrayLike,
        lat: ArrayLike,
        lon: ArrayLike,
        u: ArrayLike,
        v: ArrayLike,
        start_time: np.datetime64 | None = None,
        real_time: ArrayLike | None = None,
        source: str = "arrays",
    ) -> None:
        self.source = source
        self.t_s = _check_axis(t_s, "t_s", source)
        self.alt_m = _check_axis(alt_m, "alt_m", source)
        self.lat = _check_axis(lat, "lat", source)
        self.lon = _check_axis(lon, "lon", source)
        shape = (self.t_s.size, self.alt_m.size, self.lat.size, self.lon.size)
        uv = np.stack([_check_field(u, "u", shape, source), _check_field(v, "v", shape, source)], axis=-1)
        self.start_time = np.datetime64(start_time, "ns") if start_time is not None else np.datetime64(0, "ns")
        self.real_time = None if real_time is None else np.asarray(real_time)
        # Kernel form: (time, altitude, lat, lon, [u, v]) float32, axes of >= 2 points.
        axes, self.uv = _pad_axes([self.t_s, self.alt_m, self.lat, self.lon], uv)
        self.ax, self.prm = axis_params(list(axes))

    @property
    def u(self) -> NDArray[np.float32]:
        """u (m/s) on (time, altitude, lat, lon): a strided view of the interleaved `uv`."""
        return self.uv[..., 0][: self.t_s.size, : self.alt_m.size, : self.lat.size, : self.lon.size]

    @property
    def v(self) -> NDArray[np.float32]:
        """v (m/s) on (time, altitude, lat, lon): a strided view of the interleaved `uv`."""
        return self.uv[..., 1][: self.t_s.size, : self.alt_m.size, : self.lat.size, : self.lon.size]

    @classmethod
    def from_dataset(cls, ds: xr.Dataset, source: str = "dataset") -> SyntheticWinds:
        """From a synthetic cube Dataset (dims time, altitude, latitude, longitude; docs/formats.md)."""
        dims = ("time", "altitude", "latitude", "longitude")
        _require(ds, ("u", "v"), dims, source)
        t_s, start, real = _time_axis(ds, source)
        return cls(
            t_s, ds["altitude"].values, ds["latitude"].values, ds["longitude"].values,
            ds["u"].transpose(*dims).values, ds["v"].transpose(*dims).values,
            start_time=start, real_time=real, source=source,
        )

    @classmethod
    def from_zarr(cls, path: str | Path) -> SyntheticWinds:
        """Load `results/winds/synthetic/{month}.zarr` into memory."""
        return cls.from_dataset(_open_zarr(path), source=str(path))

    @property
    def duration_s(self) -> float:
        """Seconds from the first to the last time of the cube."""
        return float(self.t_s[-1] - self.t_s[0])

    def wind(self, t_s: ArrayLike, alt_m: ArrayLike, lat: ArrayLike, lon: ArrayLike) -> tuple[NDArray, NDArray]:
        """u, v (m/s, float64) at N positions (s, m, deg N, deg E), quadrilinear, clamped at edges."""
        t, z, y, x = np.broadcast_arrays(_flat(t_s), _flat(alt_m), _flat(lat), _flat(lon))
        t, z, y, x = (np.ascontiguousarray(a) for a in (t, z, y, x))
        out_u = np.empty(t.shape[0])
        out_v = np.empty(t.shape[0])
        _synthetic_many(self.uv, self.ax, self.prm, t, z, y, x, out_u, out_v)
        return out_u, out_v

    def wind_numpy(self, t_s: ArrayLike, alt_m: ArrayLike, lat: ArrayLike, lon: ArrayLike) -> tuple[NDArray, NDArray]:
        """The same as `wind` in plain numpy (the measured baseline; slower)."""
        t, z, y, x = np.broadcast_arrays(_flat(t_s), _flat(alt_m), _flat(lat), _flat(lon))
        u, v = interp_numpy([self.t_s, self.alt_m, self.lat, self.lon], [self.u, self.v], [t, z, y, x])
        return u, v

    def __repr__(self) -> str:
        return f"SyntheticWinds({self.source!r}, shape={self.u.shape})"


class ForecastWinds:
    """A forecast cube in memory: u, v (m/s) and altitude (m) on (time s, level hPa, lat deg, lon deg)."""

    def __init__(
        self,
        t_s: ArrayLike,
        level_hpa: ArrayLike,
        lat: ArrayLike,
        lon: ArrayLike,
        u: ArrayLike,
        v: ArrayLike,
        altitude: ArrayLike,
        start_time: np.datetime64 | None = None,
        real_time: ArrayLike | None = None,
        source: str = "arrays",
    ) -> None:
        self.source = source
        self.t_s = _check_axis(t_s, "t_s", source)
        self.level_hpa = np.asarray(level_hpa, dtype=np.float64).reshape(-1)
        if self.level_hpa.size == 0:
            raise ValueError(f"{source}: the forecast has no levels")
        self.lat = _check_axis(lat, "lat", source)
        self.lon = _check_axis(lon, "lon", source)
        shape = (self.t_s.size, self.level_hpa.size, self.lat.size, self.lon.size)
        self.u = _check_field(u, "u", shape, source)
        self.v = _check_field(v, "v", shape, source)
        self.altitude = _check_field(altitude, "altitude", shape, source)
        self.start_time = np.datetime64(start_time, "ns") if start_time is not None else np.datetime64(0, "ns")
        self.real_time = None if real_time is None else np.asarray(real_time)
        # Kernel form: (time, lat, lon, level, [u, v, altitude]) float32, so that the 8 corners of a
        # column are 8 contiguous reads; axes of >= 2 points.
        packed = np.stack([self.u, self.v, self.altitude], axis=-1).transpose(0, 2, 3, 1, 4)
        axes, self.packed = _pad_axes([self.t_s, self.lat, self.lon], packed)
        self.ax, self.prm = axis_params(list(axes))

    @property
    def n_levels(self) -> int:
        """Number of pressure levels of the column."""
        return int(self.level_hpa.size)

    @classmethod
    def from_dataset(cls, ds: xr.Dataset, source: str = "dataset") -> ForecastWinds:
        """From a forecast cube Dataset (dims time, level, latitude, longitude; docs/formats.md)."""
        dims = ("time", "level", "latitude", "longitude")
        _require(ds, ("u", "v", "altitude"), dims, source)
        t_s, start, real = _time_axis(ds, source)
        return cls(
            t_s, ds["level"].values, ds["latitude"].values, ds["longitude"].values,
            ds["u"].transpose(*dims).values, ds["v"].transpose(*dims).values,
            ds["altitude"].transpose(*dims).values,
            start_time=start, real_time=real, source=source,
        )

    @classmethod
    def from_zarr(cls, path: str | Path) -> ForecastWinds:
        """Load `results/winds/forecast/{month}.zarr` into memory."""
        return cls.from_dataset(_open_zarr(path), source=str(path))

    def column(self, t_s: ArrayLike, lat: ArrayLike, lon: ArrayLike) -> tuple[NDArray, NDArray, NDArray]:
        """u, v (m/s) and altitude (m) of every level, each (N, L) float64, trilinear in (t, lat, lon)."""
        t, y, x = np.broadcast_arrays(_flat(t_s), _flat(lat), _flat(lon))
        t, y, x = (np.ascontiguousarray(a) for a in (t, y, x))
        col = np.empty((3, t.shape[0], self.n_levels))
        _column_many(self.packed, self.ax, self.prm, t, y, x, col)
        return col[0], col[1], col[2]

    def column_numpy(self, t_s: ArrayLike, lat: ArrayLike, lon: ArrayLike) -> tuple[NDArray, NDArray, NDArray]:
        """The same as `column` in plain numpy (the measured baseline)."""
        t, y, x = np.broadcast_arrays(_flat(t_s), _flat(lat), _flat(lon))
        return tuple(interp_numpy([self.t_s, self.lat, self.lon],
                                  [np.moveaxis(f, 1, -1) for f in (self.u, self.v, self.altitude)], [t, y, x]))

    def __repr__(self) -> str:
        return f"ForecastWinds({self.source!r}, shape={self.u.shape})"


TIME_INTERPOLATIONS = ("linear", "previous")


def set_time_interpolation(winds: SyntheticWinds | ForecastWinds, mode: str) -> None:
    """Make the kernels read `winds` between snapshots linearly in time (`linear`) or from the
    snapshot in effect, the last one at or before the time (`previous`: piecewise constant, the
    authors' simulator). The numpy baseline (`wind_numpy`, `column_numpy`) is always linear."""
    if mode not in TIME_INTERPOLATIONS:
        raise ValueError(f"{winds.source}: unknown time interpolation {mode!r}; choose one of {TIME_INTERPOLATIONS}")
    winds.prm[0, 4] = 1.0 if mode == "previous" else 0.0
