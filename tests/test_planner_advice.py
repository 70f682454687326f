"""The forecast planner's advice as an observation feature: in the training env, in flight, and a
model trained with it flies only with it."""

from __future__ import annotations

import numpy as np
import pytest
from test_demonstrations import toy_cfg, toy_env
from test_train import MONTH, toy_results  # noqa: F401 - the fixture

from hab.agents.planner import DecidingPlannerPolicy, ForecastPlannerPolicy, PlannerDecisions, decision_interval
from hab.agents.planner_advice import N_ADVICE, AdvisedVecEnv, advised_env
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


def test_the_planner_decides_with_the_dqn_searching_every_few_decisions_and_afresh_after_a_reset(cfg, toy_results):
    c = toy_cfg(cfg).with_("eval.forecast_planner.replan_steps", 30)  # every 3 decisions of 10 steps
    data, env = toy_env(c, toy_results)
    env.reset()
    planner = ForecastPlannerPolicy(data.forecast, c.sim, c.eval.forecast_planner)
    calls = []
    real = planner.plan
    planner.plan = lambda sim: calls.append(int(sim.steps.max())) or real(sim)
    decisions = PlannerDecisions(planner, c.sim.control_interval_steps)
    for _ in range(7):
        decisions.actions(env.sim)
    assert decisions.every == 3 == decision_interval(30, 10) and len(calls) == 3
    decisions.reset(env.sim)
    decisions.actions(env.sim)
    assert len(calls) == 4


def test_the_deciding_planner_holds_its_action_between_decisions_and_flies_as_held(cfg, toy_results):
    """Flown one step at a time (`act`) or a decision at a time (`decide`, held in the simulator):
    the same flights; and the policy the tables fly is this one unless `every_step`."""
    from hab.agents.rollout import run_batch
    from hab.evaluation.episodes import evaluation_set, make_policy_factory
    from hab.sim import BatchSimulator

    c = toy_cfg(cfg).with_("eval.episodes", 8, "eval.all_episodes", False)
    data, _ = toy_env(c, toy_results)
    episodes = evaluation_set(MONTH, c, data).episodes
    factory = make_policy_factory("forecast_planner", MONTH, c, data.synthetic, data.forecast)
    policy = factory(0)
    assert isinstance(policy, DecidingPlannerPolicy) and policy.interval_steps == 10
    sim = lambda: BatchSimulator(data.synthetic, data.forecast, c.sim, len(episodes), np.random.default_rng(4))  # noqa: E731
    held, _ = run_batch(policy, sim(), episodes)
    stepper = factory(0)
    acted = []
    real_act = stepper.act
    stepper.act = lambda obs, s: acted.append(real_act(obs, s)) or acted[-1]
    stepped, _ = run_batch(stepper, sim(), episodes, record=True)  # recording flies step by step
    np.testing.assert_array_equal(held["twr50"], stepped["twr50"])
    changes = np.flatnonzero((np.diff(np.stack(acted), axis=0) != 0).any(axis=1)) + 1
    assert changes.size and (changes % 10 == 0).all(), changes  # actions change only at decisions
    every = make_policy_factory("forecast_planner", MONTH, c.with_("eval.forecast_planner.every_step", True),
                                data.synthetic, data.forecast)(0)
    assert isinstance(every, ForecastPlannerPolicy)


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
