"""The learners: stable-baselines3's DQN and sb3-contrib's QR-DQN with a batched action selection
for many parallel envs, a leaner DQN update and replay sampling (the same mathematics as SB3's, with
less work per gradient step: the hot path of training), their keyword arguments from the config,
and the device check."""

from __future__ import annotations

import dataclasses
import inspect
import weakref
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F
from gymnasium import spaces
from sb3_contrib import QRDQN
from stable_baselines3 import DQN
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.logger import Logger
from stable_baselines3.common.torch_layers import FlattenExtractor
from stable_baselines3.common.type_aliases import ReplayBufferSamples
from stable_baselines3.common.vec_env import VecEnv, VecNormalize
from stable_baselines3.dqn.policies import QNetwork

from hab.agents.optim import adam_step, clip_grad_norm
from hab.agents.update_kernel import KernelStep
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


class _BatchedActions:
    """Batched action selection for many parallel envs, shared by the DQN and QR-DQN learners.

    `predict` on an (N, obs_dim) batch evaluates the network once and, when exploring, takes a
    random action for each env independently with probability `exploration_rate` (SB3 draws one
    coin for the whole batch), from a generator seeded by `set_random_seed`. It skips SB3's
    per-call `set_training_mode` walk over the modules (the MLP has no dropout or batch norm, so
    the mode changes nothing). `_update_info_buffer` reads only the finished envs' infos. The
    saved zip is the plain algorithm's (`DQN.load` / `QRDQN.load` read it).
    """

    _eps_rng: np.random.Generator | None = None

    def set_random_seed(self, seed: int | None = None) -> None:
        """Seed SB3 (python, numpy, torch, the env) and this model's exploration generator."""
        super().set_random_seed(seed)  # type: ignore[misc]
        self._eps_rng = generator(0 if seed is None else seed, "explore")

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "_eps_rng", "use_kernel", "_kernel"]  # type: ignore[misc]

    def predict(
        self,
        observation: np.ndarray | dict[str, np.ndarray],
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        """Greedy actions for an observation batch, epsilon-greedy per env unless `deterministic`."""
        if isinstance(observation, dict) or np.ndim(observation) != 2:
            return super().predict(observation, state, episode_start, deterministic)  # type: ignore[misc]
        with torch.no_grad():
            obs = torch.as_tensor(observation, device=self.device, dtype=torch.float32)
            actions = action_values(self, obs).argmax(dim=1).cpu().numpy()
        if not deterministic and self.exploration_rate > 0.0:
            if self._eps_rng is None:
                self._eps_rng = generator(0 if self.seed is None else self.seed, "explore")
            explore = self._eps_rng.random(actions.shape[0]) < self.exploration_rate
            n = int(explore.sum())
            if n:
                actions[explore] = self._eps_rng.integers(0, int(self.action_space.n), n)
        return actions, state

    def _update_info_buffer(self, infos: list[dict[str, Any]], dones: np.ndarray | None = None) -> None:
        if dones is None:
            super()._update_info_buffer(infos, dones)  # type: ignore[misc]
            return
        ended = np.flatnonzero(dones)
        if ended.size:
            super()._update_info_buffer([infos[i] for i in ended], np.asarray(dones)[ended])  # type: ignore[misc]


def action_values(model: DQN | QRDQN, obs: torch.Tensor) -> torch.Tensor:
    """(N, n_actions) action values of a DQN (its Q-network) or a QR-DQN (the mean of its quantiles)."""
    if isinstance(model, QRDQN):
        return model.quantile_net(obs).mean(dim=1)
    return q_values(model.q_net, obs)


# The layers (Linear, ReLU after it) of each plain-MLP Q-network seen so far, or None for another
# network: worked out once per network (about 20 us, three times per vec step of training otherwise).
Layers = tuple[tuple[torch.nn.Linear, bool], ...]
_PLAIN_LAYERS: weakref.WeakKeyDictionary[torch.nn.Module, Layers | None] = weakref.WeakKeyDictionary()


def plain_layers(q_net: torch.nn.Module) -> Layers | None:
    """The layers (each Linear, and whether a ReLU follows it) of an SB3 `QNetwork` that is a plain
    ReLU MLP on flat observations (SB3's default `MlpPolicy`), or None for anything else (another
    activation, features extractor or layer), which then runs through its modules. Remembered per
    network (its modules are not rearranged after it is built; their weights are read at each call)."""
    if q_net not in _PLAIN_LAYERS:
        _PLAIN_LAYERS[q_net] = _find_plain_layers(q_net)
    return _PLAIN_LAYERS[q_net]


def _find_plain_layers(q_net: torch.nn.Module) -> Layers | None:
    mlp = getattr(q_net, "q_net", None)
    space = getattr(q_net, "observation_space", None)
    if not (isinstance(getattr(q_net, "features_extractor", None), FlattenExtractor)
            and isinstance(mlp, torch.nn.Sequential) and isinstance(space, spaces.Box) and len(space.shape) == 1):
        return None
    mods = list(mlp)
    layers = []
    for i, m in enumerate(mods):
        if isinstance(m, torch.nn.Linear) and m.bias is not None:
            layers.append((m, i + 1 < len(mods) and isinstance(mods[i + 1], torch.nn.ReLU)))
        elif not (isinstance(m, torch.nn.ReLU) and i > 0 and isinstance(mods[i - 1], torch.nn.Linear)):
            return None
    return tuple(layers)


def q_values(q_net: torch.nn.Module, obs: torch.Tensor) -> torch.Tensor:
    """`q_net(obs)`, computed with the same kernels in the same order (`F.linear`, `F.relu`) but
    without the modules' call overhead when it is a plain MLP (`plain_layers`); else its modules."""
    layers = plain_layers(q_net)
    if layers is None or obs.dim() != 2:
        return q_net(obs)
    x = obs.float()  # SB3's preprocessing of a Box observation; the flatten of (N, D) is a no-op
    for linear, relu in layers:
        x = F.linear(x, linear.weight, linear.bias)
        if relu:
            x = F.relu(x)
    return x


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
    """SB3's replay buffer with a cheaper `sample`: the same random draws (the same transitions for
    the same seed) gathered by one `np.take` per array along the flattened (position, env) axis
    instead of two-index fancy indexing, and handed to torch without a second copy. Falls back to
    SB3's sampling with observation normalisation or `optimize_memory_usage`."""

    def _get_samples(self, batch_inds: np.ndarray, env: VecNormalize | None = None) -> ReplayBufferSamples:
        if env is not None or self.optimize_memory_usage:
            return super()._get_samples(batch_inds, env)
        env_indices = np.random.randint(0, high=self.n_envs, size=(len(batch_inds),))  # as SB3 draws it
        flat = batch_inds * self.n_envs + env_indices

        def take(a: np.ndarray) -> torch.Tensor:
            rows = np.take(a.reshape(-1, *a.shape[2:]), flat, axis=0)
            return torch.from_numpy(rows).to(self.device)

        dones = (self.dones.reshape(-1)[flat] * (1 - self.timeouts.reshape(-1)[flat])).reshape(-1, 1)
        rewards = self.rewards.reshape(-1)[flat].reshape(-1, 1)
        return ReplayBufferSamples(take(self.observations), take(self.actions), take(self.next_observations),
                                   torch.from_numpy(dones).to(self.device), torch.from_numpy(rewards).to(self.device))


class HabDQN(_BatchedActions, DQN):
    """stable-baselines3's DQN with batched action selection (`_BatchedActions`) and a leaner update.

    `train` is SB3's DQN update (Huber loss on the 1-step TD target of the target network, gradient
    norm clipped to `max_grad_norm`, the optimiser's step), with less work per gradient step: no
    `set_training_mode` walk over the modules (no dropout or batch norm), the networks evaluated
    layer by layer without the modules' call overhead (`q_values`), the gradient clipped with
    torch's foreach kernels called directly (`clip_grad_norm`), and the losses summed on the
    tensor side (no `item()` per step). The same kernels run in the same order as in SB3's update,
    so the weights are the same numbers. Where it applies (a plain ReLU MLP, a plain Adam, the CPU,
    1-step returns; `use_kernel`), each gradient step is instead one numba kernel
    (`hab.agents.update_kernel`): SB3's update to float rounding, about a third less time.
    """

    # the gradient step as one numba kernel (`hab.agents.update_kernel`) where it applies;
    # `train.update: torch` (`new_model`) sets False: torch's kernels, SB3's arithmetic exactly
    use_kernel: bool = True

    _kernel: tuple[tuple[int, ...], KernelStep | None] | None = None

    def _kernel_step(self, optimizer: torch.optim.Optimizer) -> KernelStep | None:
        """The update kernel bound to this learner's tensors, or None where it does not apply;
        bound again when a tensor it reads was replaced (a loaded checkpoint's Adam state)."""
        online, target = plain_layers(self.q_net), plain_layers(self.q_net_target)
        key = KernelStep.key(online, target, optimizer)
        if self._kernel is None or self._kernel[0] != key:
            self._kernel = (key, KernelStep.bind(online, target, optimizer))
        return self._kernel[1]

    def train(self, gradient_steps: int, batch_size: int = 100) -> None:
        """`gradient_steps` DQN updates on replay batches of `batch_size` transitions."""
        optimizer = self.policy.optimizer
        self._update_learning_rate(optimizer)
        # the trained parameters, in the policy's order (the target network's have no gradient)
        params = list(self.q_net.parameters())
        max_norm = float(self.max_grad_norm)
        loss_sum = torch.zeros((), device=self.device)
        kernel = self._kernel_step(optimizer) if self.use_kernel and self._vec_normalize_env is None else None
        for _ in range(gradient_steps):
            data = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)  # type: ignore[union-attr]
            if kernel is not None and data.discounts is None and data.observations.dim() == 2:
                loss_sum += kernel(data.observations, data.next_observations, data.actions, data.rewards,
                                   data.dones, self.gamma, max_norm)
                continue
            discounts = data.discounts if data.discounts is not None else self.gamma
            with torch.no_grad():
                next_q = q_values(self.q_net_target, data.next_observations).max(dim=1)[0].reshape(-1, 1)
                target = data.rewards + (1 - data.dones) * discounts * next_q
            current = torch.gather(q_values(self.q_net, data.observations), dim=1, index=data.actions.long())
            loss = F.smooth_l1_loss(current, target)
            for p in params:
                p.grad = None  # optimizer.zero_grad()
            loss.backward()
            with torch.no_grad():
                clip_grad_norm([p.grad for p in params if p.grad is not None], max_norm)
            adam_step(optimizer)
            loss_sum += loss.detach()
        self._n_updates += gradient_steps
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/loss", float(loss_sum) / max(gradient_steps, 1))


class HabQRDQN(_BatchedActions, QRDQN):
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
    not saved in its zip)."""
    model.use_kernel = cfg.train.update == "kernel"
    return model


def quiet_logger(model: DQN, tb_dir: str | Path | None) -> DQN:
    """`model` with a logger that keeps its values in memory and writes nothing, when there is no
    TensorBoard folder `tb_dir`: SB3's `learn` otherwise makes an empty SB3-<time> folder in the
    system's temporary directory at every call. With a folder, SB3's own logger (TensorBoard)."""
    if tb_dir is None:
        model.set_logger(Logger(folder=None, output_formats=[]))
    return model
