"""The offline source's regional climatologies: the tables the nature run is built on.

One `ClimateTables` per region kind (`region.climate` in the config): the monthly zonal-wind and
temperature profiles, the anomalies' amplitude with height and season, their spectra, and (in the
tropics) the quasi-biennial oscillation. Sources and how far to trust each number are in
docs/offline-source.md; the model that turns a table into winds, heights and temperatures is
`hab.sources.nature`.

Units: km (table heights), m/s, m/s per degree of latitude, K, days, months.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from numpy.typing import NDArray

OMEGA = 7.292115e-5  # s-1, Earth's rotation rate

# Anchor months of every table; other months are interpolated periodically between them.
ANCHOR_MONTHS = (1, 4, 7, 9, 10)
# Heights (km) of the wind and envelope knots.
WIND_KNOTS_KM = np.array([0, 3, 6, 9, 11, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30], dtype=float)


@dataclass(frozen=True, eq=False)
class ClimateTables:
    """A region's climatology: rows are the anchor months, columns the knots of `WIND_KNOTS_KM`.

    `temperature`: per anchor month sea-level T (K), tropopause height (km) and T (K), T at 20,
    25 and 30 km (K). `stream`: extra names of the region's random streams (none for the
    south-western tables, whose draws predate the other regions)."""

    name: str
    ref_lat: float  # deg N: latitude of the profiles (the local plane's cos and the jet's slope)
    coriolis_lat: float  # deg N: where the balanced heights take their Coriolis parameter
    u_ms: NDArray[np.float64]
    dudlat_ms_per_deg: NDArray[np.float64]
    temperature: NDArray[np.float64]
    envelope: NDArray[np.float64]
    season_factor: NDArray[np.float64]
    planetary_factor: NDArray[np.float64]
    planetary_envelope: NDArray[np.float64]
    planetary_horizontal_km: tuple[float, float]
    planetary_vertical_m: tuple[float, float]
    planetary_period_days: tuple[float, float]
    # the small-scale modes' spectrum (log-uniform ranges; periods of either sign), alike in both regions
    horizontal_km: tuple[float, float] = (300.0, 4000.0)
    vertical_m: tuple[float, float] = (1500.0, 12000.0)
    period_days: tuple[float, float] = (1.0, 10.0)
    stream: tuple[str, ...] = ()
    # the quasi-biennial oscillation: amplitude (m/s) at the knots, period (months), downward phase
    # speed (km per month) and the month (YYYY-MM) whose westerly maximum sits at `qbo_ref_km`
    qbo_amplitude_ms: NDArray[np.float64] | None = None
    qbo_period_months: float = 28.0
    qbo_descent_km_per_month: float = 1.0
    qbo_ref_month: str = "2023-01"
    qbo_ref_km: float = 24.0

    @property
    def f0(self) -> float:
        """Coriolis parameter (s-1) of the balanced heights."""
        return float(2.0 * OMEGA * np.sin(np.radians(self.coriolis_lat)))

    def qbo_ms(self, start: pd.Timestamp) -> NDArray[np.float64]:
        """The QBO's zonal wind (m/s) at the knots in the month starting at `start` (zeros without one).

        A downward-propagating wave: u = A(z) cos(2 pi (months / P + (z - z_ref) / (c P))), the
        phase fronts descending at c km per month; constant within a month (it moves ~1 km a month).
        """
        if self.qbo_amplitude_ms is None:
            return np.zeros_like(WIND_KNOTS_KM)
        ref = pd.Timestamp(self.qbo_ref_month + "-01")
        months = (start.year - ref.year) * 12 + (start.month - ref.month)
        wavelength_km = self.qbo_descent_km_per_month * self.qbo_period_months
        phase = 2 * np.pi * (months / self.qbo_period_months + (WIND_KNOTS_KM - self.qbo_ref_km) / wavelength_km)
        return self.qbo_amplitude_ms * np.cos(phase)


# --- the south-western USA (30-45 N): docs/offline-source.md, "Climatology" ----------------
SOUTHWEST = ClimateTables(
    name="southwest",
    ref_lat=35.0,
    coriolis_lat=35.0,
    # zonal wind u (m/s) at 35 N. January, April, July and October: fitted to the real Tucson
    # (72274, 32.2 N) soundings of 2016-2019 (resources/real/tucson): their mean u at each knot,
    # moved to 35 N with du/dlat below; September: the TUS 2019-09 fixture (docs/offline-source.md)
    u_ms=np.array([
        [-0.2, 5.5, 15.1, 21.3, 26.4, 28.0, 26.3, 21.2, 12.4, 4.8, 0.9, -0.3, 1.2, 4.3, 8.4],  # January
        [2.1, 5.4, 14.1, 21.4, 27.1, 29.3, 27.5, 21.8, 12.5, 5.6, 2.3, 2.0, 3.1, 6.0, 10.4],  # April
        [0.9, 1.1, -1.1, 2.5, 4.9, 6.2, 5.9, 2.2, -3.4, -9.0, -12.3, -14.9, -15.9, -17.5, -18.9],  # July
        [0, 2, 4, 8, 13, 15, 15, 10, 2, -4, -8, -11, -13, -14, -14],  # September
        [-0.6, 4.1, 11.3, 17.4, 22.6, 24.6, 24.5, 17.7, 8.3, 4.1, 1.3, 0.2, 0.7, 3.3, 6.1],  # October
    ], dtype=float),
    # du/dlat (m/s per deg, positive: more westerly to the north). Above 16 km in January, July and
    # October: fitted to Salt Lake City's (40.8 N) 2023 radiosonde directions, their opposing-wind
    # score and ERA5's direction agreement (a weak, opposing lower stratosphere in January, the
    # summer jet still westerly at 15-18 km in July, coherent westerlies aloft in October)
    dudlat_ms_per_deg=np.array([
        [0, 0, 0, -0.5, -1.0, -1.0, -0.5, -0.3, -0.3, -0.3, -0.2, 0, 0.3, 0.6, 1.0],
        [0, 0, 0.2, 0.3, 0.3, 0.3, 0.2, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1],
        [0, 0.2, 0.5, 0.8, 1.0, 1.2, 1.4, 1.3, 0.8, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3],
        [0, 0.2, 0.5, 0.8, 1.0, 1.0, 0.8, 0.5, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3],
        [0, 0.1, 0.3, 0.4, 0.4, 0.4, 0.3, 0.2, 0.3, 0.5, 0.5, 0.6, 0.6, 0.6, 0.6],
    ]),
    # T0, z_trop_km, T_trop, T20, T25, T30 at 35 N
    temperature=np.array([
        [284.0, 12.5, 214.0, 214.0, 218.0, 224.0],  # January
        [291.0, 14.5, 208.0, 213.0, 219.0, 226.0],  # April
        [302.0, 16.2, 201.0, 211.0, 220.0, 228.0],  # July
        [298.0, 16.5, 199.0, 211.0, 220.0, 227.0],  # September
        [294.0, 15.0, 205.0, 212.0, 219.0, 226.0],  # October
    ]),
    envelope=np.array([0.5, 0.8, 1.1, 1.5, 1.7, 1.7, 1.4, 1.1, 1.0, 1.0, 1.0, 1.05, 1.1, 1.2, 1.3]),
    # fitted to the real Tucson 2016-2019 wind speeds at 20-28 km and opposing shares per band:
    # less small-scale structure than first assumed, the winter's variability mostly in deep modes
    season_factor=np.array([0.4, 0.6, 0.8, 0.8, 0.45]),
    planetary_factor=np.array([1.2, 0.9, 0.3, 0.3, 0.9]),
    planetary_envelope=np.array([0.3, 0.4, 0.5, 0.5, 0.5, 0.5, 0.6, 0.7, 0.8, 1.0, 1.1, 1.2, 1.3, 1.4, 1.5]),
    planetary_horizontal_km=(2500.0, 8000.0),
    planetary_vertical_m=(10000.0, 30000.0),
    planetary_period_days=(5.0, 25.0),
)

# --- an equatorial region (5 S-10 N, the eastern Pacific and north-western South America) ---
# docs/offline-source.md, "The equatorial region". Weak mean winds in the flight layer, the QBO
# above 18 km, equatorial waves in place of the mid-latitude planetary waves.
EQUATORIAL = ClimateTables(
    name="equatorial",
    ref_lat=2.5,
    # f vanishes at the equator; balanced heights of the equatorial waves scale with f at about
    # the equatorial Rossby radius (~10 deg), not with f at the region's centre
    coriolis_lat=10.0,
    # zonal wind u (m/s) at 2.5 N without the QBO: the trades below 6 km, the upper-tropospheric
    # westerly duct of the eastern Pacific in boreal winter and spring, easterlies near the
    # tropopause and the weak mean easterlies of the equatorial stratosphere
    u_ms=np.array([
        [-4, -6, -4, 0, 3, 4, 2, -2, -5, -5, -6, -7, -8, -9, -10],  # January
        [-3, -5, -4, -1, 1, 2, 0, -3, -5, -5, -6, -7, -8, -9, -10],  # April
        [-5, -7, -5, -3, -4, -5, -7, -8, -7, -5, -6, -7, -8, -9, -10],  # July
        [-4, -6, -4, -2, -3, -4, -6, -7, -6, -5, -6, -7, -8, -9, -10],  # September
        [-4, -6, -4, -1, 0, 0, -2, -4, -5, -5, -6, -7, -8, -9, -10],  # October
    ], dtype=float),
    # no linear slope across the region: the QBO and the trades are nearly symmetric about the equator
    dudlat_ms_per_deg=np.zeros((5, len(WIND_KNOTS_KM))),
    # the tropical tropopause: high (16.5-17 km) and cold, coldest in boreal winter
    temperature=np.array([
        [299.0, 17.0, 191.0, 205.0, 220.0, 229.0],  # January
        [300.0, 16.8, 193.0, 206.0, 221.0, 230.0],  # April
        [299.0, 16.5, 196.0, 207.0, 221.0, 230.0],  # July
        [299.0, 16.6, 195.0, 206.0, 220.0, 229.0],  # September
        [299.0, 16.8, 194.0, 206.0, 220.0, 229.0],  # October
    ]),
    # no jet-level maximum; convectively coupled waves keep the upper troposphere disturbed
    envelope=np.array([0.5, 0.7, 0.9, 1.1, 1.2, 1.2, 1.2, 1.2, 1.1, 1.0, 1.0, 1.05, 1.1, 1.2, 1.3]),
    season_factor=np.array([1.0, 1.0, 1.0, 1.0, 1.0]),  # little seasonality in the tropics
    planetary_factor=np.array([0.8, 0.8, 0.8, 0.8, 0.8]),
    planetary_envelope=np.array([0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]),
    # Kelvin and mixed Rossby-gravity waves: planetary zonal scales, a few km deep, 4-20 days
    planetary_horizontal_km=(4000.0, 20000.0),
    planetary_vertical_m=(4000.0, 12000.0),
    planetary_period_days=(4.0, 20.0),
    stream=("equatorial",),
    qbo_amplitude_ms=np.array([0, 0, 0, 0, 0, 0, 0, 0, 6, 12, 16, 18, 18, 17, 15], dtype=float),
)

CLIMATES: dict[str, ClimateTables] = {t.name: t for t in (SOUTHWEST, EQUATORIAL)}


def climate_tables(name: str) -> ClimateTables:
    """The tables of climate `name` (ValueError naming the known ones)."""
    try:
        return CLIMATES[name]
    except KeyError:
        raise ValueError(f"unknown offline climate {name!r}; choose one of {sorted(CLIMATES)}") from None
