"""The forecast planner's advice as an observation feature: the DQN learns when to trust the plan.

At each of the DQN's decisions the forecast planner (`hab.agents.planner.ForecastPlannerPolicy`,
which sees what the DQN sees) gives the action its plan recommends (the go-to-altitude controller's
toward the plan's first target, the planner's own decisions: `hab.agents.planner.PlannerDecisions`), and
the observation gains its one-hot (descend, stay, ascend): `N_ADVICE` entries in [0, 1] after the
simulator's own. `AdvisedVecEnv` adds it in training (an SB3 `VecEnvWrapper`), `AdvisedDQNPolicy`
(the deciding planner whose decision the network reads) in flight, the same way; both search for
the whole batch at once (its balloons start and end their episodes together).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray
from stable_baselines3.common.vec_env import VecEnvWrapper
from stable_baselines3.common.vec_env.base_vec_env import VecEnvStepReturn

from hab.agents.planner import DecidingPlannerPolicy, ForecastPlannerPolicy, PlannerDecisions
from hab.agents.policies import DQNPolicy, Policy
from hab.core.config import Config
from hab.sim import BatchSimulator
from hab.sim.actions import N_ACTIONS
from hab.sim.vec_env import HabVecEnv
from hab.winds.lookup import ForecastWinds

N_ADVICE = N_ACTIONS


def one_hot(actions: NDArray[np.int64]) -> NDArray[np.float32]:
    """The advice rows (N, N_ADVICE) of the planner's actions (N,)."""
    return np.eye(N_ADVICE, dtype=np.float32)[actions]


def advised(obs: NDArray[np.floating], advice: NDArray[np.float32]) -> NDArray[np.float32]:
    """The observation (N, D) with the advice (N, N_ADVICE) after it."""
    return np.concatenate([np.asarray(obs, dtype=np.float32), advice], axis=1)


class AdvisedVecEnv(VecEnvWrapper):
    """A `HabVecEnv` whose observations end with the planner's advice (see the module doc). A finished
    episode's `terminal_observation` carries the advice of its last decision."""

    def __init__(self, venv: HabVecEnv, planner: ForecastPlannerPolicy) -> None:
        box = venv.observation_space
        assert isinstance(box, spaces.Box)
        space = spaces.Box(np.concatenate([box.low, np.zeros(N_ADVICE, np.float32)]),
                           np.concatenate([box.high, np.ones(N_ADVICE, np.float32)]), dtype=np.float32)
        super().__init__(venv, observation_space=space)
        self.sim: BatchSimulator = venv.sim
        self.decisions = PlannerDecisions(planner, self.sim.cfg.control_interval_steps)
        self.last = np.zeros((venv.num_envs, N_ADVICE), np.float32)

    def reset(self) -> NDArray[np.float32]:
        """Reset every balloon and return the advised first observations."""
        obs = self.venv.reset()
        self.decisions.reset(self.sim)
        self.last = one_hot(self.decisions.actions(self.sim))
        return advised(obs, self.last)

    def step_wait(self) -> VecEnvStepReturn:
        """Step the balloons; the next observations with the advice for the next decision."""
        obs, rewards, dones, infos = self.venv.step_wait()
        for i in np.flatnonzero(dones):
            infos[i]["terminal_observation"] = advised(infos[i]["terminal_observation"][None], self.last[i:i + 1])[0]
        if dones.any():
            self.decisions.reset(self.sim)
        self.last = one_hot(self.decisions.actions(self.sim))
        return advised(obs, self.last), rewards, dones, infos


class AdvisedDQNPolicy(DecidingPlannerPolicy):
    """A DQN trained on advised observations, flown with the same advice: at each decision (every
    `interval_steps` simulator steps, held in between) the planner's action, one-hot, ends the
    observation the network decides on."""

    name = "dqn_advised"

    def __init__(self, dqn: DQNPolicy, planner: ForecastPlannerPolicy, interval_steps: int) -> None:
        super().__init__(planner, interval_steps)
        self.dqn = dqn

    def decide(self, obs: NDArray[np.floating]) -> NDArray[np.int64]:
        """The network's actions (N,) on the observation advised by the planner's decision."""
        return self.dqn.decide(advised(obs, one_hot(super().decide(obs))))


def advised_env(cfg: Config, env: HabVecEnv, forecast: ForecastWinds) -> HabVecEnv | AdvisedVecEnv:
    """The training env of `cfg`: `env` with the planner's advice in its observations when
    `train.planner_advice`, else `env` itself."""
    if not cfg.train.planner_advice:
        return env
    return AdvisedVecEnv(env, ForecastPlannerPolicy(forecast, cfg.sim, cfg.eval.forecast_planner))


def advised_flight(cfg: Config, forecast: ForecastWinds) -> Callable[[DQNPolicy], Policy]:
    """How a DQN of `cfg` flies in `forecast`'s month: with the planner's advice (`AdvisedDQNPolicy`,
    one planner for every flight) when `train.planner_advice`, else as it is."""
    if not cfg.train.planner_advice:
        return lambda dqn: dqn
    planner = ForecastPlannerPolicy(forecast, cfg.sim, cfg.eval.forecast_planner)
    return lambda dqn: AdvisedDQNPolicy(dqn, planner, cfg.sim.control_interval_steps)
