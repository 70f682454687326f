"""Figure of the soundings' quality control: usable ascents and top heights per station and month."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from hab.report.plots.winds import _pyplot, _save


def plot_soundings_qc(table: pd.DataFrame, tops: pd.DataFrame, layer_m: tuple[float, float], path: str | Path) -> None:
    """Per station and month: the shares of ascents ok, ok with levels dropped, rejected and missing
    (left, from the table of `hab.sources.qc.station_table`), and the top heights (km) of the ok
    ascents (right, `tops`: month, station, top_height_m of each ok ascent; boxes with the median)
    against the flight layer `layer_m` (m, shaded), to the PNG `path` (atomic)."""
    if table.empty:
        raise ValueError("soundings QC table is empty: nothing to plot")
    plt = _pyplot()
    several = table["month"].nunique() > 1
    labels = [f"{st} {m}" if several else st for m, st in zip(table["month"], table["station"], strict=True)]
    x = np.arange(len(table))
    n = table["ascents"].to_numpy(dtype=float)
    parts = [("ok", table["ok"] - table["ok_with_drops"], "tab:green"),
             ("ok, levels dropped", table["ok_with_drops"], "tab:olive"),
             ("rejected", table["rejected"], "tab:red"),
             ("missing", table["missing"], "lightgrey")]
    fig, (left, right) = plt.subplots(1, 2, figsize=(max(8.0, 0.45 * len(table) + 4.0), 4.4), sharex=True)
    bottom = np.zeros(len(table))
    for name, count, colour in parts:
        share = np.divide(count.to_numpy(dtype=float), n, out=np.zeros_like(n), where=n > 0)
        left.bar(x, share, bottom=bottom, color=colour, label=name, width=0.8)
        bottom += share
    left.set_ylim(0, 1)
    left.set_ylabel("share of ascents")
    left.set_title("ascents per station", pad=24)
    left.legend(loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=4, fontsize=7, frameon=False)
    right.axhspan(layer_m[0] / 1000.0, layer_m[1] / 1000.0, color="tab:blue", alpha=0.12, label="flight layer")
    groups = [tops.loc[(tops["month"] == m) & (tops["station"] == st), "top_height_m"].to_numpy(dtype=float) / 1000.0
              for m, st in zip(table["month"], table["station"], strict=True)]
    filled = [i for i, g in enumerate(groups) if g.size]
    if filled:
        right.boxplot([groups[i] for i in filled], positions=x[filled], widths=0.6, showfliers=True,
                      medianprops={"color": "tab:blue"}, flierprops={"markersize": 3})
    right.set_ylabel("top height of the ok ascents (km)")
    right.set_title("top of the usable ascents", pad=24)
    right.legend(loc="lower center", bbox_to_anchor=(0.5, 1.0), fontsize=7, frameon=False)
    for ax in (left, right):
        ax.set_xticks(x)
        ax.set_xticklabels(labels, rotation=90, fontsize=7)
        ax.set_xlim(-0.6, len(table) - 0.4)
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)
