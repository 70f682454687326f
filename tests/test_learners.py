"""The learners: replay sampling draws SB3's very transitions, `train.update: torch` is SB3's own
update exactly, action selection is batched, and the saved zip is the plain algorithm's."""

from __future__ import annotations

import copy
import dataclasses

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3 import DQN
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.save_util import load_from_zip_file
from test_callbacks import LayerVecEnv

from hab.agents.learners import (
    FlatReplayBuffer,
    HabDQN,
    dqn_kwargs,
    load_q_network,
    new_model,
)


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
    for full in (False, True):  # part of the ring, then all of it (SB3 draws below buffer_size)
        if full:
            ours.full = sb3.full = True
        np.random.seed(7)
        a = ours.sample(64)
        after_ours = np.random.randint(0, 2**31)
        np.random.seed(7)
        b = sb3.sample(64)
        assert np.random.randint(0, 2**31) == after_ours  # the same draws, no more, no fewer
        for name in ("observations", "actions", "next_observations", "dones", "rewards"):
            x, y = getattr(a, name), getattr(b, name)
            assert x.dtype == y.dtype and x.shape == y.shape, name
            torch.testing.assert_close(x, y, rtol=0, atol=0, msg=name)
    assert float(b.dones.sum()) > 0  # ended episodes are in the batch, and timeouts are not dones
    assert float(b.dones.sum()) < float(torch.as_tensor(sb3.dones).sum())


def small_model(cfg, kernel: bool = False, **dqn: object) -> HabDQN:
    """A small HabDQN with SB3's default Adam (and `dqn` over the config's train.dqn), after 400 env
    steps; its gradient step SB3's unless `kernel` (`hab.agents.update_kernel`)."""
    dqn = {**cfg.train.dqn, "learning_starts": 50, "net_arch": [32, 32], "batch_size": 32,
           "policy_kwargs": {"optimizer_kwargs": {}}, **dqn}
    kwargs = dqn_kwargs(dataclasses.replace(cfg, train=dataclasses.replace(cfg.train, dqn=dqn)))
    model = HabDQN("MlpPolicy", LayerVecEnv(n_envs=4, length=20, seed=0), seed=3, device="cpu", **kwargs)
    model.use_kernel = kernel
    model.learn(400)
    return model


def assert_train_is_sb3s(model: HabDQN, gradient_steps: int) -> None:
    """`model.train` and SB3's `DQN.train`, from the same weights, buffer and random draws, end at
    the same weights exactly (so the same update), and it moved them."""
    twin = copy.deepcopy(model)
    before = [p.detach().clone() for p in model.policy.parameters()]
    np.random.seed(11)
    model.train(gradient_steps=gradient_steps, batch_size=32)
    np.random.seed(11)
    DQN.train(twin, gradient_steps=gradient_steps, batch_size=32)
    for p, q in zip(model.policy.parameters(), twin.policy.parameters(), strict=True):
        torch.testing.assert_close(p, q, rtol=0, atol=0)
    assert any(not torch.equal(p, p0) for p, p0 in zip(model.policy.parameters(), before, strict=True))
    assert model.logger.name_to_value["train/loss"] == twin.logger.name_to_value["train/loss"]


def test_the_torch_update_is_sb3s_update_on_sb3s_and_on_the_flat_buffer(cfg):
    assert_train_is_sb3s(small_model(cfg, replay_buffer_class=ReplayBuffer), gradient_steps=3)
    model = small_model(cfg, policy_kwargs={"optimizer_kwargs": {"fused": True}})
    assert isinstance(model.replay_buffer, FlatReplayBuffer)
    assert_train_is_sb3s(model, gradient_steps=3)


def test_load_q_network_is_the_saved_models_network(cfg, tmp_path):
    model = small_model(cfg)
    model.save(tmp_path / "dqn.zip")
    net = load_q_network(tmp_path / "dqn.zip")
    assert net is not None and net.observation_space == model.observation_space and net.action_space.n == 3
    obs = torch.randn(50, model.observation_space.shape[0])
    with torch.no_grad():
        torch.testing.assert_close(net.q_net(obs), model.q_net(obs), rtol=0, atol=0)
    # a model saved with SB3's defaults (no policy_kwargs) gets them back: a [64, 64] ReLU MLP
    default = DQN("MlpPolicy", LayerVecEnv(n_envs=1, length=5, seed=0), seed=0)
    default.save(tmp_path / "default.zip")
    net = load_q_network(tmp_path / "default.zip")
    assert net is not None and [m.out_features for m in net.q_net.q_net if isinstance(m, torch.nn.Linear)] == [64, 64, 3]
    obs = torch.randn(50, default.observation_space.shape[0])
    with torch.no_grad():
        torch.testing.assert_close(net.q_net(obs), default.q_net(obs), rtol=0, atol=0)
    # any other policy than SB3's default MLP (here a features extractor's kwargs) is not rebuilt
    odd = DQN("MlpPolicy", LayerVecEnv(n_envs=1, length=5, seed=0), seed=0,
              policy_kwargs={"features_extractor_kwargs": {}, "net_arch": [8]})
    odd.save(tmp_path / "odd.zip")
    assert load_q_network(tmp_path / "odd.zip") is None


def test_the_saved_zip_is_sb3s_without_habs_attributes(cfg, tmp_path):
    model = small_model(cfg, kernel=True)
    model.train(gradient_steps=2, batch_size=32)
    model.predict(np.zeros((4, 3), np.float32))
    assert model.kernel_binder is not None and model.eps_rng is not None
    assert set(HabDQN.NOT_SAVED) == {"eps_rng", "use_kernel", "kernel_binder"}

    def saved(name: str, **kwargs: object) -> set[str]:
        model.save(tmp_path / name, **kwargs)
        return set(load_from_zip_file(tmp_path / name)[0])

    plain = saved("dqn.zip")
    assert not set(HabDQN.NOT_SAVED) & plain and {"tau", "exploration_rate", "policy_kwargs"} <= plain
    assert saved("no_tau.zip", exclude=["tau"]) == plain - {"tau"}  # SB3's own `exclude` still applies
    assert saved("with.zip", include=["use_kernel"]) == plain | {"use_kernel"}  # and `include`
    assert not set(HabDQN.NOT_SAVED) & set(vars(DQN.load(tmp_path / "dqn.zip")))


def test_actions_are_batched_greedy_and_explore_per_env_from_the_seed(cfg):
    model = small_model(cfg)
    obs = np.random.default_rng(0).normal(size=(200, 3)).astype(np.float32)
    with torch.no_grad():
        greedy = model.q_net(torch.as_tensor(obs)).argmax(dim=1).numpy()
    model.train(gradient_steps=1, batch_size=32)  # SB3's update leaves the policy in training mode
    np.testing.assert_array_equal(model.predict(obs, deterministic=True)[0], greedy)
    assert not model.policy.training
    model.exploration_rate = 0.5
    runs = []
    for _ in range(2):
        model.set_random_seed(5)
        runs.append(model.predict(obs)[0])
    np.testing.assert_array_equal(runs[0], runs[1])  # seeded
    changed = runs[0] != greedy
    assert 0.2 < changed.mean() < 0.5  # each env its own coin (1/2 explore, 2/3 of those another action)


def test_the_default_learner_uses_the_lean_parts(cfg):
    kwargs = dqn_kwargs(cfg)
    assert kwargs["replay_buffer_class"] is FlatReplayBuffer
    assert kwargs["policy_kwargs"]["optimizer_kwargs"] == {"fused": True}


def test_n_step_returns_get_sb3s_n_step_buffer_and_sb3s_update(cfg):
    from stable_baselines3.common.buffers import NStepReplayBuffer

    n_step = {**cfg.train.dqn, "n_steps": 3}
    assert "replay_buffer_class" not in dqn_kwargs(dataclasses.replace(cfg, train=dataclasses.replace(cfg.train,
                                                                                                     dqn=n_step)))
    model = small_model(cfg, kernel=True, n_steps=3)
    assert isinstance(model.replay_buffer, NStepReplayBuffer) and model.replay_buffer.n_steps == 3
    np.random.seed(5)
    batch = model.replay_buffer.sample(64)
    gamma = model.gamma
    # three steps ahead unless the episode ended sooner: gamma^3, gamma^2 or gamma
    d = batch.discounts.numpy().ravel().astype(np.float64)
    assert np.isclose(d[:, None], gamma ** np.arange(1, 4)[None, :], rtol=1e-6).any(axis=1).all(), d
    assert float(batch.discounts.min()) < gamma  # most bootstrap three steps ahead
    assert model.kernel_step() is None
    assert_train_is_sb3s(model, gradient_steps=2)


def test_a_model_without_tensorboard_writes_no_log_folder(cfg, tmp_path, monkeypatch):
    import tempfile

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))  # where SB3 would make its SB3-<time> folder
    model = new_model(cfg, LayerVecEnv(n_envs=2, length=5, seed=0), seed=0, tb_dir=None)
    model.learn(20)
    assert list(tmp_path.iterdir()) == []
    assert model.logger.dir is None
