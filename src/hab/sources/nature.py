"""The nature run of the offline source: seeded, continuous winds over the region, 0-30 km.

The "truth" from which the offline ERA5 product and the offline soundings are both sampled
(an observing-system simulation). It is never stored: every product evaluates it where it
samples it, vectorised over numpy arrays of points.

Vertical coordinate. `zeta` (m) is the log-pressure height of the month's reference
atmosphere: the geopotential height that pressure p has in the reference temperature
profile at the region's reference latitude (`Climatology.zeta_of_pressure`). The winds are functions of
(zeta, lat, lon, t). The true geopotential height of a pressure surface is
`zeta + height_offset(zeta, lat, lon, t)`, where the offset (tens to hundreds of metres)
is in geostrophic balance with the winds: the climatological part integrates
f u_clim across latitude, the anomaly part is f psi / g of the anomaly streamfunction psi.
The temperature follows hydrostatically: T = T_ref(zeta) (1 + d offset / d zeta).

Winds = a monthly climatological profile (the region's tables in `hab.sources.climates`, with
their sources in docs/offline-source.md; in the tropics with the QBO) + anomalies: sums of random
non-divergent plane waves drawn per month from `hab.core.rng`: small-scale modes (south-western
tables: horizontal wavelengths 300-4000 km, vertical 1.5-12 km, periods 1-10 days, drifting with
the flow) and planetary-scale ones (2500-8000 km, 10-30 km deep, 5-25 days, strongest in winter;
in the tropics the equatorial waves: 4000-20000 km, 4-12 km deep, 4-20 days).

Units: m, m/s, hPa, K, s (time is seconds since the first instant of the month, UTC).

Why one module of ~450 lines: the winds, the heights and the temperature are one balanced model
(each derived from the same streamfunction and climatology tables); split, the balance would be
spread over files that must change together.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import NamedTuple

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike, NDArray

from hab.core.config import OfflineConfig, Region
from hab.core.geo import G0, KM_PER_DEG_LAT
from hab.core.months import parse_month
from hab.core.rng import generator
from hab.sources.climates import ANCHOR_MONTHS, SOUTHWEST, WIND_KNOTS_KM, ClimateTables, climate_tables

R_DRY = 287.05  # J kg-1 K-1
SEA_LEVEL_HPA = 1015.0
M_PER_DEG = KM_PER_DEG_LAT * 1000.0
BUOYANCY_FREQUENCY = 0.02  # s-1, typical of the lower stratosphere
DRIFT_FRACTION = 0.7  # modes drift at this fraction of the mean wind of a random steering level

_Z_GRID_M = np.arange(0.0, 60000.0 + 1.0, 20.0)


def _season_weights(month_of_year: int) -> tuple[int, int, float]:
    """Indices of the two anchor months around `month_of_year` (periodically) and the weight of
    the second: linear interpolation in the month number between anchors."""
    anchors = np.array(ANCHOR_MONTHS)
    i = int(np.searchsorted(anchors, month_of_year, side="right")) - 1  # -1: before the first
    j = (i + 1) % len(anchors)
    a, b = anchors[i], anchors[j]
    span = (b - a) % 12 or 12
    return i % len(anchors), j, float(((month_of_year - a) % 12) / span)


def _blend(table: NDArray, month_of_year: int) -> NDArray:
    i, j, w = _season_weights(month_of_year)
    return (1.0 - w) * table[i] + w * table[j]


def _sincos(phase: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """sin and cos of a float64 phase, reduced to [-pi, pi) in float64 and evaluated in float32.

    float32 sin/cos are vectorised (SIMD) in numpy and ~10x faster than float64 here; after the
    float64 range reduction their error (~1e-7) is far below anything the products resolve.
    """
    red = (phase - (2 * np.pi) * np.rint(phase * (0.5 / np.pi))).astype(np.float32)
    return np.sin(red).astype(np.float64), np.cos(red).astype(np.float64)


@dataclass(frozen=True, eq=False)
class Climatology:
    """The monthly climatological state: u(zeta, lat), the reference temperature and pressure."""

    month_of_year: int
    tables: ClimateTables
    u_ms: NDArray[np.float64]  # at WIND_KNOTS_KM, at tables.ref_lat (the QBO included)
    dudlat: NDArray[np.float64]  # m/s per deg at WIND_KNOTS_KM
    temperature_km: NDArray[np.float64]  # knots of the reference temperature profile
    temperature_k: NDArray[np.float64]
    anomaly_factor: float
    planetary_factor: float
    lnp_grid: NDArray[np.float64]  # ln(p/hPa) on _Z_GRID_M (reference atmosphere)

    @classmethod
    def for_month(cls, start: pd.Timestamp, tables: ClimateTables = SOUTHWEST) -> Climatology:
        """The climatology of the month starting at `start` (UTC): `tables` interpolated between their
        anchor months, with the QBO of that month where the tables have one."""
        month_of_year = start.month
        t0, zt, tt, t20, t25, t30 = _blend(tables.temperature, month_of_year)
        tkm = np.array([0.0, zt, 20.0, 25.0, 30.0, 50.0, 60.0])
        tk = np.array([t0, tt, t20, t25, t30, 265.0, 250.0])
        if zt >= 20.0:
            raise ValueError("tropopause must be below 20 km")
        temp = np.interp(_Z_GRID_M / 1000.0, tkm, tk)
        inv_t = 1.0 / temp
        integral = np.concatenate([[0.0], np.cumsum(0.5 * (inv_t[1:] + inv_t[:-1]) * np.diff(_Z_GRID_M))])
        lnp = np.log(SEA_LEVEL_HPA) - G0 / R_DRY * integral
        return cls(
            month_of_year=month_of_year,
            tables=tables,
            u_ms=_blend(tables.u_ms, month_of_year) + tables.qbo_ms(start),
            dudlat=_blend(tables.dudlat_ms_per_deg, month_of_year),
            temperature_km=tkm,
            temperature_k=tk,
            anomaly_factor=float(_blend(tables.season_factor, month_of_year)),
            planetary_factor=float(_blend(tables.planetary_factor, month_of_year)),
            lnp_grid=lnp,
        )

    @property
    def tropopause_m(self) -> float:
        """Height of the reference tropopause (m)."""
        return float(self.temperature_km[1] * 1000.0)

    def zeta_of_pressure(self, p_hpa: ArrayLike) -> NDArray[np.float64]:
        """Log-pressure height (m): the height of pressure `p_hpa` in the reference atmosphere."""
        lnp = np.log(np.asarray(p_hpa, dtype=float))
        return np.interp(-lnp, -self.lnp_grid, _Z_GRID_M)

    def pressure_of_zeta(self, zeta_m: ArrayLike) -> NDArray[np.float64]:
        """Pressure (hPa) at log-pressure height `zeta_m` (m)."""
        return np.exp(np.interp(np.asarray(zeta_m, dtype=float), _Z_GRID_M, self.lnp_grid))

    def temperature(self, zeta_m: ArrayLike) -> NDArray[np.float64]:
        """Reference temperature (K) at log-pressure height `zeta_m` (m)."""
        return np.interp(np.asarray(zeta_m, dtype=float) / 1000.0, self.temperature_km, self.temperature_k)

    def u(self, zeta_m: ArrayLike, lat: ArrayLike) -> NDArray[np.float64]:
        """Climatological zonal wind (m/s)."""
        zk = np.asarray(zeta_m, dtype=float) / 1000.0
        u0 = np.interp(zk, WIND_KNOTS_KM, self.u_ms)
        u1 = np.interp(zk, WIND_KNOTS_KM, self.dudlat)
        return u0 + u1 * (np.asarray(lat, dtype=float) - self.tables.ref_lat)

    def height_offset(self, zeta_m: ArrayLike, lat: ArrayLike) -> NDArray[np.float64]:
        """Climatological height of pressure surfaces minus zeta (m), geostrophic with `u`."""
        zk = np.asarray(zeta_m, dtype=float) / 1000.0
        u0 = np.interp(zk, WIND_KNOTS_KM, self.u_ms)
        u1 = np.interp(zk, WIND_KNOTS_KM, self.dudlat)
        dlat = np.asarray(lat, dtype=float) - self.tables.ref_lat
        return -(self.tables.f0 / G0) * M_PER_DEG * (u0 * dlat + 0.5 * u1 * dlat**2)

    def envelope(self, zeta_m: ArrayLike) -> NDArray[np.float64]:
        """Relative anomaly amplitude with height (dimensionless, times the season factor)."""
        return self.anomaly_factor * np.interp(np.asarray(zeta_m, dtype=float) / 1000.0, WIND_KNOTS_KM,
                                               self.tables.envelope)


class State(NamedTuple):
    """The nature run at points: wind (m/s), height offset (m) and its derivative in zeta."""

    u: NDArray[np.float64]
    v: NDArray[np.float64]
    offset: NDArray[np.float64]
    slope: NDArray[np.float64]

    def __add__(self, other: State) -> State:  # type: ignore[override]
        return State(*(a + b for a, b in zip(self, other)))


@dataclass(frozen=True, eq=False)
class Modes:
    """Plane-wave anomaly modes: phase = kx x + ky y + m zeta - omega t + phase0.

    Each mode is a streamfunction wave psi = a cos(phase); its wind is non-divergent,
    u = -dpsi/dy, v = dpsi/dx, so `amp_u`, `amp_v` (m/s) and `amp_psi` (m2/s) are tied
    by the wave vector. x, y (m) are east/north distances from the region's centre on a
    local plane (x uses the cos of the climatology's reference latitude).
    """

    kx: NDArray[np.float64]  # rad/m
    ky: NDArray[np.float64]
    m: NDArray[np.float64]  # rad/m (vertical, in zeta)
    omega: NDArray[np.float64]  # rad/s
    phase0: NDArray[np.float64]
    amp_u: NDArray[np.float64]  # m/s: u = amp_u sin(phase)
    amp_v: NDArray[np.float64]  # m/s: v = amp_v sin(phase)
    amp_psi: NDArray[np.float64]  # m2/s: psi = amp_psi cos(phase)

    def __len__(self) -> int:
        return len(self.kx)

    @property
    def horizontal_wavelength_m(self) -> NDArray[np.float64]:
        return 2 * np.pi / np.hypot(self.kx, self.ky)

    @property
    def vertical_wavelength_m(self) -> NDArray[np.float64]:
        return 2 * np.pi / np.abs(self.m)

    def scaled(self, weights: ArrayLike) -> Modes:
        """The same modes with their amplitudes multiplied by `weights` (one per mode)."""
        w = np.asarray(weights, dtype=float)
        return replace(self, amp_u=self.amp_u * w, amp_v=self.amp_v * w, amp_psi=self.amp_psi * w)

    @classmethod
    def draw(cls, rng: np.random.Generator, n: int, rms_ms: float, clim: Climatology,
             horizontal_km: tuple[float, float], vertical_m: tuple[float, float],
             period_days: tuple[float, float]) -> Modes:
        """`n` random modes whose sum has RMS `rms_ms` (m/s) per wind component: horizontal
        wavelengths (km), vertical wavelengths (m) and periods (days) log-uniform in the ranges."""
        lh = 1000.0 * np.exp(rng.uniform(*np.log(horizontal_km), n))
        alpha = rng.uniform(0.0, 2 * np.pi, n)
        lz = np.exp(rng.uniform(*np.log(vertical_m), n)) * rng.choice([-1.0, 1.0], n)
        period = 86400.0 * np.exp(rng.uniform(*np.log(period_days), n)) * rng.choice([-1.0, 1.0], n)
        steering_m = rng.uniform(3000.0, 28000.0, n)
        cx = DRIFT_FRACTION * clim.u(steering_m, clim.tables.ref_lat) + rng.normal(0.0, 3.0, n)
        cy = rng.normal(0.0, 2.0, n)
        phase0 = rng.uniform(0.0, 2 * np.pi, n)
        k = 2 * np.pi / lh
        kx, ky = k * np.cos(alpha), k * np.sin(alpha)
        # sum of n waves of speed amplitude s: var(u) + var(v) = n s^2 / 2 = 2 rms^2
        s = 2.0 * rms_ms / np.sqrt(n)
        m = 2 * np.pi / lz
        return cls(
            kx=kx,
            ky=ky,
            m=m,
            omega=kx * cx + ky * cy + 2 * np.pi / period,
            phase0=phase0,
            amp_u=s * np.sin(alpha),
            amp_v=-s * np.cos(alpha),
            # geostrophic (f psi) for balanced modes, capped by the gravity-wave polarisation
            # |phi'| = N |u'| / |m| so that temperature anomalies stay |T'|/T <= N |u'| / g.
            amp_psi=s * np.minimum(1.0 / k, BUOYANCY_FREQUENCY / (clim.tables.f0 * np.abs(m))),
        )


@dataclass(frozen=True, eq=False)
class Anomalies:
    """A set of modes with an amplitude profile in zeta: anomaly = envelope(zeta) * sum of modes;
    `f0` (s-1) turns their streamfunction into heights."""

    modes: Modes
    envelope_km: NDArray[np.float64]
    envelope: NDArray[np.float64]
    f0: float

    def _env(self, zeta_m: NDArray) -> NDArray:
        return np.interp(zeta_m / 1000.0, self.envelope_km, self.envelope)

    def at_points(self, x_m: ArrayLike, y_m: ArrayLike, zeta_m: ArrayLike, t_s: ArrayLike) -> State:
        """Anomalies of u, v (m/s), of the height offset (m) and its zeta-derivative at points."""
        x, y, z, t = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (x_m, y_m, zeta_m, t_s)))
        md = self.modes
        ph = (x[..., None] * md.kx + y[..., None] * md.ky + z[..., None] * md.m - t[..., None] * md.omega
              + md.phase0)
        s, c = _sincos(ph)
        env = self._env(z)
        denv = (self._env(z + 50.0) - self._env(z - 50.0)) / 100.0
        psi = (self.f0 / G0) * (c @ md.amp_psi)
        dpsi = -(self.f0 / G0) * (s @ (md.amp_psi * md.m))
        return State(env * (s @ md.amp_u), env * (s @ md.amp_v), env * psi, denv * psi + env * dpsi)

    def on_grid(self, x_m: NDArray, y_m: NDArray, zeta_m: NDArray, t_s: NDArray,
                times_per_chunk: int = 8) -> tuple[NDArray, NDArray, NDArray]:
        """Anomalies of u, v (m/s) and of the height offset (m) on the grid (t, zeta, y, x).

        Separable: exp(i phase) = exp(i kx x) exp(i ky y) exp(i (m zeta - omega t + phase0)),
        so each chunk of times is one matrix product (t l, k) @ (k, y x).
        """
        md = self.modes
        x_m, y_m, zeta_m, t_s = (np.asarray(a, dtype=float) for a in (x_m, y_m, zeta_m, t_s))
        plane = (np.exp(1j * np.outer(md.ky, y_m))[:, :, None] * np.exp(1j * np.outer(md.kx, x_m))[:, None, :])
        plane = plane.reshape(len(md), -1)  # (k, y x)
        # Im(c p) = Re c Im p + Im c Re p and Re(c p) = Re c Re p - Im c Im p: one real product each
        for_imag = np.concatenate([plane.imag, plane.real])  # (2k, y x)
        for_real = np.concatenate([plane.real, -plane.imag])
        env = self._env(zeta_m)[None, :, None, None]
        nt, nl, ny, nx = len(t_s), len(zeta_m), len(y_m), len(x_m)
        out = np.empty((3, nt, nl, ny, nx))
        for a in range(0, nt, times_per_chunk):
            t = t_s[a:a + times_per_chunk]
            ct = np.exp(1j * (zeta_m[None, :, None] * md.m - t[:, None, None] * md.omega + md.phase0))  # (t, l, k)
            ct = ct.reshape(-1, len(md))
            wind = np.concatenate([ct[None] * md.amp_u, ct[None] * md.amp_v]).reshape(-1, len(md))
            f = np.concatenate([wind.real, wind.imag], axis=1) @ for_imag
            out[:2, a:a + len(t)] = f.reshape(2, len(t), nl, ny, nx)
            geo = ct * (md.amp_psi * self.f0 / G0)
            out[2, a:a + len(t)] = (np.concatenate([geo.real, geo.imag], axis=1) @ for_real).reshape(len(t), nl, ny, nx)
        return out[0] * env, out[1] * env, out[2] * env


@dataclass(frozen=True, eq=False)
class NatureRun:
    """Winds, heights and temperature of one month: climatology + anomalies (+ a bias).

    The same class serves the truth and the reanalysis-like view of it (`reanalysis`).
    """

    month: str
    start: pd.Timestamp
    climate: Climatology
    anomalies: tuple[Anomalies, ...]
    lat0: float
    lon0: float
    bias_ms: tuple[float, float] = (0.0, 0.0)

    @classmethod
    def for_month(cls, seed: int, month: str, region: Region, anomaly_scale_ms: float = 4.0,
                  n_modes: int = 64) -> NatureRun:
        """The nature run of `month` (YYYY-MM), deterministic from `seed`.

        `anomaly_scale_ms` is the RMS (m/s) of each anomaly wind component at 20 km before the
        seasonal factor; `n_modes` the number of random small-scale modes (plus n_modes / 4
        planetary-scale ones).
        """
        start, _ = parse_month(month)
        tables = climate_tables(region.climate)
        clim = Climatology.for_month(start, tables)
        rng = generator(seed, "nature", *tables.stream, month)
        small = Modes.draw(rng, n_modes, anomaly_scale_ms, clim, tables.horizontal_km, tables.vertical_m,
                           tables.period_days)
        planetary = Modes.draw(rng, max(1, n_modes // 4), anomaly_scale_ms, clim, tables.planetary_horizontal_km,
                               tables.planetary_vertical_m, tables.planetary_period_days)
        return cls(
            month=month,
            start=start,
            climate=clim,
            anomalies=(Anomalies(small, WIND_KNOTS_KM, clim.anomaly_factor * tables.envelope, tables.f0),
                       Anomalies(planetary, WIND_KNOTS_KM, clim.planetary_factor * tables.planetary_envelope,
                                 tables.f0)),
            lat0=0.5 * (region.lat_min + region.lat_max),
            lon0=0.5 * (region.lon_min + region.lon_max),
        )

    def reanalysis(self, seed: int, offline: OfflineConfig) -> NatureRun:
        """The ERA5-like view: modes of small vertical/horizontal scale damped, own errors, a bias.

        A mode of vertical wavelength Lz keeps 1 / (1 + (era5_vertical_cutoff_m / Lz)^4) of its
        amplitude (likewise horizontally with era5_horizontal_cutoff_km); n_modes / 4 independent
        large-scale error modes of RMS `era5_error_ms` per component and a constant bias of
        magnitude `era5_bias_ms` (m/s) in a direction drawn per month are added.
        """
        rng = generator(seed, "era5-error", *self.climate.tables.stream, self.month)
        kept = []
        for an in self.anomalies:
            md = an.modes
            w = 1.0 / (1.0 + (offline.era5_vertical_cutoff_m / md.vertical_wavelength_m) ** 4)
            w = w / (1.0 + (1000.0 * offline.era5_horizontal_cutoff_km / md.horizontal_wavelength_m) ** 4)
            kept.append(replace(an, modes=md.scaled(w)))
        n_err = max(1, offline.n_modes // 4)
        err_modes = Modes.draw(rng, n_err, offline.era5_error_ms, self.climate,
                               horizontal_km=(1000.0, 4000.0), vertical_m=(6000.0, 15000.0),
                               period_days=self.climate.tables.period_days)
        err = Anomalies(err_modes, np.array([0.0, 60.0]), np.array([1.0, 1.0]), self.climate.tables.f0)
        direction = rng.uniform(0.0, 2 * np.pi)
        bias = (offline.era5_bias_ms * np.cos(direction), offline.era5_bias_ms * np.sin(direction))
        return replace(self, anomalies=(*kept, err), bias_ms=(float(bias[0]), float(bias[1])))

    # --- coordinates ---
    def xy_m(self, lat: ArrayLike, lon: ArrayLike) -> tuple[NDArray, NDArray]:
        """East/north distances (m) of (lat, lon) (deg) from the region's centre on the local plane."""
        x = (np.asarray(lon, dtype=float) - self.lon0) * M_PER_DEG * np.cos(np.radians(self.climate.tables.ref_lat))
        y = (np.asarray(lat, dtype=float) - self.lat0) * M_PER_DEG
        return x, y

    def seconds(self, time: pd.Timestamp | ArrayLike) -> NDArray[np.float64]:
        """Seconds since the start of the month of (UTC, tz-naive) times."""
        if isinstance(time, pd.Timestamp):
            return np.array([(time - self.start) / pd.Timedelta(seconds=1)])
        return np.asarray((pd.DatetimeIndex(np.atleast_1d(time)) - self.start).total_seconds(), dtype=float)

    # --- fields at points ---
    def state(self, zeta_m: ArrayLike, lat: ArrayLike, lon: ArrayLike, t_s: ArrayLike) -> State:
        """u, v (m/s), height offset (m) and d offset / d zeta at log-pressure height `zeta_m` (m),
        latitude/longitude (deg) and time `t_s` (s since the month's start); broadcast together."""
        zeta = np.asarray(zeta_m, dtype=float)
        x, y = self.xy_m(lat, lon)
        h = 50.0
        clim_off = self.climate.height_offset(zeta, lat)
        clim_slope = (self.climate.height_offset(zeta + h, lat) - self.climate.height_offset(zeta - h, lat)) / (2 * h)
        st = State(self.climate.u(zeta, lat) + self.bias_ms[0], np.zeros_like(clim_off) + self.bias_ms[1],
                   clim_off, clim_slope)
        for an in self.anomalies:
            st = st + an.at_points(x, y, zeta, t_s)
        return st

    def wind(self, zeta_m: ArrayLike, lat: ArrayLike, lon: ArrayLike, t_s: ArrayLike) -> tuple[NDArray, NDArray]:
        """(u, v) in m/s at log-pressure height `zeta_m` (m), lat/lon (deg), time `t_s` (s)."""
        st = self.state(zeta_m, lat, lon, t_s)
        return st.u, st.v

    def height_offset(self, zeta_m: ArrayLike, lat: ArrayLike, lon: ArrayLike, t_s: ArrayLike) -> NDArray:
        """Geopotential height of the pressure surface at `zeta_m` minus zeta (m)."""
        return self.state(zeta_m, lat, lon, t_s).offset

    def geopotential_height(self, p_hpa: ArrayLike, lat: ArrayLike, lon: ArrayLike, t_s: ArrayLike) -> NDArray:
        """Geopotential height (m) of pressure `p_hpa` (hPa)."""
        zeta = self.climate.zeta_of_pressure(p_hpa)
        return zeta + self.height_offset(zeta, lat, lon, t_s)

    def at_heights(self, z_m: ArrayLike, lat: ArrayLike, lon: ArrayLike, t_s: ArrayLike) -> tuple[NDArray, State]:
        """Log-pressure height (m) of the pressure at geopotential height `z_m` (m), and the state there.

        Solves zeta + offset(zeta) = z by one Newton step from the climatological guess
        (the remaining error is well below a metre).
        """
        z = np.asarray(z_m, dtype=float)
        zeta = z - self.climate.height_offset(z, lat)
        st = self.state(zeta, lat, lon, t_s)
        zeta = zeta - (zeta + st.offset - z) / (1.0 + st.slope)
        return zeta, self.state(zeta, lat, lon, t_s)

    def temperature(self, zeta_m: ArrayLike, lat: ArrayLike, lon: ArrayLike, t_s: ArrayLike,
                    state: State | None = None) -> NDArray:
        """Temperature (K) at `zeta_m`, hydrostatic with the heights: T_ref (1 + d offset/d zeta)."""
        st = state if state is not None else self.state(zeta_m, lat, lon, t_s)
        return self.climate.temperature(zeta_m) * (1.0 + st.slope)

    # --- fields on a grid ---
    def on_pressure_grid(self, levels_hpa: ArrayLike, lats: ArrayLike, lons: ArrayLike,
                         t_s: ArrayLike) -> dict[str, NDArray[np.float64]]:
        """u, v (m/s) and geopotential height `height_m` (m) on the grid (time, level, lat, lon)."""
        lats = np.asarray(lats, dtype=float)
        lons = np.asarray(lons, dtype=float)
        zeta = self.climate.zeta_of_pressure(levels_hpa)
        x, _ = self.xy_m(self.lat0, lons)
        _, y = self.xy_m(lats, self.lon0)
        t = np.asarray(t_s, dtype=float)
        shape = (len(t), len(zeta), len(lats), len(lons))
        u = np.broadcast_to(self.climate.u(zeta[:, None], lats[None, :])[None, :, :, None], shape) + self.bias_ms[0]
        v = np.full(shape, self.bias_ms[1])
        dz = np.broadcast_to(self.climate.height_offset(zeta[:, None], lats[None, :])[None, :, :, None], shape)
        for an in self.anomalies:
            du, dv, ddz = an.on_grid(x, y, zeta, t)
            u, v, dz = u + du, v + dv, dz + ddz
        return {"u": u, "v": v, "height_m": zeta[None, :, None, None] + dz}
