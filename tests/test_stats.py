"""The paired statistics: t intervals, episode sets, paired differences, the gap-closed bootstrap,
and the long tables with their one column namer."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from test_tables import eval_frame

from hab.evaluation.stats import (
    cells,
    column_name,
    episode_mask,
    gap_closed,
    gap_closed_interval,
    long_frame,
    paired_difference,
    same_episodes,
    t_interval,
    two_sample_interval,
    widen,
)

T975 = {1: 12.706204736174707, 2: 4.302652729749464, 3: 3.182446305284263}  # Student's t 97.5 % quantiles


def test_t_interval_by_hand():
    m, lo, hi = t_interval([0.2, 0.4])
    assert m == pytest.approx(0.3)
    assert (lo, hi) == pytest.approx((0.3 - T975[1] * 0.1, 0.3 + T975[1] * 0.1))  # sd sqrt(0.02) / sqrt(2) = 0.1
    m, lo, hi = t_interval([1.0, 2.0, 3.0, 4.0], level=0.9)
    half = 2.353363434801823 * np.sqrt(5.0 / 3.0) / 2.0  # t(0.95, 3), sd sqrt(5/3), sqrt(4)
    assert m == 2.5 and (lo, hi) == pytest.approx((2.5 - half, 2.5 + half))
    m, lo, hi = t_interval([0.7])
    assert m == 0.7 and np.isnan(lo) and np.isnan(hi)


def test_an_unknown_episode_set_is_refused():
    df = eval_frame(2, [0.1, 0.2], [0.0, 0.5])
    assert episode_mask(df, "all").tolist() == [True, True] and episode_mask(df, "counted").tolist() == [False, True]
    with pytest.raises(ValueError, match="unknown episode set 'some'"):
        episode_mask(df, "some")


def test_the_gap_closed_interval_is_a_paired_bootstrap_over_episodes_and_seeds():
    rng = np.random.default_rng(5)
    n = 400
    fs = np.full(n, 0.5)
    g = rng.uniform(0.1, 0.5, n)
    o = np.minimum(1.0, g + 0.4)
    # a policy halfway between greedy and the oracle on every episode, two seeds a little apart
    seeds = [eval_frame(n, g + 0.2 + d, fs) for d in (-0.02, 0.02)]
    greedy, oracle = eval_frame(n, g, fs), eval_frame(n, o, fs)
    lo, hi = gap_closed_interval(seeds, greedy, oracle, "counted", np.random.default_rng(0))
    assert lo < 0.5 < hi and hi - lo < 0.3
    # paired episodes: with one seed exactly halfway on each episode, every resample says 1/2
    half = [eval_frame(n, (g + o) / 2, fs)]
    lo1, hi1 = gap_closed_interval(half, greedy, oracle, "counted", np.random.default_rng(0))
    assert lo1 == pytest.approx(0.5) and hi1 == pytest.approx(0.5)
    # the seeds' spread widens it: the same mean, seeds 0.1 apart
    wide = [eval_frame(n, g + 0.2 + d, fs) for d in (-0.1, 0.1)]
    wlo, whi = gap_closed_interval(wide, greedy, oracle, "counted", np.random.default_rng(0))
    assert whi - wlo > hi - lo
    # seeded: the same generator gives the same interval
    assert gap_closed_interval(seeds, greedy, oracle, "counted", np.random.default_rng(0)) == (lo, hi)
    # no gap: no interval
    assert np.isnan(gap_closed_interval(seeds, greedy, greedy, "counted", np.random.default_rng(0))[0])


class _Recording:
    """A generator that records the size of every draw of `integers`."""

    def __init__(self, seed: int) -> None:
        self.rng, self.sizes = np.random.default_rng(seed), []

    def integers(self, low, high, size):  # noqa: ANN001, ANN201
        self.sizes.append((high, size))
        return self.rng.integers(low, high, size=size)


def test_the_gap_closed_bootstrap_draws_n_boot_resamples_and_seeds_only_when_there_are_several():
    fs = [0.5] * 5
    greedy = eval_frame(5, [0.2, 0.4, 0.1, 0.6, 0.3], fs)
    oracle = eval_frame(5, [0.6, 0.8, 0.5, 1.0, 0.9], fs)
    dqn = [eval_frame(5, [0.4, 0.6, 0.3, 0.8, 0.5], fs), eval_frame(5, [0.3, 0.7, 0.2, 0.9, 0.4], fs)]
    one = _Recording(0)
    gap_closed_interval(dqn[:1], greedy, oracle, "all", one, n_boot=2000)
    assert one.sizes == [(5, (250, 5))] * 8  # 2000 resamples of the 5 episodes, no seed to draw
    two = _Recording(0)
    gap_closed_interval(dqn, greedy, oracle, "all", two, n_boot=600)
    assert two.sizes == [(5, (250, 5)), (2, (250, 2))] * 2 + [(5, (100, 5)), (2, (100, 2))]


def test_same_episodes_names_what_it_compares():
    a = eval_frame(3, [0.1, 0.2, 0.3], [0.5] * 3)
    same_episodes([a, a.copy()], "x")
    b = a.assign(seed=[0, 1, 7])
    with pytest.raises(ValueError, match="2023-07 dqn: the evaluation frames do not hold the same episodes"):
        same_episodes([a, b], "2023-07 dqn")


def test_paired_difference_against_a_baseline_and_seed_against_seed():
    fs = [0.5, 0.5, 0.0, 0.5]
    base = eval_frame(4, [0.2, 0.4, 0.0, 0.6], fs)
    seeds = [eval_frame(4, [0.4, 0.6, 0.0, 0.8], fs), eval_frame(4, [0.3, 0.5, 0.9, 0.7], fs)]
    # every seed against the one baseline frame: per-seed means 0.2 and 0.1 on the counted episodes
    d = paired_difference(seeds, [base], "twr50", "counted", pairing="episode")
    assert (d["mean"], d["ci_lo"], d["ci_hi"]) == pytest.approx(t_interval([0.2, 0.1]))
    # one seed: t over the episodes' differences
    d = paired_difference(seeds[:1], [base], "twr50", "all", pairing="episode")
    assert (d["mean"], d["ci_lo"], d["ci_hi"]) == pytest.approx(t_interval([0.2, 0.2, 0.0, 0.2]))
    # seed k against seed k of another learned policy
    other = [s.assign(twr50=s["twr50"] - k * 0.1) for k, s in enumerate(seeds)]
    d = paired_difference(seeds, other, "twr50", "counted", pairing="seed")
    assert (d["mean"], d["ci_lo"], d["ci_hi"]) == pytest.approx(t_interval([0.0, 0.1]))
    # a boolean mask in place of an episode set
    d = paired_difference(seeds[:1], [base], "twr50", np.array([True, False, False, False]), pairing="episode")
    assert d["mean"] == pytest.approx(0.2) and math.isnan(d["ci_lo"])
    with pytest.raises(ValueError, match="2 seeds against 1 .*seed k with seed k"):
        paired_difference(seeds, [base], "twr50", "counted", pairing="seed")
    with pytest.raises(ValueError, match="a baseline has one"):
        paired_difference(seeds, seeds, "twr50", "counted", pairing="episode")
    with pytest.raises(ValueError, match="unknown pairing"):
        paired_difference(seeds, seeds, "twr50", "counted", pairing="month")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="same episodes"):
        paired_difference(seeds[:1], [base.assign(seed=[4, 5, 6, 7])], "twr50", "all", pairing="episode")


def test_two_sample_interval_pools_the_seed_sd():
    d = np.array([0.40, 0.42, 0.44])
    # one toggled seed against three default seeds: the default's seed SD, t with 2 df, sqrt(1/3 + 1)
    eff, lo, hi = two_sample_interval(d, np.array([0.47]))
    half = T975[2] * d.std(ddof=1) * math.sqrt(1 / 3 + 1)
    assert eff == pytest.approx(0.05) and (lo, hi) == pytest.approx((0.05 - half, 0.05 + half))
    assert all(math.isnan(x) for x in two_sample_interval(np.array([0.4]), np.array([0.5]))[1:])


def test_gap_closed_needs_a_positive_gap():
    assert gap_closed(0.6, 0.4, 0.8) == pytest.approx(0.5)
    assert math.isnan(gap_closed(0.6, 0.4, 0.4)) and math.isnan(gap_closed(0.6, 0.5, 0.4))


def test_column_names_of_the_long_rows():
    assert column_name("counted", "twr50", "mean") == "counted_twr50_mean"
    assert column_name("all", "episodes") == "all_episodes"
    assert column_name("counted", "twr50_minus_greedy", "ci_lo") == "counted_twr50_minus_greedy_ci_lo"
    assert column_name("", "seeds") == "seeds"
    assert column_name("", "effect", "lo", "2023-01") == "effect_lo_2023-01"


def test_widen_keeps_the_order_of_first_appearance_and_the_value_types():
    rows = [*cells({"month": "b", "policy": "p"}, "", "seeds", value=2),
            *cells({"month": "b", "policy": "p"}, "counted", "twr50", mean=0.5, ci_lo=0.4),
            *cells({"month": "a", "policy": "p"}, "", "seeds", value=1),
            *cells({"month": "a", "policy": "p"}, "all", "gap_closed", value=0.25),
            *cells({"month": "b", "policy": "p"}, "", "ci_method", value="t over seed means")]
    long = long_frame(rows, ["month", "policy"])
    assert list(long.columns) == ["month", "policy", "set", "metric", "statistic", "value"]
    wide = widen(long, ["month", "policy"])
    # the first row's columns, then those a later row brings
    assert list(wide.columns) == ["month", "policy", "seeds", "counted_twr50_mean", "counted_twr50_ci_lo",
                                  "ci_method", "all_gap_closed"]
    assert wide["month"].tolist() == ["b", "a"] and wide["seeds"].dtype.kind == "i"
    assert math.isnan(wide.loc[1, "counted_twr50_mean"]) and wide.loc[0, "ci_method"] == "t over seed means"
    # counts stay integers even when no text makes the long values a mixed column
    only_numbers = long_frame(cells({"k": 1}, "", "episodes", value=3) + cells({"k": 1}, "", "p", value=0.5), ["k"])
    assert widen(only_numbers, ["k"])["episodes"].dtype.kind == "i"
    by_month = long_frame(cells({"e": "x", "month": "2023-01"}, "", "effect", lo=0.1), ["e", "month"])
    assert list(widen(by_month, ["e"], suffix="month").columns) == ["e", "effect_lo_2023-01"]
