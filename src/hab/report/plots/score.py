"""Figure 5 of the paper: the filtered (score > 0) Forecast Score distributions of each month.

The histogram counting is a pure function, tested apart from drawing; drawing uses
matplotlib's Agg backend and writes the PNG atomically.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike, NDArray

from hab.core.io import atomic_path
from hab.score.tables import read_scores

CUBES = (("fs_forecast", "Forecast cube (ERA5 pressure levels)"), ("fs_synthetic", "Synthetic cube (250 m levels)"))


def filtered_histogram(scores: ArrayLike, n_bins: int = 20) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Percent of the scores above 0 in each of `n_bins` equal bins of [0, 1], and the bin edges.

    Scores of 0 (no opposing winds) and NaN are left out; the last bin is closed. The percents
    sum to 100 (or are all 0 when no score is above 0).
    """
    s = np.asarray(scores, dtype=np.float64)
    s = s[np.isfinite(s) & (s > 0)]
    edges = np.linspace(0.0, 1.0, n_bins + 1)
    counts, _ = np.histogram(s, bins=edges)
    pct = 100.0 * counts / s.size if s.size else np.zeros(n_bins)
    return pct, edges


def plot_distributions(scores: Mapping[str, pd.DataFrame], path: str | Path, n_bins: int = 20) -> None:
    """Draw one row per cube and one column per month of filtered score histograms to `path` (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    months = list(scores)
    if not months:
        raise ValueError(f"no month to plot for {path}")
    fig, axes = plt.subplots(
        len(CUBES), len(months), figsize=(3.2 * len(months), 5.6), sharex=True, sharey="row", squeeze=False
    )
    for col, month in enumerate(months):
        df = scores[month]
        for row, (column, label) in enumerate(CUBES):
            ax = axes[row][col]
            pct, edges = filtered_histogram(df[column], n_bins)
            ax.bar(edges[:-1], pct, width=np.diff(edges), align="edge", color=f"C{row}", edgecolor="white")
            kept = df[column][df[column] > 0]
            zero = 100.0 * float((df[column] == 0).mean()) if len(df) else float("nan")
            ax.set_title(f"{pd.Timestamp(month + '-01'):%B %Y}", fontsize=10)
            summary = f"{kept.mean():.3f} ± {kept.std(ddof=1):.3f}" if len(kept) > 1 else "no spread"
            if kept.empty:
                summary = "no score > 0"
            ax.text(
                0.03,
                0.97,
                f"{summary}\nn = {len(kept)} ({zero:.1f}% zero)",
                transform=ax.transAxes,
                va="top",
                fontsize=8,
            )
            ax.set_xlim(0.0, 1.0)
            if col == 0:
                ax.set_ylabel(f"{label}\n% of samples with score > 0", fontsize=9)
            if row == len(CUBES) - 1:
                ax.set_xlabel("Forecast Score")
    fig.suptitle("Filtered Forecast Score distributions (score > 0)")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=130)
    plt.close(fig)


def plot_score_files(score_paths: Mapping[str, str | Path], path: str | Path) -> None:
    """Figure 5 from the monthly score CSVs (`results/score/{month}.csv`), month -> file."""
    plot_distributions({month: read_scores(p) for month, p in score_paths.items()}, path)
