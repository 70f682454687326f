"""Column statistics of binned ascents (hab.score.climatology), on hand-made columns."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from hab.core.config import load_config
from hab.score import climatology as cl


@pytest.fixture(scope="module")
def cfg():
    return load_config()


def _columns(cfg, u_profile, v_profile, n=4):
    levels = cl.lattice_m(cfg)
    u = np.tile(u_profile(levels), (n, 1))
    v = np.tile(v_profile(levels), (n, 1))
    return u, v, levels


def test_a_reversal_in_the_flight_layer_scores_and_a_steady_column_does_not(cfg) -> None:
    u, v, levels = _columns(cfg, lambda z: np.where(z < 20000, 5.0, -5.0), lambda z: 0 * z)
    s = cl.column_statistics(u, v, levels, cfg)
    assert s["score_zero"] == (0.0, 4)
    assert s["opposing_18_22km"] == (1.0, 4)
    assert s["opposing_22_26km"][0] == 0.0 and s["opposing_26_30km"][0] == 0.0
    u, v, levels = _columns(cfg, lambda z: 0 * z + 7.0, lambda z: 0 * z)
    s = cl.column_statistics(u, v, levels, cfg)
    assert s["score_zero"] == (1.0, 4) and np.isnan(s["score_mean_positive"][0])
    assert s["speed_p50_24km"][0] == pytest.approx(7.0) and s["calm"][0] == 0.0


def test_calm_and_speed_percentiles(cfg) -> None:
    levels = cl.lattice_m(cfg)
    u = np.vstack([np.full(levels.size, s) for s in (1.0, 3.0, 5.0, 7.0, 9.0)])
    v = np.zeros_like(u)
    s = cl.column_statistics(u, v, levels, cfg)
    assert s["calm"] == (0.2, 5)
    assert s["speed_p10_20km"][0] == pytest.approx(np.percentile([1, 3, 5, 7, 9], 10))
    assert s["speed_p90_28km"] == (pytest.approx(np.percentile([1, 3, 5, 7, 9], 90)), 5)


def test_a_column_that_covers_too_little_of_a_band_does_not_count(cfg) -> None:
    u, v, levels = _columns(cfg, lambda z: np.where(z < 20000, 5.0, -5.0), lambda z: 0 * z, n=2)
    u[0, levels > 24000] = np.nan  # an early burst: the top of the flight layer and the bands above missing
    v[0, levels > 24000] = np.nan
    s = cl.column_statistics(u, v, levels, cfg)
    assert s["opposing_26_30km"][1] == 1 and s["score_zero"][1] == 2
    s = cl.column_statistics(u[:0], v[:0], levels, cfg)
    assert all(np.isnan(x) and n == 0 for x, n in s.values())


def test_compare_with_real_spans_the_years_and_flags_outside(cfg) -> None:
    real = pd.DataFrame({"station": "TUS", "year": [2016, 2017, 2018], "month": 1, "statistic": "calm",
                         "value": [0.5, 0.7, 0.6], "n": 60})
    offline = pd.DataFrame({"station": ["TUS"], "month": [1], "statistic": ["calm"], "value": [0.8], "n": [180]})
    out = cl.compare_with_real(real, offline)
    row = out.iloc[0]
    assert (row.real_min, row.real_median, row.real_max, row.real_years) == (0.5, 0.6, 0.7, 3)
    assert not row.inside
    offline["value"] = 0.65
    assert cl.compare_with_real(real, offline).iloc[0].inside
