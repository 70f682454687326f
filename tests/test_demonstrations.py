"""The forecast planner as a teacher: its flights in the replay buffer, before RL, once per run."""

from __future__ import annotations

import numpy as np
import pytest
from test_planner import planner_cfg
from test_train import MONTH, Kill, short_sim, tiny, toy_results  # noqa: F401 - the fixture

from hab.agents.demonstrations import fill_with_demonstrations, planner_teacher
from hab.agents.learners import new_model
from hab.agents.planner import ForecastPlannerPolicy, decision_interval
from hab.agents.pool import build_pool
from hab.agents.studies import MODEL_KEYS, model_keys
from hab.agents.train import load_month, month_env_factory, train_month


def toy_cfg(cfg, **train):
    """The toy month's tiny training, 4-hour episodes of 24 decisions, a small forecast planner."""
    c = short_sim(planner_cfg(tiny(cfg, n_envs=8, pool_candidates=200, **train)), steps=240)
    return c.with_("sim.control_interval_steps", 10)


def toy_env(cfg, results, seed=1):
    data = load_month(MONTH, results, cfg)
    winds = (data.synthetic, data.forecast)
    pool = build_pool(cfg, MONTH, winds, data.forecast_ds)
    return data, month_env_factory(cfg, MONTH, winds, pool.above(cfg.train.score_threshold), results)(seed)


def test_the_teacher_replans_at_its_own_interval_in_decisions():
    assert decision_interval(15, 10) == 2
    assert decision_interval(30, 10) == 3
    assert decision_interval(5, 10) == 1


def test_demonstrations_are_the_planners_flights_written_as_sb3_writes_transitions(cfg, toy_results):
    c = toy_cfg(cfg)
    data, env = toy_env(c, toy_results)
    model = new_model(c, env, 3, None)
    planner = ForecastPlannerPolicy(data.forecast, c.sim, c.eval.forecast_planner)
    d = fill_with_demonstrations(model.replay_buffer, env, planner, 8 * 48)  # 48 vec steps: 2 episodes of 24 decisions
    buf = model.replay_buffer
    assert d.transitions == 8 * 48 and buf.pos == 48 and d.episodes == 16
    assert set(np.unique(buf.actions[:48])) <= {0, 1, 2} and np.unique(buf.actions[:48]).size > 1
    # each episode's last transition is terminal, with the episode's last observation as its next one
    assert buf.dones[:48].sum(axis=0).tolist() == [2] * 8 and buf.dones[[23, 47]].all()
    assert not np.array_equal(buf.next_observations[23], buf.observations[24])  # not the next episode's first
    np.testing.assert_array_equal(buf.next_observations[:23], buf.observations[1:24])
    # the teacher keeps station in the toy month (it comes back on the westward layer): better than staying
    _, env2 = toy_env(c, toy_results)
    stay_twr = []
    env2.reset()
    for _ in range(24):
        _, _, done, infos = env2.step(np.ones(8, dtype=np.int64))
        stay_twr += [i["twr50"] for i, dn in zip(infos, done) if dn]
    assert d.mean_twr50 > np.mean(stay_twr) + 0.1, (d.mean_twr50, np.mean(stay_twr))
    # the same seed, the same demonstrations
    _, env3 = toy_env(c, toy_results)
    again = new_model(c, env3, 3, None)
    fill_with_demonstrations(again.replay_buffer, env3, ForecastPlannerPolicy(data.forecast, c.sim, c.eval.forecast_planner),
                             8 * 48)
    np.testing.assert_array_equal(again.replay_buffer.actions[:48], buf.actions[:48])


def test_no_teacher_by_default_and_its_planner_settings_become_model_keys(cfg):
    assert cfg.train.teacher_decisions == 0 and planner_teacher(cfg, None) is None
    assert "eval.forecast_planner" not in model_keys(cfg) and model_keys(cfg) == MODEL_KEYS
    taught = cfg.with_("train.teacher_decisions", 1000)
    assert model_keys(taught)[-1] == "eval.forecast_planner"
    assert model_keys(cfg.with_("train.planner_advice", True))[-1] == "eval.forecast_planner"


def test_a_new_learner_is_taught_once_and_a_resumed_one_not_again(cfg, toy_results, tmp_path, monkeypatch):
    import hab.agents.demonstrations as demos

    c = toy_cfg(cfg, teacher_decisions=64, total_timesteps=2000, checkpoint_every_steps=800, select_best=False)
    calls = []
    real = demos.fill_with_demonstrations
    monkeypatch.setattr(demos, "fill_with_demonstrations", lambda *a, **k: calls.append(a[3]) or real(*a, **k))
    args = (c, MONTH, tmp_path / "dqn.zip", tmp_path / "curve.csv", tmp_path / "ck")
    with pytest.raises(KeyboardInterrupt):
        train_month(*args, results_dir=toy_results, progress=False, callbacks=[Kill(1200)])
    assert calls == [64]
    train_month(*args, results_dir=toy_results, progress=False)
    assert calls == [64] and (tmp_path / "dqn.zip").is_file()
