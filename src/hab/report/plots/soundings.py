"""Figure of the soundings' quality control: usable ascents and top heights per station and month."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from hab.report.plots.winds import _pyplot, _save


def plot_soundings_qc(table: pd.DataFrame, layer_m: tuple[float, float], path: str | Path) -> None:
    """Per station (one bar group per month): the shares of ascents ok, ok with levels dropped,
    rejected and missing (left), and the median top height (km) of the ok ascents against the
    flight layer `layer_m` (m, shaded; right), from the table of `hab.sources.qc.station_table`,
    to the PNG `path` (atomic)."""
    if table.empty:
        raise ValueError("soundings QC table is empty: nothing to plot")
    plt = _pyplot()
    labels = [f"{st}\n{m}" if table["month"].nunique() > 1 else st
              for m, st in zip(table["month"], table["station"], strict=True)]
    x = np.arange(len(table))
    n = table["ascents"].to_numpy(dtype=float)
    parts = [("ok", table["ok"] - table["ok_with_drops"], "tab:green"),
             ("ok, levels dropped", table["ok_with_drops"], "tab:olive"),
             ("rejected", table["rejected"], "tab:red"),
             ("missing", table["missing"], "lightgrey")]
    fig, (left, right) = plt.subplots(1, 2, figsize=(max(8.0, 0.45 * len(table) + 4.0), 4.0), sharex=True)
    bottom = np.zeros(len(table))
    for name, count, colour in parts:
        share = np.divide(count.to_numpy(dtype=float), n, out=np.zeros_like(n), where=n > 0)
        left.bar(x, share, bottom=bottom, color=colour, label=name, width=0.8)
        bottom += share
    left.set_ylim(0, 1)
    left.set_ylabel("share of ascents")
    left.set_title("ascents per station")
    left.legend(loc="lower left", fontsize=7, framealpha=0.9)
    right.axhspan(layer_m[0] / 1000.0, layer_m[1] / 1000.0, color="tab:blue", alpha=0.12, label="flight layer")
    right.plot(x, table["median_top_m"] / 1000.0, "o", color="tab:blue", label="median top (ok ascents)")
    right.set_ylabel("height (km)")
    right.set_title("top of the usable ascents")
    right.legend(loc="lower left", fontsize=7, framealpha=0.9)
    for ax in (left, right):
        ax.set_xticks(x)
        ax.set_xticklabels(labels, rotation=90, fontsize=7)
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)
