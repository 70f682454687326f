"""The forecast planner's advice as an observation feature: in the training env, in flight, and a
model trained with it flies only with it."""

from __future__ import annotations

import numpy as np
import pytest
from test_demonstrations import toy_cfg, toy_env
from test_train import MONTH, toy_results  # noqa: F401 - the fixture

from hab.agents.planner import ForecastPlannerPolicy
from hab.agents.planner_advice import N_ADVICE, AdvisedVecEnv, PlannerAdvice, advised_env
from hab.agents.policies import altitude_actions


def test_the_env_is_advised_only_when_configured(cfg, toy_results):
    c = toy_cfg(cfg)
    data, env = toy_env(c, toy_results)
    assert advised_env(c, env, data.forecast) is env
    _, env2 = toy_env(c.with_("train.planner_advice", True), toy_results)
    assert isinstance(env2, AdvisedVecEnv)


def test_the_advice_is_the_one_hot_of_the_plans_action_and_ends_every_observation(cfg, toy_results):
    c = toy_cfg(cfg, planner_advice=True)
    data, env = toy_env(c, toy_results)
    base = env.venv.observation_space.shape[0]
    assert env.observation_space.shape == (base + N_ADVICE,)
    obs = env.reset()
    assert obs.shape == (8, base + N_ADVICE)
    # the advice at the first decision is the planner's own, searched on the same simulator state
    planner = ForecastPlannerPolicy(data.forecast, c.sim, c.eval.forecast_planner)
    expected = altitude_actions(env.sim.alt, planner.plan(env.sim), planner.cfg.tolerance_m)
    np.testing.assert_array_equal(obs[:, base:].argmax(axis=1), expected)
    assert (obs[:, base:].sum(axis=1) == 1.0).all()
    seen = set()
    for _ in range(24):  # a whole episode: its terminal observation is advised too
        obs, _, done, infos = env.step(obs[:, base:].argmax(axis=1))  # follow the advice
        seen |= set(obs[:, base:].argmax(axis=1).tolist())
        assert obs.shape == (8, base + N_ADVICE)
    assert done.all() and all(i["terminal_observation"].shape == (base + N_ADVICE,) for i in infos)
    assert np.mean([i["twr50"] for i in infos]) > 0.5  # following the advice keeps station in the toy month
    assert len(seen) > 1


def test_the_adviser_searches_every_few_decisions_and_afresh_after_a_reset(cfg, toy_results):
    c = toy_cfg(cfg).with_("eval.forecast_planner.replan_steps", 30)  # every 3 decisions of 10 steps
    data, env = toy_env(c, toy_results)
    env.reset()
    planner = ForecastPlannerPolicy(data.forecast, c.sim, c.eval.forecast_planner)
    calls = []
    real = planner.plan
    planner.plan = lambda sim: calls.append(int(sim.steps.max())) or real(sim)
    adviser = PlannerAdvice(planner, c.sim.control_interval_steps)
    for _ in range(7):
        adviser.advise(env.sim)
    assert adviser.every == 3 and len(calls) == 3
    adviser.reset(env.sim)
    adviser.advise(env.sim)
    assert len(calls) == 4


def test_a_model_trained_with_advice_flies_with_it_and_refuses_plain_observations(cfg, toy_results, tmp_path):
    from hab.agents.train import load_month, train_month
    from hab.evaluation.episodes import evaluate_policy

    c = toy_cfg(cfg, planner_advice=True, total_timesteps=800, checkpoint_every_steps=400, validation_episodes=8)
    out = tmp_path / "dqn.zip"
    train_month(c, MONTH, out, tmp_path / "curve.csv", tmp_path / "ck", results_dir=toy_results, progress=False)
    data = load_month(MONTH, toy_results, c)
    small = c.with_("eval.episodes", 8, "eval.all_episodes", False)
    advised = evaluate_policy("dqn", data, small, model_path=out)
    assert len(advised) >= 8 and advised["twr50"].between(0, 1).all()
    with pytest.raises(ValueError, match="expects observations of size"):
        evaluate_policy("dqn", data, small.with_("train.planner_advice", False), model_path=out)
