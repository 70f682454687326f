"""The seasonal ordering on real winds: counted TWR50 by calendar month, one line per year, one panel
per policy (the DQN, greedy, the forecast planner where flown, the oracle), the paper's Table 5
values beside them. Takes `hab.evaluation.real_winds.real_twr50_table`'s table; PNG, atomic."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from hab.evaluation.real_winds import ORDERING_POLICIES, SAMPLE_OUT, month_name, paper_twr50
from hab.report.plots.results import _save


def plot_seasonal_ordering(table: pd.DataFrame, path: str | Path, forecast: str = "") -> None:
    """Counted TWR50 (with its 95 % interval) against calendar month, one line per year (the test
    years solid, the training years dashed), one panel per policy of ORDERING_POLICIES present."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    reference = paper_twr50()
    policies = [p for p in ORDERING_POLICIES if p in set(table["policy"])]
    keys = sorted(set(table["calendar_month"]))
    x = np.arange(len(keys))
    fig, axes = plt.subplots(1, len(policies), figsize=(3.6 * len(policies), 4.0), squeeze=False, sharey=True,
                             layout="constrained")
    for ax, policy in zip(axes.ravel(), policies, strict=True):
        sub = table[table["policy"] == policy]
        for year, g in sub.groupby("year", sort=True):
            g = g.set_index("calendar_month").reindex(keys)
            y = g["counted_twr50_mean"].to_numpy(dtype=np.float64)
            lo = y - g["counted_twr50_ci_lo"].to_numpy(dtype=np.float64)
            hi = g["counted_twr50_ci_hi"].to_numpy(dtype=np.float64) - y
            err = np.where(np.isfinite(np.vstack([lo, hi])), np.vstack([lo, hi]), 0.0)
            out = (g["sample"] == SAMPLE_OUT).any()
            ax.errorbar(x, y, yerr=err, marker="o", capsize=2, ls="-" if out else "--",
                        lw=2.0 if out else 1.0, label=f"{year}{' (test)' if out else ''}")
        paper = [reference.get(k, np.nan) for k in keys]
        ax.plot(x, paper, "k:", marker="x", label="paper (2023, ERA5)")
        ax.set_xticks(x, [month_name(k) for k in keys])
        ax.set_title(policy)
        ax.set_ylim(0, 1)
        ax.grid(alpha=0.3)
    axes.ravel()[0].set_ylabel("TWR50 (counted episodes)")
    handles, labels = axes.ravel()[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=len(labels), fontsize=8)
    fig.suptitle(f"Tucson radiosonde winds (one station: horizontally uniform), forecast: {forecast}", fontsize=9)
    _save(fig, path)
