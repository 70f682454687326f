"""Flying a policy through the batched simulator: one batch (`run_batch`), a whole episode set in
batches with seeded noise (`simulate_policy`), and recorded tracks.

The simulator's vertical-speed noise of batch `b` comes from
`hab.core.rng.generator(cfg.seed, stream, month, "sim", b)` (`stream` the test stream of Table 5's
episodes, `hab.core.rng.TEST_STREAM`, or the validation stream), so every policy meets the same noise
and rerunning one batch reproduces its flights exactly.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hab.agents.policies import Policy
from hab.core.config import Config
from hab.core.rng import TEST_STREAM, generator
from hab.sim import BatchSimulator, Episodes
from hab.sim.dynamics import TWR_RADII_KM
from hab.winds.lookup import ForecastWinds, SyntheticWinds


@dataclass
class Tracks:
    """Recorded positions of a batch: (T + 1, N) arrays, row 0 the start (deg, deg, m, s)."""

    lat: NDArray[np.float64]
    lon: NDArray[np.float64]
    alt: NDArray[np.float64]
    t: NDArray[np.float64]


def run_batch(policy: Policy, sim: BatchSimulator, episodes: Episodes, record: bool = False
              ) -> tuple[dict[str, NDArray], Tracks | None]:
    """Fly `episodes` (as many as the simulator's balloons) with `policy` until they end (all
    after `sim.steps` steps); return the per-episode metrics and, with `record`, the tracks.

    The metrics are the simulator's own counters (the step kernel's TWR, one definition):
    `twr25`, `twr50`, `twr75` (share of steps within 25/50/75 km after the step),
    `total_reward`, `final_distance_km`, and `max_distance_km` (the largest after any step).
    """
    obs = sim.reset(episodes=episodes)
    policy.reset(sim)
    n = len(episodes)
    max_d = np.zeros(n)
    rows: list[tuple[NDArray, ...]] = []
    if record:
        rows.append(_position(sim))
    # a policy that decides every k steps (the DQN at sim.control_interval_steps) and exposes its
    # decision (`decide`) is held in the simulator for k steps per call: the same flights, with the
    # observation composed only where it decides; recording tracks needs every step
    hold = int(getattr(policy, "interval_steps", 1))
    held = hold > 1 and not record and hasattr(policy, "decide")
    while True:
        if held:
            actions = policy.decide(obs)  # type: ignore[attr-defined]
            obs, _reward, done, info = sim.step(actions, hold=hold)
        else:
            actions = policy.act(obs, sim)
            obs, _reward, done, info = sim.step(actions)
        max_d = np.maximum(max_d, info["max_distance_km"])
        if record:
            rows.append(_position(sim))
        if done.all():
            break
        if done.any():
            raise RuntimeError("run_batch: episodes of one batch must end together (same sim.steps)")
    metrics: dict[str, NDArray] = {f"twr{int(r)}": sim.twr(int(r)) for r in TWR_RADII_KM}
    metrics["total_reward"] = sim.total_reward.copy()
    metrics["final_distance_km"] = sim.distance_km.copy()
    metrics["max_distance_km"] = max_d
    tracks = None
    if record:
        lat, lon, alt, t = (np.stack(c) for c in zip(*rows, strict=True))
        tracks = Tracks(lat, lon, alt, t)
    return metrics, tracks


def _position(sim: BatchSimulator) -> tuple[NDArray, ...]:
    return tuple(np.array(getattr(sim, k), dtype=np.float64) for k in ("lat", "lon", "alt", "t"))


PolicyFactory = Callable[[int], Policy]  # batch index -> policy


def batch_slices(n: int, batch_size: int) -> list[slice]:
    """Consecutive index slices of at most `batch_size` covering range(n)."""
    if batch_size < 1:
        raise ValueError(f"batch_size must be >= 1, got {batch_size}")
    return [slice(i, min(i + batch_size, n)) for i in range(0, n, batch_size)]


def simulate_policy(
    make_policy: PolicyFactory,
    synthetic: SyntheticWinds,
    forecast: ForecastWinds,
    episodes: Episodes,
    cfg: Config,
    month: str,
    batches: Sequence[int] | None = None,
    record: bool = False,
    progress: bool = False,
    stream: str = TEST_STREAM,
) -> tuple[dict[str, NDArray], dict[int, Tracks]]:
    """Run every batch (or the listed `batches`) of `episodes` with the policy built by
    `make_policy(batch_index)`, batch b's noise from `generator(cfg.seed, stream, month, "sim", b)`;
    return metrics (over the batches run, in episode order) and the recorded tracks per batch index."""
    slices = batch_slices(len(episodes), cfg.eval.batch_size)
    chosen = range(len(slices)) if batches is None else sorted(set(batches))
    parts: list[dict[str, NDArray]] = []
    tracks: dict[int, Tracks] = {}
    bar: Any = None
    if progress:  # counts episodes (a month is often one batch, and "1/1 batch" says nothing)
        from hab.core.progress import progress as progress_bar

        bar = progress_bar(total=sum(slices[b].stop - slices[b].start for b in chosen), desc=f"eval {month}",
                           unit="episode")
    for b in chosen:
        sl = slices[b]
        idx = np.arange(sl.start, sl.stop)
        rng = generator(cfg.seed, stream, month, "sim", b)
        sim = BatchSimulator(synthetic, forecast, cfg.sim, len(idx), rng)
        result, tr = run_batch(make_policy(b), sim, episodes.take(idx), record=record)
        parts.append(result)
        if tr is not None:
            tracks[b] = tr
        if bar is not None:
            bar.update(len(idx))
    if bar is not None:
        bar.close()
    merged = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    return merged, tracks
