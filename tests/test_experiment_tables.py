"""The experiments' tables from hand-made per-episode frames: pairing, episode sets, bins, transfer."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from hab.evaluation.stats import paired_difference, t_interval
from hab.experiments import tables as T


def frame(twr50, fs=None, counted=None, seeds=None) -> pd.DataFrame:
    """A per-episode evaluation frame with the columns the tables read."""
    twr = np.asarray(twr50, dtype=np.float64)
    n = twr.size
    fs = np.linspace(0.05, 0.95, n) if fs is None else np.asarray(fs, dtype=np.float64)
    counted = fs > 0 if counted is None else np.asarray(counted, dtype=bool)
    return pd.DataFrame({"seed": np.arange(n) if seeds is None else seeds, "fs_forecast": fs, "counted": counted,
                         "twr50": twr})


def test_rewards_table_pairs_seed_with_seed_and_stacks_months():
    rng = np.random.default_rng(0)
    base = {m: [frame(rng.uniform(0.3, 0.9, 40)) for _ in range(3)] for m in ("2023-01", "2023-07")}
    shift = np.array([-0.10, -0.12, -0.08])
    google = {m: [df.assign(twr50=df["twr50"] + d) for df, d in zip(fr, shift, strict=True)] for m, fr in base.items()}
    table = T.rewards_table({"piecewise": base, "google": google})
    assert list(table["month"].unique()) == ["2023-01", "2023-07", "all"]
    row = table[(table["month"] == "2023-01") & (table["reward"] == "google")].iloc[0]
    assert row["seeds"] == 3 and row["ci_method"] == "t over seed means"
    mean, lo, hi = t_interval(shift)
    assert row["counted_minus_piecewise"] == pytest.approx(mean)
    assert row["counted_minus_piecewise_ci_lo"] == pytest.approx(lo)
    assert row["counted_minus_piecewise_ci_hi"] == pytest.approx(hi)
    ref = table[(table["month"] == "2023-01") & (table["reward"] == "piecewise")].iloc[0]
    assert ref["counted_minus_piecewise"] == 0.0
    want = np.mean([df["twr50"].mean() for df in base["2023-01"]])
    assert ref["counted_twr50_mean"] == pytest.approx(want)
    everything = table[(table["month"] == "all") & (table["reward"] == "piecewise")].iloc[0]
    assert everything["counted_episodes"] == 80
    stacked = [np.concatenate([base[m][k]["twr50"] for m in base]).mean() for k in range(3)]
    assert everything["counted_twr50_mean"] == pytest.approx(np.mean(stacked))


def test_rewards_table_counted_and_all_episode_sets_differ():
    df = frame([1.0, 0.0, 0.5, 0.5], fs=[0.0, 0.0, 0.5, 0.5])
    table = T.rewards_table({"piecewise": {"2023-01": [df]}, "google": {"2023-01": [df.assign(twr50=0.25)]}})
    g = table[table["reward"] == "google"].iloc[0]
    assert g["counted_episodes"] == 2 and g["all_episodes"] == 4
    assert g["counted_minus_piecewise"] == pytest.approx(-0.25)
    assert g["all_minus_piecewise"] == pytest.approx(np.mean([0.25 - 1.0, 0.25, -0.25, -0.25]))
    assert g["ci_method"] == "t over episodes"


def test_rewards_table_errors_name_the_problem():
    a = frame([0.5, 0.5])
    with pytest.raises(ValueError, match="reference reward 'piecewise'"):
        T.rewards_table({"google": {"2023-01": [a]}})
    with pytest.raises(ValueError, match="google.*2023-07"):
        T.rewards_table({"piecewise": {"2023-07": [a]}, "google": {"2023-01": [a]}})
    with pytest.raises(ValueError, match="same episodes"):
        T.rewards_table({"piecewise": {"2023-01": [a]}, "google": {"2023-01": [frame([0.5, 0.5], seeds=[3, 4])]}})
    with pytest.raises(ValueError, match="seed k with seed k"):
        paired_difference([a, a], [a], "twr50", "counted", pairing="seed")


def test_score_bin_table_shares_of_perfect_twr50_per_bin():
    fs = np.array([0.0, 0.1, 0.2, 0.5, 0.85, 0.9, 1.0, 0.95])
    twr = np.array([1.0, 1.0, 0.0, 0.5, 1.0, 1.0, 0.5, 0.0])
    seed2 = twr.copy()
    seed2[4] = 0.0
    frames = {"synthetic": {"2023-01": [frame(twr, fs), frame(seed2, fs)]}}
    table = T.score_bin_table(frames, [0.0, 0.2, 0.8, 1.0]).set_index("fs_lo")
    # score 0 is in no bin; 0.2 falls in (0, 0.2]
    assert table.loc[0.0, "episodes"] == 2 and table.loc[0.0, "p_twr50_is_1"] == 0.5
    assert table.loc[0.2, "episodes"] == 1 and table.loc[0.2, "twr50_mean"] == 0.5
    top = table.loc[0.8]
    assert top["episodes"] == 4
    assert top["p_twr50_is_1"] == pytest.approx(np.mean([2 / 4, 1 / 4]))
    assert top["twr50_mean"] == pytest.approx(np.mean([2.5 / 4, 1.5 / 4]))
    empty = T.score_bin_table(frames, [0.0, 0.01, 1.0]).set_index("fs_lo")
    assert empty.loc[0.0, "episodes"] == 0 and np.isnan(empty.loc[0.0, "p_twr50_is_1"])


def test_score_bin_table_paired_difference_to_the_reference_model():
    fs = np.array([0.1, 0.9, 0.9, 0.95, 0.85])
    main = frame([1.0, 1.0, 0.5, 0.0, 0.5], fs)
    perfect = frame([1.0, 1.0, 1.0, 1.0, 0.5], fs)
    table = T.score_bin_table({"forecast": {"2023-01": [main]}, "synthetic": {"2023-01": [perfect]}},
                              [0.0, 0.8, 1.0], reference="forecast")
    top = table[(table["model"] == "synthetic") & (table["fs_lo"] == 0.8)].iloc[0]
    diffs = np.array([0.0, 1.0, 1.0, 0.0])  # TWR50 = 1 indicators, perfect minus main, episode by episode
    mean, lo, hi = t_interval(diffs)
    assert top["p_minus_ref"] == pytest.approx(mean) and top["p_minus_ref_ci_lo"] == pytest.approx(lo)
    assert top["p_minus_ref_ci_hi"] == pytest.approx(hi)
    assert top["twr50_minus_ref"] == pytest.approx(np.mean([0.0, 0.5, 1.0, 0.0]))
    ref = table[table["model"] == "forecast"]
    assert (ref["p_minus_ref"].fillna(0.0) == 0.0).all()
    with pytest.raises(ValueError, match="reference model 'main'"):
        T.score_bin_table({"forecast": {"2023-01": [main]}}, [0.0, 1.0], reference="main")


def test_transfer_table_diagonal_is_the_own_evaluation():
    rng = np.random.default_rng(1)
    own = {m: [frame(rng.uniform(0, 1, 30), seeds=np.arange(30) + i) for _ in range(2)]
           for i, m in enumerate(("2023-01", "2023-07"))}
    frames = {
        "2023-01": {"2023-01": own["2023-01"], "2023-07": [df.assign(twr50=df["twr50"] * 0.5) for df in own["2023-07"]]},
        "2023-07": {"2023-01": [df.assign(twr50=0.1) for df in own["2023-01"]], "2023-07": own["2023-07"]},
        "pooled": {m: fr[:1] for m, fr in own.items()},
    }
    table = T.transfer_table(frames).set_index(["train_month", "eval_month"])
    for m, fr in own.items():
        assert table.loc[(m, m), "counted_twr50_mean"] == pytest.approx(np.mean([df["twr50"].mean() for df in fr]))
        assert table.loc[(m, m), "counted_minus_own"] == 0.0
    assert table.loc[("2023-07", "2023-01"), "counted_twr50_mean"] == pytest.approx(0.1)
    assert table.loc[("2023-01", "2023-07"), "counted_minus_own"] == pytest.approx(
        -0.5 * table.loc[("2023-07", "2023-07"), "counted_twr50_mean"])
    assert table.loc[("pooled", "2023-01"), "seeds"] == 1


