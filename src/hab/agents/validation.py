"""Validation of a learner during training and tuning: its greedy policy's mean TWR50 on a fixed,
seeded set of validation episodes of the month, a stream apart from training's pool and from the
evaluation set."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from stable_baselines3 import DQN

from hab.agents.planner_advice import advised_flight
from hab.agents.policies import DQNPolicy, Policy
from hab.agents.pool import EpisodePool, build_pool, lowest_threshold
from hab.agents.rollout import run_batch
from hab.core.config import Config
from hab.core.rng import generator
from hab.sim import BatchSimulator
from hab.sim.episodes import Episodes
from hab.winds.month import MonthData


def validation_episodes(cfg: Config, pool: EpisodePool, n: int | None = None) -> Episodes:
    """The first `n` (default `tune.validation_episodes`) episodes of `pool` above the lowest score
    threshold training uses (`hab.agents.pool.lowest_threshold`: `train.score_threshold`, or a
    curriculum's final one), so that a curriculum's models are chosen on the episodes they end on."""
    threshold = lowest_threshold(cfg.train)
    keep = np.flatnonzero(pool.mask(threshold))
    n = cfg.tune.validation_episodes if n is None else int(n)
    if keep.size < n:
        raise ValueError(f"{pool.name}: only {keep.size} of {len(pool)} candidates score above "
                         f"{threshold}, {n} validation episodes asked for")
    return pool.episodes.take(keep[:n])


def mean_twr50(model: DQN, make_sim: Callable[[int], BatchSimulator], episodes: Episodes,
               interval_steps: int = 1, flown: Callable[[DQNPolicy], Policy] | None = None) -> float:
    """Mean TWR50 (0-1) of `model`'s greedy policy on `episodes`, flown as one batch (as
    `flown(policy)` flies it, e.g. `hab.agents.planner_advice.advised_flight`).

    `make_sim(n)` builds a fresh BatchSimulator of n balloons (with a fixed seed).
    """
    sim = make_sim(len(episodes))
    policy = DQNPolicy(model, interval_steps=interval_steps)
    metrics, _ = run_batch(policy if flown is None else flown(policy), sim, episodes)
    return float(np.mean(metrics["twr50"]))


def validation_objective(cfg: Config, month: str, data: MonthData, n: int, stream: str) -> Callable[[DQN], float]:
    """`model -> mean TWR50` (0-1) of its greedy policy on `n` fixed validation episodes of `month`.

    The episodes are the first `n` above the lowest training threshold of a pool of 4 n candidates (or, when
    fewer than n of those qualify, `train.pool_candidates`, as many as training's pool) drawn from
    `hab.core.rng.generator(cfg.seed, "pool", "validation", month)` (a stream of its own, apart from
    training's pool and hab.evaluation.episodes's evaluation episodes); the BatchSimulator of each evaluation is
    seeded with `generator(cfg.seed, stream, month, "sim")`. `data` is the month's
    `hab.winds.month.MonthData`.
    """
    winds = (data.synthetic, data.forecast)
    candidates = build_pool(cfg, month, winds, data.forecast_ds, n=4 * n, key="validation")
    if int(candidates.mask(lowest_threshold(cfg.train)).sum()) < n and cfg.train.pool_candidates > 4 * n:
        candidates = build_pool(cfg, month, winds, data.forecast_ds, key="validation")
    episodes = validation_episodes(cfg, candidates, n)

    def make_sim(k: int) -> BatchSimulator:
        return BatchSimulator(data.synthetic, data.forecast, cfg.sim, k, generator(cfg.seed, stream, month, "sim"))

    flown = advised_flight(cfg, data.forecast)
    return lambda model: mean_twr50(model, make_sim, episodes, cfg.sim.control_interval_steps, flown)
