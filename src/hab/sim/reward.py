"""Reward functions of the paper (Eqs. 2-4), as scalar numba kernels and a vectorised wrapper.

With rho the station radius (`radius_km`, 50 km), the cliff beyond it is
`c_cliff * 2 ** (-(d - rho) / tau)` in every variant, and inside it:

- piecewise (the paper's default): 2 within `inner_radius_km` (25 km), 1 from there to rho;
- google (Bellemare et al. 2020): 1;
- euclidean: the paper prints `|Delta|`, a reward that grows with the distance inside the
  station and falls at its edge, which cannot be what was meant. We read it as a reward linear
  in the Euclidean distance, `2 - d / rho`: 2 at the target, 1 at the rim (the piecewise
  reward's values at both ends), then the same cliff; it is monotone decreasing everywhere.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hab.core.jit import cached_njit

REWARDS = ("piecewise", "google", "euclidean")
PIECEWISE, GOOGLE, EUCLIDEAN = 0, 1, 2


def reward_code(name: str) -> int:
    """The kernel's integer code of a reward name (ValueError naming the choices)."""
    try:
        return REWARDS.index(name)
    except ValueError:
        raise ValueError(f"unknown reward {name!r}; choose one of {REWARDS}") from None


@cached_njit(inline="always")
def reward_at(d_km: float, kind: int, c_cliff: float, tau_km: float, inner_km: float, radius_km: float) -> float:
    """Reward of one step at distance `d_km` (km) from the target."""
    if kind == PIECEWISE:
        if d_km <= inner_km:
            return 2.0
        if d_km <= radius_km:
            return 1.0
    elif kind == GOOGLE:
        if d_km < radius_km:
            return 1.0
    else:
        if d_km < radius_km:
            return 2.0 - d_km / radius_km
    return c_cliff * 2.0 ** (-(d_km - radius_km) / tau_km)


@cached_njit()
def _reward_many(d, kind, c_cliff, tau_km, inner_km, radius_km, out):  # noqa: ANN001, ANN202
    for i in range(d.shape[0]):
        out[i] = reward_at(d[i], kind, c_cliff, tau_km, inner_km, radius_km)


def cliff_tau_km(tau_km: float, base: float = 2.0) -> float:
    """The base-2 decay length (km) equal to a cliff `base ** (-(d - rho) / tau_km)`.

    The kernels compute `2 ** (-(d - rho) / tau)`; any other base b is the same curve with
    tau / log2(b), so a configured base (`sim.cliff_base`) costs nothing in the hot path.
    """
    if base <= 1.0:
        raise ValueError(f"cliff base must be above 1, got {base}")
    return float(tau_km) / float(np.log2(base))


def reward(
    distance_km: ArrayLike,
    kind: str = "piecewise",
    c_cliff: float = 0.4,
    tau_km: float = 100.0,
    inner_km: float = 25.0,
    radius_km: float = 50.0,
) -> NDArray[np.float64]:
    """Reward per step for distances (km) to the target, any shape."""
    d = np.asarray(distance_km, dtype=np.float64)
    out = np.empty(d.size)
    _reward_many(np.ascontiguousarray(d.reshape(-1)), reward_code(kind), float(c_cliff), float(tau_km),
                 float(inner_km), float(radius_km), out)
    return out.reshape(d.shape)
