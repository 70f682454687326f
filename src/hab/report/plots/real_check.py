"""Figures of the real-data check: the offline source inside the real interannual spread, and ERA5
against radiosonde by month (tables of `hab.score.real_check`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from hab.report.plots.results import _grid, _save
from hab.score.climatology import STATISTICS

MONTH_NAMES = ("Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul", "Aug", "Sep", "Oct", "Nov", "Dec")
_UNITS = {"speed": "m/s", "score_mean_positive": "score", "score_zero": "share", "opposing": "share", "calm": "share"}


def _unit(statistic: str) -> str:
    return next((u for k, u in _UNITS.items() if statistic.startswith(k)), "")


def plot_offline_vs_real(compare: pd.DataFrame, path: str | Path) -> None:
    """One panel per statistic: per calendar month the real range over the years (bar: min to max,
    dot: median) and the offline value (cross, red when outside the range); one station's rows."""
    stations = sorted(compare["station"].unique())
    stats = [s for s in STATISTICS if s in set(compare["statistic"])]
    fig, axes = _grid(len(stats), ncols=3)
    for ax, stat in zip(axes, stats):
        for k, station in enumerate(stations):
            g = compare[(compare["statistic"] == stat) & (compare["station"] == station)].sort_values("month")
            x = g["month"].to_numpy(int) + 0.15 * (k - (len(stations) - 1) / 2)
            ax.vlines(x, g["real_min"], g["real_max"], color="0.45", lw=5, alpha=0.6,
                      label=f"real {station}, min-max over years" if k == 0 else None)
            ax.plot(x, g["real_median"], "o", color="0.15", ms=4, label="real median" if k == 0 else None)
            inside = g["inside"].astype(bool).to_numpy()
            ax.plot(x[inside], g["offline"].to_numpy()[inside], "x", color="tab:blue", ms=8, mew=2,
                    label="offline, inside" if k == 0 else None)
            ax.plot(x[~inside], g["offline"].to_numpy()[~inside], "x", color="tab:red", ms=8, mew=2,
                    label="offline, outside" if k == 0 else None)
        months = sorted(compare["month"].astype(int).unique())
        ax.set_xticks(months, [MONTH_NAMES[m - 1] for m in months])
        ax.set_title(stat.replace("_", " "), fontsize=10)
        ax.set_ylabel(_unit(stat))
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, loc="best")
    fig.suptitle(f"Offline source against real soundings at {', '.join(stations)} (one station's column: the "
                 "vertical profile and its variability, not the horizontal structure)", fontsize=11)
    _save(fig, path)


def plot_era5_vs_radiosonde(era5: pd.DataFrame, path: str | Path) -> None:
    """Mean wrapped direction difference ERA5 - radiosonde (deg) by month, one panel per band, a line
    per station (solid: real tables; dashed: the offline source at that station); last panels: the
    share of zero opposing-wind scores of the ERA5 and radiosonde columns."""
    angle = era5[era5["statistic"] == "angle_mean"]
    bands = list(dict.fromkeys(angle["band"]))
    panels = [*bands, "score_zero_era5", "score_zero_radiosonde"]
    fig, axes = _grid(len(panels), ncols=4)
    colours = {s: f"C{i}" for i, s in enumerate(sorted(era5["station"].unique()))}
    for ax, panel in zip(axes, panels):
        rows = angle[angle["band"] == panel] if panel in bands else era5[era5["statistic"] == panel]
        for (source, station), g in rows.groupby(["source", "station"]):
            g = g.sort_values("month")
            x = pd.to_datetime(g["month"]).dt.month.to_numpy()
            ax.plot(x, g["value"], "-" if source == "real" else "--", marker="o" if source == "real" else "s",
                    ms=3, color=colours[station], label=f"{station} {source}")
        ax.set_xticks(range(1, 13), [m[0] for m in MONTH_NAMES])
        ax.set_title(panel if panel in bands else panel.replace("_", " "), fontsize=10)
        ax.set_ylabel("deg" if panel in bands else "share")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, ncol=2)
    fig.suptitle("ERA5 against radiosonde, 2023: mean |direction difference| by band, and zero-score shares",
                 fontsize=11)
    _save(fig, path)


def plot_real_check_files(compare_csv: str | Path, era5_csv: str | Path, compare_png: str | Path,
                          era5_png: str | Path) -> None:
    """Both figures from the tables' CSVs."""
    plot_offline_vs_real(pd.read_csv(compare_csv), compare_png)
    era5 = pd.read_csv(era5_csv)
    plot_era5_vs_radiosonde(era5[np.isfinite(era5["value"])], era5_png)
