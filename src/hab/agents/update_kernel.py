"""The DQN gradient step as one numba kernel: the learner's hot path without torch's per-operation cost.

One step of `hab.agents.learners.HabDQN.train` for SB3's plain ReLU MLP Q-network on flat
observations: the target network's 1-step TD target, the online network's forward, the Huber
loss (SB3's `smooth_l1_loss`, mean over the batch), the backward pass, the gradient clipped to a
global 2-norm (`clip_grad_norm_`) and torch's Adam update, all in one compiled call on the
network's own float32 weights and the optimiser's own moment tensors (numpy views of them, updated
in place). The matrix products go to BLAS (`np.dot`: OpenBLAS, through scipy), the rest are plain
loops; the number of layers is the length of the weight tuples (one compiled version per depth).

It is the same arithmetic as torch's, not the same kernels: sums run in another order, so the
weights differ from torch's by float rounding (`tests/test_update_kernel.py` holds them to SB3's
update at rtol 1e-5 over a few steps), and over a whole training that difference grows by chaos as
any rounding change does. Adam's scalars (bias corrections, step size) are worked out in float64 and
the element-wise update in float32, as in torch's fused CPU kernel.

BLAS threads: Snakemake sets OPENBLAS_NUM_THREADS to a job's threads (1 for a training); run by
hand, OpenBLAS may use every core for the larger products.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np

# numba's np.dot calls scipy's OpenBLAS: loaded with this module, so that the thread limit a
# training sets (hab.agents.train) applies to it too
import scipy.linalg  # noqa: F401
import torch
from gymnasium import spaces
from stable_baselines3.common.torch_layers import FlattenExtractor
from threadpoolctl import threadpool_limits

from hab.agents.optim import plain_adam
from hab.core.jit import cached_njit


@contextmanager
def learner_threads(n: int) -> Iterator[None]:
    """Run the learner on `n` CPU threads: torch's, and as many for the BLAS of this kernel's
    products, whose OpenBLAS (numpy's and scipy's) starts one thread per core unless limited:
    learners side by side outside Snakemake (which sets OPENBLAS_NUM_THREADS per job) would
    otherwise contend for the cores. The BLAS limits are restored on exit; torch's count stays."""
    torch.set_num_threads(n)
    with threadpool_limits(limits=n, user_api="blas"):
        yield


# (Linear, whether a ReLU follows it) per layer of a Q-network (`plain_layers`)
Layers = tuple[tuple[torch.nn.Linear, bool], ...]


def plain_layers(q_net: torch.nn.Module) -> Layers | None:
    """The layers (each Linear, and whether a ReLU follows it) of an SB3 `QNetwork` that is a plain
    ReLU MLP on flat observations (SB3's default `MlpPolicy`), or None for anything else (another
    activation, features extractor or layer), which the kernel does not compute."""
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


@cached_njit()
def _forward(weights, biases, x, acts):  # type: ignore[no-untyped-def]
    """Each layer's output (after its ReLU, none after the last) into `acts`; returns the last."""
    n = len(weights)
    for i in range(n):
        h = np.dot(x, weights[i].T)
        b = biases[i]
        rows, cols = h.shape
        if i < n - 1:
            for r in range(rows):
                for c in range(cols):
                    h[r, c] = max(h[r, c] + b[c], np.float32(0.0))
        else:
            for r in range(rows):
                for c in range(cols):
                    h[r, c] += b[c]
        acts[i] = h
        x = h
    return x


@cached_njit()
def _adam(param, grad, exp_avg, exp_avg_sq, coef, step, lr, beta1, beta2, eps):  # type: ignore[no-untyped-def]
    """Adam's update of one flat float32 parameter at `step` (torch's fused CPU Adam, no weight decay
    or amsgrad: the scalars worked out in float64, then the element-wise update in float32), its
    gradient first scaled by the clipping coefficient `coef`."""
    step_size = np.float32(lr / (1.0 - beta1 ** step))
    bc2_sqrt = np.float32(np.sqrt(1.0 - beta2 ** step))
    c = np.float32(coef)
    b1, b2 = np.float32(beta1), np.float32(beta2)
    g1, g2 = np.float32(1.0 - beta1), np.float32(1.0 - beta2)
    e = np.float32(eps)
    for j in range(param.size):
        g = grad[j] * c
        m = exp_avg[j] * b1 + g * g1
        v = exp_avg_sq[j] * b2 + g * g * g2
        exp_avg[j] = m
        exp_avg_sq[j] = v
        param[j] = param[j] - step_size * m / (np.sqrt(v) / bc2_sqrt + e)


@cached_njit()
def dqn_update(weights, biases, target_weights, target_biases, grad_w, grad_b, avg_w, avg_sq_w, avg_b, avg_sq_b,
               steps, obs, next_obs, actions, rewards, dones, gamma, lr, beta1, beta2, eps, max_norm):  # type: ignore[no-untyped-def]
    """One DQN gradient step in place; returns the batch's mean Huber loss.

    weights[i] (out, in), biases[i] (out,): the online network's layers (ReLU between them), updated
    in place; target_*: the target network's. grad_*: buffers of the same shapes, left holding the
    clipped gradient. avg_*/avg_sq_*: Adam's first and second moments (in place). steps: Adam's step
    count of each weight and bias, already incremented for this step (2 per layer, weight first).
    obs, next_obs (B, D) float32; actions (B,) int64; rewards, dones (B,) float32 (dones already
    zero on time-limit truncations). gamma: discount; max_norm: the gradient norm clip.
    """
    n = len(weights)
    batch = obs.shape[0]
    t_acts = [np.empty((1, 1), np.float32) for _ in range(n)]
    next_q = _forward(target_weights, target_biases, next_obs, t_acts)
    acts = [np.empty((1, 1), np.float32) for _ in range(n)]
    q = _forward(weights, biases, obs, acts)
    n_actions = q.shape[1]
    g = np.zeros((batch, n_actions), np.float32)
    loss = 0.0
    inv_batch = np.float32(1.0) / np.float32(batch)
    for r in range(batch):
        best = next_q[r, 0]
        for c in range(1, n_actions):
            best = max(best, next_q[r, c])
        target = rewards[r] + (np.float32(1.0) - dones[r]) * np.float32(gamma) * best
        d = q[r, actions[r]] - target
        if abs(d) < 1.0:  # Huber (smooth L1, beta 1) and its gradient, mean over the batch
            loss += 0.5 * d * d
            g[r, actions[r]] = d * inv_batch
        else:
            loss += abs(d) - 0.5
            g[r, actions[r]] = (np.float32(1.0) if d > 0 else np.float32(-1.0)) * inv_batch
    sq_norm = 0.0
    for i in range(n - 1, -1, -1):
        if i < n - 1:  # through the ReLU after layer i
            h = acts[i]
            for r in range(batch):
                for c in range(h.shape[1]):
                    if h[r, c] <= 0.0:
                        g[r, c] = 0.0
        inp = obs if i == 0 else acts[i - 1]
        gw = grad_w[i]
        gw[:, :] = np.dot(g.T, inp)
        gb = grad_b[i]
        gb[:] = 0.0
        for r in range(batch):
            for c in range(g.shape[1]):
                gb[c] += g[r, c]
        flat = gw.ravel()
        sq_norm += np.dot(flat, flat) + np.dot(gb, gb)
        if i > 0:
            g = np.dot(g, weights[i])
    coef = min(np.float32(max_norm) / (np.float32(np.sqrt(sq_norm)) + np.float32(1e-6)), np.float32(1.0))
    for i in range(n):
        _adam(weights[i].ravel(), grad_w[i].ravel(), avg_w[i].ravel(), avg_sq_w[i].ravel(), coef, steps[2 * i],
              lr, beta1, beta2, eps)
        _adam(biases[i], grad_b[i], avg_b[i], avg_sq_b[i], coef, steps[2 * i + 1], lr, beta1, beta2, eps)
    return loss / batch


def _array(t: torch.Tensor) -> np.ndarray | None:
    """A numpy view of a CPU float32 contiguous tensor (sharing its memory), else None."""
    if t.device.type != "cpu" or t.dtype != torch.float32 or not t.is_contiguous():
        return None
    return t.detach().numpy()


@dataclasses.dataclass(frozen=True)
class KernelStep:
    """`dqn_update` bound to one learner's networks and Adam: numpy views of the online and target
    layers' weights and of Adam's moments (the tensors themselves, so a checkpoint saves what the
    kernel wrote), the step counts, and gradient buffers. `KernelBinder` binds it again whenever one
    of those tensors was replaced (loading a checkpoint replaces Adam's state tensors)."""

    weights: tuple[np.ndarray, ...]
    biases: tuple[np.ndarray, ...]
    target_weights: tuple[np.ndarray, ...]
    target_biases: tuple[np.ndarray, ...]
    avg_w: tuple[np.ndarray, ...]
    avg_sq_w: tuple[np.ndarray, ...]
    avg_b: tuple[np.ndarray, ...]
    avg_sq_b: tuple[np.ndarray, ...]
    steps: list[torch.Tensor]
    group: dict
    grad_w: tuple[np.ndarray, ...]
    grad_b: tuple[np.ndarray, ...]

    @staticmethod
    def tensors(q_net: torch.nn.Module, q_net_target: torch.nn.Module,
                optimizer: torch.optim.Optimizer) -> tuple[object, ...]:
        """Every object a binding reads: the optimiser, both networks' parameters and Adam's state
        tensors of the online ones (a binding stays valid while they are the same objects)."""
        params = list(q_net.parameters())
        out: list[object] = [optimizer, *params, *q_net_target.parameters()]
        for p in params:
            state = optimizer.state.get(p) or {}
            out.extend((state.get("exp_avg"), state.get("exp_avg_sq"), state.get("step")))
        return tuple(out)

    @classmethod
    def bind(cls, q_net: torch.nn.Module, q_net_target: torch.nn.Module,
             optimizer: torch.optim.Optimizer) -> KernelStep | None:
        """The binding of a DQN's online and target Q-networks and its optimiser, or None where the
        kernel does not compute what torch would: networks that are not the same plain ReLU MLP
        (`plain_layers`, ReLU after every layer but the last), an optimiser that is not a plain Adam
        without weight decay over exactly the online layers (weight, bias, in order), or a tensor
        that is not CPU float32 contiguous, or Adam's state not made yet (its first step goes
        through torch)."""
        online, target = plain_layers(q_net), plain_layers(q_net_target)
        if not online or not target or len(online) != len(target):
            return None
        relus = tuple(i < len(online) - 1 for i in range(len(online)))
        if tuple(r for _, r in online) != relus or tuple(r for _, r in target) != relus:
            return None
        if not plain_adam(optimizer) or len(optimizer.param_groups) != 1:
            return None
        group = optimizer.param_groups[0]
        params = [p for lin, _ in online for p in (lin.weight, lin.bias)]
        if group["weight_decay"] != 0 or len(group["params"]) != len(params) or any(
                a is not b for a, b in zip(group["params"], params)):
            return None
        states = [optimizer.state.get(p) for p in params]
        if not all(s and isinstance(s.get("step"), torch.Tensor) and "exp_avg" in s and "exp_avg_sq" in s
                   for s in states):
            return None
        online_arrays = [_array(p) for p in params]
        target_arrays = [_array(p) for lin, _ in target for p in (lin.weight, lin.bias)]
        avg = [_array(s["exp_avg"]) for s in states]
        avg_sq = [_array(s["exp_avg_sq"]) for s in states]
        arrays = online_arrays + target_arrays + avg + avg_sq
        if any(a is None for a in arrays) or any(
                t.shape != o.shape for t, o in zip(target_arrays + avg + avg_sq, online_arrays * 3)):
            return None
        return cls(tuple(online_arrays[0::2]), tuple(online_arrays[1::2]), tuple(target_arrays[0::2]),
                   tuple(target_arrays[1::2]), tuple(avg[0::2]), tuple(avg_sq[0::2]), tuple(avg[1::2]),
                   tuple(avg_sq[1::2]), [s["step"] for s in states], group,
                   tuple(np.empty_like(a) for a in online_arrays[0::2]),
                   tuple(np.empty_like(a) for a in online_arrays[1::2]))

    def __call__(self, obs: torch.Tensor, next_obs: torch.Tensor, actions: torch.Tensor, rewards: torch.Tensor,
                 dones: torch.Tensor, gamma: float, max_norm: float) -> float:
        """One gradient step on a replay batch (SB3's `ReplayBufferSamples` fields, CPU tensors:
        obs and next_obs (B, D) float32, actions (B, 1), rewards and dones (B, 1)); returns its loss."""
        torch._foreach_add_(self.steps, 1)
        steps = torch.stack(self.steps).numpy().astype(np.float64)
        beta1, beta2 = self.group["betas"]
        return float(dqn_update(
            self.weights, self.biases, self.target_weights, self.target_biases, self.grad_w, self.grad_b,
            self.avg_w, self.avg_sq_w, self.avg_b, self.avg_sq_b, steps,
            _batch(obs, np.float32), _batch(next_obs, np.float32), _batch(actions, np.int64).reshape(-1),
            _batch(rewards, np.float32).reshape(-1), _batch(dones, np.float32).reshape(-1),
            float(gamma), float(self.group["lr"]), float(beta1), float(beta2), float(self.group["eps"]),
            float(max_norm)))


class KernelBinder:
    """`KernelStep.bind` of a learner, bound again only when an object it reads was replaced (Adam's
    state made by its first step or loaded from a checkpoint): `binder(q_net, q_net_target, optimizer)`."""

    def __init__(self) -> None:
        self.tensors: tuple[object, ...] = ()
        self.step: KernelStep | None = None

    def __call__(self, q_net: torch.nn.Module, q_net_target: torch.nn.Module,
                 optimizer: torch.optim.Optimizer) -> KernelStep | None:
        tensors = KernelStep.tensors(q_net, q_net_target, optimizer)
        if len(tensors) != len(self.tensors) or any(a is not b for a, b in zip(tensors, self.tensors)):
            self.tensors, self.step = tensors, KernelStep.bind(q_net, q_net_target, optimizer)
        return self.step

    def __deepcopy__(self, memo: dict) -> KernelBinder:
        # a copied learner's tensors are other tensors (and a copied binding's arrays are not views of them)
        return KernelBinder()


def _batch(t: torch.Tensor, dtype: type) -> np.ndarray:
    """A replay batch tensor as a C-contiguous numpy array of `dtype` (no copy when it already is)."""
    return np.ascontiguousarray(t.detach().cpu().numpy(), dtype=dtype)


def compile_kernel(n_layers: tuple[int, ...] = (3,)) -> float:
    """Compile (or load from numba's cache) `dqn_update` for networks of each of `n_layers` layers
    (the demo's [128, 128] network has 3) on a tiny random batch; returns the seconds it took."""
    import time

    t0 = time.perf_counter()
    rng = np.random.default_rng(0)
    for n in n_layers:
        shapes = [(4, 2)] + [(4, 4)] * (n - 2) + [(3, 4)] if n > 1 else [(3, 2)]
        w = tuple(rng.normal(size=s).astype(np.float32) for s in shapes)
        b = tuple(np.zeros(s[0], np.float32) for s in shapes)

        def like(arrays: tuple[np.ndarray, ...]) -> tuple[np.ndarray, ...]:
            return tuple(np.zeros_like(a) for a in arrays)

        obs = rng.normal(size=(5, 2)).astype(np.float32)
        dqn_update(w, b, like(w), like(b), like(w), like(b), like(w), like(w), like(b), like(b), np.ones(2 * n),
                   obs, obs, np.zeros(5, np.int64), np.zeros(5, np.float32), np.zeros(5, np.float32),
                   0.9, 1e-3, 0.9, 0.999, 1e-8, 10.0)
    return time.perf_counter() - t0


if __name__ == "__main__":
    print(f"hab: the DQN update kernel ready in {compile_kernel():.1f} s")
