"""Other years' weather: the month arithmetic and the table of each month's models on other years."""

from __future__ import annotations

import pytest
from test_tables import eval_frame

from hab.core.errors import ConfigError
from hab.core.months import same_month_of
from hab.evaluation.transfer import other_years_table


def test_same_month_of_another_year():
    assert same_month_of("2023-07", 2022) == "2022-07"
    assert same_month_of("2023-01", 2024) == "2024-01"
    with pytest.raises(ConfigError, match="2023-13"):
        same_month_of("2023-13", 2022)
    with pytest.raises(ConfigError, match="bad year"):
        same_month_of("2023-07", 22)


def test_each_month_is_paired_on_the_other_years_episodes():
    fs = [0.5, 0.0, 0.5, 0.5]
    frames = {
        ("2023-07", "2022-07", "dqn"): [eval_frame(4, [0.8, 0.0, 0.6, 0.7], fs),
                                        eval_frame(4, [0.6, 0.0, 0.6, 0.5], fs)],
        ("2023-07", "2022-07", "greedy"): [eval_frame(4, [0.4, 0.9, 0.4, 0.4], fs)],
        ("2023-07", "2022-07", "oracle"): [eval_frame(4, [1.0, 1.0, 1.0, 0.7], fs)],
        ("2023-01", "2024-01", "dqn"): [eval_frame(4, [0.2, 0.2, 0.2, 0.2], fs)],
        ("2023-01", "2024-01", "greedy"): [eval_frame(4, [0.1, 0.1, 0.1, 0.1], fs)],
    }
    t = other_years_table(frames).set_index(["trained_on", "policy"])
    assert list(t.columns[:2]) == ["year", "month"]
    jul = t.loc[("2023-07", "dqn")]
    assert jul["month"] == "2022-07" and jul["year"] == 2022 and jul["seeds"] == 2
    # counted episodes 0, 2, 3: seed means 0.7 and 0.5667 -> 0.6333; greedy 0.4; oracle 0.9
    assert jul["counted_twr50_mean"] == pytest.approx((2.1 / 3 + 1.7 / 3) / 2)
    assert jul["counted_twr50_minus_greedy"] == pytest.approx((2.1 / 3 + 1.7 / 3) / 2 - 0.4)
    assert jul["counted_gap_closed"] == pytest.approx(((2.1 / 3 + 1.7 / 3) / 2 - 0.4) / (2.7 / 3 - 0.4))
    jan = t.loc[("2023-01", "dqn")]
    assert jan["year"] == 2024 and jan["counted_twr50_minus_greedy"] == pytest.approx(0.1)
    assert "counted_gap_closed" not in t.columns or t.loc[("2023-01", "dqn")].isna()["counted_gap_closed"]
