"""Models flown on weather they did not train on: the region-transfer table (other years: test_other_years.py)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from test_tables import eval_frame

from hab.evaluation.transfer import region_scores_table, region_transfer_table


def test_region_transfer_pairs_each_away_model_with_the_models_trained_there():
    fs = [0.5, 0.0, 0.5, 0.5]
    frames = {
        # in the equatorial region: its own models, the south-west's, and its baselines
        ("equatorial", "equatorial", "2023-07", "dqn"): [eval_frame(4, [0.9, 0.0, 0.9, 0.8], fs),
                                                        eval_frame(4, [0.7, 0.0, 0.9, 0.8], fs)],
        ("southwest", "equatorial", "2023-07", "dqn"): [eval_frame(4, [0.6, 1.0, 0.6, 0.5], fs),
                                                       eval_frame(4, [0.6, 1.0, 0.3, 0.5], fs)],
        ("", "equatorial", "2023-07", "greedy"): [eval_frame(4, [0.4, 0.0, 0.4, 0.4], fs)],
        ("", "equatorial", "2023-07", "oracle"): [eval_frame(4, [1.0, 0.0, 1.0, 1.0], fs)],
        # at home, the south-west's models only
        ("southwest", "southwest", "2023-07", "dqn"): [eval_frame(4, [0.5] * 4, fs), eval_frame(4, [0.6] * 4, fs)],
    }
    t = region_transfer_table(frames)
    assert list(t.columns[:4]) == ["flown_in", "month", "trained_in", "policy"]
    eq = t[t["flown_in"] == "equatorial"].set_index("policy")
    assert set(eq.index) == {"dqn_equatorial", "dqn_southwest", "greedy", "oracle"}
    away, local = eq.loc["dqn_southwest"], eq.loc["dqn_equatorial"]
    assert away["trained_in"] == "southwest" and eq.loc["greedy", "trained_in"] == ""
    # counted episodes 0, 2, 3; per-seed paired differences (0.6-0.9 + 0.6-0.9 + 0.5-0.8) / 3 = -0.3 and
    # (0.6-0.7 + 0.3-0.9 + 0.5-0.8) / 3 = -1/3: a t interval over the two seeds
    assert away["counted_twr50_minus_local"] == pytest.approx((-0.3 - 1 / 3) / 2)
    lo, hi = away["counted_twr50_minus_local_ci_lo"], away["counted_twr50_minus_local_ci_hi"]
    assert lo < away["counted_twr50_minus_local"] < hi
    # every episode: episode 1 (score 0) is where the south-west's models did better (1.0 against 0.0)
    assert away["all_twr50_minus_local"] > away["counted_twr50_minus_local"]
    assert np.isnan(local["counted_twr50_minus_local"]) and np.isnan(eq.loc["greedy", "counted_twr50_minus_local"])
    # the gap is the flown region's: greedy 0.4, oracle 1.0 on the counted episodes
    assert away["counted_gap_closed"] == pytest.approx((away["counted_twr50_mean"] - 0.4) / 0.6)
    home = t[t["flown_in"] == "southwest"].set_index("policy")
    assert list(home.index) == ["dqn_southwest"] and np.isnan(home.loc["dqn_southwest", "counted_twr50_minus_local"])


def test_region_transfer_refuses_models_seeded_differently():
    fs = [0.5, 0.5]
    frames = {
        ("a", "a", "2023-07", "dqn"): [eval_frame(2, [0.9, 0.9], fs), eval_frame(2, [0.8, 0.8], fs)],
        ("b", "a", "2023-07", "dqn"): [eval_frame(2, [0.5, 0.5], fs)],
    }
    with pytest.raises(ValueError, match="2023-07 in a: b's models against the local ones: .*1 seeds against 2"):
        region_transfer_table(frames)


def test_region_scores_side_by_side(tmp_path):
    for region, zero in (("southwest", 42.2), ("equatorial", 1.5)):
        pd.DataFrame({"month": ["2023-01"], "samples": [100], "forecast_zero_pct": [zero],
                      "synthetic_zero_pct": [zero / 2]}).to_csv(tmp_path / f"{region}_zero.csv", index=False)
        pd.DataFrame({"month": ["2023-01"], "forecast_mean": [0.2 if zero > 10 else 0.6]}).to_csv(
            tmp_path / f"{region}_mean.csv", index=False)
    t = region_scores_table({r: (tmp_path / f"{r}_zero.csv", tmp_path / f"{r}_mean.csv")
                             for r in ("southwest", "equatorial")}).set_index("region")
    assert t.loc["equatorial", "forecast_zero_pct"] == 1.5 and t.loc["southwest", "forecast_mean"] == 0.2
