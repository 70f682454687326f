"""The real-winds tables: every policy on every month of a real-winds profile, and the seasonal ordering.

`real_twr50_table` is `hab.evaluation.tables.policies_table` (TWR50 with its interval, the paired
difference to greedy with its interval, the share of the greedy-to-oracle gap closed with its
bootstrap interval, on each month's own evaluation set) with the calendar month, the year, whether
the learned policies flew it out of sample (a test year) or in sample (a training year), and the
observed-forecast mode in front, plus the share of the month's drawn episodes whose forecast
score is 0. `ordering_table` ranks the calendar months by counted TWR50 per year and policy and
compares with the paper's July > April > October > January (its Table 5).
"""

from __future__ import annotations

import calendar as _calendar
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from hab.evaluation.tables import Key, policies_table, read_frames, write_table

PAPER_VALUES = "paper_values.yaml"  # hab/data: the paper's tables, Table 5's TWR50 by month among them
ORDERING_POLICIES: tuple[str, ...] = ("dqn", "greedy", "forecast_planner", "oracle")
SAMPLE_OUT, SAMPLE_IN = "out of sample", "in sample"


def month_name(key: str) -> str:
    """"07" -> "Jul"."""
    return _calendar.month_abbr[int(key)]


def paper_twr50() -> dict[str, float]:
    """The paper's Table 5 TWR50 (2023) by calendar month key ("07": 0.51), from hab/data/paper_values.yaml."""
    import importlib.resources

    import yaml

    data = yaml.safe_load((importlib.resources.files("hab") / "data" / PAPER_VALUES).read_text())
    return {m[5:]: float(v["twr50"]["mean"]) for m, v in data["tables"][5]["values"].items()}


def real_twr50_table(frames: Mapping[Key, Sequence[pd.DataFrame]], test_years: Sequence[int],
                     forecast: str) -> pd.DataFrame:
    """Per (month, policy) of `frames` (the evaluation frames, one per seed for the DQN): the
    policies table's row with forecast, calendar_month, year, sample in front and
    `all_fs_zero_share` (share of every drawn episode whose forecast score is 0) after them."""
    t = policies_table(frames)
    years = t["month"].str[:4].astype(int)
    zero = {m: float(np.mean(fr[0]["fs_forecast"].to_numpy() <= 0.0)) for (m, _), fr in frames.items()}
    front = pd.DataFrame({
        "forecast": forecast,
        "calendar_month": t["month"].str[5:],
        "year": years,
        "sample": np.where(years.isin([int(y) for y in test_years]), SAMPLE_OUT, SAMPLE_IN),
    })
    out = pd.concat([front, t], axis=1)
    out["all_fs_zero_share"] = out["month"].map(zero)
    return out.sort_values(["calendar_month", "year", "policy"], kind="stable").reset_index(drop=True)


def order_of(values: Mapping[str, float]) -> list[str]:
    """Calendar-month keys by decreasing value (ties: the earlier month first)."""
    return sorted(values, key=lambda k: (-values[k], k))


def ordering_table(table: pd.DataFrame, policies: Sequence[str] = ORDERING_POLICIES) -> pd.DataFrame:
    """Per year and policy (those of `policies` present): counted TWR50 per calendar month, the months
    in decreasing order, which leads and trails, and whether the order is the paper's (only where
    the year has all four of the paper's months)."""
    paper = tuple(order_of(paper_twr50()))  # July > April > October > January
    keys = sorted(set(table["calendar_month"]))
    rows = []
    for (year, policy), g in table.groupby(["year", "policy"], sort=True):
        if policy not in policies:
            continue
        values = dict(zip(g["calendar_month"], g["counted_twr50_mean"].astype(float), strict=True))
        order = order_of(values)
        row: dict[str, object] = {"year": int(year), "policy": policy, "sample": g["sample"].iloc[0]}
        row |= {f"twr50_{month_name(k)}": values.get(k, np.nan) for k in keys}
        row["order"] = " > ".join(month_name(k) for k in order)
        row["leads"], row["trails"] = month_name(order[0]), month_name(order[-1])
        has_all = set(paper) <= set(values)
        row["paper_order"] = (tuple(k for k in order if k in paper) == paper) if has_all else None
        rows.append(row)
    return pd.DataFrame(rows)


def run_real_tables(paths: Mapping[Key, Sequence[str | Path]], test_years: Sequence[int], forecast: str,
                    table_path: str | Path, ordering_path: str | Path) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Read every (month, policy)'s evaluation files; write and return the real-winds table and the
    ordering table."""
    table = real_twr50_table(read_frames(paths), test_years, forecast)
    ordering = ordering_table(table)
    write_table(table, table_path)
    write_table(ordering, ordering_path)
    return table, ordering
