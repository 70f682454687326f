"""Wind climatology of a station's ascents, real or offline, through hab's own QC and binning.

Each ascent (a canonical frame of `hab.sources.soundings`, after the level QC) is binned onto the
synthetic cube's 250 m lattice (`hab.winds.binning.bin_ascent`), extended to `TOP_M` so that the
bands above the flight layer can be seen. Per (year, month) of a station the statistics are:

- ``score_zero`` / ``score_mean_positive``: the paper's opposing-wind score of each ascent's column
  over the flight layer (`winds.altitude_min_m` to `altitude_max_m`; `hab.score.algorithm.column_scores`,
  one snapshot, `score.n_bins` bins): the share of columns scoring 0, the mean of the positive scores;
- ``opposing_<lo>_<hi>km``: the share of columns with at least one opposing pair inside that band;
- ``speed_p<q>_<h>km``: the q-th percentile of the binned wind speed (m/s) at height h, over ascents;
- ``calm``: the share of columns with a bin slower than `CALM_MS` in the flight layer.

A column counts for a statistic when it has data in at least `MIN_COVERAGE` of the bins concerned
(an early burst leaves the top empty); ``n`` is the number of columns that counted. The same
function serves the real pages and the offline source's soundings at the same station, so the two
are compared like for like (`hab.score.real_check`).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from hab.core.config import Config
from hab.score.algorithm import column_scores
from hab.winds.binning import bin_ascent

TOP_M = 30000.0  # the lattice reaches this high (m) so that the 26-30 km band is seen
BANDS_KM: tuple[tuple[float, float], ...] = ((18.0, 22.0), (22.0, 26.0), (26.0, 30.0))
SPEED_HEIGHTS_KM: tuple[float, ...] = (20.0, 24.0, 28.0)
SPEED_PERCENTILES: tuple[int, ...] = (10, 50, 90)
CALM_MS = 2.0
MIN_COVERAGE = 0.8

STATISTICS: tuple[str, ...] = (
    "score_zero", "score_mean_positive",
    *(f"opposing_{lo:g}_{hi:g}km" for lo, hi in BANDS_KM),
    *(f"speed_p{q}_{h:g}km" for h in SPEED_HEIGHTS_KM for q in SPEED_PERCENTILES),
    "calm",
)


def lattice_m(cfg: Config) -> NDArray[np.float64]:
    """Bin centres (m): the synthetic cube's levels from `winds.altitude_min_m`, `winds.bin_m` apart, to `TOP_M`."""
    w = cfg.winds
    n = int(round((max(TOP_M, w.altitude_max_m) - w.altitude_min_m) / w.bin_m))
    return w.altitude_min_m + w.bin_m * np.arange(n + 1, dtype=np.float64)


def binned_columns(frames: Iterable[pd.DataFrame], levels_m: NDArray[np.float64]) -> tuple[NDArray, NDArray]:
    """u, v (m/s), shape (ascents, levels), of canonical ascents binned onto `levels_m` (NaN = no data)."""
    us, vs = [], []
    for df in frames:
        u, v = bin_ascent(df["height_m"].to_numpy(float), df["u_ms"].to_numpy(float), df["v_ms"].to_numpy(float),
                          levels_m, where=f"{df['station'].iloc[0]} {pd.Timestamp(df['time'].iloc[0]):%Y-%m-%d %HZ}")
        us.append(u)
        vs.append(v)
    if not us:
        empty = np.empty((0, levels_m.size))
        return empty, empty.copy()
    return np.vstack(us), np.vstack(vs)


def _covered(u: NDArray, sel: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """Columns with data in at least `MIN_COVERAGE` of the bins `sel`."""
    return np.isfinite(u[:, sel]).mean(axis=1) >= MIN_COVERAGE


def column_statistics(u: NDArray, v: NDArray, levels_m: NDArray, cfg: Config) -> dict[str, tuple[float, int]]:
    """Every statistic of `STATISTICS` of binned columns u, v (m/s, (ascents, levels)): name -> (value, n).

    A statistic that no column covers is NaN with n = 0.
    """
    out: dict[str, tuple[float, int]] = {}
    nan = (float("nan"), 0)
    flight = (levels_m >= cfg.winds.altitude_min_m) & (levels_m <= cfg.winds.altitude_max_m)
    ok = _covered(u, flight) if u.shape[0] else np.zeros(0, bool)
    if ok.any():
        s = column_scores(u[ok][:, flight], v[ok][:, flight], cfg.score.n_bins, cfg.score.min_speed_ms)
        out["score_zero"] = (float(np.mean(s == 0)), int(ok.sum()))
        pos = s[s > 0]
        out["score_mean_positive"] = (float(pos.mean()), int(pos.size)) if pos.size else nan
        speed = np.hypot(u[ok][:, flight], v[ok][:, flight])
        with np.errstate(invalid="ignore"):
            out["calm"] = (float(np.mean(np.nanmin(speed, axis=1) < CALM_MS)), int(ok.sum()))
    else:
        out["score_zero"] = out["score_mean_positive"] = out["calm"] = nan
    for lo, hi in BANDS_KM:
        sel = (levels_m >= lo * 1000.0) & (levels_m <= hi * 1000.0)
        ok = _covered(u, sel) if u.shape[0] else np.zeros(0, bool)
        name = f"opposing_{lo:g}_{hi:g}km"
        if ok.any():
            s = column_scores(u[ok][:, sel], v[ok][:, sel], cfg.score.n_bins, cfg.score.min_speed_ms)
            out[name] = (float(np.mean(s > 0)), int(ok.sum()))
        else:
            out[name] = nan
    for h in SPEED_HEIGHTS_KM:
        j = int(np.argmin(np.abs(levels_m - h * 1000.0)))
        speed = np.hypot(u[:, j], v[:, j]) if u.shape[0] else np.zeros(0)
        speed = speed[np.isfinite(speed)]
        for q in SPEED_PERCENTILES:
            out[f"speed_p{q}_{h:g}km"] = (float(np.percentile(speed, q)), int(speed.size)) if speed.size else nan
    return {k: out[k] for k in STATISTICS}


def month_statistics(frames: Sequence[pd.DataFrame], cfg: Config, by_year: bool = True) -> pd.DataFrame:
    """A long table (station, year, month, statistic, value, n, ascents) of canonical ascents of any
    stations and months, one group per (station, year, calendar month); with ``by_year=False`` one
    group per (station, calendar month), the years pooled (year -1), as the offline value of
    `compare_with_real`."""
    levels = lattice_m(cfg)
    groups: dict[tuple[str, int, int], list[pd.DataFrame]] = {}
    for df in frames:
        t = pd.Timestamp(df["time"].iloc[0])
        groups.setdefault((str(df["station"].iloc[0]), t.year if by_year else -1, t.month), []).append(df)
    rows = []
    for (station, year, month), group in sorted(groups.items()):
        u, v = binned_columns(group, levels)
        for name, (value, n) in column_statistics(u, v, levels, cfg).items():
            rows.append({"station": station, "year": year, "month": month, "statistic": name, "value": value,
                         "n": n, "ascents": len(group)})
    return pd.DataFrame(rows, columns=["station", "year", "month", "statistic", "value", "n", "ascents"])


def compare_with_real(real: pd.DataFrame, offline: pd.DataFrame) -> pd.DataFrame:
    """Per (station, calendar month, statistic): the real values' min, median and max over the years,
    the years, the offline value (its ascents pooled over the years it was made for, as one sample:
    `month_statistics` with ``by_year=False``), and whether the offline value lies inside the real range."""
    g = real.dropna(subset=["value"]).groupby(["station", "month", "statistic"], sort=False)["value"]
    spread = g.agg(real_min="min", real_median="median", real_max="max", real_years="count").reset_index()
    out = spread.merge(offline.rename(columns={"value": "offline", "n": "offline_n"})[
        ["station", "month", "statistic", "offline", "offline_n"]], on=["station", "month", "statistic"], how="left")
    out["inside"] = (out["offline"] >= out["real_min"]) & (out["offline"] <= out["real_max"])
    order = {s: i for i, s in enumerate(STATISTICS)}
    out = out.sort_values(["station", "month", "statistic"], key=lambda c: c.map(order) if c.name == "statistic" else c)
    return out.reset_index(drop=True)

