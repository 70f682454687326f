"""The oracle planner: it knows the synthetic winds (the truth) and plans ahead with them.

An upper bound on what a policy can reach from the same starts (none of the published systems
report one). Its search, `RecedingHorizonSearch`, takes the winds its look-ahead flies in as a
parameter: the oracle's are the synthetic winds; the forecast planner (`hab.agents.planner`) flies
the same search in the forecast corrected by what the balloon measured. Receding horizon over
altitude plans:

- every `replan_steps` (R) steps, for every balloon, the candidates are its current altitude
  (hold) and `candidates` (K) altitudes evenly spread over [altitude_min_m, altitude_max_m];
- a plan is flown `horizon_steps` (H) simulator steps ahead (or to the end of the episode) by the
  go-to-altitude controller (`hab.agents.policies.altitude_actions`) in the batched simulator with
  the synthetic winds and *mean* vertical speeds (`deterministic=True`): all balloons x plans in
  one batched rollout, branched from the real simulator's state (`get_state`). The rollout steps
  `plan_dt_s` (default 300 s, five simulator steps) at a time, with a hold band wide enough (half
  the largest vertical move of a planner step) that the controller does not overshoot;
- with `segments: 1` a plan is one target held for the whole horizon (K + 1 plans);
- with `segments: S` > 1 the horizon is cut into S equal segments and a plan is a target per
  segment, searched by beam search: every plan kept so far (at first the start) is extended by
  every candidate of its balloon at the segment's start (its altitude there, and the K levels),
  flown to the segment's end, and the `beam` (B) best per balloon are kept. `beam` >= K + 1 keeps
  every plan (two segments: all (K + 1)^2 ordered pairs). The one-target plans are scored too and
  compete with the beam's, so the best plan never scores below the one-segment search's;
- the plan with the highest horizon reward minus `terminal_weight_per_km` times its final
  distance (km) wins, and the controller flies it in the real (noisy) simulator until the next
  replan: toward its first target, and toward the next one from the step its segment starts
  (when segments are shorter than the replanning interval).

Cost in planner balloon-steps per replan and balloon, with C = K + 1 and P = H / (plan_dt_s /
dt_s) planner steps: C * P for one segment; with S segments of P / S steps, C * P / S for the
first, min(B, C^s) * C * P / S for segment s + 1, and C * P for the one-target plans (the default,
one segment: 10 * 24 = 240 per 30 replanned steps, i.e. 8 times the episode's own balloon-steps).
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hab.agents.policies import altitude_actions
from hab.core.config import OracleConfig, SimConfig
from hab.sim.dynamics import ALT, DIST

if TYPE_CHECKING:
    from hab.sim.core import BatchSimulator, SimState
    from hab.winds.lookup import ForecastWinds, SyntheticWinds


def planner_sim_config(cfg: SimConfig, plan_dt_s: float) -> tuple[SimConfig, int]:
    """The look-ahead simulator's config (time step `plan_dt_s` rounded to a whole number of
    `cfg.dt_s` steps, s) and that number of simulator steps per planner step."""
    ratio = max(1, round(plan_dt_s / cfg.dt_s))
    return cfg.with_("dt_s", cfg.dt_s * ratio), int(ratio)


def candidate_altitudes(alt_m: ArrayLike, k: int, alt_min_m: float, alt_max_m: float) -> NDArray[np.float64]:
    """(N, k + 1) target altitudes (m): column 0 each balloon's current altitude (hold), then
    `k` altitudes evenly spaced over [alt_min_m, alt_max_m] (ends included)."""
    alt = np.asarray(alt_m, dtype=np.float64).reshape(-1)
    grid = np.linspace(alt_min_m, alt_max_m, k)
    return np.concatenate([alt[:, None], np.broadcast_to(grid, (alt.size, k))], axis=1)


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


class RecedingHorizonSearch:
    """Receding-horizon altitude planner whose look-ahead flies in `winds` (a
    `hab.winds.lookup.SyntheticWinds`: what moves the look-ahead's balloons), with `forecast` the
    column the look-ahead's observation reads; see the module doc. Subclasses may correct the
    look-ahead's winds per balloon (`_measure` at each replan, `_adjust` after each look-ahead step)."""

    name = "receding_horizon"

    def __init__(self, winds: SyntheticWinds, forecast: ForecastWinds, sim_cfg: SimConfig, cfg: OracleConfig) -> None:
        self.winds = winds
        self.forecast = forecast
        self.sim_cfg = sim_cfg
        self.cfg = cfg
        self.plan_cfg, self.plan_ratio = planner_sim_config(sim_cfg, cfg.plan_dt_s)
        max_move_m = max(sim_cfg.ascend_ms.mean, sim_cfg.descend_ms.mean) * self.plan_cfg.dt_s
        self.plan_tolerance_m = max(cfg.tolerance_m, 0.5 * max_move_m)
        self.targets_m: NDArray[np.float64] | None = None  # (N, S): the plan's target per segment
        self.switch_steps: NDArray[np.int64] = np.zeros(1, dtype=np.int64)  # segment starts (simulator steps)
        self._planners: dict[int, BatchSimulator] = {}
        self._steps_taken = 0

    def reset(self, sim: BatchSimulator) -> None:
        """New batch: plan afresh at the first step."""
        self.targets_m = None
        self._steps_taken = 0

    def _planner_for(self, n: int) -> BatchSimulator:
        """The look-ahead simulator of `n` balloons (one per size the search uses, kept)."""
        from hab.sim import BatchSimulator

        if n not in self._planners:
            # deterministic: mean vertical speeds, no draws (the generator is never used)
            self._planners[n] = BatchSimulator(
                self.winds, self.forecast, self.plan_cfg, n, np.random.default_rng(0), deterministic=True
            )
        return self._planners[n]

    def plan(self, sim: BatchSimulator) -> NDArray[np.float64]:
        """Best (first) target altitude (m) of every balloon of `sim` over the coming horizon."""
        return self.plan_full(sim)[0][:, 0]

    def plan_full(self, sim: BatchSimulator) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.float64]]:
        """Each balloon's best plan: its target per segment (N, S) (m), the simulator step (from
        now) at which each segment starts (S,), and its score (horizon reward, less the weighted
        final distance)."""
        remaining = int(self.sim_cfg.steps - np.max(sim.steps))
        horizon = max(1, -(-min(self.cfg.horizon_steps, remaining) // self.plan_ratio))  # planner steps
        state = sim.get_state()
        self._measure(state)
        first, score = self._beam(state, np.array([0, horizon]))  # the one-target plans
        segments = min(self.cfg.segments, horizon)
        if segments == 1:
            return first, np.zeros(1, dtype=np.int64), score
        bounds = np.linspace(0, horizon, segments + 1).round().astype(np.int64)
        plans, beam_score = self._beam(state, bounds)
        better = beam_score > score  # ties keep the one-target plan
        targets = np.where(better[:, None], plans, first)
        return targets, bounds[:-1] * self.plan_ratio, np.where(better, beam_score, score)

    def _measure(self, state: SimState) -> None:
        """Hook at each replan, with the real simulator's state (`SimState`) of the balloons planned
        for: the oracle needs nothing (its look-ahead flies in the true winds)."""

    def _adjust(self, planner: BatchSimulator, n: int) -> None:
        """Hook after each look-ahead step of `planner` (a `BatchSimulator` of branches of the `n`
        balloons planned for, balloon-major): the oracle changes nothing."""

    def _candidates(self, alt_m: NDArray[np.float64]) -> NDArray[np.float64]:
        return candidate_altitudes(alt_m, self.cfg.candidates, self.sim_cfg.altitude_min_m, self.sim_cfg.altitude_max_m)

    def _fly(self, state: SimState, targets: NDArray[np.float64], steps: int, n: int
             ) -> tuple[BatchSimulator, NDArray[np.float64]]:
        """Fly the balloons of `state` (branches of `n` balloons, balloon-major) toward `targets` (m,
        one per balloon) for `steps` planner steps; the planner (its state at the end) and each
        balloon's reward (in simulator-step units)."""
        planner = self._planner_for(state.n)
        planner.set_state(state, restore_rng=False)
        total = np.zeros(state.n)
        for _ in range(steps):
            actions = altitude_actions(planner.alt, targets, self.plan_tolerance_m)
            _, reward, _, _ = planner.step(actions, with_obs=False)  # the rollout needs no observation
            self._adjust(planner, n)
            total += reward * self.plan_ratio
        return planner, total

    def _beam(self, state: SimState, bounds: NDArray[np.int64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Best plan per balloon of the beam search over the segments [bounds[s], bounds[s + 1])
        (planner steps; see the module doc): its targets (N, S) (m) and score. One segment is the
        one-target search."""
        n, segments = state.n, bounds.size - 1
        plans = np.zeros((n, 1, 0))  # the targets of each kept plan so far (n, b, s)
        reward = np.zeros((n, 1))
        for s in range(segments):
            if s > 0:  # keep the `beam` best plans so far, and branch from where each ended
                keep = np.sort(np.argsort(-scores, axis=1, kind="stable")[:, : self.cfg.beam], axis=1)
                rows = np.arange(n)[:, None]
                plans, reward = plans[rows, keep], reward[rows, keep]
                state = select_state(planner.get_state(), (rows * scores.shape[1] + keep).reshape(-1))
            b = reward.shape[1]
            cand = self._candidates(state.X[ALT])  # (n * b, c): the kept plans' own altitudes, and the levels
            c = cand.shape[1]
            planner, total = self._fly(branch_state(state, c), cand.reshape(-1), int(bounds[s + 1] - bounds[s]), n)
            reward = np.repeat(reward, c, axis=1) + total.reshape(n, b * c)  # plan (j, k) at j * c + k
            plans = np.concatenate([np.repeat(plans, c, axis=1), cand.reshape(n, b * c, 1)], axis=2)
            scores = plan_scores(reward, planner.X[DIST].reshape(n, b * c), self.cfg.terminal_weight_per_km)
        rows = np.arange(n)
        best = best_candidate(scores)
        return plans[rows, best], scores[rows, best]

    def act(self, obs: NDArray[np.floating], sim: BatchSimulator) -> NDArray[np.int64]:
        """Actions (N,) of the altitude controller toward the target of the plan's current segment,
        replanning every `replan_steps` steps."""
        since = self._steps_taken % self.cfg.replan_steps
        if self.targets_m is None or since == 0:
            self.targets_m, self.switch_steps, _ = self.plan_full(sim)
        segment = int(np.searchsorted(self.switch_steps, since, side="right")) - 1
        self._steps_taken += 1
        return altitude_actions(sim.alt, self.targets_m[:, segment], self.cfg.tolerance_m)


class OraclePolicy(RecedingHorizonSearch):
    """Receding-horizon altitude planner with the true (synthetic) winds; see the module doc."""

    name = "oracle"

    def __init__(self, synthetic: SyntheticWinds, forecast: ForecastWinds, sim_cfg: SimConfig,
                 cfg: OracleConfig) -> None:
        super().__init__(synthetic, forecast, sim_cfg, cfg)
        self.synthetic = synthetic


def branch_state(state: SimState, copies: int) -> SimState:
    """The simulator state (`hab.sim.core.SimState`) of N balloons repeated `copies` times each
    (balloon-major: copy j of balloon i at i * copies + j), for one batched rollout of all
    candidates. The generator state is kept as is (the planner is deterministic)."""
    return select_state(state, np.repeat(np.arange(state.n), copies))


def select_state(state: SimState, idx: NDArray[np.int64]) -> SimState:
    """The simulator state of the balloons `idx` of `state`, in that order (generator state kept)."""
    return dataclasses.replace(
        state,
        X=state.X[:, idx],
        obs=state.obs[idx],
        started=state.started[idx],
        history=None if state.history is None else state.history[:, idx],
    )
