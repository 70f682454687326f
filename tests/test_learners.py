"""The learners' leaner update and replay sampling compute what stable-baselines3's own do."""

from __future__ import annotations

import copy
import dataclasses

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3 import DQN
from stable_baselines3.common.buffers import ReplayBuffer
from test_callbacks import LayerVecEnv

from hab.agents.learners import (
    FlatReplayBuffer,
    HabDQN,
    dqn_kwargs,
    load_q_network,
    new_model,
    plain_layers,
    q_values,
)
from hab.agents.optim import _direct_adam


def filled(cls: type, n_envs: int = 4, rows: int = 50) -> ReplayBuffer:
    """A buffer of `cls` with `rows` seeded vec steps, some episodes ended and some timed out."""
    rng = np.random.default_rng(0)
    buf = cls(400, spaces.Box(-1.0, 1.0, (5,), np.float32), spaces.Discrete(3), device="cpu", n_envs=n_envs)
    for _ in range(rows):
        obs = rng.normal(size=(n_envs, 5)).astype(np.float32)
        done = rng.random(n_envs) < 0.3
        infos = [{"TimeLimit.truncated": bool(d and rng.random() < 0.5)} for d in done]
        buf.add(obs, obs + 1.0, rng.integers(0, 3, (n_envs, 1)), rng.normal(size=n_envs).astype(np.float32), done,
                infos)
    return buf


def test_flat_sampling_draws_the_same_transitions_as_sb3():
    ours, sb3 = filled(FlatReplayBuffer), filled(ReplayBuffer)
    np.random.seed(7)
    a = ours.sample(64)
    np.random.seed(7)
    b = sb3.sample(64)
    for name in ("observations", "actions", "next_observations", "dones", "rewards"):
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype and x.shape == y.shape, name
        torch.testing.assert_close(x, y, rtol=0, atol=0, msg=name)
    assert float(b.dones.sum()) > 0  # ended episodes are in the batch, and timeouts are not dones
    assert float(b.dones.sum()) < float(torch.as_tensor(sb3.dones).sum())


def small_model(cfg, kernel: bool = False, **dqn: object) -> HabDQN:
    """A small HabDQN with SB3's default Adam (and `dqn` over the config's train.dqn), after 400 env
    steps; its gradient step on torch's kernels unless `kernel` (`hab.agents.update_kernel`)."""
    dqn = {**cfg.train.dqn, "learning_starts": 50, "net_arch": [32, 32], "batch_size": 32,
           "policy_kwargs": {"optimizer_kwargs": {}}, **dqn}
    kwargs = dqn_kwargs(dataclasses.replace(cfg, train=dataclasses.replace(cfg.train, dqn=dqn)))
    model = HabDQN("MlpPolicy", LayerVecEnv(n_envs=4, length=20, seed=0), seed=3, device="cpu", **kwargs)
    model.use_kernel = kernel
    model.learn(400)
    return model


def assert_lean_update_is_sb3s(model: HabDQN, gradient_steps: int) -> None:
    """HabDQN.train and SB3's DQN.train, from the same weights, buffer and random draws, end at the
    same weights, and the lean update moved them."""
    twin = copy.deepcopy(model)
    before = [p.detach().clone() for p in model.policy.parameters()]
    np.random.seed(11)
    model.train(gradient_steps=gradient_steps, batch_size=32)
    np.random.seed(11)
    DQN.train(twin, gradient_steps=gradient_steps, batch_size=32)
    for p, q in zip(model.policy.q_net.parameters(), twin.policy.q_net.parameters(), strict=True):
        torch.testing.assert_close(p, q, rtol=1e-6, atol=1e-7)
    assert any(not torch.equal(p, p0) for p, p0 in zip(model.policy.parameters(), before, strict=True))
    assert model._n_updates == twin._n_updates


def test_the_lean_update_is_sb3s_update(cfg):
    assert_lean_update_is_sb3s(small_model(cfg, replay_buffer_class=ReplayBuffer), gradient_steps=3)


def test_the_lean_update_with_fused_adam_is_sb3s_update_exactly(cfg):
    model = small_model(cfg, policy_kwargs={"optimizer_kwargs": {"fused": True}})
    assert _direct_adam(model.policy.optimizer)  # learn() took steps: the fused kernel is called directly
    twin = copy.deepcopy(model)
    np.random.seed(11)
    model.train(gradient_steps=3, batch_size=32)
    np.random.seed(11)
    DQN.train(twin, gradient_steps=3, batch_size=32)
    for p, q in zip(model.policy.parameters(), twin.policy.parameters(), strict=True):
        torch.testing.assert_close(p, q, rtol=0, atol=0)


def test_load_q_network_is_the_saved_models_network(cfg, tmp_path):
    model = small_model(cfg)
    model.save(tmp_path / "dqn.zip")
    net = load_q_network(tmp_path / "dqn.zip")
    assert net is not None and net.observation_space == model.observation_space and net.action_space.n == 3
    obs = torch.randn(50, model.observation_space.shape[0])
    with torch.no_grad():
        torch.testing.assert_close(q_values(net.q_net, obs), model.q_net(obs), rtol=0, atol=0)
    # a model saved with SB3's defaults (no policy_kwargs) gets them back: a [64, 64] ReLU MLP
    default = DQN("MlpPolicy", LayerVecEnv(n_envs=1, length=5, seed=0), seed=0)
    default.save(tmp_path / "default.zip")
    net = load_q_network(tmp_path / "default.zip")
    assert net is not None and [m.out_features for m in net.q_net.q_net if isinstance(m, torch.nn.Linear)] == [64, 64, 3]
    obs = torch.randn(50, default.observation_space.shape[0])
    with torch.no_grad():
        torch.testing.assert_close(q_values(net.q_net, obs), default.q_net(obs), rtol=0, atol=0)
    # any other policy than SB3's default MLP (here a features extractor's kwargs) is not rebuilt
    odd = DQN("MlpPolicy", LayerVecEnv(n_envs=1, length=5, seed=0), seed=0,
              policy_kwargs={"features_extractor_kwargs": {}, "net_arch": [8]})
    odd.save(tmp_path / "odd.zip")
    assert load_q_network(tmp_path / "odd.zip") is None


def test_the_default_learner_uses_the_lean_parts(cfg):
    kwargs = dqn_kwargs(cfg)
    assert kwargs["replay_buffer_class"] is FlatReplayBuffer
    assert kwargs["policy_kwargs"]["optimizer_kwargs"] == {"fused": True}


def test_n_step_returns_get_sb3s_n_step_buffer_and_the_lean_update_bootstraps_with_its_discounts(cfg):
    from stable_baselines3.common.buffers import NStepReplayBuffer

    n_step = {**cfg.train.dqn, "n_steps": 3}
    assert "replay_buffer_class" not in dqn_kwargs(dataclasses.replace(cfg, train=dataclasses.replace(cfg.train,
                                                                                                     dqn=n_step)))
    model = small_model(cfg, n_steps=3)
    assert isinstance(model.replay_buffer, NStepReplayBuffer) and model.replay_buffer.n_steps == 3
    np.random.seed(5)
    batch = model.replay_buffer.sample(64)
    gamma = model.gamma
    # three steps ahead unless the episode ended sooner: gamma^3, gamma^2 or gamma
    d = batch.discounts.numpy().ravel().astype(np.float64)
    assert np.isclose(d[:, None], gamma ** np.arange(1, 4)[None, :], rtol=1e-6).any(axis=1).all(), d
    assert float(batch.discounts.min()) < gamma  # most bootstrap three steps ahead
    assert_lean_update_is_sb3s(model, gradient_steps=2)


def test_q_values_are_the_modules_numbers_and_other_networks_run_through_their_modules(cfg):
    model = small_model(cfg)
    obs = torch.randn(17, model.observation_space.shape[0])
    layers = plain_layers(model.q_net)
    assert layers is not None and [relu for _, relu in layers] == [True, True, False]
    assert plain_layers(model.q_net) is layers  # worked out once per network
    with torch.no_grad():
        torch.testing.assert_close(q_values(model.q_net, obs), model.q_net(obs), rtol=0, atol=0)
    tanh = small_model(cfg, policy_kwargs={"optimizer_kwargs": {}, "activation_fn": torch.nn.Tanh})
    assert plain_layers(tanh.q_net) is None
    with torch.no_grad():
        torch.testing.assert_close(q_values(tanh.q_net, obs), tanh.q_net(obs), rtol=0, atol=0)


def test_a_model_without_tensorboard_writes_no_log_folder(cfg, tmp_path, monkeypatch):
    import tempfile

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))  # where SB3 would make its SB3-<time> folder
    model = new_model(cfg, LayerVecEnv(n_envs=2, length=5, seed=0), seed=0, tb_dir=None)
    model.learn(20)
    assert list(tmp_path.iterdir()) == []
    assert model.logger.dir is None
