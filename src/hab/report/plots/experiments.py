"""Figures of the paper's other findings (hab.experiments.stages): rewards, perfect forecasts, transfer
across months, hyperparameter importance. Each takes the experiment's table (or frames) and
writes a PNG atomically with matplotlib's Agg backend."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from hab.report.plots.results import Heatmap, _save, heatmap_counts


def _figure(ncols: int = 1, width: float = 6.5, height: float = 4.2):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, ncols, figsize=(width * ncols, height), squeeze=False, layout="constrained")
    return fig, axes.ravel()


def _bars(ax, table: pd.DataFrame, group: str, series: str, value: str, lo: str, hi: str) -> None:
    groups = list(dict.fromkeys(table[group]))
    names = list(dict.fromkeys(table[series]))
    width = 0.8 / max(len(names), 1)
    x = np.arange(len(groups))
    for k, name in enumerate(names):
        sub = table[table[series] == name].set_index(group).reindex(groups)
        y = sub[value].to_numpy(dtype=np.float64)
        err = np.vstack([y - sub[lo].to_numpy(dtype=np.float64), sub[hi].to_numpy(dtype=np.float64) - y])
        err = np.where(np.isfinite(err), err, 0.0)
        ax.bar(x + (k - (len(names) - 1) / 2) * width, y, width, yerr=err, capsize=3, label=str(name))
    ax.set_xticks(x, groups)


def plot_rewards(table: pd.DataFrame, path: str | Path, source: str = "") -> None:
    """Counted-episode TWR50 per month and reward with 95 % intervals (the table of `rewards_table`)."""
    fig, (ax,) = _figure(width=8.0)
    _bars(ax, table, "month", "reward", "counted_twr50_mean", "counted_twr50_ci_lo", "counted_twr50_ci_hi")
    ax.set_ylabel("TWR50 (counted episodes)")
    ax.set_ylim(0, 1)
    ax.legend(title="reward", fontsize=8)
    title = f"DQN trained with each reward, scored by TWR50 ({source} data)"
    every = table[table["month"] == "all"]
    if len(every):
        title += "\nall months: " + ", ".join(f"{r} {v:.3f}" for r, v in zip(every["reward"],
                                                                       every["counted_twr50_mean"], strict=True))
    ax.set_title(title, fontsize=10)
    _save(fig, path)


def plot_perfect_forecast(frames: Mapping[str, pd.DataFrame], path: str | Path, labels: Mapping[str, str],
                          n_bins: int = 10, min_count: int = 5, top_bin: float = 0.8) -> dict[str, Heatmap]:
    """Side by side, TWR50 against forecast score of each model's episodes (`frames[model]`, every
    month stacked), with the share of perfect TWR50 above forecast score `top_bin` in the title."""
    fig, axes = _figure(ncols=len(frames), width=5.0, height=4.6)
    maps = {name: heatmap_counts(df["twr50"], df["fs_forecast"], n_bins, min_count) for name, df in frames.items()}
    vmax = max([int(h.counts.max()) if h.counts.count() else 1 for h in maps.values()] + [1])
    mesh = None
    for ax, (name, hm) in zip(axes, maps.items(), strict=True):
        df = frames[name]
        mesh = ax.pcolormesh(hm.fs_edges, hm.twr_edges, hm.counts, cmap="viridis", vmin=0, vmax=vmax)
        top = df["fs_forecast"].to_numpy() > top_bin
        p = float((df["twr50"].to_numpy()[top] >= 1.0).mean()) if top.any() else float("nan")
        ax.set_xlim(0, 1)
        ax.set_ylim(0, 1)
        ax.set_aspect("equal")
        ax.set_xlabel("forecast score (forecast cube)")
        ax.set_ylabel("TWR50")
        ax.set_title(f"{labels.get(name, name)}\nP(TWR50 = 1 | score > {top_bin:g}) = {p:.2f} "
                     f"({int(top.sum())} episodes)", fontsize=9)
    if mesh is not None:
        fig.colorbar(mesh, ax=list(axes), shrink=0.8, label="episodes")
    _save(fig, path)
    return maps


def plot_transfer(table: pd.DataFrame, path: str | Path, source: str = "") -> None:
    """The training month x evaluation month matrix of counted-episode TWR50 (`transfer_table`)."""
    rows = list(dict.fromkeys(table["train_month"]))
    cols = list(dict.fromkeys(table["eval_month"]))
    grid = table.pivot(index="train_month", columns="eval_month", values="counted_twr50_mean").reindex(
        index=rows, columns=cols)
    fig, (ax,) = _figure(width=1.3 * len(cols) + 2.5, height=1.0 * len(rows) + 1.8)
    im = ax.imshow(grid.to_numpy(dtype=np.float64), cmap="viridis", vmin=0, vmax=1)
    for i in range(len(rows)):
        for j in range(len(cols)):
            v = grid.iloc[i, j]
            if np.isfinite(v):
                own = rows[i] == cols[j]
                ax.text(j, i, f"{v:.2f}", ha="center", va="center", color="w", fontsize=9,
                        fontweight="bold" if own else "normal")
    ax.set_xticks(range(len(cols)), cols)
    ax.set_yticks(range(len(rows)), rows)
    ax.set_xlabel("evaluated on")
    ax.set_ylabel("trained on")
    fig.colorbar(im, ax=ax, label="TWR50 (counted episodes)")
    ax.set_title(f"Transfer across months ({source} data; bold: own month)", fontsize=10)
    _save(fig, path)


def plot_importance(table: pd.DataFrame, path: str | Path, trials: Sequence[int] = ()) -> None:
    """PED-ANOVA importance of each tuned parameter per month (`importance_frame` rows stacked)."""
    order = table.groupby("param")["importance"].mean().sort_values(ascending=True).index.tolist()
    months = list(dict.fromkeys(table["month"]))
    fig, (ax,) = _figure(width=7.5, height=0.45 * len(order) * max(len(months), 1) ** 0.5 + 1.8)
    h = 0.8 / max(len(months), 1)
    y = np.arange(len(order))
    for k, m in enumerate(months):
        sub = table[table["month"] == m].set_index("param").reindex(order)
        ax.barh(y + (k - (len(months) - 1) / 2) * h, sub["importance"].to_numpy(dtype=np.float64), h, label=m)
    ax.set_yticks(y, order)
    ax.set_xlabel("importance (PED-ANOVA, normalised; objective: validation TWR50)")
    ax.legend(fontsize=8)
    what = f" ({', '.join(str(t) for t in trials)} completed trials)" if trials else ""
    top = table.groupby("param")["importance"].mean().sort_values(ascending=False).head(3)
    means = ", ".join(f"{k} {v:.2f}" for k, v in top.items())
    ax.set_title(f"Hyperparameter importance per month{what}\nmean over months: {means}", fontsize=10)
    _save(fig, path)
