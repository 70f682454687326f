"""The real-winds table and the seasonal ordering from hand-made evaluation frames, and its figure."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from hab.evaluation import real_winds as R


def frame(twr50, fs) -> pd.DataFrame:
    """A per-episode evaluation frame with the columns the policies table reads."""
    twr = np.asarray(twr50, dtype=np.float64)
    n = twr.size
    return pd.DataFrame({"seed": np.arange(n), "fs_forecast": fs, "counted": fs > 0, "twr50": twr,
                         "twr25": twr, "twr75": twr, "total_reward": twr, "final_distance_km": 50 * (1 - twr)})


LEVEL = {"01": 0.2, "04": 0.4, "07": 0.6, "10": 0.3}


def frames(years=(2018, 2019), months=("01", "04", "07", "10"), swap=None):
    rng = np.random.default_rng(1)
    out = {}
    for y in years:
        for k in months:
            level = LEVEL[k] if swap is None or y != swap else 1.0 - LEVEL[k]
            fs = np.where(np.arange(60) % 4 == 0, 0.0, rng.uniform(0.1, 0.9, 60))
            greedy = np.clip(level + rng.normal(0, 0.05, 60), 0, 1)
            m = f"{y}-{k}"
            out[(m, "greedy")] = [frame(greedy, fs)]
            out[(m, "oracle")] = [frame(np.clip(greedy + 0.3, 0, 1), fs)]
            out[(m, "dqn")] = [frame(np.clip(greedy + d, 0, 1), fs) for d in (0.05, 0.10, 0.15)]
    return out


def test_table_has_the_keys_intervals_paired_difference_and_gap_closed():
    t = R.real_twr50_table(frames(), [2019], "persistence")
    assert list(t.columns[:5]) == ["forecast", "calendar_month", "year", "sample", "month"]
    row = t[(t["month"] == "2019-07") & (t["policy"] == "dqn")].iloc[0]
    assert row["sample"] == R.SAMPLE_OUT and row["seeds"] == 3
    assert row["counted_twr50_ci_lo"] < row["counted_twr50_mean"] < row["counted_twr50_ci_hi"]
    assert row["counted_twr50_minus_greedy"] == pytest.approx(0.10, abs=0.02)
    assert row["counted_twr50_minus_greedy_ci_lo"] < 0.10 < row["counted_twr50_minus_greedy_ci_hi"]
    assert 0.0 < row["counted_gap_closed"] < 1.0
    assert row["all_fs_zero_share"] == pytest.approx(0.25)
    assert set(t[t["year"] == 2018]["sample"]) == {R.SAMPLE_IN}


def test_ordering_names_the_leader_and_trailer_and_compares_with_the_paper():
    t = R.real_twr50_table(frames(swap=2018), [2019], "persistence")
    o = R.ordering_table(t).set_index(["year", "policy"])
    assert o.loc[(2019, "greedy"), "order"] == "Jul > Apr > Oct > Jan"
    assert o.loc[(2019, "greedy"), "leads"] == "Jul" and o.loc[(2019, "greedy"), "trails"] == "Jan"
    assert bool(o.loc[(2019, "greedy"), "paper_order"]) is True
    assert o.loc[(2018, "greedy"), "leads"] == "Jan"
    assert bool(o.loc[(2018, "greedy"), "paper_order"]) is False
    assert R.order_of(R.paper_twr50()) == ["07", "04", "10", "01"]


def test_ordering_without_all_four_months_makes_no_claim():
    t = R.real_twr50_table(frames(months=("01", "07")), [2019], "synthetic")
    o = R.ordering_table(t)
    assert o["paper_order"].isna().all()


def test_figure_is_written(tmp_path):
    from hab.report.plots.real_winds import plot_seasonal_ordering

    t = R.real_twr50_table(frames(), [2019], "persistence")
    path = tmp_path / "real.png"
    plot_seasonal_ordering(t, path, "persistence")
    assert path.stat().st_size > 10_000
