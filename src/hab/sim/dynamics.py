"""The fused numba kernels of the batched simulator: move, look up, reward and observe N balloons.

All per-balloon state lives in one float64 matrix `X` of shape (N_STATE, N), one row per
quantity (row indices below), so that a copy of the state is one array copy and numpy views of
a row are contiguous. Scalar settings travel in the float64 vector `par` (indices `P_*`).

One step of balloon i (explicit Euler over `dt`):
1. vertical speed w (m/s, drawn by the caller: mean[a] + sd[a] * z, z ~ N(0, 1), z = 0 when
   deterministic), altitude += w * dt, clamped to [altitude_min_m, altitude_max_m];
2. horizontal move with the synthetic wind (WU, WV) looked up at the balloon's position and time at
   the START of the step (the wind it moves with for the whole step);
3. time += dt; the synthetic wind at the new position and time is looked up and kept (it is the
   balloon's velocity for the observation and the wind of the next step);
4. distance to the target, reward, the within-25/50/75 km counters, the history memory
   (`sim.observation: history`).

The step kernel repeats this `hold` times with the same actions (the learned controller holds its
action for `sim.control_interval_steps` steps), summing the rewards, and stops after the step in
which any episode ends. The observation (the paper's entries and the history) is composed once, by
`observe_kernel`, after the last step: the steps inside a held action need only the distance.
"""

from __future__ import annotations

import numba
import numpy as np

from hab.core.jit import cached_njit
from hab.sim.actions import N_ACTIONS
from hab.sim.geometry import move, range_home
from hab.sim.observation import N_HEAD, remember, write_history, write_obs
from hab.sim.reward import reward_at
from hab.winds.lookup import forecast_column_at, synthetic_uv_at

# Rows of the state matrix X.
LAT, LON, ALT, T, WU, WV, TLAT, TLON, T0, ALT0, STEPS, N25, N50, N75, TOTAL, DIST = range(16)
N_STATE = 16
STATE_ROWS = ("lat", "lon", "alt", "t", "wind_u", "wind_v", "target_lat", "target_lon", "t0_s", "alt0_m",
              "steps", "n25", "n50", "n75", "total_reward", "distance_km")

# Entries of the parameter vector par.
(P_DT, P_ALT_LO, P_ALT_HI, P_MAX_STEPS, P_HALF_ARENA, P_C_CLIFF, P_TAU, P_R_IN, P_R_OUT, P_REWARD,
 P_OBSERVE, P_ALT_MID, P_ALT_HALF) = range(13)
N_PAR = 13
OBSERVE_FORECAST, OBSERVE_SYNTHETIC = 0, 1
TWR_RADII_KM = (25.0, 50.0, 75.0)


@cached_njit(inline="always")
def _observe_one(i, par, X, uv, sax, sprm, packed, fax, fprm, obs, col, past, k, interval):  # noqa: ANN001, ANN202
    lat = X[LAT, i]
    lon = X[LON, i]
    t = X[T, i]
    d, he, hn = range_home(lat, lon, X[TLAT, i], X[TLON, i])
    X[DIST, i] = d
    forecast_column_at(packed, fax, fprm, t, lat, lon, col, i)
    if par[P_OBSERVE] == OBSERVE_SYNTHETIC:
        for k_ in range(col.shape[2]):
            col[0, i, k_], col[1, i, k_] = synthetic_uv_at(uv, sax, sprm, t, col[2, i, k_], lat, lon)
    write_obs(obs, i, X[ALT, i], d, he, hn, X[WU, i], X[WV, i], col, par[P_ALT_MID], par[P_ALT_HALF],
              par[P_HALF_ARENA])
    if k > 0:
        write_history(obs, i, past, k, interval, lat, lon, X[TLAT, i], X[TLON, i], par[P_ALT_MID],
                      par[P_ALT_HALF], N_HEAD + 3 * col.shape[2])


@cached_njit()
def observe_kernel(ids, par, X, uv, sax, sprm, packed, fax, fprm, obs, col, past, k, interval):  # noqa: ANN001, ANN201
    """Observation (N, D) (and distance row) of balloons `ids` from the current state: the paper's
    entries from the column `col`, then the last `k` decisions of the history memory `past`
    (decisions `interval` simulator steps apart; k = 0: the paper's observation alone)."""
    for j in range(ids.shape[0]):
        _observe_one(ids[j], par, X, uv, sax, sprm, packed, fax, fprm, obs, col, past, k, interval)


@cached_njit()
def reset_kernel(idx, tlat, tlon, t0, alt0, X, uv, sax, sprm):  # noqa: ANN001, ANN201
    """Start balloons `idx` on their targets at time t0 (s) and altitude alt0 (m); zero the counters."""
    for j in range(idx.shape[0]):
        i = idx[j]
        X[LAT, i] = tlat[j]
        X[LON, i] = tlon[j]
        X[ALT, i] = alt0[j]
        X[T, i] = t0[j]
        X[TLAT, i] = tlat[j]
        X[TLON, i] = tlon[j]
        X[T0, i] = t0[j]
        X[ALT0, i] = alt0[j]
        for r in (STEPS, N25, N50, N75, TOTAL, DIST):
            X[r, i] = 0.0
        X[WU, i], X[WV, i] = synthetic_uv_at(uv, sax, sprm, t0[j], alt0[j], tlat[j], tlon[j])


# Rows of the step kernel's (6, N) output.
O_REWARD, O_DONE, O_W25, O_W50, O_W75, O_MAXD = range(6)
N_OUT = 6


def _step(actions, noise, speeds, par, X, uv, sax, sprm, packed, fax, fprm, out, past):  # noqa: ANN001, ANN202
    """Advance every balloon by up to `noise.shape[0]` steps of `par[P_DT]` s, holding `actions` (N,);
    `noise` (hold, N) holds the unit normal draws of each step. Stops after the step in which any
    balloon's episode reaches `par[P_MAX_STEPS]`.

    Fills out (N_OUT, N): the reward summed over the steps taken, then done, within 25, 50, 75 km
    (as 0/1) after the last step, and the largest distance to the target (km) after any of them; records each step in the history memory `past` (4, N, span; span 0:
    none). Returns the number of steps taken, or -1 - i for the first balloon i whose action is
    outside {0, 1, 2} (then nothing has changed).
    """
    n = X.shape[1]
    for i in range(n):
        if actions[i] < 0 or actions[i] >= N_ACTIONS:
            return -1 - i
    dt = par[P_DT]
    lo = par[P_ALT_LO]
    hi = par[P_ALT_HI]
    kind = int(par[P_REWARD])
    hold = noise.shape[0]
    taken = 0
    for s in range(hold):
        ended = 0
        for i in numba.prange(n):
            a = actions[i]
            alt = min(max(X[ALT, i] + (speeds[0, a] + speeds[1, a] * noise[s, i]) * dt, lo), hi)
            lat, lon = move(X[LAT, i], X[LON, i], X[WU, i], X[WV, i], dt)
            t = X[T, i] + dt
            X[LAT, i] = lat
            X[LON, i] = lon
            X[ALT, i] = alt
            X[T, i] = t
            wu, wv = synthetic_uv_at(uv, sax, sprm, t, alt, lat, lon)
            X[WU, i] = wu
            X[WV, i] = wv
            remember(past, i, a, wu, wv, alt)
            d = range_home(lat, lon, X[TLAT, i], X[TLON, i])[0]
            X[DIST, i] = d
            r = reward_at(d, kind, par[P_C_CLIFF], par[P_TAU], par[P_R_IN], par[P_R_OUT])
            w25 = 1.0 if d <= TWR_RADII_KM[0] else 0.0
            w50 = 1.0 if d <= TWR_RADII_KM[1] else 0.0
            w75 = 1.0 if d <= TWR_RADII_KM[2] else 0.0
            X[TOTAL, i] += r
            X[STEPS, i] += 1.0
            X[N25, i] += w25
            X[N50, i] += w50
            X[N75, i] += w75
            done = 1.0 if X[STEPS, i] >= par[P_MAX_STEPS] else 0.0
            out[O_REWARD, i] = r if s == 0 else out[O_REWARD, i] + r
            out[O_MAXD, i] = d if s == 0 else max(out[O_MAXD, i], d)
            out[O_DONE, i] = done
            out[O_W25, i] = w25
            out[O_W50, i] = w50
            out[O_W75, i] = w75
            if done > 0.0:
                ended += 1
        taken = s + 1
        if ended > 0:
            break
    return taken


# One source, two compilations: serial (prange is range; cached) and multi-threaded over the
# balloons (compiled on first use and not cached: numba's cache index would not tell the two apart).
step_kernel = cached_njit()(_step)
_PARALLEL: list = []


def step_kernel_parallel():  # noqa: ANN201
    """The multi-threaded step kernel (threads: `numba.set_num_threads`)."""
    if not _PARALLEL:
        _PARALLEL.append(numba.njit(parallel=True)(_step))
    return _PARALLEL[0]


def speed_table(ascend: tuple[float, float], descend: tuple[float, float], stay: tuple[float, float]) -> np.ndarray:
    """(2, 3) float64: signed mean and SD (m/s) of the vertical speed per action 0 descend, 1 stay, 2 ascend."""
    return np.array([[-descend[0], stay[0], ascend[0]], [descend[1], stay[1], ascend[1]]], dtype=np.float64)
