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

import numba
import numpy as np
from numpy.typing import NDArray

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


@numba.njit(cache=True, inline="always")
def _clip(x: float, lo: float, hi: float) -> float:
    return min(max(x, lo), hi)


@numba.njit(cache=True, inline="always", fastmath=FASTMATH)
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
