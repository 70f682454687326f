"""ERA5 against radiosonde at a station: direction differences by altitude band, and the opposing-wind
score of each column, from direction tables (`hab.sources.radiowinds.DirectionTable`).

The real tables are the paper authors' RadioWinds tables; the offline counterpart builds the same
two tables from the offline source at the same station and times (`offline_tables`), so both go
through these functions like for like.

- ``angle_mean`` / ``angle_sd`` (deg) per band: the wrapped absolute difference of the ERA5
  direction at each ERA5 height and the radiosonde direction of the 500 m bin holding that height
  (a bin labelled h holds (h - 500, h]), over every (ascent, height) where both exist; the paper's
  "mean angular difference". The band ``50hPa`` is `LEVEL_WINDOW_M` around the 50 hPa height.
- ``score_zero`` / ``score_mean_positive`` per source: the paper's opposing-wind score of one
  column per ascent (`hab.score.algorithm.column_scores`, `score.n_bins` bins, directions only):
  the ERA5 column at its heights nearest the pipeline's forecast pressure levels
  (`era5.pressure_levels_hpa`, heights from the US Standard Atmosphere 1976), the radiosonde column
  on its 500 m bins whose centres lie in the flight layer. Levels below the ERA5 table's lowest
  height collapse onto it (counted once). Only complete ERA5 columns and radiosonde columns with
  at least `MIN_BINS_SHARE` of their bins count.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike, NDArray

from hab.core.config import Config, Station
from hab.score.algorithm import column_scores
from hab.sources.radiowinds import DirectionTable

BANDS_KM: tuple[tuple[float, float], ...] = ((15.0, 18.0), (18.0, 22.0), (22.0, 26.0), (26.0, 28.5))
LEVEL_WINDOW_M = 750.0
RS_BIN_M = 500.0
MIN_BINS_SHARE = 0.8

# US Standard Atmosphere 1976 up to 47 km: base height (m), base temperature (K), lapse rate (K/m), base pressure (hPa)
_USSA = ((0.0, 288.15, -0.0065, 1013.25), (11000.0, 216.65, 0.0, 226.321), (20000.0, 216.65, 0.001, 54.7489),
         (32000.0, 228.65, 0.0028, 8.68019))
_G0, _R = 9.80665, 287.053


def standard_height_m(p_hpa: ArrayLike) -> NDArray[np.float64]:
    """Geopotential height (m) of pressure `p_hpa` (hPa) in the US Standard Atmosphere 1976 (1-1013 hPa)."""
    p = np.atleast_1d(np.asarray(p_hpa, dtype=float))
    if np.any((p < 1.0) | (p > 1013.25)):
        raise ValueError(f"pressure outside 1-1013.25 hPa: {p[(p < 1.0) | (p > 1013.25)][0]:g}")
    out = np.empty_like(p)
    for i, pi in enumerate(p):
        h0, t0, lapse, p0 = next(layer for layer in reversed(_USSA) if pi <= layer[3])
        if lapse == 0.0:
            out[i] = h0 - _R * t0 / _G0 * np.log(pi / p0)
        else:
            out[i] = h0 + t0 / lapse * ((pi / p0) ** (-_R * lapse / _G0) - 1.0)
    return out


def wrapped_difference_deg(a: ArrayLike, b: ArrayLike) -> NDArray[np.float64]:
    """|a - b| wrapped to [0, 180] deg."""
    d = np.abs(np.asarray(a, dtype=float) - np.asarray(b, dtype=float)) % 360.0
    return np.minimum(d, 360.0 - d)


def direction_score(direction_from_deg: NDArray, n_bins: int) -> NDArray[np.float64]:
    """The opposing-wind score of columns of directions (deg, FROM; (columns, levels), NaN = none)."""
    rad = np.radians(direction_from_deg)
    return column_scores(-np.sin(rad), -np.cos(rad), n_bins)


def common_times(rs: DirectionTable, era5: DirectionTable) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """Row indices of the times in both tables, in time order."""
    both = rs.times.intersection(era5.times).sort_values()
    return rs.times.get_indexer(both), era5.times.get_indexer(both)


def rs_bin_index(rs: DirectionTable, heights_m: NDArray) -> NDArray[np.intp]:
    """Column of `rs` whose 500 m bin (label - 500, label] holds each height (-1 where none)."""
    labels = rs.heights_m
    j = np.searchsorted(labels, heights_m, side="left")
    ok = (j < labels.size)
    jc = np.minimum(j, labels.size - 1)
    ok &= heights_m > labels[jc] - RS_BIN_M
    return np.where(ok, jc, -1)


def band_masks(heights_m: NDArray, level_50hpa_m: float) -> dict[str, NDArray[np.bool_]]:
    """Band name -> which heights (m) it holds: `BANDS_KM` and the window around the 50 hPa height."""
    out = {f"{lo:g}-{hi:g}km": (heights_m >= lo * 1000.0) & (heights_m < hi * 1000.0) for lo, hi in BANDS_KM}
    out["50hPa"] = np.abs(heights_m - level_50hpa_m) <= LEVEL_WINDOW_M
    return out


def forecast_columns(era5: DirectionTable, cfg: Config) -> NDArray[np.intp]:
    """Columns of `era5` nearest the heights of `era5.pressure_levels_hpa` (unique, ascending), among
    the columns filled in at least `MIN_BINS_SHARE` of the table's rows (the table's end columns are
    mostly blank: its header heights are means, and a row's own heights may fall outside them)."""
    target = standard_height_m(cfg.era5.pressure_levels_hpa)
    filled = np.flatnonzero(np.isfinite(era5.direction_deg).mean(axis=0) >= MIN_BINS_SHARE)
    if filled.size == 0:
        raise ValueError(f"{era5.source}: no column filled in {MIN_BINS_SHARE:.0%} of the rows")
    return np.unique([int(filled[np.argmin(np.abs(era5.heights_m[filled] - h))]) for h in target])


def month_comparison(rs: DirectionTable, era5: DirectionTable, cfg: Config, cols: NDArray[np.intp]) -> pd.DataFrame:
    """Long rows (statistic, band, value, n) of one month's tables of one station (see the module
    docstring); `cols` are the ERA5 columns of the forecast score (`forecast_columns`)."""
    ir, ie = common_times(rs, era5)
    rows = []
    level50 = float(standard_height_m([50.0])[0])
    j = rs_bin_index(rs, era5.heights_m)
    has = j >= 0
    a = era5.direction_deg[ie][:, has]
    b = rs.direction_deg[ir][:, j[has]]
    diff = wrapped_difference_deg(a, b)
    for band, mask in band_masks(era5.heights_m[has], level50).items():
        d = diff[:, mask]
        d = d[np.isfinite(d)]
        rows.append({"statistic": "angle_mean", "band": band, "value": float(d.mean()) if d.size else np.nan,
                     "n": int(d.size)})
        rows.append({"statistic": "angle_sd", "band": band, "value": float(d.std(ddof=1)) if d.size > 1 else np.nan,
                     "n": int(d.size)})
    e = era5.direction_deg[ie][:, cols]
    e = e[np.isfinite(e).all(axis=1)]
    centres = rs.heights_m - RS_BIN_M / 2.0
    flight = (centres >= cfg.winds.altitude_min_m) & (centres <= cfg.winds.altitude_max_m)
    r = rs.direction_deg[ir][:, flight]
    r = r[np.isfinite(r).mean(axis=1) >= MIN_BINS_SHARE] if r.size else r
    for source, cols_dir in (("era5", e), ("radiosonde", r)):
        s = direction_score(cols_dir, cfg.score.n_bins) if cols_dir.shape[0] else np.zeros(0)
        pos = s[s > 0]
        rows.append({"statistic": f"score_zero_{source}", "band": "flight layer",
                     "value": float(np.mean(s == 0)) if s.size else np.nan, "n": int(s.size)})
        rows.append({"statistic": f"score_mean_positive_{source}", "band": "flight layer",
                     "value": float(pos.mean()) if pos.size else np.nan, "n": int(pos.size)})
    return pd.DataFrame(rows, columns=["statistic", "band", "value", "n"])


def station_comparison(rs: DirectionTable, era5: DirectionTable, cfg: Config, source: str,
                       cols: NDArray[np.intp] | None = None) -> pd.DataFrame:
    """`month_comparison` for every month the two tables share; columns source, station, month, statistic,
    band, value, n (month as YYYY-MM). `cols`: the ERA5 columns of the score (default: `forecast_columns`
    of the whole table; the offline counterpart takes the real table's)."""
    cols = forecast_columns(era5, cfg) if cols is None else cols
    months = sorted(set(rs.times.strftime("%Y-%m")) & set(era5.times.strftime("%Y-%m")))
    frames = []
    for m in months:
        part = month_comparison(rs.month(m), era5.month(m), cfg, cols)
        part.insert(0, "month", m)
        frames.append(part)
    out = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=["month", "statistic", "band",
                                                                                  "value", "n"])
    out.insert(0, "station", rs.station)
    out.insert(0, "source", source)
    return out


# --- the offline counterpart -------------------------------------------------------------------


def bin_directions(height_m: NDArray, direction_from_deg: NDArray, labels_m: NDArray) -> NDArray[np.float64]:
    """Circular mean direction (deg, FROM) of the levels in each 500 m bin (label - 500, label]; NaN if none."""
    ok = np.isfinite(height_m) & np.isfinite(direction_from_deg)
    h, d = height_m[ok], np.radians(direction_from_deg[ok])
    j = np.searchsorted(labels_m, h, side="left")
    inside = (j < labels_m.size) & (h > labels_m[np.minimum(j, labels_m.size - 1)] - RS_BIN_M)
    s = np.bincount(j[inside], np.sin(d[inside]), labels_m.size)
    c = np.bincount(j[inside], np.cos(d[inside]), labels_m.size)
    n = np.bincount(j[inside], minlength=labels_m.size)
    return np.where(n > 0, np.round(np.degrees(np.arctan2(s, c)), 9) % 360.0, np.nan)


def offline_tables(cfg: Config, station: Station, months: list[str], like: tuple[DirectionTable, DirectionTable]
                   ) -> tuple[DirectionTable, DirectionTable]:
    """The offline source's radiosonde and ERA5 tables at `station`, for `months` at the config's
    sounding hours, on the bins and heights of the real tables `like` (radiosonde, era5).

    The radiosonde table bins each offline ascent (after the level QC, as real pages are read);
    the ERA5 table reads the offline ERA5 view (`hab.sources.offline.era5_view`) at the real ERA5
    table's heights over the station. An ascent the offline source leaves missing or the QC
    rejects is missing from both tables, as in the real ones.
    """
    from hab.core.geo import wind_direction_from_deg
    from hab.core.months import month_times
    from hab.sources.offline import ascent_frames, era5_view

    rs_like, era5_like = like
    z = era5_like.heights_m
    times, rs_rows, era5_rows = [], [], []
    for month in months:
        view = era5_view(cfg, month)
        for df in ascent_frames(cfg, station, month_times(month, cfg.soundings.hours_utc)):
            t = pd.Timestamp(df["time"].iloc[0])
            rs_rows.append(bin_directions(df["height_m"].to_numpy(float), df["direction_deg"].to_numpy(float),
                                          rs_like.heights_m))
            _zeta, st = view.at_heights(z, np.full(z.size, station.lat), np.full(z.size, station.lon),
                                        np.full(z.size, view.seconds(t)[0]))
            era5_rows.append(wind_direction_from_deg(st.u, st.v))
            times.append(t)
    index = pd.DatetimeIndex(times)
    src = f"offline source at {station.id}"
    return (DirectionTable(station.id, "radiosonde", src, index, rs_like.heights_m, np.vstack(rs_rows)),
            DirectionTable(station.id, "era5", src, index, era5_like.heights_m, np.vstack(era5_rows)))


def tolerance_check(table: pd.DataFrame, statistics: tuple[str, ...] = ("angle_mean", "score_zero_era5",
                                                                        "score_zero_radiosonde")) -> pd.DataFrame:
    """The offline rows of an ``era5_vs_radiosonde`` table against the real ones of the same station,
    month, statistic and band: within tolerance when |offline - real| <= the real station's median
    month-to-month change of that statistic over its year (one number per statistic and station, over
    its bands): about the noise of one month of one station's ascents. Columns station, month,
    statistic, band, real, offline, tolerance, within."""
    t = table[table["statistic"].isin(statistics)]
    real = t[t["source"] == "real"]
    off = t[t["source"] == "offline"]
    keys = ["station", "month", "statistic", "band"]
    j = real.merge(off, on=keys, suffixes=("_real", "_offline"))[[*keys, "value_real", "value_offline"]]
    j = j.rename(columns={"value_real": "real", "value_offline": "offline"})
    tol = {}
    for (station, stat), g in real.groupby(["station", "statistic"]):
        wide = g.pivot_table(index="month", columns="band", values="value").sort_index()
        tol[(station, stat)] = float(np.nanmedian(wide.diff().abs().to_numpy()))
    j["tolerance"] = [tol[(s, st)] for s, st in zip(j["station"], j["statistic"])]
    j["within"] = (j["offline"] - j["real"]).abs() <= j["tolerance"]
    return j.reset_index(drop=True)
