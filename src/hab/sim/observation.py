"""The observation vector (paper Table 2) and its scaling for the network.

Layout, `3 + 3 L` float32 values for a column of L levels (7 by default), each scaled to about
[-1, 1] and clipped to the bounds of the Gymnasium `Box`:

| index | name | raw quantity | scaled as | bounds |
|---|---|---|---|---|
| 0 | `altitude` | balloon altitude (m) | (alt - mid) / half, mid and half of [altitude_min_m, altitude_max_m] | [-1, 1] |
| 1 | `distance` | great-circle distance to the target (km) | d / (arena_km / 2): 1 at the arena's edge | [0, 4] |
| 2 | `bearing` | angle between the balloon's motion and the direction home (deg, 0-180) | deg / 180: 0 straight home, 1 straight away | [0, 1] |
| 3+3k | `level{k}_altitude` | true altitude of level k at the balloon (m) | as `altitude` | [-4, 4] |
| 4+3k | `level{k}_speed` | wind speed at level k (m/s) | speed / 30 m/s | [0, 4] |
| 5+3k | `level{k}_bearing` | angle between level k's wind and the direction home (deg, 0-180) | deg / 180 | [0, 1] |

Levels are in the forecast's order (decreasing pressure: increasing altitude). A direction that
does not exist (a calm wind, or a balloon exactly on its target) gives the neutral 90 deg (0.5).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from hab.core.jit import cached_njit
from hab.sim.actions import N_ACTIONS, Action
from hab.sim.geometry import angle_to_deg
from hab.winds.lookup import FASTMATH

SPEED_SCALE_MS = 30.0
DISTANCE_CLIP = 4.0
LEVEL_ALT_CLIP = 4.0
SPEED_CLIP = 4.0
N_HEAD = 3


def obs_names(n_levels: int) -> tuple[str, ...]:
    """Names of the observation's entries, in order."""
    names = ["altitude", "distance", "bearing"]
    for k in range(n_levels):
        names += [f"level{k}_altitude", f"level{k}_speed", f"level{k}_bearing"]
    return tuple(names)


def obs_bounds(n_levels: int) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
    """(low, high) of each entry, float32 (the Box of the Gymnasium env)."""
    low = [-1.0, 0.0, 0.0] + [-LEVEL_ALT_CLIP, 0.0, 0.0] * n_levels
    high = [1.0, DISTANCE_CLIP, 1.0] + [LEVEL_ALT_CLIP, SPEED_CLIP, 1.0] * n_levels
    return np.asarray(low, dtype=np.float32), np.asarray(high, dtype=np.float32)


@cached_njit(inline="always")
def _clip(x: float, lo: float, hi: float) -> float:
    return min(max(x, lo), hi)


@cached_njit(inline="always", fastmath=FASTMATH)
def write_obs(obs, i, alt, d_km, he, hn, wu, wv, col, alt_mid, alt_half, half_arena_km):  # noqa: ANN001, ANN201
    """Fill row `i` of `obs` from the balloon's state and its column `col[:, i]` (u, v m/s; altitude m).

    (he, hn) is the unit vector (east, north) from the balloon toward its target, (0, 0) on the
    target; (wu, wv) is the balloon's velocity (m/s).
    """
    obs[i, 0] = _clip((alt - alt_mid) / alt_half, -1.0, 1.0)
    obs[i, 1] = min(d_km / half_arena_km, DISTANCE_CLIP)
    obs[i, 2] = angle_to_deg(wu, wv, he, hn) / 180.0
    for k in range(col.shape[2]):
        u = col[0, i, k]
        v = col[1, i, k]
        j = N_HEAD + 3 * k
        obs[i, j] = _clip((col[2, i, k] - alt_mid) / alt_half, -LEVEL_ALT_CLIP, LEVEL_ALT_CLIP)
        obs[i, j + 1] = min(math.sqrt(u * u + v * v) / SPEED_SCALE_MS, SPEED_CLIP)
        obs[i, j + 2] = angle_to_deg(u, v, he, hn) / 180.0


# -- the history extension (`sim.observation: history`) ------------------------------------------
# Appended after the paper's entries, for each of the last k decisions j = 1..k (newest first; a
# decision is sim.control_interval_steps simulator steps, as the learned controller holds its
# action): the decision's action one-hot, then where it left the balloon: the measured ground
# velocity (what a GPS gives: the true wind it moved with) as its component toward home and across
# (positive to the left of home, both in the balloon's present frame) scaled as the wind speeds
# (/ SPEED_SCALE_MS) and clipped to [-SPEED_CLIP, SPEED_CLIP], and its altitude scaled as
# `altitude`. j = 1 is the present. A decision not yet made (early in an episode) is all zero.
HISTORY_ENTRIES = (*(a.name.lower() for a in Action), "toward_home", "across_home", "altitude")
N_HISTORY = len(HISTORY_ENTRIES)


def history_names(k: int) -> tuple[str, ...]:
    """Names of the history entries for the last k decisions."""
    return tuple(f"decision{j}_{name}" for j in range(1, k + 1) for name in HISTORY_ENTRIES)


def history_bounds(k: int) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
    """(low, high) of the history entries, float32."""
    low = ([0.0] * N_ACTIONS + [-SPEED_CLIP, -SPEED_CLIP, -1.0]) * k
    high = ([1.0] * N_ACTIONS + [SPEED_CLIP, SPEED_CLIP, 1.0]) * k
    return np.asarray(low, dtype=np.float32), np.asarray(high, dtype=np.float32)


@cached_njit(inline="always")
def write_history(obs, i, past, k, interval, lat, lon, tlat, tlon, alt_mid, alt_half, first):  # noqa: ANN001, ANN201
    """Fill the history entries of row `i` of `obs` from column `first` on, for the last `k` decisions.

    `past` (4, N, span) is the history memory, newest first, one column per simulator step: action
    (-1: none yet), ground velocity u, v (m/s) and altitude (m) after the step; the end of decision
    j (1 = the present) is column (j - 1) * `interval`. The direction home is the balloon's present
    initial great-circle bearing toward (tlat, tlon) (deg), as a unit vector; zero on the target.
    """
    p1 = math.radians(lat)
    p2 = math.radians(tlat)
    dl = math.radians(tlon - lon)
    east = math.sin(dl) * math.cos(p2)
    north = math.cos(p1) * math.sin(p2) - math.sin(p1) * math.cos(p2) * math.cos(dl)
    norm = math.hypot(east, north)
    ex = east / norm if norm > 0.0 else 0.0
    ey = north / norm if norm > 0.0 else 0.0
    for j in range(k):
        c = j * interval
        o = first + j * N_HISTORY
        for m in range(N_HISTORY):
            obs[i, o + m] = 0.0
        a = int(past[0, i, c])
        if a >= 0:
            u = past[1, i, c]
            v = past[2, i, c]
            obs[i, o + a] = 1.0
            obs[i, o + N_ACTIONS] = _clip((u * ex + v * ey) / SPEED_SCALE_MS, -SPEED_CLIP, SPEED_CLIP)
            obs[i, o + N_ACTIONS + 1] = _clip((-u * ey + v * ex) / SPEED_SCALE_MS, -SPEED_CLIP, SPEED_CLIP)
            obs[i, o + N_ACTIONS + 2] = _clip((past[3, i, c] - alt_mid) / alt_half, -1.0, 1.0)


@cached_njit(inline="always")
def remember(past, i, action, wu, wv, alt):  # noqa: ANN001, ANN201
    """Shift balloon `i`'s history memory one simulator step back and put this step first."""
    span = past.shape[2]
    if span == 0:
        return
    for r in range(4):
        for c in range(span - 1, 0, -1):
            past[r, i, c] = past[r, i, c - 1]
    past[0, i, 0] = action
    past[1, i, 0] = wu
    past[2, i, 0] = wv
    past[3, i, 0] = alt


def observation_layout(
    n_levels: int, observation: str, history_steps: int
) -> tuple[tuple[str, ...], NDArray[np.float32], NDArray[np.float32]]:
    """(names, low, high) of the whole observation of `sim.observation` (`paper` or `history`)."""
    names, (low, high) = obs_names(n_levels), obs_bounds(n_levels)
    if observation != "history":
        return names, low, high
    h_low, h_high = history_bounds(history_steps)
    return names + history_names(history_steps), np.concatenate([low, h_low]), np.concatenate([high, h_high])


def observation_names(n_levels: int, observation: str, history_steps: int) -> tuple[str, ...]:
    """Names of the whole observation of `sim.observation` (`paper` or `history`)."""
    return observation_layout(n_levels, observation, history_steps)[0]
