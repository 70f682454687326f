"""The DQN gradient step as one numba kernel computes SB3's update (to float rounding), writes into
the learner's own tensors, and steps aside wherever it would not compute what torch does."""

from __future__ import annotations

import copy
import dataclasses

import numpy as np
import pytest
import torch
from stable_baselines3 import DQN
from test_callbacks import LayerVecEnv
from test_learners import small_model

from hab.agents.learners import new_model, quiet_logger
from hab.agents.update_kernel import KernelStep, plain_layers


def adam_state(model: DQN) -> list[torch.Tensor]:
    opt = model.policy.optimizer
    return [opt.state[p][k] for p in model.policy.q_net.parameters() for k in ("exp_avg", "exp_avg_sq", "step")]


def assert_kernel_is_sb3s_update(model: DQN, gradient_steps: int, batch_size: int = 32) -> None:
    """`model.train` through the kernel and SB3's `DQN.train` on a copy, from the same weights,
    buffer and draws, end at the same weights and Adam state to float rounding."""
    twin = copy.deepcopy(model)
    assert model.kernel_step() is not None  # the kernel runs
    assert twin.kernel_binder is not model.kernel_binder and twin.kernel_step() is not model.kernel_step()
    before = [p.detach().clone() for p in model.policy.q_net.parameters()]
    np.random.seed(11)
    model.train(gradient_steps=gradient_steps, batch_size=batch_size)
    after = np.random.randint(0, 2**31)
    np.random.seed(11)
    DQN.train(twin, gradient_steps=gradient_steps, batch_size=batch_size)
    assert np.random.randint(0, 2**31) == after  # the replay draws were SB3's
    for p, q in zip(model.policy.q_net.parameters(), twin.policy.q_net.parameters(), strict=True):
        torch.testing.assert_close(p, q, rtol=1e-5, atol=1e-6)
    for a, b in zip(adam_state(model), adam_state(twin), strict=True):
        torch.testing.assert_close(a, b, rtol=1e-5, atol=1e-8)
    assert all(not torch.equal(p, p0) for p, p0 in zip(model.policy.q_net.parameters(), before, strict=True))
    assert model.logger.name_to_value["train/loss"] == pytest.approx(twin.logger.name_to_value["train/loss"],
                                                                     rel=1e-5)
    assert model.logger.name_to_value["train/learning_rate"] == twin.logger.name_to_value["train/learning_rate"]
    rates = [[g["lr"] for g in m.policy.optimizer.param_groups] for m in (model, twin)]
    assert rates[0] == rates[1]


@pytest.mark.parametrize("net_arch", [[32, 32], [16], [8, 24, 16]])
@pytest.mark.parametrize("fused", [True, False])
def test_the_kernel_step_is_sb3s_update(cfg, net_arch, fused):
    model = small_model(cfg, kernel=True, net_arch=net_arch, policy_kwargs={"optimizer_kwargs": {"fused": fused}})
    assert_kernel_is_sb3s_update(model, gradient_steps=5)


def test_the_kernel_clips_the_gradient_norm_as_sb3(cfg):
    # a tiny max_grad_norm: every step is clipped, so a wrong norm or coefficient shows
    model = small_model(cfg, kernel=True, max_grad_norm=1e-3, learning_rate=1e-2)
    assert_kernel_is_sb3s_update(model, gradient_steps=4)


def test_the_kernel_takes_the_huber_losss_linear_branch_as_sb3(cfg):
    # rewards far off the network's values: TD errors above 1, where the Huber gradient is the sign
    model = small_model(cfg, kernel=True)
    model.replay_buffer.rewards *= 50.0
    assert_kernel_is_sb3s_update(model, gradient_steps=3)


def test_the_kernel_writes_into_a_loaded_checkpoints_tensors(cfg, tmp_path):
    model = small_model(cfg, kernel=True)
    model.train(gradient_steps=2, batch_size=32)
    old = model.kernel_step()
    assert old is not None and model.kernel_step() is old  # bound once while its tensors stay
    # a checkpoint's Adam state replaces the state tensors: the old binding must not be used
    model.policy.optimizer.load_state_dict(copy.deepcopy(model.policy.optimizer.state_dict()))
    state = adam_state(model)
    assert_kernel_is_sb3s_update(model, gradient_steps=2)
    assert model.kernel_step() is not old
    assert all(a is b for a, b in zip(adam_state(model), state, strict=True))  # updated in place
    # and a whole saved model, loaded to resume, trains through the kernel on its own tensors
    model.save(tmp_path / "dqn.zip")
    loaded = type(model).load(tmp_path / "dqn.zip", env=LayerVecEnv(n_envs=4, length=20, seed=0), device="cpu")
    loaded = quiet_logger(loaded, None)
    loaded.replay_buffer = model.replay_buffer
    assert loaded.use_kernel and "use_kernel" not in DQN.load(tmp_path / "dqn.zip").__dict__
    assert loaded.kernel_binder is None  # not saved: bound afresh to the loaded tensors
    assert_kernel_is_sb3s_update(loaded, gradient_steps=2)


def test_plain_layers_are_those_of_a_relu_mlp_only(cfg):
    model = small_model(cfg)
    layers = plain_layers(model.q_net)
    assert layers is not None and [relu for _, relu in layers] == [True, True, False]
    assert [lin for lin, _ in layers] == [m for m in model.q_net.q_net if isinstance(m, torch.nn.Linear)]
    tanh = small_model(cfg, policy_kwargs={"optimizer_kwargs": {}, "activation_fn": torch.nn.Tanh})
    assert plain_layers(tanh.q_net) is None


def test_the_kernel_steps_aside_where_it_would_not_compute_torchs_update(cfg):
    model = small_model(cfg, kernel=True)
    opt = model.policy.optimizer
    assert KernelStep.bind(model.q_net, model.q_net_target, opt) is not None
    # no Adam state yet (the first step goes through torch, which makes it)
    fresh = copy.deepcopy(opt)
    fresh.state.clear()
    assert KernelStep.bind(model.q_net, model.q_net_target, fresh) is None
    # another activation than ReLU
    tanh = small_model(cfg, kernel=True, policy_kwargs={"optimizer_kwargs": {}, "activation_fn": torch.nn.Tanh})
    assert KernelStep.bind(tanh.q_net, tanh.q_net_target, tanh.policy.optimizer) is None
    assert_learns_through_torch(tanh)
    # weight decay, amsgrad, another optimiser
    for kwargs, cls in (({"weight_decay": 0.01}, torch.optim.Adam), ({"amsgrad": True}, torch.optim.Adam),
                        ({}, torch.optim.SGD)):
        other = small_model(cfg, kernel=True, policy_kwargs={"optimizer_class": cls,
                                                             "optimizer_kwargs": kwargs})
        assert KernelStep.bind(other.q_net, other.q_net_target, other.policy.optimizer) is None, (kwargs, cls)
        assert_learns_through_torch(other)
    # n-step returns (per-transition discounts) go through torch too
    assert_learns_through_torch(small_model(cfg, kernel=True, n_steps=3))
    # and a learning-rate schedule (the kernel knows no training progress)
    assert_learns_through_torch(small_model(cfg, kernel=True, learning_rate=lambda progress: 1e-3 * progress))
    # and `train.update: torch`
    assert_learns_through_torch(small_model(cfg, kernel=False))


def test_observation_normalisation_gets_sb3s_update(cfg):
    from stable_baselines3.common.vec_env import VecNormalize

    from hab.agents.learners import HabDQN, dqn_kwargs

    dqn = {**cfg.train.dqn, "learning_starts": 50, "net_arch": [16], "batch_size": 16}
    kwargs = dqn_kwargs(dataclasses.replace(cfg, train=dataclasses.replace(cfg.train, dqn=dqn)))
    model = HabDQN("MlpPolicy", VecNormalize(LayerVecEnv(n_envs=4, length=20, seed=0)), seed=3, **kwargs)
    model.learn(200)
    assert model.get_vec_normalize_env() is not None
    assert_learns_through_torch(model)


def assert_learns_through_torch(model: DQN) -> None:
    """`model.train` is SB3's update exactly (torch's kernels, not the update kernel)."""
    assert model.kernel_step() is None
    twin = copy.deepcopy(model)
    np.random.seed(3)
    model.train(gradient_steps=2, batch_size=32)
    np.random.seed(3)
    DQN.train(twin, gradient_steps=2, batch_size=32)
    for p, q in zip(model.policy.parameters(), twin.policy.parameters(), strict=True):
        torch.testing.assert_close(p, q, rtol=0, atol=0)


def test_the_config_chooses_the_update(cfg):
    env = LayerVecEnv(n_envs=2, length=5, seed=0)
    assert cfg.train.update == "kernel" and new_model(cfg, env, seed=0, tb_dir=None).use_kernel
    torch_cfg = dataclasses.replace(cfg, train=dataclasses.replace(cfg.train, update="torch"))
    assert not new_model(torch_cfg, env, seed=0, tb_dir=None).use_kernel


def test_learner_threads_hold_torch_and_blas_to_n_and_restore_blas() -> None:
    from threadpoolctl import threadpool_info

    from hab.agents.update_kernel import learner_threads

    def blas() -> dict[str, int]:
        return {i["filepath"]: i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"}

    before = blas()
    assert len(before) >= 2  # numpy's OpenBLAS and scipy's, which the kernel's products use
    with learner_threads(1):
        assert set(blas().values()) == {1} and torch.get_num_threads() == 1
    assert blas() == before
