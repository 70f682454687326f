"""Tables of models flown on weather they did not train on: other years' months, other regions.

Both are `hab.evaluation.tables.policies_table` per flown month (the paired difference to greedy and
the gap to the oracle closed on that month's episodes), with where the models trained in front; a
model flown in another region also gets its paired difference to the models trained there.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import pandas as pd

from hab.evaluation.tables import SETS, Key, paired_seeds, policies_table, write_table


def other_years_table(frames: Mapping[tuple[str, str, str], Sequence[pd.DataFrame]]) -> pd.DataFrame:
    """The per-policy table of each month's models flown on the same calendar month of other years.

    `frames[(trained_on, month, policy)]`: the frames of `policy` on `month`'s evaluation set, where
    the learned policies' models are those trained on `trained_on` (the baselines need no training).
    Per (trained_on, month) the rows are `policies_table`'s (the paired difference to greedy and the
    gap to the oracle closed are on `month`'s episodes), with `trained_on` and `year` in front."""
    groups: dict[tuple[str, str], dict[Key, Sequence[pd.DataFrame]]] = {}
    for (trained_on, month, policy), fr in frames.items():
        groups.setdefault((trained_on, month), {})[(month, policy)] = fr
    parts = []
    for (trained_on, month), fr in groups.items():
        t = policies_table(fr)
        t.insert(0, "year", int(month[:4]))
        t.insert(0, "trained_on", trained_on)
        parts.append(t)
    return pd.concat(parts, ignore_index=True)


def run_other_years_table(paths: Mapping[tuple[str, str, str], Sequence[str | Path]], out_path: str | Path
                          ) -> pd.DataFrame:
    """Read the evaluation files of every (trained_on, month, policy) and write `other_years_table`."""
    from hab.evaluation.episodes import read_eval

    table = other_years_table({k: [read_eval(p) for p in ps] for k, ps in paths.items()})
    write_table(table, out_path)
    return table


def region_transfer_table(frames: Mapping[tuple[str, str, str, str], Sequence[pd.DataFrame]]) -> pd.DataFrame:
    """Every region's models flown in every region, beside the flown region's baselines.

    `frames[(trained_in, flown_in, month, policy)]`: the frames of `policy` on `flown_in`'s evaluation
    set of `month`; the learned policies' models are those trained in `trained_in` (the baselines
    have `trained_in` ""). Per (flown_in, month) the rows are `policies_table`'s, the learned ones
    named `<policy>_<trained_in>` (paired difference to greedy and gap closed on the flown region's
    episodes); a model flown away from home also gets `*_twr50_minus_local`, its paired difference
    to the models trained in the flown region (seed against seed, same episodes)."""
    groups: dict[tuple[str, str], dict[str, tuple[str, str, Sequence[pd.DataFrame]]]] = {}
    for (trained_in, flown_in, month, policy), fr in frames.items():
        name = f"{policy}_{trained_in}" if trained_in else policy
        groups.setdefault((flown_in, month), {})[name] = (trained_in, policy, fr)
    parts = []
    for (flown_in, month), members in groups.items():
        t = policies_table({(month, name): fr for name, (_, _, fr) in members.items()})
        extra = []
        for name in t["policy"]:
            trained_in, policy, fr = members[name]
            local = members.get(f"{policy}_{flown_in}")
            row: dict[str, object] = {"trained_in": trained_in}
            for which in SETS:
                d = dict.fromkeys(("mean", "ci_lo", "ci_hi"), float("nan"))
                if trained_in not in ("", flown_in) and local:
                    try:
                        d = paired_seeds(fr, local[2], "twr50", which)
                    except ValueError as exc:
                        raise ValueError(f"{month} in {flown_in}: {trained_in}'s models against the local ones: "
                                         f"{exc}") from None
                row |= {f"{which}_twr50_minus_local": d["mean"], f"{which}_twr50_minus_local_ci_lo": d["ci_lo"],
                        f"{which}_twr50_minus_local_ci_hi": d["ci_hi"]}
            extra.append(row)
        t = pd.concat([t, pd.DataFrame(extra, index=t.index)], axis=1)
        t.insert(1, "trained_in", t.pop("trained_in"))
        t.insert(0, "flown_in", flown_in)
        parts.append(t)
    return pd.concat(parts, ignore_index=True)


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
