"""The evaluation tables: Table 5's episode sets, seeds and intervals, paired differences."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from hab.evaluation.tables import policies_table, run_twr50_table, t_interval, twr50_table


def eval_frame(n: int, twr50, fs, counted=None) -> pd.DataFrame:
    """A hand-made per-episode evaluation frame (docs/formats.md columns)."""
    fs = np.asarray(fs, float)
    return pd.DataFrame(
        {
            "seed": np.arange(n),
            "lat": np.full(n, 35.0),
            "lon": np.full(n, -110.0),
            "start_time": pd.date_range("2023-07-01", periods=n, freq="h"),
            "initial_altitude_m": np.full(n, 20000.0),
            "fs_forecast": fs,
            "fs_synthetic": fs,
            "counted": fs > 0 if counted is None else np.asarray(counted, bool),
            "twr25": np.asarray(twr50, float) / 2,
            "twr50": np.asarray(twr50, float),
            "twr75": np.minimum(1.0, np.asarray(twr50, float) * 1.5),
            "total_reward": np.arange(n, dtype=float),
            "final_distance_km": np.full(n, 40.0),
            "max_distance_km": np.full(n, 90.0),
        }
    )


def test_table5_filter_on_a_hand_made_evaluation_csv(tmp_path):
    from hab.evaluation.episodes import write_eval  # here: it imports the agents (torch), the others need not

    # 6 episodes, 2 with forecast score 0: the counted set is the 4 others
    df = eval_frame(6, [0.0, 0.1, 0.5, 0.5, 1.0, 0.2], [0.0, 0.0, 0.4, 0.8, 0.6, 0.2])
    path = tmp_path / "dqn" / "seed0.csv"
    write_eval(df, path)
    t = run_twr50_table({"2023-07": [path]}, tmp_path / "twr50.csv").iloc[0]
    assert t["counted_episodes"] == 4 and t["all_episodes"] == 6
    assert t["counted_twr50_mean"] == pytest.approx(np.mean([0.5, 0.5, 1.0, 0.2]))
    assert t["counted_twr50_sd"] == pytest.approx(np.std([0.5, 0.5, 1.0, 0.2], ddof=1))
    assert t["all_twr50_mean"] == pytest.approx(np.mean([0.0, 0.1, 0.5, 0.5, 1.0, 0.2]))
    assert t["counted_fs_mean"] == pytest.approx(0.5)
    assert t["counted_fs_sd"] == pytest.approx(np.std([0.4, 0.8, 0.6, 0.2], ddof=1))
    assert t["all_fs_mean"] == pytest.approx(2.0 / 6)
    assert t["ci_method"] == "t over episodes"
    half = stats.t.ppf(0.975, 3) * np.std([0.5, 0.5, 1.0, 0.2], ddof=1) / 2
    assert t["counted_twr50_ci_hi"] - t["counted_twr50_mean"] == pytest.approx(half, rel=1e-6)
    back = pd.read_csv(tmp_path / "twr50.csv")
    assert {"counted_twr50_mean", "all_twr50_mean", "counted_episodes"} <= set(back.columns)


def test_counted_column_not_the_score_decides():
    # the threshold is applied at evaluation: a table trusts `counted`
    df = eval_frame(3, [0.2, 0.4, 0.6], [0.1, 0.3, 0.5], counted=[False, True, True])
    t = twr50_table({"2023-01": [df]}).iloc[0]
    assert t["counted_episodes"] == 2
    assert t["counted_twr50_mean"] == pytest.approx(0.5)


def test_seeds_give_a_t_interval_over_seed_means():
    fs = [0.5] * 4
    seeds = [eval_frame(4, [0.2, 0.4, 0.4, 0.2], fs), eval_frame(4, [0.5, 0.5, 0.5, 0.5], fs),
             eval_frame(4, [0.4, 0.4, 0.4, 0.4], fs)]
    t = twr50_table({"2023-04": seeds}).iloc[0]
    means = [0.3, 0.5, 0.4]
    m, lo, hi = t_interval(means)
    assert t["seeds"] == 3 and t["ci_method"] == "t over seed means"
    assert t["counted_twr50_mean"] == pytest.approx(0.4)
    assert (t["counted_twr50_ci_lo"], t["counted_twr50_ci_hi"]) == pytest.approx((lo, hi))
    assert hi - m == pytest.approx(stats.t.ppf(0.975, 2) * np.std(means, ddof=1) / np.sqrt(3))


def test_policies_table_pairs_with_greedy_and_measures_the_gap_closed():
    fs = [0.5, 0.5, 0.0, 0.5]
    frames = {
        ("2023-01", "greedy"): [eval_frame(4, [0.2, 0.4, 0.0, 0.6], fs)],
        ("2023-01", "oracle"): [eval_frame(4, [0.6, 0.8, 0.1, 1.0], fs)],
        ("2023-01", "dqn"): [eval_frame(4, [0.4, 0.6, 0.0, 0.8], fs), eval_frame(4, [0.3, 0.5, 0.9, 0.7], fs)],
    }
    t = policies_table(frames).set_index(["month", "policy"])
    dqn = t.loc[("2023-01", "dqn")]
    # counted episodes 0, 1, 3: greedy 0.4, oracle 0.8, dqn seeds 0.6 and 0.5
    assert dqn["counted_twr50_mean"] == pytest.approx(0.55)
    assert dqn["counted_twr50_minus_greedy"] == pytest.approx(0.15)
    assert dqn["counted_gap_closed"] == pytest.approx(0.15 / 0.4)
    assert t.loc[("2023-01", "greedy"), "counted_twr50_minus_greedy"] == pytest.approx(0.0)
    assert dqn["seeds"] == 2 and dqn["counted_episodes"] == 3 and dqn["all_episodes"] == 4


def test_frames_of_different_episodes_are_refused():
    a = eval_frame(3, [0.1, 0.2, 0.3], [0.5] * 3)
    b = a.copy()
    b["seed"] = [0, 1, 7]
    with pytest.raises(ValueError, match="same episodes"):
        twr50_table({"2023-07": [a, b]})


def test_summary_markdown_has_every_policy_and_the_paired_columns():
    from hab.evaluation.tables import summary_markdown

    fs = [0.5, 0.5, 0.0, 0.5]
    frames = {
        ("2023-01", "greedy"): [eval_frame(4, [0.2, 0.4, 0.0, 0.6], fs)],
        ("2023-01", "oracle"): [eval_frame(4, [0.6, 0.8, 0.1, 1.0], fs)],
        ("2023-01", "dqn"): [eval_frame(4, [0.4, 0.6, 0.0, 0.8], fs), eval_frame(4, [0.3, 0.5, 0.9, 0.7], fs)],
    }
    text = summary_markdown(policies_table(frames), "offline")
    lines = text.strip().splitlines()
    assert lines[2].startswith("| month | episodes (counted / all) | dqn | greedy | oracle | DQN - greedy | gap closed |")
    assert lines[4].startswith("| 2023-01 | 3 / 4 | 0.550 [")
    assert lines[4].endswith("| 38 % |")


def test_the_tuned_dqn_is_paired_with_the_default_seed_against_seed():
    fs = [0.5, 0.5, 0.0, 0.5]
    dqn = [eval_frame(4, [0.4, 0.6, 0.0, 0.8], fs), eval_frame(4, [0.3, 0.5, 0.9, 0.7], fs)]
    tuned = [eval_frame(4, [0.5, 0.7, 0.0, 0.9], fs), eval_frame(4, [0.5, 0.5, 0.0, 0.7], fs)]
    t = policies_table({("2023-01", "dqn"): dqn, ("2023-01", "dqn_tuned"): tuned}).set_index(["month", "policy"])
    row = t.loc[("2023-01", "dqn_tuned")]
    # counted episodes 0, 1, 3: seed 0 gains 0.1 on each, seed 1 gains 0.2 on episode 0 only
    assert row["counted_twr50_minus_dqn"] == pytest.approx((0.1 + 0.2 / 3) / 2)
    assert row["counted_twr50_minus_dqn_ci_lo"] < row["counted_twr50_minus_dqn"] < row["counted_twr50_minus_dqn_ci_hi"]
    assert pd.isna(t.loc[("2023-01", "dqn"), "counted_twr50_minus_dqn"])
    with pytest.raises(ValueError, match="seeds"):
        policies_table({("2023-01", "dqn"): dqn, ("2023-01", "dqn_tuned"): tuned[:1]})
