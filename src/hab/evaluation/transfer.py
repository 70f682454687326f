"""Tables of models flown on weather they did not train on: other years' months, other regions.

Both are `hab.evaluation.tables.policies_long` per flown month (the paired difference to greedy and
the gap to the oracle closed on that month's episodes), with where the models trained in front; a
model flown in another region also gets its paired difference to the models trained there.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from hab.evaluation.stats import SETS, interval_cells, long_frame, paired_difference, widen
from hab.evaluation.tables import KEYS, Key, policies_long, write_table

OTHER_YEARS_KEYS: tuple[str, ...] = ("trained_on", "year", *KEYS)
REGION_KEYS: tuple[str, ...] = ("flown_in", "month", "trained_in", "policy")


def other_years_long(frames: Mapping[tuple[str, str, str], Sequence[pd.DataFrame]]) -> pd.DataFrame:
    """The per-policy table of each month's models flown on the same calendar month of other years, long.

    `frames[(trained_on, month, policy)]`: the frames of `policy` on `month`'s evaluation set, where
    the learned policies' models are those trained on `trained_on` (the baselines need no training).
    Per (trained_on, month) the rows are `policies_long`'s (the paired difference to greedy and the
    gap to the oracle closed are on `month`'s episodes), keyed by `trained_on` and `year` too."""
    groups: dict[tuple[str, str], dict[Key, Sequence[pd.DataFrame]]] = {}
    for (trained_on, month, policy), fr in frames.items():
        groups.setdefault((trained_on, month), {})[(month, policy)] = fr
    parts = [policies_long(fr).assign(trained_on=trained_on, year=int(month[:4]))
             for (trained_on, month), fr in groups.items()]
    return pd.concat(parts, ignore_index=True)[[*OTHER_YEARS_KEYS, "set", "metric", "statistic", "value"]]


def other_years_table(frames: Mapping[tuple[str, str, str], Sequence[pd.DataFrame]]) -> pd.DataFrame:
    """`other_years_long` as written: one row per (trained_on, month, policy), `trained_on` and `year` in front."""
    return widen(other_years_long(frames), OTHER_YEARS_KEYS)


def run_other_years_table(paths: Mapping[tuple[str, str, str], Sequence[str | Path]], out_path: str | Path
                          ) -> pd.DataFrame:
    """Read the evaluation files of every (trained_on, month, policy) and write `other_years_table`."""
    from hab.evaluation.episodes import read_eval

    table = other_years_table({k: [read_eval(p) for p in ps] for k, ps in paths.items()})
    write_table(table, out_path)
    return table


def transfer_name(policy: str, trained_in: str) -> str:
    """The row name of `policy`'s models trained in `trained_in` ("" for a baseline: the policy's own)."""
    return f"{policy}_{trained_in}" if trained_in else policy


def region_transfer_long(frames: Mapping[tuple[str, str, str, str], Sequence[pd.DataFrame]]) -> pd.DataFrame:
    """Every region's models flown in every region, beside the flown region's baselines, long.

    `frames[(trained_in, flown_in, month, policy)]`: the frames of `policy` on `flown_in`'s evaluation
    set of `month`; the learned policies' models are those trained in `trained_in` (the baselines
    have `trained_in` ""). Per (flown_in, month) the rows are `policies_long`'s, the learned ones
    named by `transfer_name` (paired difference to greedy and gap closed on the flown region's
    episodes); a model flown away from home also gets `twr50_minus_local`, its paired difference
    to the models trained in the flown region (seed against seed, same episodes)."""
    groups: dict[tuple[str, str], dict[str, tuple[str, str, Sequence[pd.DataFrame]]]] = {}
    for (trained_in, flown_in, month, policy), fr in frames.items():
        groups.setdefault((flown_in, month), {})[transfer_name(policy, trained_in)] = (trained_in, policy, fr)
    parts = []
    for (flown_in, month), members in groups.items():
        t = policies_long({(month, name): fr for name, (_, _, fr) in members.items()})
        t = t.assign(flown_in=flown_in, trained_in=t["policy"].map({n: m[0] for n, m in members.items()}))
        extra: list[dict[str, Any]] = []
        for name, (trained_in, policy, fr) in members.items():
            local = members.get(transfer_name(policy, flown_in))
            key = {"flown_in": flown_in, "month": month, "trained_in": trained_in, "policy": name}
            for which in SETS:
                d = dict.fromkeys(("mean", "ci_lo", "ci_hi"), float("nan"))
                if trained_in not in ("", flown_in) and local:
                    try:
                        d = paired_difference(fr, local[2], "twr50", which, pairing="seed")
                    except ValueError as exc:
                        raise ValueError(f"{month} in {flown_in}: {trained_in}'s models against the local ones: "
                                         f"{exc}") from None
                extra += interval_cells(key, which, "twr50_minus_local", d)
        parts += [t[list(REGION_KEYS) + ["set", "metric", "statistic", "value"]], long_frame(extra, REGION_KEYS)]
    return pd.concat(parts, ignore_index=True)


def region_transfer_table(frames: Mapping[tuple[str, str, str, str], Sequence[pd.DataFrame]]) -> pd.DataFrame:
    """`region_transfer_long` as written: one row per (flown_in, month, trained_in, policy)."""
    return widen(region_transfer_long(frames), REGION_KEYS)


def region_scores_table(scores: Mapping[str, tuple[str | Path, str | Path]]) -> pd.DataFrame:
    """The regions' forecast scores side by side: per region and month, Table 3's shares of zero
    scores (%) and Table 4's means, from each region's `forecast_score_zero.csv` and `_mean.csv`."""
    parts = []
    for region, (zero_csv, mean_csv) in scores.items():
        t = pd.read_csv(zero_csv).merge(pd.read_csv(mean_csv), on="month", how="outer")
        t.insert(0, "region", region)
        parts.append(t)
    return pd.concat(parts, ignore_index=True)


def run_region_transfer_table(paths: Mapping[tuple[str, str, str, str], Sequence[str | Path]],
                              scores: Mapping[str, tuple[str | Path, str | Path]], out_table: str | Path,
                              out_scores: str | Path) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Read every (trained_in, flown_in, month, policy)'s evaluation files and write `region_transfer_table`
    and `region_scores_table`."""
    from hab.evaluation.episodes import read_eval

    table = region_transfer_table({k: [read_eval(p) for p in ps] for k, ps in paths.items()})
    write_table(table, out_table)
    score_table = region_scores_table(scores)
    write_table(score_table, out_scores)
    return table, score_table
