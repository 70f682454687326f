"""Figure of the soundings' quality control: station x month heatmaps of usable ascents, rejected and
missing ones, and the usable ascents' median top height."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from hab.report.plots.winds import _pyplot, _save


def qc_grids(table: pd.DataFrame, tops: pd.DataFrame) -> tuple[list[str], list[str], dict[str, np.ndarray]]:
    """Stations (in the table's order), months (sorted) and station x month arrays of the QC table
    (`hab.sources.qc.station_table` rows): `usable` (ok / ascents), `ok`, `ascents`, `rejected`,
    `missing`, `drops` (ok with levels dropped) and `top_km`, the median top height (km) of the ok
    ascents in `tops` (month, station, top_height_m); NaN where a station has no row that month."""
    stations = list(dict.fromkeys(table["station"]))
    months = sorted(table["month"].unique())
    shape = (len(stations), len(months))
    grids = {k: np.full(shape, np.nan) for k in ("usable", "ok", "ascents", "rejected", "missing", "drops", "top_km")}
    for row in table.itertuples(index=False):
        i, j = stations.index(row.station), months.index(row.month)
        grids["ascents"][i, j] = row.ascents
        grids["ok"][i, j] = row.ok
        grids["rejected"][i, j] = row.rejected
        grids["missing"][i, j] = row.missing
        grids["drops"][i, j] = row.ok_with_drops
        grids["usable"][i, j] = row.ok / row.ascents if row.ascents else np.nan
        top = tops.loc[(tops["month"] == row.month) & (tops["station"] == row.station), "top_height_m"]
        grids["top_km"][i, j] = float(top.median()) / 1000.0 if len(top) else np.nan
    return stations, months, grids


def plot_soundings_qc(table: pd.DataFrame, tops: pd.DataFrame, layer_m: tuple[float, float], path: str | Path) -> None:
    """Three station x month heatmaps to the PNG `path` (atomic): the share of ascents usable (ok /
    ascents, the count in each cell), the ascents rejected and missing (`r/m` in each cell, coloured by
    their share), and the median top height (km) of the ok ascents, a cell marked where it is below
    the top of the flight layer `layer_m` (m). One row per station, one column per month, so the
    figure keeps its size and its labels' size whatever the number of station-months."""
    if table.empty:
        raise ValueError("soundings QC table is empty: nothing to plot")
    plt = _pyplot()
    stations, months, g = qc_grids(table, tops)
    ns, nm = len(stations), len(months)
    cell_w = 0.62 if nm > 2 else 0.9
    fig, axes = plt.subplots(1, 3, figsize=(max(7.5, 3 * (cell_w * nm + 1.3)), 0.27 * ns + 1.9), sharey=True)
    lost = np.divide(g["rejected"] + g["missing"], g["ascents"], out=np.full_like(g["ascents"], np.nan),
                     where=g["ascents"] > 0)
    top_lo = np.nanmin(g["top_km"]) if np.isfinite(g["top_km"]).any() else layer_m[1] / 1000.0
    lost_hi = max(0.2, float(np.nanmax(lost))) if np.isfinite(lost).any() else 0.2
    panels = [
        ("usable ascents (ok / all)", g["usable"], "RdYlGn", (0.0, 1.0),
         lambda i, j: f"{g['ok'][i, j]:.0f}/{g['ascents'][i, j]:.0f}"),
        ("rejected / missing", lost, "Reds", (0.0, lost_hi),
         lambda i, j: f"{g['rejected'][i, j]:.0f}/{g['missing'][i, j]:.0f}"),
        ("median top of the ok ascents (km)", g["top_km"], "viridis",
         (min(top_lo, layer_m[1] / 1000.0), max(np.nanmax(g["top_km"]) if np.isfinite(g["top_km"]).any() else 30.0,
                                                 layer_m[1] / 1000.0 + 0.5)),
         lambda i, j: f"{g['top_km'][i, j]:.1f}" + ("*" if g["top_km"][i, j] < layer_m[1] / 1000.0 else "")),
    ]
    for ax, (title, values, cmap, (lo, hi), text) in zip(axes, panels, strict=True):
        image = ax.imshow(np.ma.masked_invalid(values), cmap=cmap, vmin=lo, vmax=hi, aspect="auto")
        for i in range(ns):
            for j in range(nm):
                if np.isfinite(values[i, j]) or np.isfinite(g["ascents"][i, j]):
                    shade = image.norm(values[i, j]) if np.isfinite(values[i, j]) else 0.5
                    dark = (shade < 0.3 or shade > 0.85) if cmap == "RdYlGn" else (shade > 0.6 if cmap == "Reds"
                                                                                   else shade < 0.35)
                    ax.text(j, i, "-" if not np.isfinite(values[i, j]) else text(i, j), ha="center",
                            va="center", fontsize=7, color="white" if dark else "black")
        ax.set_title(title, fontsize=9)
        ax.set_xticks(range(nm))
        ax.set_xticklabels(months, rotation=45 if nm > 3 else 0, ha="right" if nm > 3 else "center", fontsize=8)
        ax.set_xticks(np.arange(-0.5, nm), minor=True)
        ax.set_yticks(np.arange(-0.5, ns), minor=True)
        ax.grid(which="minor", color="white", linewidth=0.8)
        ax.tick_params(which="minor", length=0)
        bar = fig.colorbar(image, ax=ax, orientation="horizontal", fraction=0.04, pad=0.12 if nm > 3 else 0.08)
        bar.ax.tick_params(labelsize=7)
    axes[0].set_yticks(range(ns))
    axes[0].set_yticklabels(stations, fontsize=8)
    fig.text(0.5, 0.005, f"* below the top of the flight layer ({layer_m[1] / 1000.0:g} km); "
             "middle: ascents rejected by the QC / not in the archive", ha="center", fontsize=7)
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    _save(fig, path)
    plt.close(fig)
