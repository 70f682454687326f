"""Evaluation policies over a batch of balloons: stay, random, greedy and the trained DQN.

Every policy maps the batched simulator's observation (N, obs_dim) and the simulator itself to
N discrete actions (0 descend, 1 stay, 2 ascend) in ONE call per step for the whole batch. The
oracle planner, which also implements this protocol, lives in `hab.agents.oracle`.

The pure pieces (which forecast level points home, the go-to-altitude controller) are functions
over arrays so that they can be tested on hand-made columns.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hab.core import geo
from hab.sim.actions import N_ACTIONS, Action

if TYPE_CHECKING:
    from sb3_contrib import QRDQN
    from stable_baselines3 import DQN

    from hab.agents.learners import TrainedQNetwork
    from hab.sim.core import BatchSimulator

    # What `DQNPolicy` flies: a DQN's Q-network alone (`load_q_network`), or a whole SB3 DQN or QR-DQN.
    FlownModel = DQN | QRDQN | TrainedQNetwork

DESCEND, STAY, ASCEND = int(Action.DESCEND), int(Action.STAY), int(Action.ASCEND)


@runtime_checkable
class Policy(Protocol):
    """A batched policy: `reset` after each simulator reset, `act` once per step."""

    name: str

    def reset(self, sim: BatchSimulator) -> None:
        """Start a new batch of episodes on `sim` (already reset)."""

    def act(self, obs: NDArray[np.floating], sim: BatchSimulator) -> NDArray[np.int64]:
        """Actions (N,) in {0 descend, 1 stay, 2 ascend} for observations (N, obs_dim)."""


# ---------------------------------------------------------------------------------------------
# Pure pieces
# ---------------------------------------------------------------------------------------------


def altitude_actions(alt_m: ArrayLike, target_m: ArrayLike, tolerance_m: float) -> NDArray[np.int64]:
    """Go-to-altitude controller: ascend below `target_m - tolerance_m`, descend above
    `target_m + tolerance_m`, stay inside the band (all in m)."""
    alt = np.asarray(alt_m, dtype=np.float64)
    target = np.asarray(target_m, dtype=np.float64)
    actions = np.full(np.broadcast(alt, target).shape, STAY, dtype=np.int64)
    actions[alt < target - tolerance_m] = ASCEND
    actions[alt > target + tolerance_m] = DESCEND
    return actions


def homeward_alignment(u: ArrayLike, v: ArrayLike, bearing_home_deg: ArrayLike) -> NDArray[np.float64]:
    """Cosine of the angle between each level's wind (u east, v north; m/s; shape (N, L)) and
    the direction home (deg clockwise from north, shape (N,)): 1 = blowing straight home.

    A calm level (speed 0) points nowhere and scores 0; a missing (NaN) level scores -inf.
    """
    u = np.asarray(u, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    b = np.radians(np.asarray(bearing_home_deg, dtype=np.float64))[..., None]
    speed = np.hypot(u, v)
    along = u * np.sin(b) + v * np.cos(b)
    with np.errstate(invalid="ignore", divide="ignore"):
        cos = np.where(speed > 0, along / np.where(speed > 0, speed, 1.0), 0.0)
    missing = ~(np.isfinite(u) & np.isfinite(v))
    return np.where(missing, -np.inf, cos)


def greedy_target_altitude(
    u: ArrayLike,
    v: ArrayLike,
    level_alt_m: ArrayLike,
    bearing_home_deg: ArrayLike,
    alt_min_m: float,
    alt_max_m: float,
) -> NDArray[np.float64]:
    """Altitude (m) of the level whose wind points most nearly home, clipped to the flight range.

    `u`, `v` (m/s) and `level_alt_m` (m) have shape (N, L); `bearing_home_deg` (N,). Ties go to
    the lowest-index level.
    """
    score = homeward_alignment(u, v, bearing_home_deg)
    best = np.argmax(score, axis=-1)
    alt = np.take_along_axis(np.asarray(level_alt_m, dtype=np.float64), best[..., None], axis=-1)[..., 0]
    return np.clip(alt, alt_min_m, alt_max_m)


# ---------------------------------------------------------------------------------------------
# Policies
# ---------------------------------------------------------------------------------------------


class StayPolicy:
    """Always stay (action 1): the balloon drifts at its initial altitude."""

    name = "stay"

    def reset(self, sim: BatchSimulator) -> None:
        """Nothing to reset."""

    def act(self, obs: NDArray[np.floating], sim: BatchSimulator) -> NDArray[np.int64]:
        """All-stay actions (N,)."""
        return np.full(len(obs), STAY, dtype=np.int64)


class RandomPolicy:
    """Uniformly random actions from a seeded `numpy.random.Generator`."""

    name = "random"

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng

    def reset(self, sim: BatchSimulator) -> None:
        """Nothing to reset (the generator's stream continues)."""

    def act(self, obs: NDArray[np.floating], sim: BatchSimulator) -> NDArray[np.int64]:
        """Actions (N,) drawn uniformly from {0, 1, 2}."""
        return self.rng.integers(0, N_ACTIONS, size=len(obs), dtype=np.int64)


class GreedyPolicy:
    """Go toward the observed forecast level whose wind points most nearly home.

    At every step, from the wind column the balloon observes (`sim.column()`: the forecast's
    levels at its time and position, or the synthetic winds at those levels' altitudes with
    `sim.observe: synthetic`), pick the level whose wind direction is closest to the bearing
    home, and ascend or descend toward that level's altitude (clipped to the flight range);
    stay within `tolerance_m` of it.
    """

    name = "greedy"

    def __init__(self, alt_min_m: float, alt_max_m: float, tolerance_m: float) -> None:
        self.alt_min_m = alt_min_m
        self.alt_max_m = alt_max_m
        self.tolerance_m = tolerance_m

    def reset(self, sim: BatchSimulator) -> None:
        """Nothing to reset."""

    def target_altitude(self, sim: BatchSimulator) -> NDArray[np.float64]:
        """The greedy level's altitude (m) for every balloon of `sim`."""
        u, v, level_alt = sim.column()
        home = geo.bearing_deg(sim.lat, sim.lon, sim.target_lat, sim.target_lon)
        return greedy_target_altitude(u, v, level_alt, home, self.alt_min_m, self.alt_max_m)

    def act(self, obs: NDArray[np.floating], sim: BatchSimulator) -> NDArray[np.int64]:
        """Actions (N,) toward the greedy level."""
        return altitude_actions(sim.alt, self.target_altitude(sim), self.tolerance_m)


class HeldDecisions:
    """A policy that decides every `interval_steps` simulator steps (`decide`, the actions (N,) of one
    decision, which `hab.agents.rollout.run_batch` holds in the simulator) and, flown one step at a
    time (`act`), holds its last decision in between. `sim` is the simulator of the last `reset`."""

    interval_steps: int = 1

    def reset(self, sim: BatchSimulator | None) -> None:
        """Start a new batch on `sim`: the next step is a decision."""
        self.sim: BatchSimulator | None = sim
        self._held: NDArray[np.int64] | None = None
        self._steps = 0

    def decide(self, obs: NDArray[np.floating]) -> NDArray[np.int64]:
        """The actions (N,) of one decision."""
        raise NotImplementedError

    def act(self, obs: NDArray[np.floating], sim: BatchSimulator) -> NDArray[np.int64]:
        """Actions (N,): a decision at every `interval_steps`-th step, the held ones in between."""
        if self._held is None or self._steps % self.interval_steps == 0:
            self._held = self.decide(obs)
        self._steps += 1
        return self._held.copy()


class DQNPolicy(HeldDecisions):
    """A trained stable-baselines3 DQN, greedy (deterministic) on the whole batch at once, or
    epsilon-greedy (`exploring`).

    `act` evaluates the Q-network once on the (N, obs_dim) batch and takes the argmax, exactly
    what `model.predict(obs, deterministic=True)` returns, without its per-call overhead.
    """

    name = "dqn"

    def __init__(
        self,
        model: FlownModel,
        source: str = "<model>",
        epsilon: float = 0.0,
        rng: np.random.Generator | None = None,
        interval_steps: int = 1,
        members: Sequence[FlownModel] = (),
    ) -> None:
        if not 0.0 <= epsilon <= 1.0:
            raise ValueError(f"DQN policy {source}: epsilon must be in [0, 1], got {epsilon}")
        if epsilon > 0.0 and rng is None:
            raise ValueError(f"DQN policy {source}: an epsilon-greedy policy needs a seeded generator")
        self.model = model
        self.source = source
        self.epsilon = float(epsilon)
        self.rng = rng
        if interval_steps < 1:
            raise ValueError(f"DQN policy {source}: interval_steps must be >= 1, got {interval_steps}")
        # decide every `interval_steps` steps and hold the action in between (sim.control_interval_steps),
        # as the training env does; the batch's balloons step in lockstep
        self.interval_steps = int(interval_steps)
        self.reset(None)
        shape = model.observation_space.shape
        self.obs_dim = int(shape[0]) if shape else None
        self.members = tuple(members)  # further networks of an ensemble (`ensemble`), same observation

    def exploring(self, epsilon: float, rng: np.random.Generator) -> DQNPolicy:
        """The same network acting epsilon-greedily: a uniformly random action with probability
        `epsilon` per balloon and decision, drawn from `rng`."""
        return DQNPolicy(self.model, self.source, epsilon, rng, self.interval_steps, self.members)

    def every(self, interval_steps: int) -> DQNPolicy:
        """The same network deciding every `interval_steps` steps (holding its action in between)."""
        return DQNPolicy(self.model, self.source, self.epsilon, self.rng, interval_steps, self.members)

    @classmethod
    def ensemble(cls, policies: Sequence[DQNPolicy]) -> DQNPolicy:
        """One controller of several trained networks (a month's seeds): its greedy action is the
        argmax of their summed (so mean) action values. A vote would tie among three actions of
        three networks; the mean keeps each network's confidence. The networks must share the
        observation (size) and the action set."""
        if not policies:
            raise ValueError("a DQN ensemble needs at least one model")
        first = policies[0]
        odd = [p.source for p in policies if p.obs_dim != first.obs_dim]
        if odd:
            raise ValueError(f"DQN ensemble: models {odd} expect observations of another size than "
                             f"{first.source} ({first.obs_dim})")
        return cls(first.model, " + ".join(p.source for p in policies), interval_steps=first.interval_steps,
                   members=[p.model for p in policies[1:]])

    @classmethod
    def load(cls, path: str | Path, torch_threads: int = 1, algorithm: str = "dqn") -> DQNPolicy:
        """Load `path` (an SB3 DQN zip, or an sb3-contrib QR-DQN zip for `algorithm` qrdqn) on the CPU."""
        import torch
        from sb3_contrib import QRDQN
        from stable_baselines3 import DQN

        from hab.agents.learners import load_q_network

        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"DQN model {path} does not exist (train it first: results/models/<month>/seed<k>/dqn.zip)")
        torch.set_num_threads(max(1, int(torch_threads)))
        try:
            # a DQN's Q-network alone (what flying reads); QR-DQN and unusual policies load whole
            model: FlownModel | None = None if algorithm == "qrdqn" else load_q_network(path)
            if model is None:
                model = (QRDQN if algorithm == "qrdqn" else DQN).load(path, device="cpu")
        except Exception as exc:  # noqa: BLE001 - name the file whatever SB3 raised
            raise ValueError(f"cannot load DQN model {path}: {exc}") from exc
        return cls(model, source=str(path))

    def decide(self, obs: NDArray[np.floating]) -> NDArray[np.int64]:
        """The actions (N,) of one decision: the Q-network's greedy ones (epsilon-greedy when exploring).

        `hab.agents.rollout.run_batch` calls it once per decision and holds the actions in the
        simulator for `interval_steps` steps; `act` is the same, one simulator step at a time."""
        import torch

        obs = np.asarray(obs, dtype=np.float32)
        if obs.ndim != 2 or (self.obs_dim is not None and obs.shape[1] != self.obs_dim):
            raise ValueError(
                f"DQN model {self.source} expects observations of size {self.obs_dim}, "
                f"the simulator gives {obs.shape[1:] if obs.ndim == 2 else obs.shape}"
            )
        from hab.agents.learners import action_values

        with torch.no_grad():
            x = torch.as_tensor(obs, device=self.model.device)
            q = action_values(self.model, x)
            for member in self.members:
                q = q + action_values(member, x)
        actions = q.argmax(dim=1).cpu().numpy().astype(np.int64)
        if self.epsilon > 0.0:
            assert self.rng is not None
            explore = self.rng.random(actions.shape[0]) < self.epsilon
            actions[explore] = self.rng.integers(0, N_ACTIONS, int(explore.sum()))
        return actions
