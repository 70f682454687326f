"""The experiments' tables: per-episode evaluation frames in, one table per experiment out.

Pure functions (no files). The statistics are `hab.evaluation.stats`': with two or more seeds a 95 %
Student-t interval over seed means, with one over episodes; paired differences are per seed
index on the same episodes (`paired_difference(..., pairing="seed")`). `ALL_MONTHS` rows pool the
months' episodes. Each table is computed long (`*_long`) and widened (`stats.widen`) as written.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd

from hab.evaluation.stats import (
    SETS,
    cells,
    episode_mask,
    interval_cells,
    long_frame,
    paired_difference,
    same_episodes,
    summary,
    widen,
)

# The main pipeline's reward (what the reward variants are compared with).
MAIN_REWARD = "piecewise"
# The month key of rows over every month's episodes.
ALL_MONTHS = "all"


Frames = Sequence[pd.DataFrame]


def concat_months(frames: Mapping[str, Frames]) -> list[pd.DataFrame]:
    """Per seed, the frames of every month stacked (the all-months episode set); `seed` made unique."""
    counts = {len(v) for v in frames.values()}
    if len(counts) != 1:
        raise ValueError(f"months have different numbers of seeds: { {m: len(v) for m, v in frames.items()} }")
    out = []
    for k in range(counts.pop()):
        parts = [fr[k].assign(seed=f"{m}/" + fr[k]["seed"].astype(str)) for m, fr in frames.items()]
        out.append(pd.concat(parts, ignore_index=True))
    return out


def _with_all_months(frames: Mapping[str, Frames]) -> dict[str, list[pd.DataFrame]]:
    out = {m: list(fr) for m, fr in frames.items()}
    if len(out) > 1:
        out[ALL_MONTHS] = concat_months(frames)
    return out


REWARD_KEYS: tuple[str, ...] = ("month", "reward")
BIN_KEYS: tuple[str, ...] = ("model", "month", "fs_lo", "fs_hi")
TRANSFER_KEYS: tuple[str, ...] = ("train_month", "eval_month")
NO_INTERVAL = {"mean": np.nan, "ci_lo": np.nan, "ci_hi": np.nan}


def rewards_long(frames: Mapping[str, Mapping[str, Frames]], reference: str = MAIN_REWARD) -> pd.DataFrame:
    """TWR50 per (month, reward) from `frames[reward][month]` (one frame per seed), long: per episode
    set the mean with its 95 % CI and the paired difference to `reference` (seed k minus seed k).
    An `all` month row stacks every month's episodes."""
    if reference not in frames:
        raise ValueError(f"rewards table: no frames of the reference reward {reference!r}")
    by_reward = {r: _with_all_months(f) for r, f in frames.items()}
    rows: list[dict[str, Any]] = []
    for month in by_reward[reference]:
        base = by_reward[reference][month]
        for reward, fr in by_reward.items():
            if month not in fr:
                raise ValueError(f"rewards table: reward {reward!r} has no evaluation of {month}")
            key = {"month": month, "reward": reward}
            rows += cells(key, "", "seeds", value=len(fr[month]))
            for which in SETS:
                s = summary(fr[month], "twr50", which)
                d = paired_difference(fr[month], base, "twr50", which, pairing="seed")
                rows += cells(key, which, "episodes", value=int(episode_mask(fr[month][0], which).sum()))
                rows += cells(key, which, "twr50", mean=s["mean"], ci_lo=s["ci_lo"], ci_hi=s["ci_hi"])
                rows += interval_cells(key, which, f"minus_{reference}", d)
            rows += cells(key, "", "ci_method", value=summary(fr[month], "twr50", "counted")["ci_method"])
    return long_frame(rows, REWARD_KEYS)


def rewards_table(frames: Mapping[str, Mapping[str, Frames]], reference: str = MAIN_REWARD) -> pd.DataFrame:
    """`rewards_long` as written: one row per (month, reward)."""
    return widen(rewards_long(frames, reference), REWARD_KEYS)


def _with_perfect(frames: Frames) -> list[pd.DataFrame]:
    """The frames with `twr50_is_1`, 1.0 where TWR50 = 1 (the episode held the station the whole time)."""
    return [df.assign(twr50_is_1=(df["twr50"].to_numpy(dtype=np.float64) >= 1.0).astype(np.float64))
            for df in frames]


def score_bin_long(frames: Mapping[str, Mapping[str, Frames]], edges: Sequence[float],
                   reference: str | None = None) -> pd.DataFrame:
    """Per (model, month, forecast-score bin) from `frames[model][month]` (one frame per seed), long: the
    episodes in the bin (per seed; bins open below, closed above, so score-0 episodes fall in none),
    the share with TWR50 = 1 and the mean TWR50, each the mean over seeds. An `all` month row
    stacks every month's episodes. With a `reference` model, each model's paired difference to it
    on the bin's episodes (`p_minus_ref`, `twr50_minus_ref`, with 95 % CIs)."""
    e = np.asarray(edges, dtype=np.float64)
    if reference is not None and reference not in frames:
        raise ValueError(f"score-bin table: no frames of the reference model {reference!r}")
    ref = None if reference is None else _with_all_months(frames[reference])
    rows: list[dict[str, Any]] = []
    for model, by_month in frames.items():
        for month, fr in _with_all_months(by_month).items():
            same_episodes(fr, f"{model} {month}")
            if ref is not None:
                if month not in ref or len(ref[month]) != len(fr):
                    raise ValueError(f"score-bin table: {model} {month} has no reference frames of as many seeds")
                same_episodes([*ref[month], *fr], f"{model} {month} against {reference}")
                pairs = (_with_perfect(fr), _with_perfect(ref[month]))
            fs = fr[0]["fs_forecast"].to_numpy(dtype=np.float64)
            for lo, hi in itertools.pairwise(e):
                with np.errstate(invalid="ignore"):
                    m = (fs > lo) & (fs <= hi)
                n = int(m.sum())
                perfect = [float((df["twr50"].to_numpy()[m] >= 1.0).mean()) if n else np.nan for df in fr]
                mean = [float(df["twr50"].to_numpy()[m].mean()) if n else np.nan for df in fr]
                key = {"model": model, "month": month, "fs_lo": float(lo), "fs_hi": float(hi)}
                rows += cells(key, "", "seeds", value=len(fr))
                rows += cells(key, "", "episodes", value=n)
                rows += cells(key, "", "p_twr50_is_1", value=float(np.mean(perfect)))
                rows += cells(key, "", "twr50", mean=float(np.mean(mean)))
                if ref is not None:
                    for name, metric in (("p", "twr50_is_1"), ("twr50", "twr50")):
                        d = paired_difference(*pairs, metric, m, pairing="seed") if n else NO_INTERVAL
                        rows += interval_cells(key, "", f"{name}_minus_ref", d)
    return long_frame(rows, BIN_KEYS)


def score_bin_table(frames: Mapping[str, Mapping[str, Frames]], edges: Sequence[float],
                    reference: str | None = None) -> pd.DataFrame:
    """`score_bin_long` as written: one row per (model, month, bin)."""
    return widen(score_bin_long(frames, edges, reference), BIN_KEYS)


def transfer_long(frames: Mapping[str, Mapping[str, Frames]]) -> pd.DataFrame:
    """TWR50 of each training month's models (`frames[train][eval month]`, one frame per seed; the
    `pooled` model is a training "month" too) on each month's evaluation set, long: counted and all
    episode means with the 95 % CI, and the difference to the evaluated month's own models (`minus_own`)."""
    rows: list[dict[str, Any]] = []
    means: dict[tuple[str, str, str], float] = {}
    for train_month, by_month in frames.items():
        for month, fr in by_month.items():
            same_episodes(fr, f"{train_month} on {month}")
            key = {"train_month": train_month, "eval_month": month}
            rows += cells(key, "", "seeds", value=len(fr))
            for which in SETS:
                s = summary(fr, "twr50", which)
                means[(train_month, month, which)] = s["mean"]
                rows += cells(key, which, "twr50", mean=s["mean"], ci_lo=s["ci_lo"], ci_hi=s["ci_hi"])
            rows += cells(key, "", "ci_method", value=summary(fr, "twr50", "counted")["ci_method"])
    for which in SETS:
        for (train_month, month, w), mean in means.items():
            if w == which:
                own = means.get((month, month, which), np.nan)
                rows += cells({"train_month": train_month, "eval_month": month}, which, "minus_own",
                              value=float(np.float64(mean) - np.float64(own)))
    return long_frame(rows, TRANSFER_KEYS)


def transfer_table(frames: Mapping[str, Mapping[str, Frames]]) -> pd.DataFrame:
    """`transfer_long` as written: one row per (training month, evaluated month)."""
    return widen(transfer_long(frames), TRANSFER_KEYS)
