"""The oracle planner: it knows the synthetic winds (the truth) and plans ahead with them.

An upper bound on what a policy can reach from the same starts (none of the published systems
report one). Receding horizon over altitude targets:

- every `replan_steps` (R) steps, for every balloon, the candidates are its current altitude
  (hold) and `candidates` (K) altitudes evenly spread over [altitude_min_m, altitude_max_m];
- each candidate is flown `horizon_steps` (H) simulator steps ahead (or to the end of the
  episode) by the go-to-altitude controller (`hab.agents.policies.altitude_actions`) in the
  batched simulator with the synthetic winds and *mean* vertical speeds (`deterministic=True`):
  all balloons x candidates in ONE batched rollout, branched from the real simulator's state
  (`get_state`). The rollout steps `plan_dt_s` (default 300 s, five simulator steps) at a time,
  with a hold band wide enough (half the largest vertical move of a planner step) that the
  controller does not overshoot;
- with `segments: 2` a plan is a pair of those targets, the first flown for the first half of the
  horizon and the second after it ((K + 1)^2 plans, the one-target plans among them): a plan can
  climb into one layer and then drop into another;
- the plan with the highest horizon reward minus `terminal_weight_per_km` times its final
  distance (km) wins, and the controller flies toward its first target in the real (noisy)
  simulator until the next replan.

Cost: about (K + 1)^segments * H / (R * plan_dt_s / dt_s) times the episode's own balloon-steps
(default, one segment: 10 * 120 / (30 * 5) = 8).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hab.agents.policies import altitude_actions
from hab.core.config import OracleConfig, SimConfig


def planner_sim_config(cfg: SimConfig, plan_dt_s: float) -> tuple[SimConfig, int]:
    """The look-ahead simulator's config (time step `plan_dt_s` rounded to a whole number of
    `cfg.dt_s` steps, s) and that number of simulator steps per planner step."""
    ratio = max(1, round(plan_dt_s / cfg.dt_s))
    return dataclasses.replace(cfg, dt_s=cfg.dt_s * ratio), int(ratio)


def candidate_altitudes(alt_m: ArrayLike, k: int, alt_min_m: float, alt_max_m: float) -> NDArray[np.float64]:
    """(N, k + 1) target altitudes (m): column 0 each balloon's current altitude (hold), then
    `k` altitudes evenly spaced over [alt_min_m, alt_max_m] (ends included)."""
    alt = np.asarray(alt_m, dtype=np.float64).reshape(-1)
    grid = np.linspace(alt_min_m, alt_max_m, k)
    return np.concatenate([alt[:, None], np.broadcast_to(grid, (alt.size, k))], axis=1)


def plan_targets(cand: ArrayLike, segments: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The plans' (first, second) target altitudes (N, P) from the candidates (N, C): one segment,
    P = C and the same target twice; two segments, P = C * C, every ordered pair (plan j * C + k:
    candidate j, then k), so the one-target plans (j == k, and j == 0 holding first) are among them."""
    cand = np.asarray(cand, dtype=np.float64)
    if segments == 1:
        return cand, cand
    if segments != 2:
        raise ValueError(f"eval.oracle.segments must be 1 or 2, got {segments}")
    n, c = cand.shape
    return np.repeat(cand, c, axis=1), np.tile(cand, (1, c))


def plan_scores(
    horizon_reward: ArrayLike, final_distance_km: ArrayLike, terminal_weight_per_km: float
) -> NDArray[np.float64]:
    """Score of each candidate (N, C): horizon reward minus the weighted final distance (km)."""
    return np.asarray(horizon_reward, dtype=np.float64) - terminal_weight_per_km * np.asarray(
        final_distance_km, dtype=np.float64
    )


def best_candidate(scores: ArrayLike) -> NDArray[np.int64]:
    """Index of the best candidate per balloon (N, C) -> (N,); ties go to the lowest index
    (column 0, holding the current altitude)."""
    return np.argmax(np.asarray(scores, dtype=np.float64), axis=1).astype(np.int64)


class OraclePolicy:
    """Receding-horizon altitude planner with the true (synthetic) winds; see the module doc."""

    name = "oracle"

    def __init__(self, synthetic: Any, forecast: Any, sim_cfg: SimConfig, cfg: OracleConfig) -> None:
        self.synthetic = synthetic
        self.forecast = forecast
        self.sim_cfg = sim_cfg
        self.cfg = cfg
        self.plan_cfg, self.plan_ratio = planner_sim_config(sim_cfg, cfg.plan_dt_s)
        max_move_m = max(sim_cfg.ascend_ms.mean, sim_cfg.descend_ms.mean) * self.plan_cfg.dt_s
        self.plan_tolerance_m = max(cfg.tolerance_m, 0.5 * max_move_m)
        self.target_m: NDArray[np.float64] | None = None
        self._planner: Any = None
        self._steps_taken = 0

    def reset(self, sim: Any) -> None:
        """New batch: plan afresh at the first step."""
        self.target_m = None
        self._steps_taken = 0

    def _planner_for(self, n: int) -> Any:
        from hab.sim import BatchSimulator

        if self._planner is None or self._planner.n != n:
            # deterministic: mean vertical speeds, no draws (the generator is never used)
            self._planner = BatchSimulator(
                self.synthetic, self.forecast, self.plan_cfg, n, np.random.default_rng(0), deterministic=True
            )
        return self._planner

    def plan(self, sim: Any) -> NDArray[np.float64]:
        """Best (first) target altitude (m) of every balloon of `sim` over the coming horizon."""
        return self.plan_scored(sim)[0]

    def plan_scored(self, sim: Any) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """`plan`'s targets (m) and each balloon's best plan score (horizon reward, less the
        weighted final distance)."""
        n = sim.n
        cand = candidate_altitudes(sim.alt, self.cfg.candidates, self.sim_cfg.altitude_min_m, self.sim_cfg.altitude_max_m)
        first, second = plan_targets(cand, self.cfg.segments)
        c = first.shape[1]
        planner = self._planner_for(n * c)
        planner.set_state(branch_state(sim.get_state(), c), restore_rng=False)
        remaining = int(self.sim_cfg.steps - np.max(sim.steps))
        horizon = max(1, -(-min(self.cfg.horizon_steps, remaining) // self.plan_ratio))  # planner steps
        switch = horizon if self.cfg.segments == 1 else -(-horizon // 2)  # the second target's first step
        total = np.zeros(n * c)
        dist = np.zeros(n * c)
        for k in range(horizon):
            targets = (first if k < switch else second).reshape(-1)  # balloon-major: row i * c + j
            actions = altitude_actions(planner.alt, targets, self.plan_tolerance_m)
            _, reward, _, info = planner.step(actions)
            total += reward * self.plan_ratio  # in simulator-step units
            dist = info["distance_km"]
        scores = plan_scores(total.reshape(n, c), np.asarray(dist).reshape(n, c), self.cfg.terminal_weight_per_km)
        best = best_candidate(scores)
        rows = np.arange(n)
        return first[rows, best], scores[rows, best]

    def act(self, obs: NDArray[np.floating], sim: Any) -> NDArray[np.int64]:
        """Actions (N,) of the altitude controller toward the planned target, replanning every
        `replan_steps` steps."""
        if self.target_m is None or self._steps_taken % self.cfg.replan_steps == 0:
            self.target_m = self.plan(sim)
        self._steps_taken += 1
        return altitude_actions(sim.alt, self.target_m, self.cfg.tolerance_m)


def branch_state(state: Any, copies: int) -> Any:
    """The simulator state (`hab.sim.core.SimState`) of N balloons repeated `copies` times each
    (balloon-major: copy j of balloon i at i * copies + j), for one batched rollout of all
    candidates. The generator state is kept as is (the planner is deterministic)."""
    return dataclasses.replace(
        state,
        X=np.repeat(state.X, copies, axis=1),
        obs=np.repeat(state.obs, copies, axis=0),
        started=np.repeat(state.started, copies, axis=0),
        history=None if state.history is None else np.repeat(state.history, copies, axis=1),
    )
