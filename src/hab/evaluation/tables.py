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

The statistics are `hab.evaluation.stats`' (intervals over seeds or episodes, `ci_method` says
which; the paired differences; the gap closed with its bootstrap, seeded per month, policy and
episode set). Each table is computed long (`*_long`: month, policy, set, metric, statistic, value)
and widened (`stats.widen`) for the CSV.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from hab.core.io import atomic_path
from hab.core.rng import generator
from hab.evaluation.registry import display_order, names
from hab.evaluation.stats import (
    SETS,
    cells,
    column_name,
    episode_mask,
    gap_closed,
    gap_closed_interval,
    interval_cells,
    long_frame,
    paired_difference,
    same_episodes,
    sd,
    seed_means,
    summary,
    widen,
)

METRICS: tuple[str, ...] = ("twr25", "twr50", "twr75")
Key = tuple[str, str]  # (month, policy)
KEYS: tuple[str, ...] = ("month", "policy")


def twr50_long(frames: Mapping[str, Sequence[pd.DataFrame]]) -> pd.DataFrame:
    """Table 5, long, from the DQN's frames by month (one per seed): per episode set, the number of
    episodes, mean and SD of TWR50 (with the CI) and of the forecast score (forecast cube)."""
    rows: list[dict[str, Any]] = []
    for month, fr in frames.items():
        same_episodes(fr, f"{month} dqn")
        key = {"month": month, "policy": "dqn"}
        rows += cells(key, "", "seeds", value=len(fr))
        for which in SETS:
            m = episode_mask(fr[0], which)
            s = summary(fr, "twr50", which)
            fs = fr[0]["fs_forecast"].to_numpy()[m]
            rows += cells(key, which, "episodes", value=int(m.sum()))
            rows += cells(key, which, "twr50", mean=s["mean"], sd=s["sd"], ci_lo=s["ci_lo"], ci_hi=s["ci_hi"])
            rows += cells(key, which, "fs", mean=float(fs.mean()), sd=sd(fs))
        rows += cells(key, "", "ci_method", value=s["ci_method"])
    return long_frame(rows, KEYS)


def twr50_table(frames: Mapping[str, Sequence[pd.DataFrame]]) -> pd.DataFrame:
    """The paper's Table 5 as written: `twr50_long` with one row per month."""
    return widen(twr50_long(frames), ["month"])


def _gap_cells(key: Mapping[str, Any], which: str, frames: Sequence[pd.DataFrame], greedy: Sequence[pd.DataFrame],
               top: Sequence[pd.DataFrame], mean: float, metric: str, rng: np.random.Generator) -> list[dict[str, Any]]:
    """Long rows of the share of the greedy-to-`top` TWR50 gap that `frames` (mean TWR50 `mean`) close,
    with its bootstrap interval drawn from `rng` (`top`: the oracle, or the forecast planner)."""
    g = float(seed_means(greedy, "twr50", which).mean())
    t = float(seed_means(top, "twr50", which).mean())
    lo, hi = gap_closed_interval(frames, greedy[0], top[0], which, rng)
    return cells(key, which, metric, value=gap_closed(mean, g, t), ci_lo=lo, ci_hi=hi)


def policies_long(frames: Mapping[Key, Sequence[pd.DataFrame]]) -> pd.DataFrame:
    """Per (month, policy), long: per episode set, mean, SD and CI of TWR25/50/75, mean total reward
    and final distance (km), and (where greedy and the oracle were run) the paired TWR50
    difference to greedy and the share of the greedy-to-oracle gap closed; for dqn_tuned, the
    paired TWR50 difference to the default DQN (seed against seed); for every policy but the
    baselines, where the forecast planner was run, the paired TWR50 difference to it and the
    share of the greedy-to-forecast-planner gap closed."""
    rows: list[dict[str, Any]] = []
    for (month, policy), fr in frames.items():
        same_episodes(fr, f"{month} {policy}")
        greedy = frames.get((month, "greedy"))
        oracle = frames.get((month, "oracle"))
        default = frames.get((month, "dqn"))
        planner = None if policy in names("baseline") else frames.get((month, "forecast_planner"))
        key = {"month": month, "policy": policy}
        rows += cells(key, "", "seeds", value=len(fr))
        for which in SETS:
            rows += cells(key, which, "episodes", value=int(episode_mask(fr[0], which).sum()))
            for metric in METRICS:
                s = summary(fr, metric, which)
                bounds = {"ci_lo": s["ci_lo"], "ci_hi": s["ci_hi"]} if metric == "twr50" else {}
                rows += cells(key, which, metric, mean=s["mean"], sd=s["sd"], **bounds)
                if metric == "twr50":
                    mean = s["mean"]
            for metric in ("total_reward", "final_distance_km"):
                rows += cells(key, which, metric, mean=float(np.mean(seed_means(fr, metric, which))))
            if greedy is not None:
                rows += interval_cells(key, which, "twr50_minus_greedy",
                                       paired_difference(fr, greedy, "twr50", which, pairing="episode"))
                if oracle is not None:
                    rows += _gap_cells(key, which, fr, greedy, oracle, mean, "gap_closed",
                                       generator(0, "gap closed", month, policy, which))
            if planner is not None:
                rows += interval_cells(key, which, "twr50_minus_forecast_planner",
                                       paired_difference(fr, planner, "twr50", which, pairing="episode"))
                if greedy is not None:
                    rows += _gap_cells(key, which, fr, greedy, planner, mean, "gap_closed_forecast_planner",
                                       generator(0, "gap closed", month, policy, which, "forecast_planner"))
            if policy == "dqn_tuned" and default is not None:
                d = paired_difference(fr, default, "twr50", which, pairing="seed")
                rows += interval_cells(key, which, "twr50_minus_dqn", d)
        rows += cells(key, "", "ci_method", value=summary(fr, "twr50", "counted")["ci_method"])
    return long_frame(rows, KEYS)


def policies_table(frames: Mapping[Key, Sequence[pd.DataFrame]]) -> pd.DataFrame:
    """The per-policy table as written: `policies_long` with one row per (month, policy)."""
    return widen(policies_long(frames), KEYS)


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


def _cell(r: pd.Series, metric: str) -> str:
    """`metric`'s counted-episode estimate in row `r` with its interval where it has one."""
    mean, lo, hi = (r.get(column_name("counted", metric, s), float("nan"))
                    for s in (_ESTIMATE[metric], "ci_lo", "ci_hi"))
    bounded = np.isfinite(lo) and np.isfinite(hi)
    if metric.startswith("gap_closed"):
        if not np.isfinite(mean):
            return ""
        return f"{100 * mean:.0f} %" + (f" [{100 * lo:.0f}, {100 * hi:.0f}]" if bounded else "")
    return f"{mean:.3f} [{lo:.3f}, {hi:.3f}]" if bounded else f"{mean:.3f}"


_ESTIMATE = {"twr50": "mean", "twr50_minus_greedy": "value", "gap_closed": "value",
             "twr50_minus_forecast_planner": "value", "gap_closed_forecast_planner": "value"}


def summary_markdown(policies: pd.DataFrame, source: str = "") -> str:
    """The README's results table from `policies.csv`: per month, each policy's mean TWR50 on the
    counted episodes with its 95 % interval, the DQN's paired difference to greedy and the share
    of the greedy-to-oracle gap it closes, and the counted/all episode numbers; where the forecast
    planner flew, the DQN's and the ensemble's paired difference to it and the share of the
    greedy-to-forecast-planner gap the DQN closes."""
    months = list(dict.fromkeys(policies["month"]))
    order = display_order(policies["policy"])
    t = policies.set_index(["month", "policy"])
    head = ["month", "episodes (counted / all)", *order]
    has_diff = column_name("counted", "twr50_minus_greedy") in t.columns and "dqn" in order
    if has_diff:
        head += ["DQN - greedy", "gap closed"]
    vs_planner = [p for p in ("dqn", "dqn_ensemble") if p in order
                  and column_name("counted", "twr50_minus_forecast_planner") in t.columns]
    head += [f"{'DQN' if p == 'dqn' else p} - forecast_planner" for p in vs_planner]
    if "dqn" in vs_planner:
        head.append("gap closed to forecast_planner")
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for m in months:
        first = t.loc[(m, order[0])]
        row = [m, " / ".join(str(int(first[column_name(w, "episodes")])) for w in SETS)]
        row += [_cell(t.loc[(m, p)], "twr50") for p in order]
        if has_diff:
            row += [_cell(t.loc[(m, "dqn")], "twr50_minus_greedy"), _cell(t.loc[(m, "dqn")], "gap_closed")]
        row += [_cell(t.loc[(m, p)], "twr50_minus_forecast_planner") for p in vs_planner]
        if "dqn" in vs_planner:
            row.append(_cell(t.loc[(m, "dqn")], "gap_closed_forecast_planner"))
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
