"""The experiments' tables: per-episode evaluation frames in, one table per experiment out.

Pure functions (no files). Uncertainty follows `hab.evaluation.tables`: with two or more seeds a 95 %
Student-t interval over seed means, with one over episodes; paired differences are per seed
index on the same episodes (`paired_seeds`). `ALL_MONTHS` rows pool the months' episodes.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd

from hab.evaluation.tables import episode_mask, summary, t_interval

# The main pipeline's reward (what the reward variants are compared with).
MAIN_REWARD = "piecewise"
# The month key of rows over every month's episodes.
ALL_MONTHS = "all"


Frames = Sequence[pd.DataFrame]


def _same_episodes(frames: Frames, what: str) -> None:
    first = frames[0]["seed"].to_numpy()
    for df in frames[1:]:
        if not np.array_equal(df["seed"].to_numpy(), first):
            raise ValueError(f"{what}: the evaluation frames do not hold the same episodes (rerun the evaluation)")


def paired_seeds(frames: Frames, base: Frames, metric: str, which: str) -> dict[str, float]:
    """Mean and 95 % CI of `frames` minus `base`, seed k paired with seed k on the same episodes:
    t over the per-seed mean differences with two or more pairs, over episodes with one."""
    if len(frames) != len(base):
        raise ValueError(f"paired difference: {len(frames)} frames against {len(base)} reference frames "
                         "(pair seed k with seed k)")
    _same_episodes([*base, *frames], "paired difference")
    m = episode_mask(base[0], which)
    diffs = [df[metric].to_numpy()[m] - b[metric].to_numpy()[m] for df, b in zip(frames, base, strict=True)]
    values = np.array([d.mean() for d in diffs]) if len(diffs) >= 2 else diffs[0]
    mean, lo, hi = t_interval(values)
    return {"mean": mean, "ci_lo": lo, "ci_hi": hi}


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


def rewards_table(frames: Mapping[str, Mapping[str, Frames]], reference: str = MAIN_REWARD) -> pd.DataFrame:
    """TWR50 per (month, reward) from `frames[reward][month]` (one frame per seed): per episode set
    the mean with its 95 % CI and the paired difference to `reference` (seed k minus seed k).
    An `all` month row stacks every month's episodes."""
    if reference not in frames:
        raise ValueError(f"rewards table: no frames of the reference reward {reference!r}")
    by_reward = {r: _with_all_months(f) for r, f in frames.items()}
    rows = []
    for month in by_reward[reference]:
        base = by_reward[reference][month]
        for reward, fr in by_reward.items():
            if month not in fr:
                raise ValueError(f"rewards table: reward {reward!r} has no evaluation of {month}")
            row: dict[str, Any] = {"month": month, "reward": reward, "seeds": len(fr[month])}
            for which in ("counted", "all"):
                s = summary(fr[month], "twr50", which)
                d = paired_seeds(fr[month], base, "twr50", which)
                row |= {
                    f"{which}_episodes": int(episode_mask(fr[month][0], which).sum()),
                    f"{which}_twr50_mean": s["mean"], f"{which}_twr50_ci_lo": s["ci_lo"],
                    f"{which}_twr50_ci_hi": s["ci_hi"],
                    f"{which}_minus_{reference}": d["mean"], f"{which}_minus_{reference}_ci_lo": d["ci_lo"],
                    f"{which}_minus_{reference}_ci_hi": d["ci_hi"],
                }
            row["ci_method"] = summary(fr[month], "twr50", "counted")["ci_method"]
            rows.append(row)
    return pd.DataFrame(rows)


def _bin_difference(fr: Frames, base: Frames, m: np.ndarray, perfect: bool) -> dict[str, float]:
    """Paired difference (seed k minus seed k) over the episodes `m` of the share of TWR50 = 1
    (`perfect`) or of TWR50: t over seed means with two or more pairs, over episodes with one."""
    def values(df: pd.DataFrame) -> np.ndarray:
        x = df["twr50"].to_numpy(dtype=np.float64)[m]
        return (x >= 1.0).astype(np.float64) if perfect else x

    diffs = [values(a) - values(b) for a, b in zip(fr, base, strict=True)]
    mean, lo, hi = t_interval(np.array([d.mean() for d in diffs]) if len(diffs) >= 2 else diffs[0])
    return {"mean": mean, "ci_lo": lo, "ci_hi": hi}


def score_bin_table(frames: Mapping[str, Mapping[str, Frames]], edges: Sequence[float],
                    reference: str | None = None) -> pd.DataFrame:
    """Per (model, month, forecast-score bin) from `frames[model][month]` (one frame per seed): the
    episodes in the bin (per seed; bins open below, closed above, so score-0 episodes fall in none),
    the share with TWR50 = 1 and the mean TWR50, each the mean over seeds. An `all` month row
    stacks every month's episodes. With a `reference` model, each model's paired difference to it
    on the bin's episodes (`p_minus_ref`, `twr50_minus_ref`, with 95 % CIs)."""
    e = np.asarray(edges, dtype=np.float64)
    if reference is not None and reference not in frames:
        raise ValueError(f"score-bin table: no frames of the reference model {reference!r}")
    ref = None if reference is None else _with_all_months(frames[reference])
    rows = []
    for model, by_month in frames.items():
        for month, fr in _with_all_months(by_month).items():
            _same_episodes(fr, f"{model} {month}")
            fs = fr[0]["fs_forecast"].to_numpy(dtype=np.float64)
            for lo, hi in itertools.pairwise(e):
                with np.errstate(invalid="ignore"):
                    m = (fs > lo) & (fs <= hi)
                n = int(m.sum())
                perfect = [float((df["twr50"].to_numpy()[m] >= 1.0).mean()) if n else np.nan for df in fr]
                mean = [float(df["twr50"].to_numpy()[m].mean()) if n else np.nan for df in fr]
                row = {"model": model, "month": month, "fs_lo": float(lo), "fs_hi": float(hi), "seeds": len(fr),
                       "episodes": n, "p_twr50_is_1": float(np.mean(perfect)), "twr50_mean": float(np.mean(mean))}
                if ref is not None:
                    if month not in ref or len(ref[month]) != len(fr):
                        raise ValueError(f"score-bin table: {model} {month} has no reference frames of as many seeds")
                    _same_episodes([*ref[month], *fr], f"{model} {month} against {reference}")
                    for name, flag in (("p", True), ("twr50", False)):
                        d = (_bin_difference(fr, ref[month], m, flag) if n else
                             {"mean": np.nan, "ci_lo": np.nan, "ci_hi": np.nan})
                        row |= {f"{name}_minus_ref": d["mean"], f"{name}_minus_ref_ci_lo": d["ci_lo"],
                                f"{name}_minus_ref_ci_hi": d["ci_hi"]}
                rows.append(row)
    return pd.DataFrame(rows)


def transfer_table(frames: Mapping[str, Mapping[str, Frames]]) -> pd.DataFrame:
    """TWR50 of each training month's models (`frames[train][eval month]`, one frame per seed; the
    `pooled` model is a training "month" too) on each month's evaluation set: counted and all
    episode means with the 95 % CI, and the difference to the evaluated month's own models."""
    rows = []
    for train_month, by_month in frames.items():
        for month, fr in by_month.items():
            _same_episodes(fr, f"{train_month} on {month}")
            row: dict[str, Any] = {"train_month": train_month, "eval_month": month, "seeds": len(fr)}
            for which in ("counted", "all"):
                s = summary(fr, "twr50", which)
                row |= {f"{which}_twr50_mean": s["mean"], f"{which}_twr50_ci_lo": s["ci_lo"],
                        f"{which}_twr50_ci_hi": s["ci_hi"]}
            row["ci_method"] = summary(fr, "twr50", "counted")["ci_method"]
            rows.append(row)
    table = pd.DataFrame(rows)
    own = table[table["train_month"] == table["eval_month"]].set_index("eval_month")
    for which in ("counted", "all"):
        ref = table["eval_month"].map(own[f"{which}_twr50_mean"])
        table[f"{which}_minus_own"] = table[f"{which}_twr50_mean"] - ref
    return table
