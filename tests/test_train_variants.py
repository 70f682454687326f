"""The design comparisons (the variant runner, tuning) score on validation episodes, never on the
test stream of the Table 5 episodes."""

from __future__ import annotations

import importlib
import pkgutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from test_train import MONTH, short_sim, tiny, write_toy_cubes
from test_tune import small_tune_cfg

import hab
import hab.core.rng as rng
from hab.core.rng import TEST_STREAM, VALIDATION_STREAM


@pytest.fixture(scope="module")
def toy_results(tmp_path_factory) -> Path:
    results = tmp_path_factory.mktemp("results")
    write_toy_cubes(results)
    return results


@pytest.fixture
def streams(monkeypatch) -> list[tuple]:
    """The key paths of every seeded generator that any hab module draws from during the test."""
    seen: list[tuple] = []
    original = rng.generator

    def recording(seed, *keys):
        seen.append(tuple(keys))
        return original(seed, *keys)

    for info in pkgutil.walk_packages(hab.__path__, "hab."):
        module = importlib.import_module(info.name)
        if getattr(module, "generator", None) is original:
            monkeypatch.setattr(module, "generator", recording)
    return seen


def small_variant_cfg(cfg):
    from test_oracle import small_cfg

    c = small_cfg(short_sim(tiny(cfg, total_timesteps=800, checkpoint_every_steps=400, pool_candidates=200,
                                 validation_episodes=16), steps=120), steps=120)
    return c.with_("eval.episodes", 16, "eval.batch_size", 16)


def test_the_variant_runner_flies_validation_episodes_only(cfg, toy_results, streams):
    import benchmarks.train_variants as tv
    from hab.evaluation.episodes import MonthData, evaluation_set

    c = small_variant_cfg(cfg)
    table = tv.run_variants(c, {"base": {}, "faster": {"train": {"dqn": {"learning_rate": 0.003}}}}, [MONTH], 1,
                            toy_results)
    assert table["variant"].tolist() == ["base", "faster"] and (table["episodes"] == "validation").all()
    assert np.isfinite(table[["dqn", "greedy", "oracle", "minus_greedy", "forecast_planner", "minus_forecast_planner",
                              "ensemble", "ensemble_minus_forecast_planner"]].to_numpy()).all()
    # one seed: its ensemble is the model itself
    np.testing.assert_allclose(table["ensemble"], table["dqn"])
    used = {k[0] for k in streams}
    assert TEST_STREAM not in used, sorted(used)
    assert VALIDATION_STREAM in used
    # the validation episodes are not the test episodes (other starts), drawn the same way
    flown = pd.read_csv(toy_results / "experiments" / "train_variants" / "base" / "validation" / MONTH / "seed0.csv")
    data = MonthData.load(MONTH, *[toy_results / "winds" / k / f"{MONTH}.zarr" for k in ("synthetic", "forecast")])
    test = evaluation_set(MONTH, c, data)
    assert int(flown["counted"].sum()) == c.eval.episodes == int(test.counted.sum())
    assert not np.isin(flown["lat"].to_numpy(), test.episodes.target_lat).any()
    # both variants share the baselines' flights (their sim, eval and winds are equal)
    assert len(list((toy_results / "experiments" / "train_variants" / "baselines").iterdir())) == 1


def test_tuning_flies_no_test_episode(cfg, toy_results, tmp_path, streams):
    from hab.agents.tune import tune_month

    tune_month(small_tune_cfg(cfg), MONTH, f"sqlite:///{tmp_path / 'optuna.db'}", "toy", n_trials=1,
               results_dir=toy_results)
    assert streams and TEST_STREAM not in {k[0] for k in streams}
