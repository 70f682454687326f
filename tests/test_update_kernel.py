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

from hab.agents.learners import new_model, plain_layers, quiet_logger
from hab.agents.update_kernel import KernelStep


def adam_state(model: DQN) -> list[torch.Tensor]:
    opt = model.policy.optimizer
    return [opt.state[p][k] for p in model.policy.q_net.parameters() for k in ("exp_avg", "exp_avg_sq", "step")]


def assert_kernel_is_sb3s_update(model: DQN, gradient_steps: int, batch_size: int = 32) -> None:
    """`model.train` through the kernel and SB3's `DQN.train` on a copy, from the same weights,
    buffer and draws, end at the same weights and Adam state to float rounding."""
    twin = copy.deepcopy(model)
    twin.use_kernel = False
    before = [p.detach().clone() for p in model.policy.q_net.parameters()]
    np.random.seed(11)
    model.train(gradient_steps=gradient_steps, batch_size=batch_size)
    np.random.seed(11)
    DQN.train(twin, gradient_steps=gradient_steps, batch_size=batch_size)
    assert model._kernel is not None and model._kernel[1] is not None  # the kernel ran
    for p, q in zip(model.policy.q_net.parameters(), twin.policy.q_net.parameters(), strict=True):
        torch.testing.assert_close(p, q, rtol=1e-5, atol=1e-6)
    for a, b in zip(adam_state(model), adam_state(twin), strict=True):
        torch.testing.assert_close(a, b, rtol=1e-5, atol=1e-8)
    assert all(not torch.equal(p, p0) for p, p0 in zip(model.policy.q_net.parameters(), before, strict=True))
    assert model._n_updates == twin._n_updates
    assert model.logger.name_to_value["train/loss"] == pytest.approx(twin.logger.name_to_value["train/loss"],
                                                                     rel=1e-5)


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
    old = model._kernel
    # a checkpoint's Adam state replaces the state tensors: the old binding must not be used
    model.policy.optimizer.load_state_dict(copy.deepcopy(model.policy.optimizer.state_dict()))
    state = adam_state(model)
    assert_kernel_is_sb3s_update(model, gradient_steps=2)
    assert model._kernel is not old
    assert all(a is b for a, b in zip(adam_state(model), state, strict=True))  # updated in place
    # and a whole saved model, loaded to resume, trains through the kernel on its own tensors
    model.save(tmp_path / "dqn.zip")
    loaded = type(model).load(tmp_path / "dqn.zip", env=LayerVecEnv(n_envs=4, length=20, seed=0), device="cpu")
    loaded = quiet_logger(loaded, None)
    loaded.replay_buffer = model.replay_buffer
    assert loaded.use_kernel and "use_kernel" not in DQN.load(tmp_path / "dqn.zip").__dict__
    assert_kernel_is_sb3s_update(loaded, gradient_steps=2)


def test_the_kernel_steps_aside_where_it_would_not_compute_torchs_update(cfg):
    model = small_model(cfg, kernel=True)
    online, target, opt = plain_layers(model.q_net), plain_layers(model.q_net_target), model.policy.optimizer
    assert KernelStep.bind(online, target, opt) is not None
    # no Adam state yet (the first step goes through torch, which makes it)
    fresh = copy.deepcopy(opt)
    fresh.state.clear()
    assert KernelStep.bind(online, target, fresh) is None
    # another activation than ReLU
    tanh = small_model(cfg, kernel=True, policy_kwargs={"optimizer_kwargs": {}, "activation_fn": torch.nn.Tanh})
    assert KernelStep.bind(plain_layers(tanh.q_net), plain_layers(tanh.q_net_target), tanh.policy.optimizer) is None
    assert_learns_through_torch(tanh)
    # weight decay, amsgrad, another optimiser
    for kwargs, cls in (({"weight_decay": 0.01}, torch.optim.Adam), ({"amsgrad": True}, torch.optim.Adam),
                        ({}, torch.optim.SGD)):
        other = small_model(cfg, kernel=True, policy_kwargs={"optimizer_class": cls,
                                                             "optimizer_kwargs": kwargs})
        assert KernelStep.bind(plain_layers(other.q_net), plain_layers(other.q_net_target),
                               other.policy.optimizer) is None, (kwargs, cls)
        assert_learns_through_torch(other)
    # n-step returns (per-transition discounts) go through torch too
    n_step = small_model(cfg, kernel=True, n_steps=3)
    assert_learns_through_torch(n_step)


def assert_learns_through_torch(model: DQN) -> None:
    """`model.train` is SB3's update exactly (torch's kernels, not the update kernel)."""
    twin = copy.deepcopy(model)
    np.random.seed(3)
    model.train(gradient_steps=2, batch_size=32)
    np.random.seed(3)
    twin.use_kernel = False
    type(twin).train(twin, gradient_steps=2, batch_size=32)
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
