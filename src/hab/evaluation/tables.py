"""The evaluation tables: the paper's Table 5 (`twr50_table`) and the per-policy table.

Inputs are per-episode evaluation frames (`hab.evaluation.episodes.read_eval`), keyed by month and policy,
with one frame per training seed for learned policies (a list of one frame for the baselines,
which have no training seed). Every frame of a month holds the same episodes in the same order
(the month's evaluation set), so differences between policies are paired episode by episode.

Two episode sets, in columns with their own prefix:

- `counted_*`: the episodes of the paper's protocol, whose forecast score is above
  `eval.score_threshold` (the `counted` column of the frames). The paper's Table 5 is these.
- `all_*`: every drawn episode, score 0 included (the draw's stream prefix, see
  `hab.evaluation.episodes.evaluation_set`).

Uncertainty: a learned policy's mean is the mean over its seeds of each seed's mean over
episodes; with two or more seeds its 95 % interval is Student's t over the seed means (the
training seed is the dominant source of variation), with one seed (and for the baselines) t over
episodes. `ci_method` says which. The paired difference to greedy uses the same rule on per-seed
paired means. The share of the greedy-to-oracle gap closed has a percentile-bootstrap interval
(`gap_closed_interval`: episodes resampled, paired across the three policies, and the training
seeds resampled too), seeded per month, policy and episode set.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from scipy import stats

from hab.core.io import atomic_path
from hab.core.rng import generator

METRICS: tuple[str, ...] = ("twr25", "twr50", "twr75")
SETS: tuple[str, ...] = ("counted", "all")
Key = tuple[str, str]  # (month, policy)


def _sd(x: pd.Series | np.ndarray) -> float:
    """Sample standard deviation (ddof = 1; NaN for fewer than two values)."""
    a = np.asarray(x, dtype=np.float64)
    return float(a.std(ddof=1)) if a.size > 1 else float("nan")


def t_interval(values: Sequence[float] | np.ndarray, level: float = 0.95) -> tuple[float, float, float]:
    """Mean and Student-t confidence interval (lo, hi) of `values` (NaN bounds for one value)."""
    a = np.asarray(values, dtype=np.float64)
    m = float(a.mean())
    if a.size < 2:
        return m, float("nan"), float("nan")
    half = float(stats.t.ppf(0.5 + level / 2.0, a.size - 1) * a.std(ddof=1) / np.sqrt(a.size))
    return m, m - half, m + half


def episode_mask(df: pd.DataFrame, which: str) -> np.ndarray:
    """Rows of a frame in the episode set `which` (counted | all)."""
    if which == "all":
        return np.ones(len(df), dtype=bool)
    if which == "counted":
        return df["counted"].to_numpy(dtype=bool)
    raise ValueError(f"unknown episode set {which!r}; choose one of {SETS}")


def _check_same_episodes(frames: Sequence[pd.DataFrame], what: str) -> None:
    first = frames[0]["seed"].to_numpy()
    for df in frames[1:]:
        if not np.array_equal(df["seed"].to_numpy(), first):
            raise ValueError(f"{what}: the evaluation frames do not hold the same episodes (rerun the evaluation)")


def seed_means(frames: Sequence[pd.DataFrame], metric: str, which: str) -> np.ndarray:
    """Per frame (seed), the mean of `metric` over the episode set `which`."""
    return np.array([float(df[metric].to_numpy()[episode_mask(df, which)].mean()) for df in frames])


def summary(frames: Sequence[pd.DataFrame], metric: str, which: str) -> dict[str, Any]:
    """Mean, SD over episodes (the mean of the seeds' SDs), 95 % CI and its method, of `metric`."""
    means = seed_means(frames, metric, which)
    sds = [_sd(df[metric].to_numpy()[episode_mask(df, which)]) for df in frames]
    if len(frames) >= 2:
        mean, lo, hi = t_interval(means)
        method = "t over seed means"
    else:
        x = frames[0][metric].to_numpy()[episode_mask(frames[0], which)]
        mean, lo, hi = t_interval(x)
        method = "t over episodes"
    return {"mean": mean, "sd": float(np.mean(sds)), "ci_lo": lo, "ci_hi": hi, "ci_method": method}


def paired(frames: Sequence[pd.DataFrame], base: pd.DataFrame, metric: str, which: str) -> dict[str, float]:
    """Mean and 95 % CI of `frames` minus `base` on the same episodes (per-seed paired means)."""
    _check_same_episodes([base, *frames], "paired difference")
    m = episode_mask(base, which)
    b = base[metric].to_numpy()[m]
    if len(frames) >= 2:
        diffs = np.array([float((df[metric].to_numpy()[m] - b).mean()) for df in frames])
    else:
        diffs = frames[0][metric].to_numpy()[m] - b
    mean, lo, hi = t_interval(diffs)
    return {"mean": mean, "ci_lo": lo, "ci_hi": hi}


def paired_seeds(frames: Sequence[pd.DataFrame], base: Sequence[pd.DataFrame], metric: str,
                 which: str) -> dict[str, float]:
    """Mean and 95 % CI of one learned policy's `frames` minus another's `base`, seed k against seed
    k on the same episodes (t over the per-seed paired means; one seed: t over episodes)."""
    if len(frames) != len(base):
        raise ValueError(f"paired difference: {len(frames)} seeds against {len(base)}; train as many of each")
    if len(frames) == 1:
        return paired(frames, base[0], metric, which)
    mean, lo, hi = t_interval([paired([f], b, metric, which)["mean"] for f, b in zip(frames, base)])
    return {"mean": mean, "ci_lo": lo, "ci_hi": hi}


GAP_BOOTSTRAP = 2000  # resamples of the gap-closed interval


def gap_closed_interval(frames: Sequence[pd.DataFrame], greedy: pd.DataFrame, oracle: pd.DataFrame, which: str,
                        rng: np.random.Generator, n_boot: int = GAP_BOOTSTRAP, level: float = 0.95
                        ) -> tuple[float, float]:
    """95 % percentile-bootstrap interval of the share of the greedy-to-oracle TWR50 gap that the
    policy of `frames` closes, (policy - greedy) / (oracle - greedy), on the episode set `which`.

    Each resample draws the episodes with replacement, the same ones for the policy, greedy and
    the oracle (the comparison is paired); with several training seeds it also draws the seeds
    with replacement, so the interval holds both the episodes' and the training's spread.
    Resamples whose gap is not positive are left out (NaN when all are)."""
    _check_same_episodes([greedy, oracle, *frames], "gap closed")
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


def twr50_table(frames: Mapping[str, Sequence[pd.DataFrame]]) -> pd.DataFrame:
    """The paper's Table 5 from the DQN's frames by month (one per seed): per episode set, the
    number of episodes, mean and SD of TWR50 (with the CI) and of the forecast score (forecast cube)."""
    rows = []
    for month, fr in frames.items():
        _check_same_episodes(fr, f"{month} dqn")
        row: dict[str, Any] = {"month": month, "seeds": len(fr)}
        for which in SETS:
            m = episode_mask(fr[0], which)
            s = summary(fr, "twr50", which)
            fs = fr[0]["fs_forecast"].to_numpy()[m]
            row |= {
                f"{which}_episodes": int(m.sum()),
                f"{which}_twr50_mean": s["mean"],
                f"{which}_twr50_sd": s["sd"],
                f"{which}_twr50_ci_lo": s["ci_lo"],
                f"{which}_twr50_ci_hi": s["ci_hi"],
                f"{which}_fs_mean": float(fs.mean()),
                f"{which}_fs_sd": _sd(fs),
            }
        row["ci_method"] = s["ci_method"]
        rows.append(row)
    return pd.DataFrame(rows)


def policies_table(frames: Mapping[Key, Sequence[pd.DataFrame]]) -> pd.DataFrame:
    """Per (month, policy): per episode set, mean, SD and CI of TWR25/50/75, mean total reward
    and final distance (km), and (where greedy and the oracle were run) the paired TWR50
    difference to greedy and the share of the greedy-to-oracle gap closed; for dqn_tuned, the
    paired TWR50 difference to the default DQN (seed against seed)."""
    rows = []
    for (month, policy), fr in frames.items():
        _check_same_episodes(fr, f"{month} {policy}")
        greedy = frames.get((month, "greedy"))
        oracle = frames.get((month, "oracle"))
        row: dict[str, Any] = {"month": month, "policy": policy, "seeds": len(fr)}
        for which in SETS:
            m = episode_mask(fr[0], which)
            row[f"{which}_episodes"] = int(m.sum())
            for metric in METRICS:
                s = summary(fr, metric, which)
                row[f"{which}_{metric}_mean"] = s["mean"]
                row[f"{which}_{metric}_sd"] = s["sd"]
                if metric == "twr50":
                    row[f"{which}_twr50_ci_lo"] = s["ci_lo"]
                    row[f"{which}_twr50_ci_hi"] = s["ci_hi"]
            row[f"{which}_total_reward_mean"] = float(np.mean(seed_means(fr, "total_reward", which)))
            row[f"{which}_final_distance_km_mean"] = float(np.mean(seed_means(fr, "final_distance_km", which)))
            if greedy is not None:
                d = paired(fr, greedy[0], "twr50", which)
                row[f"{which}_twr50_minus_greedy"] = d["mean"]
                row[f"{which}_twr50_minus_greedy_ci_lo"] = d["ci_lo"]
                row[f"{which}_twr50_minus_greedy_ci_hi"] = d["ci_hi"]
                if oracle is not None:
                    g = float(seed_means(greedy, "twr50", which).mean())
                    o = float(seed_means(oracle, "twr50", which).mean())
                    gap = o - g
                    row[f"{which}_gap_closed"] = (row[f"{which}_twr50_mean"] - g) / gap if gap > 0 else float("nan")
                    rng = generator(0, "gap closed", month, policy, which)
                    lo, hi = gap_closed_interval(fr, greedy[0], oracle[0], which, rng)
                    row[f"{which}_gap_closed_ci_lo"], row[f"{which}_gap_closed_ci_hi"] = lo, hi
            default = frames.get((month, "dqn"))
            if policy == "dqn_tuned" and default is not None:
                d = paired_seeds(fr, default, "twr50", which)
                row[f"{which}_twr50_minus_dqn"] = d["mean"]
                row[f"{which}_twr50_minus_dqn_ci_lo"] = d["ci_lo"]
                row[f"{which}_twr50_minus_dqn_ci_hi"] = d["ci_hi"]
        row["ci_method"] = summary(fr, "twr50", "counted")["ci_method"]
        rows.append(row)
    return pd.DataFrame(rows)


def write_table(df: pd.DataFrame, path: str | Path) -> None:
    """Write a results table to CSV atomically (4 decimals)."""
    with atomic_path(path) as tmp:
        df.to_csv(tmp, index=False, float_format="%.4f")


def read_frames(paths: Mapping[Key, Sequence[str | Path]]) -> dict[Key, list[pd.DataFrame]]:
    """The evaluation frames of every (month, policy), one per path (seed)."""
    from hab.evaluation.episodes import read_eval

    out = {k: [read_eval(p) for p in ps] for k, ps in paths.items()}
    empty = [k for k, v in out.items() if not v]
    if empty:
        raise ValueError(f"no evaluation file for {empty}")
    return out


def run_twr50_table(paths: Mapping[str, Sequence[str | Path]], out_path: str | Path) -> pd.DataFrame:
    """Read the DQN's evaluation files of every month (one per seed) and write Table 5."""
    frames = read_frames({(m, "dqn"): ps for m, ps in paths.items()})
    table = twr50_table({m: fr for (m, _), fr in frames.items()})
    write_table(table, out_path)
    return table


def run_policies_table(paths: Mapping[Key, Sequence[str | Path]], out_path: str | Path) -> pd.DataFrame:
    """Read the evaluation files of every (month, policy) (one per seed) and write the policy table."""
    table = policies_table(read_frames(paths))
    write_table(table, out_path)
    return table


def _cell(mean: float, lo: float, hi: float) -> str:
    if np.isfinite(lo) and np.isfinite(hi):
        return f"{mean:.3f} [{lo:.3f}, {hi:.3f}]"
    return f"{mean:.3f}"


def summary_markdown(policies: pd.DataFrame, source: str = "") -> str:
    """The README's results table from `policies.csv`: per month, each policy's mean TWR50 on the
    counted episodes with its 95 % interval, the DQN's paired difference to greedy and the share
    of the greedy-to-oracle gap it closes, and the counted/all episode numbers."""
    months = list(dict.fromkeys(policies["month"]))
    order = [p for p in ("dqn", "dqn_ensemble", "dqn_tuned", "stay", "random", "greedy", "oracle")
             if p in set(policies["policy"])]
    t = policies.set_index(["month", "policy"])
    head = ["month", "episodes (counted / all)", *order]
    has_diff = "counted_twr50_minus_greedy" in t.columns and "dqn" in order
    if has_diff:
        head += ["DQN - greedy", "gap closed"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for m in months:
        first = t.loc[(m, order[0])]
        row = [m, f"{int(first['counted_episodes'])} / {int(first['all_episodes'])}"]
        for p in order:
            r = t.loc[(m, p)]
            row.append(_cell(r["counted_twr50_mean"], r["counted_twr50_ci_lo"], r["counted_twr50_ci_hi"]))
        if has_diff:
            r = t.loc[(m, "dqn")]
            row.append(_cell(r["counted_twr50_minus_greedy"], r["counted_twr50_minus_greedy_ci_lo"],
                             r["counted_twr50_minus_greedy_ci_hi"]))
            gap = r.get("counted_gap_closed", float("nan"))
            lo, hi = r.get("counted_gap_closed_ci_lo", float("nan")), r.get("counted_gap_closed_ci_hi", float("nan"))
            cell = f"{100 * gap:.0f} %" if np.isfinite(gap) else ""
            if cell and np.isfinite(lo) and np.isfinite(hi):
                cell += f" [{100 * lo:.0f}, {100 * hi:.0f}]"
            row.append(cell)
        lines.append("| " + " | ".join(row) + " |")
    note = (f"Mean TWR50 on the episodes with forecast score > 0 (the paper's Table 5 protocol), "
            f"95 % intervals in brackets{f'; {source} data' if source else ''}.")
    return note + "\n\n" + "\n".join(lines) + "\n"


def run_summary(policies_csv: str | Path, out_path: str | Path, source: str = "") -> str:
    """Write `summary_markdown` of `policies.csv` to `out_path` (atomic)."""
    text = summary_markdown(pd.read_csv(policies_csv), source)
    with atomic_path(out_path) as tmp:
        Path(tmp).write_text(text)
    return text
