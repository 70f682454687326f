"""The real-winds profile's plan: calendar months, training and test years, and its errors before any training."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from hab.core.config import ConfigError, from_dict, load_config, read_yaml
from hab.experiments import real_winds as RW

ROOT = Path(__file__).resolve().parents[1]


def profile(**overlay):
    return load_config(ROOT / "config" / "config.yaml", ROOT / "config" / "tucson.yaml", overrides=overlay)


def test_the_profile_trains_on_2016_to_2018_and_tests_on_2019():
    plan = RW.real_plan(profile())
    assert list(plan) == ["01", "04", "07", "10"]
    assert plan["07"].train == ("2016-07", "2017-07", "2018-07")
    assert plan["07"].test == ("2019-07",)
    assert RW.model_key("07") == "past-07"


def test_other_months_and_years_need_no_code_change():
    plan = RW.real_plan(profile(months=["2017-04", "2018-04", "2019-04"], real_winds={"test_years": [2018]}))
    assert list(plan) == ["04"]
    assert plan["04"].train == ("2017-04", "2019-04") and plan["04"].test == ("2018-04",)


def test_a_test_year_without_months_is_an_error():
    with pytest.raises(ConfigError, match=r"real_winds.test_years: year\(s\) \[2020\] have no month in months"):
        RW.real_plan(profile(real_winds={"test_years": [2020]}))


def test_a_year_asked_for_without_pages_is_an_error():
    months = ["2016-07", "2019-07", "2020-07"]
    with pytest.raises(ConfigError, match=r"no UWyo page for month\(s\) 2020-07.*year\(s\) 2020 have no page at all"):
        RW.real_plan(profile(months=months))


def test_a_calendar_month_with_only_test_years_is_an_error():
    with pytest.raises(ConfigError, match="calendar month 01 .* has no training year"):
        RW.real_plan(profile(months=["2019-01", "2018-07", "2019-07"]))


def test_the_forecast_mode_is_validated():
    with pytest.raises(ConfigError, match="real_winds"):
        profile(real_winds={"forecast": "era5"})
    assert profile(real_winds={"forecast": "synthetic"}).real_winds.forecast == "synthetic"
    assert from_dict(read_yaml(ROOT / "config" / "config.yaml")).real_winds.forecast == "persistence"


def test_validation_episodes_are_spread_over_the_training_years():
    assert RW.validation_split(96, 3) == 32
    assert RW.validation_split(128, 3) == 43
    assert RW.validation_split(2, 3) == 1
    cfg = profile()
    assert dataclasses.asdict(cfg.real_winds) == {"forecast": "persistence", "test_years": (2019,),
                                                  "min_ascent_days": 2}
