"""The forecast planner as a teacher: its flights written into a learner's replay buffer before RL.

`fill_with_demonstrations` flies the forecast planner (`hab.agents.planner.ForecastPlannerPolicy`,
which sees what the DQN sees) in the training VecEnv for `n_decisions` decisions and adds every
transition (observation, the planner's action, reward, next observation, done) to the learner's
replay buffer exactly as SB3's own collection would (`ReplayBuffer.add`, the terminal observation
of a finished episode as its next observation). Then RL starts as usual (SB3's `learn` resets the
env): the demonstrations are replayed among the learner's own transitions until the buffer's ring
overwrites them (after `buffer_size` decisions of training).

The planner decides as it does in flight, at the DQN's decisions (`hab.agents.planner.PlannerDecisions`:
every `sim.control_interval_steps` simulator steps, the action held in between). Every balloon of
the VecEnv starts and ends its episodes together (all episodes are `sim.steps` long), so one search
plans for all of them.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

from hab.agents.planner import ForecastPlannerPolicy, PlannerDecisions
from hab.core.config import Config
from hab.sim.vec_env import HabVecEnv
from hab.winds.lookup import ForecastWinds


@dataclass(frozen=True)
class Demonstrations:
    """What `fill_with_demonstrations` added: transitions, finished episodes and their mean TWR50 (0-1)."""

    transitions: int
    episodes: int
    mean_twr50: float


def fill_with_demonstrations(buffer: ReplayBuffer, env: HabVecEnv, planner: ForecastPlannerPolicy,
                             n_decisions: int) -> Demonstrations:
    """Fly `planner` in `env` for at least `n_decisions` decisions (whole vec steps of `env.num_envs`)
    from a fresh reset and add each transition to `buffer`; returns what was added."""
    if n_decisions <= 0:
        return Demonstrations(0, 0, float("nan"))
    sim = env.sim
    obs = env.reset()
    teacher = PlannerDecisions(planner, sim.cfg.control_interval_steps)
    teacher.reset(sim)
    vec_steps = math.ceil(n_decisions / env.num_envs)
    twr: list[float] = []
    for _ in range(vec_steps):
        actions = teacher.actions(sim)
        new_obs, rewards, dones, infos = env.step(actions)
        next_obs = new_obs.copy()
        for i in np.flatnonzero(dones):
            next_obs[i] = infos[i]["terminal_observation"]
            twr.append(float(infos[i]["twr50"]))
        if dones.any():
            teacher.reset(sim)  # new episodes: plan afresh
        buffer.add(obs, next_obs, actions.reshape(-1, 1), rewards, dones, infos)
        obs = new_obs
    return Demonstrations(vec_steps * env.num_envs, len(twr), float(np.mean(twr)) if twr else float("nan"))


def planner_teacher(cfg: Config, forecast: ForecastWinds) -> Callable[[OffPolicyAlgorithm, HabVecEnv], Demonstrations] | None:
    """`(learner, env) -> Demonstrations`: `train.teacher_decisions` decisions of the forecast planner
    (`eval.forecast_planner`) in `forecast`'s month written into the learner's replay buffer; None
    when `train.teacher_decisions` is 0."""
    n = int(cfg.train.teacher_decisions)
    if n <= 0:
        return None

    def teach(model: OffPolicyAlgorithm, env: HabVecEnv) -> Demonstrations:
        planner = ForecastPlannerPolicy(forecast, cfg.sim, cfg.eval.forecast_planner)
        assert model.replay_buffer is not None
        return fill_with_demonstrations(model.replay_buffer, env, planner, n)

    return teach
