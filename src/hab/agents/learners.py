"""The learners: stable-baselines3's DQN and sb3-contrib's QR-DQN with a batched action selection
for many parallel envs and a cheaper replay sampling, the DQN's gradient step as one numba kernel
where it applies (SB3's own update everywhere else), their keyword arguments from the config, and
the device check. They override public SB3 methods only (`tests/test_sb3_api.py` lists every SB3
name hab uses)."""

from __future__ import annotations

import dataclasses
import inspect
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np
import torch
from gymnasium import spaces
from sb3_contrib import QRDQN
from stable_baselines3 import DQN
from stable_baselines3.common.buffers import NStepReplayBuffer, ReplayBuffer
from stable_baselines3.common.logger import Logger
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.torch_layers import FlattenExtractor
from stable_baselines3.common.type_aliases import ReplayBufferSamples
from stable_baselines3.common.utils import ConstantSchedule, FloatSchedule, update_learning_rate
from stable_baselines3.common.vec_env import VecEnv, VecNormalize
from stable_baselines3.dqn.policies import QNetwork

from hab.agents.update_kernel import KernelBinder, KernelStep
from hab.core.config import Config, ConfigError
from hab.core.rng import generator


def dqn_kwargs(cfg: Config) -> dict[str, Any]:
    """The keyword arguments of the learner (`stable_baselines3.DQN`, or `sb3_contrib.QRDQN` for
    `train.algorithm: qrdqn`) from `cfg.train.dqn` (net_arch -> policy_kwargs)."""
    kwargs = dict(cfg.train.dqn)
    net_arch = kwargs.pop("net_arch", None)
    n_quantiles = kwargs.pop("n_quantiles", None)  # QR-DQN's policy argument (sb3-contrib default 200)
    cls = learner_class(cfg)
    allowed = set(inspect.signature(cls.__init__).parameters) - {"self", "policy", "env"}
    unknown = sorted(set(kwargs) - allowed)
    if unknown:
        raise ConfigError(f"config train.dqn: unknown {cls.__name__} argument(s) {unknown}")
    policy_kwargs = dict(kwargs.pop("policy_kwargs", None) or {})
    if net_arch is not None:
        policy_kwargs["net_arch"] = [int(n) for n in net_arch]
    if n_quantiles is not None and cfg.train.algorithm == "qrdqn":
        policy_kwargs["n_quantiles"] = int(n_quantiles)
    # Adam's fused kernel: one call per step for all parameters instead of a dozen small ops per
    # tensor (the same update up to rounding; on the CPU as on a GPU)
    policy_kwargs.setdefault("optimizer_kwargs", {"fused": True})
    kwargs["policy_kwargs"] = policy_kwargs
    if int(kwargs.get("n_steps", 1)) == 1:
        # n-step returns (`train.dqn.n_steps` > 1) need SB3's NStepReplayBuffer, which SB3 sets up only
        # when no buffer class is given (it ignores n_steps, with a warning, beside another class)
        kwargs.setdefault("replay_buffer_class", FlatReplayBuffer)
    return kwargs


def require_device(device: str) -> None:
    """ConfigError if `device` (cpu, cuda, auto, cuda:N) names a GPU that torch cannot see here."""
    if not device.startswith("cuda"):
        return
    if not torch.cuda.is_available():
        raise ConfigError(f"config train.device: {device!r} but torch sees no CUDA GPU on this machine "
                          "(torch.cuda.is_available() is False); use auto (a GPU when present) or cpu")
    index = int(device.split(":", 1)[1]) if ":" in device else 0
    if index >= torch.cuda.device_count():
        raise ConfigError(f"config train.device: {device!r} but this machine has {torch.cuda.device_count()} "
                          f"GPU(s) (cuda:0..cuda:{torch.cuda.device_count() - 1})")


class BatchedActions(OffPolicyAlgorithm):
    """Batched action selection for many parallel envs, shared by the DQN and QR-DQN learners
    (the base of `HabDQN` and `HabQRDQN`, before SB3's class in their bases).

    `predict` on an (N, obs_dim) batch evaluates the network once and, when exploring, takes a
    random action for each env independently with probability `exploration_rate` (SB3 draws one
    coin for the whole batch), from a generator seeded by `set_random_seed`. The saved zip is the
    plain algorithm's (`DQN.load` / `QRDQN.load` read it): `save` leaves out hab's attributes.
    """

    exploration_rate: float  # DQN's and QR-DQN's epsilon
    eps_rng: np.random.Generator | None = None
    # hab's attributes, left out of the saved zip
    NOT_SAVED: tuple[str, ...] = ("eps_rng",)

    def set_random_seed(self, seed: int | None = None) -> None:
        """Seed SB3 (python, numpy, torch, the env) and this model's exploration generator."""
        super().set_random_seed(seed)
        self.eps_rng = generator(0 if seed is None else seed, "explore")

    def save(self, path: Any, exclude: Iterable[str] | None = None, include: Iterable[str] | None = None) -> None:
        """SB3's `save`, without hab's attributes (`NOT_SAVED`)."""
        super().save(path, exclude=[*(exclude or ()), *self.NOT_SAVED], include=include)

    def predict(
        self,
        observation: np.ndarray | dict[str, np.ndarray],
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        """Greedy actions for an observation batch, epsilon-greedy per env unless `deterministic`."""
        if isinstance(observation, dict) or np.ndim(observation) != 2:
            return super().predict(observation, state, episode_start, deterministic)
        if self.policy.training:  # SB3's `train` sets training mode; its `predict` unsets it, as here
            self.policy.set_training_mode(False)
        with torch.no_grad():
            obs = torch.as_tensor(observation, device=self.device, dtype=torch.float32)
            actions = action_values(self, obs).argmax(dim=1).cpu().numpy()
        if not deterministic and self.exploration_rate > 0.0:
            if self.eps_rng is None:
                self.eps_rng = generator(0 if self.seed is None else self.seed, "explore")
            explore = self.eps_rng.random(actions.shape[0]) < self.exploration_rate
            n = int(explore.sum())
            if n:
                actions[explore] = self.eps_rng.integers(0, int(self.action_space.n), n)
        return actions, state


def action_values(model: Any, obs: torch.Tensor) -> torch.Tensor:
    """(N, n_actions) action values of a DQN (its Q-network: a learner, or a `TrainedQNetwork`) or
    a QR-DQN (the mean of its quantiles)."""
    if isinstance(model, QRDQN):
        return model.quantile_net(obs).mean(dim=1)
    return model.q_net(obs)


@dataclasses.dataclass(frozen=True)
class TrainedQNetwork:
    """A trained DQN's online Q-network alone, to fly it: what `action_values` and
    `hab.agents.policies.DQNPolicy` read of a model (no optimiser, target network or replay buffer)."""

    q_net: QNetwork
    observation_space: spaces.Space
    action_space: spaces.Discrete

    @property
    def device(self) -> torch.device:
        """Where the network lives: the CPU (`load_q_network` loads it there)."""
        return torch.device("cpu")


# SB3 DQNPolicy arguments that `load_q_network` rebuilds; a model saved with any other (a features
# extractor, its kwargs) is loaded whole.
_Q_NETWORK_KWARGS = {"net_arch", "activation_fn", "normalize_images", "optimizer_class", "optimizer_kwargs"}


def load_q_network(path: str | Path) -> TrainedQNetwork | None:
    """The online Q-network of an SB3 DQN zip (`DQN.save`) on the CPU, with its saved weights, built
    without the learner (whose optimiser costs about 2 s of imports at the first one in a process).
    None if the zip is not SB3's default MLP policy on flat observations (then load the whole model)."""
    from stable_baselines3.common.save_util import load_from_zip_file
    from stable_baselines3.dqn.policies import DQNPolicy

    data, params, _ = load_from_zip_file(path, device="cpu")
    kwargs = dict(data.get("policy_kwargs") or {})
    obs_space, act_space = data.get("observation_space"), data.get("action_space")
    if (data.get("policy_class") is not DQNPolicy or set(kwargs) - _Q_NETWORK_KWARGS
            or not isinstance(obs_space, spaces.Box) or len(obs_space.shape) != 1
            or not isinstance(act_space, spaces.Discrete) or "policy" not in params):
        return None
    extractor = FlattenExtractor(obs_space)
    # the saved network arguments; any not saved take QNetwork's defaults, as DQNPolicy's did
    net_kwargs = {k: kwargs[k] for k in ("net_arch", "activation_fn", "normalize_images") if k in kwargs}
    q_net = QNetwork(obs_space, act_space, extractor, extractor.features_dim, **net_kwargs)
    prefix = "q_net."
    q_net.load_state_dict({k[len(prefix):]: v for k, v in params["policy"].items() if k.startswith(prefix)})
    q_net.set_training_mode(False)
    return TrainedQNetwork(q_net, obs_space, act_space)


class FlatReplayBuffer(ReplayBuffer):
    """SB3's replay buffer with a cheaper `sample`: SB3's very random draws (the same transitions
    for the same seed: `BaseBuffer.sample`'s positions, then `ReplayBuffer`'s env indices), gathered
    by one `np.take` per array along the flattened (position, env) axis instead of two-index fancy
    indexing, and handed to torch without a second copy. SB3's own sampling with observation
    normalisation or `optimize_memory_usage`."""

    def sample(self, batch_size: int, env: VecNormalize | None = None) -> ReplayBufferSamples:
        """`batch_size` transitions drawn uniformly (as SB3's `ReplayBuffer.sample`)."""
        if env is not None or self.optimize_memory_usage:
            return super().sample(batch_size, env)
        upper_bound = self.buffer_size if self.full else self.pos
        batch_inds = np.random.randint(0, upper_bound, size=batch_size)
        env_indices = np.random.randint(0, high=self.n_envs, size=(batch_size,))
        flat = batch_inds * self.n_envs + env_indices

        def take(a: np.ndarray) -> torch.Tensor:
            rows = np.take(a.reshape(-1, *a.shape[2:]), flat, axis=0)
            return torch.from_numpy(rows).to(self.device)

        dones = (self.dones.reshape(-1)[flat] * (1 - self.timeouts.reshape(-1)[flat])).reshape(-1, 1)
        rewards = self.rewards.reshape(-1)[flat].reshape(-1, 1)
        return ReplayBufferSamples(take(self.observations), take(self.actions), take(self.next_observations),
                                   torch.from_numpy(dones).to(self.device), torch.from_numpy(rewards).to(self.device))


class HabDQN(BatchedActions, DQN):
    """stable-baselines3's DQN with batched action selection (`BatchedActions`) and its gradient
    step as one numba kernel where that computes SB3's update (`kernel_step`).

    `train` runs SB3's `DQN.train` unless `kernel_step` gives a kernel: then each gradient step is
    one `hab.agents.update_kernel` call (SB3's update to float rounding, in about half its CPU time
    on the demo's network: `benchmarks.bench_updates`) on a replay batch drawn as SB3 draws it,
    after SB3's learning-rate update. The loss is
    logged as SB3 logs it (`train/loss`, `train/learning_rate`); SB3's update counter
    (`train/n_updates`, which SB3 writes only to stdout and CSV logs, neither of which hab keeps)
    counts SB3's own updates only.
    """

    # the gradient step as one numba kernel where it applies; `train.update: torch`
    # (`with_update`) sets False: SB3's `DQN.train` always
    use_kernel: bool = True
    kernel_binder: KernelBinder | None = None
    NOT_SAVED = (*BatchedActions.NOT_SAVED, "use_kernel", "kernel_binder")

    def kernel_step(self) -> KernelStep | None:
        """The update kernel bound to this learner's tensors, or None where SB3's update runs:
        `use_kernel` False, observation normalisation, n-step returns, a learning-rate schedule
        that is not constant, or networks, optimiser or tensors the kernel does not compute
        (`KernelStep.bind`: a plain ReLU MLP, a plain Adam, CPU float32; not before Adam's
        first step, which makes its state)."""
        buffer = self.replay_buffer
        if (not self.use_kernel or self.get_vec_normalize_env() is not None
                or not isinstance(buffer, ReplayBuffer) or isinstance(buffer, NStepReplayBuffer)
                or constant_rate(self.lr_schedule) is None):
            return None
        if self.kernel_binder is None:
            self.kernel_binder = KernelBinder()
        return self.kernel_binder(self.q_net, self.q_net_target, self.policy.optimizer)

    def train(self, gradient_steps: int, batch_size: int = 100) -> None:
        """`gradient_steps` DQN updates on replay batches of `batch_size` transitions."""
        kernel = self.kernel_step()
        if kernel is None:
            super().train(gradient_steps, batch_size)
            return
        rate = constant_rate(self.lr_schedule)
        assert rate is not None and self.replay_buffer is not None
        update_learning_rate(self.policy.optimizer, rate)
        self.logger.record("train/learning_rate", rate)
        loss = 0.0
        for _ in range(gradient_steps):
            data = self.replay_buffer.sample(batch_size)
            loss += kernel(data.observations, data.next_observations, data.actions, data.rewards, data.dones,
                           self.gamma, float(self.max_grad_norm))
        self.logger.record("train/loss", loss / max(gradient_steps, 1))


def constant_rate(schedule: object) -> float | None:
    """The learning rate of a constant SB3 schedule (`FloatSchedule` of a `ConstantSchedule`: what
    SB3 makes of a number, and hab's `train.dqn.learning_rate` is one), else None. The same at any
    training progress, so the kernel sets it without SB3's progress counter."""
    if isinstance(schedule, FloatSchedule) and isinstance(schedule.value_schedule, ConstantSchedule):
        return float(schedule.value_schedule.val)
    return None


class HabQRDQN(BatchedActions, QRDQN):
    """sb3-contrib's QR-DQN (quantile regression, the distributional learner Loon flew) with
    batched action selection; an action's value is the mean of its quantiles."""


LEARNERS: dict[str, type] = {"dqn": HabDQN, "qrdqn": HabQRDQN}


def learner_class(cfg: Config) -> type:
    """The learner of `cfg.train.algorithm` (HabDQN or HabQRDQN)."""
    return LEARNERS[cfg.train.algorithm]


def new_model(cfg: Config, env: VecEnv, seed: int, tb_dir: str | Path | None) -> DQN:
    """A fresh learner (`train.algorithm`) with the configured hyperparameters on `env`."""
    model = learner_class(cfg)(
        "MlpPolicy",
        env,
        seed=seed,
        device=cfg.train.device,
        tensorboard_log=None if tb_dir is None else str(tb_dir),
        verbose=0,
        **dqn_kwargs(cfg),
    )
    return quiet_logger(with_update(model, cfg), tb_dir)


def with_update(model: DQN, cfg: Config) -> DQN:
    """`model` set to `cfg.train.update`'s gradient step (a new or a loaded learner: the choice is
    not saved in its zip); a QR-DQN's is sb3-contrib's."""
    if isinstance(model, HabDQN):
        model.use_kernel = cfg.train.update == "kernel"
    return model


def quiet_logger(model: DQN, tb_dir: str | Path | None) -> DQN:
    """`model` with a logger that keeps its values in memory and writes nothing, when there is no
    TensorBoard folder `tb_dir`: SB3's `learn` otherwise makes an empty SB3-<time> folder in the
    system's temporary directory at every call. With a folder, SB3's own logger (TensorBoard)."""
    if tb_dir is None:
        model.set_logger(Logger(folder=None, output_formats=[]))
    return model
