"""The evaluation tables: Table 5's episode sets, seeds and intervals, paired differences."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from hab.evaluation.stats import t_interval
from hab.evaluation.tables import policies_table, run_twr50_table, twr50_table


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
    # gap closed 0.15 / 0.4; on every episode seed 0 closes exactly half and seed 1 a quarter, so
    # resampling episodes changes nothing and resampling the seeds gives 25, 37.5 or 50 %
    assert lines[4].endswith("| 38 % [25, 50] |")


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


# ---- intervals, sets and every column, by hand ------------------------------------------------

T975 = {1: 12.706204736174707, 2: 4.302652729749464, 3: 3.182446305284263}  # Student's t 97.5 % quantiles


def test_table5_of_two_seeds_every_column_by_hand():
    # seed 0 and seed 1 on 4 episodes; episode 2 has forecast score 0 (not counted)
    fs = [0.2, 0.6, 0.0, 0.4]
    seeds = [eval_frame(4, [0.2, 0.4, 0.9, 0.6], fs), eval_frame(4, [0.4, 0.4, 0.1, 0.4], fs)]
    t = twr50_table({"2023-10": seeds}).iloc[0]
    assert t["month"] == "2023-10" and t["seeds"] == 2 and t["ci_method"] == "t over seed means"
    assert t["counted_episodes"] == 3 and t["all_episodes"] == 4
    # counted: seed means 0.4 and 0.4; all: 0.525 and 0.325
    assert t["counted_twr50_mean"] == pytest.approx(0.4)
    assert (t["counted_twr50_ci_lo"], t["counted_twr50_ci_hi"]) == pytest.approx((0.4, 0.4))
    assert t["all_twr50_mean"] == pytest.approx(0.425)
    assert (t["all_twr50_ci_lo"], t["all_twr50_ci_hi"]) == pytest.approx((0.425 - T975[1] * 0.1, 0.425 + T975[1] * 0.1))
    # SD over episodes: the mean of the seeds' SDs (0.2 and 0 counted)
    assert t["counted_twr50_sd"] == pytest.approx(0.1)
    assert t["all_twr50_sd"] == pytest.approx((np.std([0.2, 0.4, 0.9, 0.6], ddof=1) + np.std([0.4, 0.4, 0.1, 0.4], ddof=1)) / 2)
    assert t["counted_fs_mean"] == pytest.approx(0.4) and t["counted_fs_sd"] == pytest.approx(0.2)
    assert t["all_fs_mean"] == pytest.approx(0.3) and t["all_fs_sd"] == pytest.approx(np.std(fs, ddof=1))


def _three_policies():
    fs = [0.5, 0.5, 0.0, 0.5]
    greedy = eval_frame(4, [0.2, 0.4, 0.0, 0.6], fs)
    oracle = eval_frame(4, [0.6, 0.8, 0.1, 1.0], fs)
    oracle["total_reward"] = [10.0, 20.0, 30.0, 60.0]
    oracle["final_distance_km"] = [5.0, 15.0, 25.0, 1.0]
    dqn = [eval_frame(4, [0.4, 0.6, 0.0, 0.8], fs), eval_frame(4, [0.3, 0.5, 0.9, 0.7], fs)]
    return {("2023-01", "greedy"): [greedy], ("2023-01", "oracle"): [oracle], ("2023-01", "dqn"): dqn}


def test_policies_table_every_column_by_hand():
    t = policies_table(_three_policies()).set_index(["month", "policy"])
    o = t.loc[("2023-01", "oracle")]
    assert o["seeds"] == 1 and o["ci_method"] == "t over episodes"
    # the oracle alone (one frame): counted episodes 0, 1, 3
    assert o["counted_twr50_mean"] == pytest.approx(0.8) and o["counted_twr50_sd"] == pytest.approx(0.2)
    assert (o["counted_twr50_ci_lo"], o["counted_twr50_ci_hi"]) == pytest.approx(
        (0.8 - T975[2] * 0.2 / np.sqrt(3), 0.8 + T975[2] * 0.2 / np.sqrt(3)))
    assert o["counted_twr25_mean"] == pytest.approx(0.4) and o["counted_twr25_sd"] == pytest.approx(0.1)
    assert o["counted_twr75_mean"] == pytest.approx((0.9 + 1.0 + 1.0) / 3)
    assert o["counted_twr75_sd"] == pytest.approx(np.std([0.9, 1.0, 1.0], ddof=1))
    assert o["all_twr50_mean"] == pytest.approx(2.5 / 4) and o["all_twr75_mean"] == pytest.approx((0.9 + 1 + 0.15 + 1) / 4)
    assert o["counted_total_reward_mean"] == pytest.approx(30.0) and o["all_total_reward_mean"] == pytest.approx(30.0)
    assert o["counted_final_distance_km_mean"] == pytest.approx(7.0)
    assert o["all_final_distance_km_mean"] == pytest.approx(11.5)
    # oracle minus greedy, episode by episode (one frame: t over the episodes' differences 0.4, 0.4, 0.4)
    assert o["counted_twr50_minus_greedy"] == pytest.approx(0.4)
    assert (o["counted_twr50_minus_greedy_ci_lo"], o["counted_twr50_minus_greedy_ci_hi"]) == pytest.approx((0.4, 0.4))
    assert o["counted_gap_closed"] == pytest.approx(1.0)
    d = t.loc[("2023-01", "dqn")]
    # two seeds: the paired differences are per seed means (0.2 and 0.1 counted; 0.15 and 0.3 all)
    assert (d["counted_twr50_minus_greedy_ci_lo"], d["counted_twr50_minus_greedy_ci_hi"]) == pytest.approx(
        (0.15 - T975[1] * 0.05, 0.15 + T975[1] * 0.05))
    assert d["all_twr50_minus_greedy"] == pytest.approx(0.225)
    assert d["all_gap_closed"] == pytest.approx((0.525 - 0.3) / (0.625 - 0.3))  # seeds 0.45, 0.6; greedy 0.3; oracle 0.625
    assert d["counted_total_reward_mean"] == pytest.approx(4.0 / 3.0)  # episodes 0, 1, 3 of arange(4)
    assert d["ci_method"] == "t over seed means"


def test_no_gap_closed_without_an_oracle_or_a_gap():
    frames = _three_policies()
    no_oracle = {k: v for k, v in frames.items() if k[1] != "oracle"}
    t = policies_table(no_oracle).set_index(["month", "policy"])
    assert "counted_gap_closed" not in t.columns and "counted_twr50_minus_greedy" in t.columns
    alone = policies_table({("2023-01", "dqn"): frames[("2023-01", "dqn")]})
    assert not any("greedy" in c or "gap" in c for c in alone.columns)
    # an oracle no better than greedy leaves no gap to close: NaN, not a division by zero
    flat = dict(frames)
    flat[("2023-01", "oracle")] = frames[("2023-01", "greedy")]
    t = policies_table(flat).set_index(["month", "policy"])
    assert np.isnan(t.loc[("2023-01", "dqn"), "counted_gap_closed"])
    worse = dict(frames)
    worse[("2023-01", "oracle")] = [eval_frame(4, [0.0, 0.0, 0.0, 0.0], [0.5, 0.5, 0.0, 0.5])]
    assert np.isnan(policies_table(worse).set_index(["month", "policy"]).loc[("2023-01", "dqn"), "counted_gap_closed"])


def test_the_tuned_dqn_of_one_seed_is_paired_episode_by_episode():
    fs = [0.5, 0.5, 0.5]
    t = policies_table({("2023-01", "dqn"): [eval_frame(3, [0.2, 0.4, 0.6], fs)],
                        ("2023-01", "dqn_tuned"): [eval_frame(3, [0.3, 0.4, 0.8], fs)]}).set_index(["month", "policy"])
    row = t.loc[("2023-01", "dqn_tuned")]
    diffs = [0.1, 0.0, 0.2]
    half = T975[2] * np.std(diffs, ddof=1) / np.sqrt(3)
    assert row["counted_twr50_minus_dqn"] == pytest.approx(0.1)
    assert (row["counted_twr50_minus_dqn_ci_lo"], row["counted_twr50_minus_dqn_ci_hi"]) == pytest.approx((0.1 - half, 0.1 + half))


def test_files_of_the_tables_and_the_summary(tmp_path):
    from hab.evaluation.episodes import write_eval
    from hab.evaluation.tables import read_frames, run_policies_table, run_summary

    paths = {}
    for (month, policy), frames in _three_policies().items():
        paths[(month, policy)] = []
        for k, df in enumerate(frames):
            write_eval(df, tmp_path / policy / f"seed{k}.csv")
            paths[(month, policy)].append(tmp_path / policy / f"seed{k}.csv")
    table = run_policies_table(paths, tmp_path / "policies.csv")
    text = (tmp_path / "policies.csv").read_text()
    assert ",0.5500," in text and ",0.3750," in text  # 4 decimals: the DQN's counted mean and gap closed
    back = pd.read_csv(tmp_path / "policies.csv")
    assert back.shape == table.shape and back.month.tolist() == ["2023-01"] * 3
    out = run_summary(tmp_path / "policies.csv", tmp_path / "summary.md", "offline")
    assert (tmp_path / "summary.md").read_text() == out
    assert "; offline data." in out and "| 2023-01 | 3 / 4 | 0.550 [" in out and out.endswith("| 38 % [25, 50] |\n")
    with pytest.raises(ValueError, match="no evaluation file"):
        read_frames({("2023-01", "dqn"): []})


def test_summary_markdown_orders_policies_and_leaves_out_what_was_not_run():
    from hab.evaluation.tables import summary_markdown

    frames = _three_policies()
    frames[("2023-01", "stay")] = [eval_frame(4, [0.1, 0.1, 0.1, 0.1], [0.5, 0.5, 0.0, 0.5])]
    text = summary_markdown(policies_table(frames))
    lines = text.strip().splitlines()
    assert lines[0].endswith("95 % intervals in brackets.")  # no source named
    assert lines[2] == "| month | episodes (counted / all) | dqn | stay | greedy | oracle | DQN - greedy | gap closed |"
    assert lines[3] == "|" + "---|" * 8
    cells = lines[4].strip("| ").split(" | ")
    # the DQN: t over its seed means 0.6, 0.5 (half 12.706 x 0.05); stay's TWR50 is 0.1 on every episode
    assert cells[2:4] == ["0.550 [-0.085, 1.185]", "0.100 [0.100, 0.100]"]
    assert cells[6] == "0.150 [-0.485, 0.785]" and cells[7] == "38 % [25, 50]"
    # without greedy: no paired columns; a single-valued interval (NaN) prints the mean alone
    only = summary_markdown(policies_table({("2023-01", "oracle"): [eval_frame(1, [0.7], [0.5])],
                                            ("2023-01", "stay"): [eval_frame(1, [0.2], [0.5])]}))
    rows = only.strip().splitlines()
    assert rows[2] == "| month | episodes (counted / all) | stay | oracle |"
    assert rows[4] == "| 2023-01 | 1 / 1 | 0.200 | 0.700 |"
    # a gap that cannot be closed prints no share
    flat = _three_policies()
    flat[("2023-01", "oracle")] = flat[("2023-01", "greedy")]
    assert summary_markdown(policies_table(flat)).strip().endswith(" |  |")


def test_the_summary_cell_of_the_gap_closed_from_a_hand_made_table():
    from hab.evaluation.tables import summary_markdown

    def row(policy, gap, lo, hi):
        return {"month": "2023-04", "policy": policy, "counted_episodes": 9, "all_episodes": 12,
                "counted_twr50_mean": 0.5, "counted_twr50_ci_lo": 0.4, "counted_twr50_ci_hi": 0.6,
                "counted_twr50_minus_greedy": 0.1, "counted_twr50_minus_greedy_ci_lo": 0.05,
                "counted_twr50_minus_greedy_ci_hi": 0.15, "counted_gap_closed": gap, "counted_gap_closed_ci_lo": lo,
                "counted_gap_closed_ci_hi": hi}

    table = pd.DataFrame([row("dqn", 0.95, 0.9, 1.0), row("greedy", np.nan, np.nan, np.nan)])
    assert summary_markdown(table).strip().splitlines()[-1] == (
        "| 2023-04 | 9 / 12 | 0.500 [0.400, 0.600] | 0.500 [0.400, 0.600] | 0.100 [0.050, 0.150] | 95 % [90, 100] |")
    # no point estimate (no gap on the mean), whatever the resamples: an empty cell, no bare interval
    table = pd.DataFrame([row("dqn", np.nan, 0.2, 0.7), row("greedy", np.nan, np.nan, np.nan)])
    assert summary_markdown(table).strip().endswith("| 0.100 [0.050, 0.150] |  |")
    table = pd.DataFrame([row("dqn", 0.3, np.nan, 0.7), row("greedy", np.nan, np.nan, np.nan)])
    assert summary_markdown(table).strip().endswith("| 30 % |")


def test_the_other_years_table_puts_the_training_month_and_the_year_first():
    from hab.evaluation.transfer import other_years_table

    fs = [0.5, 0.5, 0.5]
    t = other_years_table({("2023-07", "2022-07", "dqn"): [eval_frame(3, [0.2, 0.4, 0.6], fs)],
                           ("2023-07", "2024-07", "dqn"): [eval_frame(3, [0.1, 0.1, 0.4], fs)]})
    assert list(t.columns[:4]) == ["trained_on", "year", "month", "policy"]
    assert t["year"].tolist() == [2022, 2024] and t["trained_on"].tolist() == ["2023-07"] * 2
    assert t["counted_twr50_mean"].tolist() == pytest.approx([0.4, 0.2])
