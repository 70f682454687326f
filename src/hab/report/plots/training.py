"""The learning curve figure (the paper's Fig. 2): mean episode reward and TWR25/50/75 against steps."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from hab.agents.callbacks import LearningCurve
from hab.core.io import atomic_path


def plot_learning_curve(curve: pd.DataFrame, path: str | Path, title: str = "") -> None:
    """Draw `curve` (columns steps, mean_reward, twr25, twr50, twr75) to the PNG `path` atomically.

    Reward on the left axis; TWRs (fraction of the episode within 25/50/75 km) on the right.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.0, 4.0))
    if len(curve):
        steps = curve["steps"].to_numpy()
        ax.plot(steps, curve["mean_reward"], color="black", lw=1.8, label="mean reward")
        ax2 = ax.twinx()
        for key, color in (("twr25", "tab:red"), ("twr50", "tab:blue"), ("twr75", "tab:green")):
            ax2.plot(steps, curve[key], color=color, lw=1.3, label=key.upper())
        ax2.set_ylim(0.0, 1.0)
        ax2.set_ylabel("time within radius (fraction)")
        lines = ax.get_lines() + ax2.get_lines()
        ax.legend(lines, [ln.get_label() for ln in lines], loc="lower right", fontsize=8)
    else:
        ax.text(0.5, 0.5, "no finished episodes yet", ha="center", va="center", transform=ax.transAxes)
    ax.set_xlabel("training steps")
    ax.set_ylabel("mean episode reward")
    ax.ticklabel_format(axis="x", style="sci", scilimits=(0, 0))
    ax.grid(alpha=0.3)
    if title:
        ax.set_title(title)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=130, bbox_inches="tight")
    plt.close(fig)


def plot_learning_curve_file(curve_csv: str | Path, path: str | Path, month: str) -> None:
    """Read a learning curve CSV (docs/formats.md) and draw it for `month`."""
    plot_learning_curve(LearningCurve.read_csv(curve_csv).to_frame(), path, title=f"DQN learning curve, {month}")


def plot_learning_curve_files(curve_csvs: list[str | Path], path: str | Path, month: str) -> None:
    """Draw the learning curves of every training seed of `month` (one panel each, with the
    validation TWR50 where recorded) to the PNG `path` atomically."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(curve_csvs)
    if n == 0:
        raise ValueError(f"{month}: no learning curve to draw")
    fig, axes = plt.subplots(1, n, figsize=(5.2 * n, 3.8), squeeze=False, sharey=True)
    for k, (ax, csv) in enumerate(zip(axes[0], curve_csvs, strict=True)):
        curve = LearningCurve.read_csv(csv).to_frame()
        steps = curve["steps"].to_numpy() if len(curve) else []
        for key, color in (("twr25", "tab:red"), ("twr50", "tab:blue"), ("twr75", "tab:green")):
            if len(curve):
                ax.plot(steps, curve[key], color=color, lw=1.3, label=f"{key.upper()} (training episodes)")
        if len(curve) and "val_twr50" in curve:
            val = curve.dropna(subset=["val_twr50"])
            ax.plot(val["steps"], val["val_twr50"], "o-", color="black", ms=4, lw=1.0,
                    label="TWR50, validation (greedy)")
        ax.set_ylim(0.0, 1.0)
        ax.set_xlabel("training steps")
        ax.ticklabel_format(axis="x", style="sci", scilimits=(0, 0))
        ax.grid(alpha=0.3)
        ax.set_title(f"{month}, seed {k}")
    axes[0][0].set_ylabel("time within radius (fraction)")
    axes[0][-1].legend(loc="lower right", fontsize=7)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
