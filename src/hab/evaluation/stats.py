"""The paired statistics every results table is computed with, and the long form tables are kept in.

Inputs are per-episode evaluation frames (`hab.evaluation.episodes.read_eval`), one per training seed
(one frame for a baseline, which has no training seed). The frames compared with each other hold
the same episodes in the same order (`same_episodes`), so differences are paired episode by episode.

Uncertainty: a learned policy's mean is the mean over its seeds of each seed's mean over episodes;
with two or more seeds its 95 % interval is Student's t over the seed means (the training seed is
the dominant source of variation), with one seed t over episodes (`summary`). A paired difference
follows the same rule on the per-seed paired means (`paired_difference`). Every t interval is
`t_bounds`; `two_sample_interval` is the pooled one of two unpaired sets of seeds. The share of the
greedy-to-oracle gap closed has a percentile-bootstrap interval (`gap_closed_interval`), drawn from
the seeded Generator passed in.

Long tables: a table is computed as rows of (its keys..., set, metric, statistic, value), `set` the
episode set (counted | all, "" for a value of no set), `statistic` mean | sd | ci_lo | ci_hi | value
(`value`: the number itself, a count or a point estimate). `cells` makes such rows, `widen` turns
them into the written table's one row per key, and `column_name` names every wide column.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, Literal

import numpy as np
import pandas as pd
from scipy import stats

SETS: tuple[str, ...] = ("counted", "all")
LONG_COLUMNS: tuple[str, ...] = ("set", "metric", "statistic", "value")
Pairing = Literal["seed", "episode"]
Frames = Sequence[pd.DataFrame]


# -- intervals --------------------------------------------------------------------------------------


def t_bounds(mean: float, sd: float, root_n: float, dof: float, level: float = 0.95) -> tuple[float, float, float]:
    """`mean` and its Student-t interval (lo, hi), half-width t(dof) * `sd` / `root_n` (the standard
    error; `sd` in `mean`'s unit, `root_n` the square root of the effective count) at `dof` degrees of
    freedom; NaN bounds for fewer than one degree of freedom."""
    if not dof >= 1:
        return mean, float("nan"), float("nan")
    half = float(stats.t.ppf(0.5 + level / 2.0, dof) * sd / root_n)
    return mean, mean - half, mean + half


def t_interval(values: Sequence[float] | np.ndarray, level: float = 0.95) -> tuple[float, float, float]:
    """Mean and Student-t confidence interval (lo, hi) of `values` (NaN bounds for one value)."""
    a = np.asarray(values, dtype=np.float64)
    m = float(a.mean())
    if a.size < 2:
        return m, float("nan"), float("nan")
    return t_bounds(m, a.std(ddof=1), np.sqrt(a.size), a.size - 1, level)


def two_sample_interval(base: np.ndarray, other: np.ndarray, level: float = 0.95) -> tuple[float, float, float]:
    """`other` minus `base` (unpaired, e.g. two runs' seed means) with its t interval from the pooled
    SD of both (dof = n_base + n_other - 2); NaN bounds without a spread to pool."""
    a, b = np.asarray(base, dtype=np.float64), np.asarray(other, dtype=np.float64)
    effect = float(b.mean() - a.mean())
    dof = a.size + b.size - 2
    if dof < 1:
        return effect, float("nan"), float("nan")
    sd = float(np.sqrt((((a - a.mean()) ** 2).sum() + ((b - b.mean()) ** 2).sum()) / dof))
    return t_bounds(effect, sd, 1 / np.sqrt(1 / a.size + 1 / b.size), dof, level)


# -- episode sets and seeds -------------------------------------------------------------------------


def episode_mask(df: pd.DataFrame, which: str | np.ndarray) -> np.ndarray:
    """Rows of a frame in the episode set `which` (counted | all, or a boolean mask as it is)."""
    if isinstance(which, np.ndarray):
        return which
    if which == "all":
        return np.ones(len(df), dtype=bool)
    if which == "counted":
        return df["counted"].to_numpy(dtype=bool)
    raise ValueError(f"unknown episode set {which!r}; choose one of {SETS}")


def same_episodes(frames: Frames, what: str) -> None:
    """Raise naming `what` unless every frame holds the same episodes (the `seed` column) in the same order."""
    first = frames[0]["seed"].to_numpy()
    for df in frames[1:]:
        if not np.array_equal(df["seed"].to_numpy(), first):
            raise ValueError(f"{what}: the evaluation frames do not hold the same episodes (rerun the evaluation)")


def sd(x: pd.Series | np.ndarray) -> float:
    """Sample standard deviation (ddof = 1; NaN for fewer than two values)."""
    a = np.asarray(x, dtype=np.float64)
    return float(a.std(ddof=1)) if a.size > 1 else float("nan")


def seed_means(frames: Frames, metric: str, which: str | np.ndarray) -> np.ndarray:
    """Per frame (seed), the mean of `metric` over the episode set `which`."""
    return np.array([float(df[metric].to_numpy()[episode_mask(df, which)].mean()) for df in frames])


def summary(frames: Frames, metric: str, which: str) -> dict[str, Any]:
    """Mean, SD over episodes (the mean of the seeds' SDs), 95 % CI and its method, of `metric`."""
    means = seed_means(frames, metric, which)
    sds = [sd(df[metric].to_numpy()[episode_mask(df, which)]) for df in frames]
    if len(frames) >= 2:
        mean, lo, hi = t_interval(means)
        method = "t over seed means"
    else:
        x = frames[0][metric].to_numpy()[episode_mask(frames[0], which)]
        mean, lo, hi = t_interval(x)
        method = "t over episodes"
    return {"mean": mean, "sd": float(np.mean(sds)), "ci_lo": lo, "ci_hi": hi, "ci_method": method}


def paired_difference(frames: Frames, base: Frames, metric: str, which: str | np.ndarray,
                      pairing: Pairing = "seed") -> dict[str, float]:
    """Mean and 95 % CI of `frames` minus `base` in `metric`'s unit, on the same episodes.

    `pairing="seed"`: `base` holds as many frames as `frames`, seed k against seed k (two learned
    policies); `"episode"`: `base` is one frame (a baseline) that every seed is set against. The
    interval is t over the per-seed mean differences with two or more seeds, over the episodes'
    differences with one. `which` is an episode set or a boolean mask of the rows."""
    if pairing == "episode":
        if len(base) != 1:
            raise ValueError(f"paired difference: {len(base)} reference frames; a baseline has one")
        base = [base[0]] * len(frames)
    elif pairing != "seed":
        raise ValueError(f"unknown pairing {pairing!r}; choose seed or episode")
    if len(frames) != len(base):
        raise ValueError(f"paired difference: {len(frames)} seeds against {len(base)} (pair seed k with seed k; "
                         "train as many of each)")
    same_episodes([base[0], *base[1:], *frames], "paired difference")
    m = episode_mask(base[0], which)
    diffs = [df[metric].to_numpy()[m] - b[metric].to_numpy()[m] for df, b in zip(frames, base, strict=True)]
    mean, lo, hi = t_interval(np.array([d.mean() for d in diffs]) if len(diffs) >= 2 else diffs[0])
    return {"mean": mean, "ci_lo": lo, "ci_hi": hi}


# -- the share of the greedy-to-oracle gap closed ----------------------------------------------------

GAP_BOOTSTRAP = 2000  # resamples of the gap-closed interval


def gap_closed(policy: float, greedy: float, oracle: float) -> float:
    """(policy - greedy) / (oracle - greedy), the share of the gap closed (NaN without a positive gap)."""
    gap = oracle - greedy
    return (policy - greedy) / gap if gap > 0 else float("nan")


def gap_closed_interval(frames: Frames, greedy: pd.DataFrame, oracle: pd.DataFrame, which: str,
                        rng: np.random.Generator, n_boot: int = GAP_BOOTSTRAP, level: float = 0.95
                        ) -> tuple[float, float]:
    """95 % percentile-bootstrap interval of the share of the greedy-to-oracle TWR50 gap that the
    policy of `frames` closes, (policy - greedy) / (oracle - greedy), on the episode set `which`.

    Each resample draws the episodes with replacement, the same ones for the policy, greedy and
    the oracle (the comparison is paired); with several training seeds it also draws the seeds
    with replacement, so the interval holds both the episodes' and the training's spread.
    Resamples whose gap is not positive are left out (NaN when all are)."""
    same_episodes([greedy, oracle, *frames], "gap closed")
    m = episode_mask(greedy, which)
    pol = np.stack([df["twr50"].to_numpy(dtype=np.float64)[m] for df in frames])  # (seeds, episodes)
    g = greedy["twr50"].to_numpy(dtype=np.float64)[m]
    o = oracle["twr50"].to_numpy(dtype=np.float64)[m]
    n, seeds = g.size, pol.shape[0]
    if n == 0:
        return float("nan"), float("nan")
    shares = []
    for start in range(0, n_boot, 250):  # chunks keep the (seeds, resamples, episodes) gather small
        k = min(250, n_boot - start)
        idx = rng.integers(0, n, size=(k, n))
        per_seed = pol[:, idx].mean(axis=2)  # (seeds, k)
        if seeds > 1:
            pick = rng.integers(0, seeds, size=(k, seeds))
            p_mean = per_seed[pick, np.arange(k)[:, None]].mean(axis=1)
        else:
            p_mean = per_seed[0]
        g_mean, o_mean = g[idx].mean(axis=1), o[idx].mean(axis=1)
        gap = o_mean - g_mean
        with np.errstate(invalid="ignore", divide="ignore"):
            shares.append(np.where(gap > 0, (p_mean - g_mean) / gap, np.nan))
    x = np.concatenate(shares)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return float("nan"), float("nan")
    lo, hi = np.percentile(x, [50 * (1 - level), 50 * (1 + level)])
    return float(lo), float(hi)


# -- long tables ----------------------------------------------------------------------------------


def column_name(set_: str, metric: str, statistic: str = "value", suffix: str = "") -> str:
    """The wide column of a long row: `<set>_<metric>_<statistic>_<suffix>`, empty parts and the
    statistic `value` left out (`counted_twr50_mean`, `all_episodes`, `counted_twr50_minus_greedy_ci_lo`,
    `seeds`; `suffix`: a key spread over columns, e.g. the month of `effect_lo_2023-01`)."""
    parts = (set_, metric, "" if statistic == "value" else statistic, suffix)
    return "_".join(p for p in parts if p)


def cells(key: Mapping[str, Any], set_: str, metric: str, **values: Any) -> list[dict[str, Any]]:
    """Long rows of one (key, set, metric): one per `statistic=value` keyword, in their order."""
    return [{**key, "set": set_, "metric": metric, "statistic": s, "value": v} for s, v in values.items()]


def interval_cells(key: Mapping[str, Any], set_: str, metric: str, d: Mapping[str, float],
                   estimate: str = "value") -> list[dict[str, Any]]:
    """Long rows of an estimate `d` (mean, ci_lo, ci_hi), the mean as the statistic `estimate`."""
    return cells(key, set_, metric, **{estimate: d["mean"], "ci_lo": d["ci_lo"], "ci_hi": d["ci_hi"]})


def long_frame(rows: Sequence[Mapping[str, Any]], keys: Sequence[str]) -> pd.DataFrame:
    """Long rows as a frame: the `keys` columns, then set, metric, statistic, value (values as they are)."""
    cols = [*keys, *LONG_COLUMNS]
    out = pd.DataFrame({c: [r[c] for r in rows] for c in cols[:-1]}, columns=cols)
    out["value"] = pd.Series([r["value"] for r in rows], dtype=object)
    return out


def widen(long: pd.DataFrame, index: Sequence[str], suffix: str | None = None) -> pd.DataFrame:
    """One row per `index` tuple (in order of first appearance), one column per (set, metric,
    statistic[, the `suffix` key column]) named by `column_name`: the first row's columns in the
    order of its long rows, then those a later row brings. A cell no long row fills is NaN;
    values keep their type (counts stay integers)."""
    rows: dict[tuple[Any, ...], dict[str, Any]] = {}
    cols = [*index, *LONG_COLUMNS, *([suffix] if suffix else [])]
    for rec in long[cols].itertuples(index=False, name=None):
        key, (set_, metric, statistic, value, *rest) = rec[:len(index)], rec[len(index):]
        row = rows.setdefault(key, dict(zip(index, key)))
        row[column_name(set_, metric, statistic, str(rest[0]) if rest else "")] = value
    return pd.DataFrame(list(rows.values()))
