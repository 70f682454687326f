"""`BatchSimulator`: N station-keeping balloons stepped at once, all state in arrays.

The per-balloon work runs in the fused numba kernels of `hab.sim.dynamics`; this class holds the
arrays, draws the random numbers (one `numpy.random.Generator` per simulator) and validates.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hab.core.config import SimConfig
from hab.sim import dynamics as dyn
from hab.sim.episodes import Episodes, extent
from hab.sim.observation import observation_layout
from hab.sim.reward import cliff_tau_km, reward_code
from hab.winds.lookup import ForecastWinds, SyntheticWinds


@dataclass(frozen=True)
class SimState:
    """A copy of every state array of a simulator, for branching rollouts (see `get_state`).

    `X` is the (N_STATE, N) state matrix (rows named by `hab.sim.dynamics.STATE_ROWS`), `obs` the
    last observation, `started` which balloons have been reset, `rng_state` the generator's
    `bit_generator.state`, `history` the history observation's memory (4, N, span: action, ground
    u, v m/s and altitude m per simulator step, newest first; see `BatchSimulator`).
    """

    X: NDArray[np.float64]
    obs: NDArray[np.float32]
    started: NDArray[np.bool_]
    rng_state: dict[str, Any] = field(repr=False)
    history: NDArray[np.float64] | None = None

    @property
    def n(self) -> int:
        """Number of balloons."""
        return int(self.X.shape[1])


class BatchSimulator:
    """N balloons over one month's cubes: synthetic winds move them, the forecast is observed.

    `reset` starts balloons on new episodes, `step` advances all of them by `cfg.dt_s` seconds.
    With `deterministic=True` the vertical speeds are the actions' means (no noise draws): for
    planning rollouts. With `parallel=True` the step runs on numba's threads (`numba.set_num_threads`);
    the result is identical, the default single thread leaves the cores to the learner.
    """

    def __init__(
        self,
        synthetic: SyntheticWinds,
        forecast: ForecastWinds,
        cfg: SimConfig,
        n: int,
        rng: np.random.Generator,
        episodes: Episodes | None = None,
        deterministic: bool = False,
        parallel: bool = False,
    ) -> None:
        if n < 1:
            raise ValueError(f"BatchSimulator: n must be at least 1, got {n}")
        if episodes is not None and len(episodes) == 0:
            raise ValueError("BatchSimulator: the episode pool is empty")
        lo, hi = float(synthetic.alt_m[0]), float(synthetic.alt_m[-1])
        if cfg.altitude_min_m < lo or cfg.altitude_max_m > hi:
            raise ValueError(f"{synthetic.source}: altitudes {lo:.0f}-{hi:.0f} m do not cover the flight range "
                             f"{cfg.altitude_min_m:.0f}-{cfg.altitude_max_m:.0f} m of sim.altitude_*_m")
        if synthetic.start_time != forecast.start_time:
            raise ValueError(f"{synthetic.source} starts at {synthetic.start_time}, {forecast.source} at "
                             f"{forecast.start_time}: the cubes must share their time axis' origin")
        self.synthetic = synthetic
        self.forecast = forecast
        self.cfg = cfg
        self.n = int(n)
        self.rng = rng
        self.pool = episodes
        self.deterministic = bool(deterministic)
        self._kernel = dyn.step_kernel_parallel() if parallel else dyn.step_kernel
        self.extent = extent((synthetic, forecast))
        self.n_levels = forecast.n_levels
        # sim.observation: the paper's Table 2 entries, or those plus the recent actions and drift
        self.history_steps = int(cfg.history_steps) if cfg.observation == "history" else 0
        names, low, high = observation_layout(self.n_levels, cfg.observation, self.history_steps)
        self.obs_names = names
        self.obs_dim = len(self.obs_names)
        self.obs_low, self.obs_high = low, high
        # the history observation's memory, newest first, one column per simulator step, as far back
        # as the k-th last decision: rows action (-1: none), ground velocity u, v (m/s), altitude (m)
        self._interval = int(cfg.control_interval_steps)
        span = (self.history_steps - 1) * self._interval + 1 if self.history_steps else 0
        self._past = np.zeros((4, int(n), span))
        self._past[0] = -1.0
        par = np.zeros(dyn.N_PAR)
        par[dyn.P_DT] = cfg.dt_s
        par[dyn.P_ALT_LO] = cfg.altitude_min_m
        par[dyn.P_ALT_HI] = cfg.altitude_max_m
        par[dyn.P_MAX_STEPS] = cfg.steps
        par[dyn.P_HALF_ARENA] = cfg.arena_km / 2.0
        par[dyn.P_C_CLIFF] = cfg.c_cliff
        par[dyn.P_TAU] = cliff_tau_km(cfg.tau_km, cfg.cliff_base)
        par[dyn.P_R_IN] = cfg.inner_radius_km
        par[dyn.P_R_OUT] = cfg.radius_km
        par[dyn.P_REWARD] = reward_code(cfg.reward)
        par[dyn.P_OBSERVE] = dyn.OBSERVE_SYNTHETIC if cfg.observe == "synthetic" else dyn.OBSERVE_FORECAST
        par[dyn.P_ALT_MID] = 0.5 * (cfg.altitude_min_m + cfg.altitude_max_m)
        par[dyn.P_ALT_HALF] = 0.5 * (cfg.altitude_max_m - cfg.altitude_min_m)
        self.par = par
        self.speeds = dyn.speed_table((cfg.ascend_ms.mean, cfg.ascend_ms.sd), (cfg.descend_ms.mean, cfg.descend_ms.sd),
                                      (cfg.stay_ms.mean, cfg.stay_ms.sd))
        self.X = np.zeros((dyn.N_STATE, self.n))
        self._obs = np.zeros((self.n, self.obs_dim), dtype=np.float32)
        self._stale = False  # a with_obs=False step has not composed self._obs
        self._out = np.zeros((dyn.N_OUT, self.n))
        self._started = np.zeros(self.n, dtype=bool)
        self._all_started = False
        self._col = np.zeros((3, self.n, self.n_levels))
        self._cubes = (synthetic.uv, synthetic.ax, synthetic.prm, forecast.packed, forecast.ax, forecast.prm)

    # -- state views (m, deg, s since cube start) -------------------------------------------
    lat = property(lambda self: self.X[dyn.LAT], doc="Latitude of each balloon (deg N).")
    lon = property(lambda self: self.X[dyn.LON], doc="Longitude of each balloon (deg E).")
    alt = property(lambda self: self.X[dyn.ALT], doc="Altitude of each balloon (m).")
    t = property(lambda self: self.X[dyn.T], doc="Time of each balloon (s since the cubes' start).")
    wind_u = property(lambda self: self.X[dyn.WU], doc="Synthetic u at each balloon now (m/s).")
    wind_v = property(lambda self: self.X[dyn.WV], doc="Synthetic v at each balloon now (m/s).")
    target_lat = property(lambda self: self.X[dyn.TLAT], doc="Latitude of each target (deg N).")
    target_lon = property(lambda self: self.X[dyn.TLON], doc="Longitude of each target (deg E).")
    distance_km = property(lambda self: self.X[dyn.DIST], doc="Distance to the target (km).")
    total_reward = property(lambda self: self.X[dyn.TOTAL], doc="Reward summed over the episode so far.")

    @property
    def steps(self) -> NDArray[np.int64]:
        """Steps taken in each balloon's episode."""
        return self.X[dyn.STEPS].astype(np.int64)

    def twr(self, radius_km: int) -> NDArray[np.float64]:
        """Time within `radius_km` (25, 50 or 75) as a fraction of the steps so far (0 before any)."""
        row = {25: dyn.N25, 50: dyn.N50, 75: dyn.N75}[int(radius_km)]
        return self.X[row] / np.maximum(self.X[dyn.STEPS], 1.0)

    def episodes(self) -> Episodes:
        """The episodes the balloons are flying now."""
        X = self.X
        return Episodes(X[dyn.TLAT].copy(), X[dyn.TLON].copy(), X[dyn.T0].copy(), X[dyn.ALT0].copy())

    # -- the three verbs ----------------------------------------------------------------------
    def reset(self, idx: ArrayLike | None = None, episodes: Episodes | None = None) -> NDArray[np.float32]:
        """Start balloons `idx` (all when None; ints or a boolean mask) on new episodes; obs (N, obs_dim).

        The episodes are `episodes` when given (one per reset balloon), else drawn uniformly from
        the pool given at construction, else sampled with `Episodes.sample`.
        """
        ids = self._indices(idx)
        k = ids.shape[0]
        if episodes is not None:
            if len(episodes) != k:
                raise ValueError(f"reset: {len(episodes)} episodes given for {k} balloons")
            ep = episodes
        elif self.pool is not None:
            ep = self.pool.take(self.rng.integers(0, len(self.pool), size=k))
        else:
            ep = Episodes.sample((self.synthetic, self.forecast), self.cfg, k, self.rng)
        self._check_episodes(ep)
        dyn.reset_kernel(ids, ep.target_lat, ep.target_lon, ep.t0_s, ep.alt0_m, self.X, *self._cubes[:3])
        self._started[ids] = True
        self._past[:, ids] = 0.0
        self._past[0, ids] = -1.0
        self._observe(ids)
        return self._obs.copy()

    def step(
        self, actions: ArrayLike, with_obs: bool = True, hold: int = 1
    ) -> tuple[NDArray[np.float32] | None, NDArray[np.float64], NDArray[np.bool_], dict[str, NDArray]]:
        """Advance every balloon with `actions` (N,) in {0 descend, 1 stay, 2 ascend}, held for up to
        `hold` steps: it stops after the step in which any balloon's episode ends.

        Returns obs (N, obs_dim) float32, reward (N,) (summed over the steps taken), done (N,) (the
        episode reached `cfg.steps`: a time limit, i.e. truncation) and info, a dict of (N,) arrays
        after the last step: `distance_km`, `within_25/50/75` (bool), and the episode's
        accumulators `steps`, `twr25/50/75`, `total_reward`; `max_distance_km` is the largest
        distance after any of the steps taken. Done balloons are not reset here (call
        `reset(done)`). With `with_obs=False` obs is None and the observation is composed only when
        asked for (`observe`, `get_state`). Holding for `hold` steps gives exactly what `hold` calls
        of one step each give (the same noise draws, rewards summed in order).
        """
        a = np.asarray(actions)
        if a.dtype.kind not in "iu":
            raise TypeError(f"step: actions must be integers, got dtype {a.dtype}")
        if a.size != self.n:
            raise ValueError(f"step: {a.size} actions for {self.n} balloons")
        if hold < 1:
            raise ValueError(f"step: hold must be at least 1 step, got {hold}")
        a = np.ascontiguousarray(a.reshape(self.n), dtype=np.int64)
        if not self._all_started:
            self._all_started = bool(self._started.all())
            if not self._all_started:
                raise RuntimeError("step: reset every balloon before stepping")
        if self.deterministic:
            noise = np.zeros((hold, self.n))
        else:
            before = self.rng.bit_generator.state if hold > 1 else None
            noise = self.rng.standard_normal((hold, self.n))
        out = self._out
        taken = self._kernel(a, noise, self.speeds, self.par, self.X, *self._cubes, out, self._past)
        if taken < 0:
            bad = -1 - taken
            raise ValueError(f"step: action {a[bad]} of balloon {bad}: actions must be 0 (descend), 1 (stay) "
                             "or 2 (ascend)")
        if taken < hold and not self.deterministic:
            # an episode ended early: draw only the steps taken, as one step at a time would have
            self.rng.bit_generator.state = before
            self.rng.standard_normal((taken, self.n))
        self._stale = True
        if with_obs:
            self._fresh()
        X = self.X
        flags = out[dyn.O_DONE:dyn.O_W75 + 1] > 0.5
        acc = X[dyn.STEPS:dyn.TOTAL + 1].copy()  # steps, n25, n50, n75, total
        twr = acc[1:4] / acc[0]
        info = {
            "distance_km": X[dyn.DIST].copy(),
            "within_25": flags[1],
            "within_50": flags[2],
            "within_75": flags[3],
            "steps": acc[0].astype(np.int64),
            "twr25": twr[0],
            "twr50": twr[1],
            "twr75": twr[2],
            "total_reward": acc[4],
            "max_distance_km": out[dyn.O_MAXD].copy(),
        }
        return (self._obs.copy() if with_obs else None), out[dyn.O_REWARD].copy(), flags[0], info

    def observe(self) -> NDArray[np.float32]:
        """The current observation (N, obs_dim) float32 (docs/simulator.md for the layout)."""
        if not self._started.all():
            raise RuntimeError("observe: reset every balloon first")
        self._fresh()
        return self._obs.copy()

    def _fresh(self) -> None:
        """Compose the observation if a `with_obs=False` step left it out."""
        if self._stale:
            self._observe(np.arange(self.n, dtype=np.int64))

    def column(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """The observed wind column (u, v m/s; altitude m), each (N, L), as of the last observation."""
        col = self._col.copy()
        return col[0], col[1], col[2]

    # -- branching -------------------------------------------------------------------------------
    def get_state(self) -> SimState:
        """A copy of all state, including the generator's state (see `set_state`)."""
        self._fresh()
        return SimState(self.X.copy(), self._obs.copy(), self._started.copy(),
                        copy.deepcopy(self.rng.bit_generator.state), self._past.copy())

    def set_state(self, state: SimState, restore_rng: bool = True) -> None:
        """Restore a `get_state` copy (of a simulator with the same N).

        With `restore_rng` (the default) the generator returns to its state at `get_state`, so
        a replay from the branch point draws the same vertical-speed noise; pass False to let the
        stream run on (independent noise per branch), or use `deterministic=True` for none.
        """
        if state.n != self.n:
            raise ValueError(f"set_state: state of {state.n} balloons for a simulator of {self.n}")
        self.X[...] = state.X
        self._obs = state.obs.copy()
        if state.history is not None and state.history.shape == self._past.shape:
            self._past[...] = state.history
        self._started[...] = state.started
        self._all_started = bool(state.started.all())
        if restore_rng:
            self.rng.bit_generator.state = copy.deepcopy(state.rng_state)
        self._observe(np.flatnonzero(self._started))

    # -- helpers --------------------------------------------------------------------------------
    def _indices(self, idx: ArrayLike | None) -> NDArray[np.int64]:
        if idx is None:
            return np.arange(self.n, dtype=np.int64)
        a = np.asarray(idx)
        if a.dtype == bool:
            if a.shape != (self.n,):
                raise ValueError(f"reset: boolean mask of shape {a.shape} for {self.n} balloons")
            return np.flatnonzero(a).astype(np.int64)
        a = np.ascontiguousarray(a.reshape(-1), dtype=np.int64)
        if a.size and (a.min() < 0 or a.max() >= self.n):
            raise ValueError(f"reset: balloon indices out of range 0..{self.n - 1}")
        return a

    def _check_episodes(self, ep: Episodes) -> None:
        ext = self.extent
        end = ep.t0_s + self.cfg.steps * self.cfg.dt_s
        tol = 1e-6
        bad = ((ep.t0_s < ext.t_s[0] - tol) | (end > ext.t_s[1] + tol)
               | (ep.target_lat < ext.lat[0]) | (ep.target_lat > ext.lat[1])
               | (ep.target_lon < ext.lon[0]) | (ep.target_lon > ext.lon[1]))
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise ValueError(f"reset: episode {i} (target {ep.target_lat[i]:.3f}, {ep.target_lon[i]:.3f} deg, "
                             f"t0 {ep.t0_s[i]:.0f} s) does not fit in the cubes {ext}")

    def _observe(self, ids: NDArray[np.int64]) -> None:
        """Compose the observation of balloons `ids` (of all of them while a held step left it stale)."""
        if self._stale:
            ids = np.arange(self.n, dtype=np.int64)
        dyn.observe_kernel(ids, self.par, self.X, *self._cubes, self._obs, self._col, self._past,
                           self.history_steps, self._interval)
        self._stale = False
