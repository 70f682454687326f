"""The forecast planner: the oracle's receding-horizon search, planned on what the DQN observes.

What a balloon operator would fly instead of a network (Loon's controller before its learned one
was of this kind): `hab.agents.oracle.RecedingHorizonSearch` with the look-ahead flown in

- the forecast cube, the very one the simulator shows the DQN (`forecast_winds`: each column's
  levels interpolated linearly in altitude onto a `GRID_STEP_M` grid over the flight range, held
  constant beyond the lowest and highest level, read in time as the forecast is);
- corrected by the winds the balloon has measured: the wind it moves with now (its GPS velocity,
  the `distance`/`bearing` entries' source) at its present altitude, and, with `sim.observation:
  history`, the ground velocity and altitude of each decision the observation holds (the last
  `sim.history_steps`, `sim.control_interval_steps` steps apart). At each replan the offset of each
  measurement from the forecast at the balloon's present position and the measured altitude,
  d_j = measured_j - forecast(z_j), is kept, and a look-ahead balloon at altitude z, `dt` seconds
  into the look-ahead, moves with forecast(z) + d_j* exp(-|z - z_j*| / measured_decay_m)
  exp(-dt / measured_decay_s), j* the measurement nearest in altitude (`correction`). At a
  measured altitude, now, that is the measured wind: the measurement replaces the forecast there.

It decides when the DQN does (`DecidingPlannerPolicy`, the default): at each of the DQN's decisions,
every `sim.control_interval_steps` simulator steps, its action is the go-to-altitude controller's
toward its plan's first target, held until the next decision, as the DQN's is; it searches afresh
every ceil(`replan_steps` / `control_interval_steps`) decisions (`decision_interval`) and at every
new episode (`PlannerDecisions`). With `eval.forecast_planner.every_step` it acts at every
simulator step instead (`ForecastPlannerPolicy.act`, the oracle's way): more control than the DQN
has, so not the comparison for a learner deciding every 10 minutes. The same decisions teach
(`hab.agents.demonstrations`) and advise (`hab.agents.planner_advice`) the DQN.

It never reads the synthetic (true) winds: its builder gets the forecast only, and what it reads
of the real simulator is its state (`get_state`: position, altitude, the wind it moves with now,
the history memory of the observation), i.e. what the balloon measures
(`tests/test_planner.py` perturbs the true winds off the balloons' paths and checks that the
flights are unchanged, where the oracle's change).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hab.agents.oracle import RecedingHorizonSearch
from hab.agents.policies import HeldDecisions, altitude_actions
from hab.core.config import ForecastPlannerConfig, SimConfig
from hab.sim.dynamics import ALT, LAT, LON, T, WU, WV
from hab.winds.lookup import ForecastWinds, SyntheticWinds

if TYPE_CHECKING:
    from hab.sim.core import BatchSimulator, SimState

GRID_STEP_M = 250.0  # altitude step of the forecast's winds on a grid (the synthetic cube's is 250 m)


def forecast_winds(forecast: ForecastWinds, alt_min_m: float, alt_max_m: float,
                   step_m: float = GRID_STEP_M) -> SyntheticWinds:
    """The forecast as winds a simulator can fly in: u, v (m/s) of each (time, lat, lon) column
    interpolated linearly in altitude between its levels (held constant beyond the ends) onto
    altitudes `alt_min_m`..`alt_max_m` (m, `step_m` apart, ends included), on the forecast's time,
    latitude and longitude axes, read in time as the forecast is (linear or previous snapshot)."""
    n = int(np.ceil((alt_max_m - alt_min_m) / step_m - 1e-9)) + 1
    grid = alt_min_m + step_m * np.arange(n)
    grid[-1] = max(grid[-1], alt_max_m)
    alt = forecast.altitude.astype(np.float64)  # (T, L, Y, X), levels ascending in altitude
    order = np.argsort(alt, axis=1)
    alt = np.take_along_axis(alt, order, axis=1)
    u = np.take_along_axis(forecast.u, order, axis=1)
    v = np.take_along_axis(forecast.v, order, axis=1)
    levels = alt.shape[1]
    shape = (alt.shape[0], n, alt.shape[2], alt.shape[3])
    gu = np.empty(shape, dtype=np.float32)
    gv = np.empty(shape, dtype=np.float32)
    for g, z in enumerate(grid):
        k = np.clip((alt <= z).sum(axis=1) - 1, 0, levels - 2)[:, None]  # level below z (T, 1, Y, X)
        z0 = np.take_along_axis(alt, k, axis=1)[:, 0]
        z1 = np.take_along_axis(alt, k + 1, axis=1)[:, 0]
        w = np.clip((z - z0) / np.maximum(z1 - z0, 1e-6), 0.0, 1.0)
        for src, dst in ((u, gu), (v, gv)):
            a = np.take_along_axis(src, k, axis=1)[:, 0]
            b = np.take_along_axis(src, k + 1, axis=1)[:, 0]
            dst[:, g] = a + w * (b - a)
    winds = SyntheticWinds(forecast.t_s, grid, forecast.lat, forecast.lon, gu, gv,
                           start_time=forecast.start_time, real_time=forecast.real_time,
                           source=f"{forecast.source} (on altitudes)")
    winds.prm[0, 4] = forecast.prm[0, 4]  # the forecast's time interpolation
    return winds


def measurements(state: SimState, history_steps: int, interval_steps: int) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """What each balloon of a simulator state (`hab.sim.SimState`) has measured: altitude (m) and
    wind u, v (m/s) now, then at the end of each older decision its history observation holds
    (`history_steps` of them, `interval_steps` simulator steps apart), each (N, J); and which of
    them exist (N, J) (a decision not made yet does not)."""
    X = state.X
    alt, u, v, ok = [X[ALT]], [X[WU]], [X[WV]], [np.ones(state.n, dtype=bool)]
    past = state.history
    if past is not None:  # the history observation's memory (none with another observation)
        for j in range(1, history_steps):
            c = j * interval_steps
            if c >= past.shape[2]:
                break
            ok.append(past[0, :, c] >= 0)
            u.append(past[1, :, c])
            v.append(past[2, :, c])
            alt.append(past[3, :, c])
    return np.stack(alt, 1), np.stack(u, 1), np.stack(v, 1), np.stack(ok, 1)


def correction(alt_m: ArrayLike, meas_alt_m: ArrayLike, offset: ArrayLike, valid: ArrayLike, elapsed_s: ArrayLike,
               decay_m: float, decay_s: float) -> NDArray[np.float64]:
    """The correction (u, v m/s, (M, 2)) added to the forecast of balloons at `alt_m` (M,),
    `elapsed_s` (M,) into the look-ahead: the offset (measured - forecast, (M, J, 2)) of the valid
    measurement nearest in altitude (`meas_alt_m` (M, J)), times exp(-|dz| / decay_m)
    exp(-dt / decay_s); 0 where a decay is 0 or no measurement is valid."""
    alt = np.asarray(alt_m, dtype=np.float64)
    if decay_m <= 0.0 or decay_s <= 0.0:
        return np.zeros((alt.size, 2))
    dz = np.where(valid, np.abs(np.asarray(meas_alt_m, dtype=np.float64) - alt[:, None]), np.inf)
    j = np.argmin(dz, axis=1)
    rows = np.arange(alt.size)
    near = dz[rows, j]
    found = np.isfinite(near)
    weight = np.where(found, np.exp(-np.where(found, near, 0.0) / decay_m), 0.0)
    weight *= np.exp(-np.maximum(np.asarray(elapsed_s, dtype=np.float64), 0.0) / decay_s)
    return weight[:, None] * np.asarray(offset, dtype=np.float64)[rows, j]


class ForecastPlannerPolicy(RecedingHorizonSearch):
    """The oracle's search in the forecast corrected by the balloon's measurements; see the module doc."""

    name = "forecast_planner"

    def __init__(self, forecast: ForecastWinds, sim_cfg: SimConfig, cfg: ForecastPlannerConfig) -> None:
        super().__init__(forecast_winds(forecast, sim_cfg.altitude_min_m, sim_cfg.altitude_max_m), forecast,
                         sim_cfg, cfg)
        self.history_steps = int(sim_cfg.history_steps) if sim_cfg.observation == "history" else 0
        self._meas: tuple[NDArray, ...] | None = None

    def _measure(self, state: SimState) -> None:
        """Keep each balloon's measurements and their offsets from the forecast (see the module doc)."""
        alt, u, v, ok = measurements(state, self.history_steps, int(self.sim_cfg.control_interval_steps))
        X = state.X
        shape = alt.shape
        rep = lambda row: np.repeat(row[:, None], shape[1], axis=1).reshape(-1)  # noqa: E731
        fu, fv = self.winds.wind(rep(X[T]), alt.reshape(-1), rep(X[LAT]), rep(X[LON]))
        offset = np.stack([u - fu.reshape(shape), v - fv.reshape(shape)], axis=2)  # (N, J, 2)
        self._meas = (alt, offset, ok, X[T].copy())

    def _adjust(self, planner: BatchSimulator, n: int) -> None:
        """Add the measured correction to the wind each look-ahead balloon moves with next."""
        if self._meas is None:
            return
        alt, offset, ok, t0 = self._meas
        owner = np.arange(planner.n) // (planner.n // n)
        X = planner.X
        c = correction(X[ALT], alt[owner], offset[owner], ok[owner], X[T] - t0[owner], self.cfg.measured_decay_m,
                       self.cfg.measured_decay_s)
        X[WU] += c[:, 0]
        X[WV] += c[:, 1]


def decision_interval(replan_steps: int, control_interval_steps: int) -> int:
    """Decisions between the planner's searches when it decides as the DQN does:
    ceil(replan_steps / control_interval_steps), at least 1."""
    return max(1, math.ceil(int(replan_steps) / max(int(control_interval_steps), 1)))


class PlannerDecisions:
    """The forecast planner's action (N,) at each of the DQN's decisions: toward its plan's first
    target, searched afresh every `decision_interval` decisions and after `reset`."""

    def __init__(self, planner: ForecastPlannerPolicy, control_interval_steps: int) -> None:
        self.planner = planner
        self.every = decision_interval(planner.cfg.replan_steps, control_interval_steps)
        self.target: NDArray[np.float64] | None = None
        self.decisions = 0

    def reset(self, sim: BatchSimulator) -> None:
        """New episodes: search afresh at the next decision."""
        self.planner.reset(sim)
        self.target = None
        self.decisions = 0

    def actions(self, sim: BatchSimulator) -> NDArray[np.int64]:
        """The action of every balloon of `sim` at this decision."""
        if self.target is None or self.decisions % self.every == 0:
            self.target = self.planner.plan(sim)
        self.decisions += 1
        return altitude_actions(sim.alt, self.target, self.planner.cfg.tolerance_m)


class DecidingPlannerPolicy(HeldDecisions):
    """The forecast planner deciding when the DQN does: every `interval_steps` simulator steps,
    the action held in between (`hab.agents.policies.HeldDecisions`)."""

    name = "forecast_planner"

    def __init__(self, planner: ForecastPlannerPolicy, interval_steps: int) -> None:
        self.decisions = PlannerDecisions(planner, interval_steps)
        self.interval_steps = int(interval_steps)

    def reset(self, sim: BatchSimulator | None) -> None:
        """Start a new batch on `sim`: the planner searches afresh at its first decision."""
        super().reset(sim)
        if sim is not None:
            self.decisions.reset(sim)

    def decide(self, obs: NDArray[np.floating]) -> NDArray[np.int64]:
        """The actions (N,) of one decision, on the simulator of the last `reset`."""
        assert self.sim is not None, "DecidingPlannerPolicy.decide before reset"
        return self.decisions.actions(self.sim)
