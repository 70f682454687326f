"""Episode pools for training: episodes whose forecast has enough wind diversity.

The paper trained "only on forecasts with decent wind diversity". A pool is a seeded sample of
candidate episodes (`hab.sim.Episodes.sample`), each scored with the Forecast Score
(`hab.score.algorithm.episode_scores`, the same function evaluation uses) of the forecast cube over the
episode's own window (`sim.steps * sim.dt_s`) at its target; training resets draw from the candidates whose score
exceeds `train.score_threshold`. With a curriculum (`train.curriculum_final_threshold`) the
threshold falls linearly to the final one over the first `train.curriculum_fraction` of
training, so the agent first sees the easier (more diverse) winds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
import xarray as xr
from numpy.typing import NDArray

from hab.core.config import Config, TrainConfig
from hab.core.rng import generator
from hab.score.algorithm import episode_scores
from hab.sim.episodes import Episodes
from hab.winds.lookup import ForecastWinds, SyntheticWinds


@dataclass(frozen=True)
class EpisodePool:
    """Candidate episodes and the forecast score (0-1) of each one's window."""

    episodes: Episodes
    scores: NDArray[np.float64]
    name: str = "pool"

    def __post_init__(self) -> None:
        if len(self.scores) != len(self.episodes):
            raise ValueError(f"{self.name}: {len(self.scores)} scores for {len(self.episodes)} episodes")

    def __len__(self) -> int:
        return len(self.episodes)

    def mask(self, threshold: float) -> NDArray[np.bool_]:
        """Which candidates score strictly above `threshold` (NaN scores never do)."""
        with np.errstate(invalid="ignore"):
            return np.asarray(self.scores > threshold)

    def above(self, threshold: float) -> Episodes:
        """The candidates scoring above `threshold` (ValueError naming the pool when none do)."""
        keep = self.mask(threshold)
        if not keep.any():
            finite = self.scores[np.isfinite(self.scores)]
            top = f"{finite.max():.3f}" if finite.size else "none (all NaN)"
            raise ValueError(f"{self.name}: no episode of {len(self)} scores above the threshold {threshold} "
                             f"(best score {top}); lower train.score_threshold")
        return self.episodes.take(keep)

    def to_frame(self) -> pd.DataFrame:
        """The candidates, one row each, with their `fs_forecast`."""
        frame = self.episodes.to_frame()
        frame["fs_forecast"] = self.scores
        return frame


def episode_start_times(forecast: xr.Dataset, episodes: Episodes) -> NDArray[np.datetime64]:
    """The (warped) start time of each episode on the cube's time axis (t0_s is s since its first time)."""
    t0 = forecast["time"].to_numpy()[0].astype("datetime64[ns]")
    return t0 + np.round(episodes.t0_s * 1e9).astype("timedelta64[ns]")


def score_episodes(ds: xr.Dataset, episodes: Episodes, cfg: Config) -> NDArray[np.float64]:
    """Forecast Score (0-1) of each episode on the cube `ds` (`hab.score.algorithm.episode_scores`: the one
    definition training pools and evaluation share) at its target over its `sim.steps * sim.dt_s`."""
    hours = cfg.sim.steps * cfg.sim.dt_s / 3600.0
    return episode_scores(ds, episodes.target_lat, episodes.target_lon, episode_start_times(ds, episodes), hours,
                          cfg.score)


def build_pool(
    cfg: Config,
    month: str,
    winds: tuple[SyntheticWinds, ForecastWinds],
    forecast: xr.Dataset,
    n: int | None = None,
    key: str = "train",
) -> EpisodePool:
    """`n` (default cfg.train.pool_candidates) seeded candidate episodes of `month`, scored.

    `key` separates independent pools of one month (training, tuning validation).
    """
    n = cfg.train.pool_candidates if n is None else n
    rng = generator(cfg.seed, "pool", key, month)
    episodes = Episodes.sample(winds, cfg.sim, n, rng)
    return EpisodePool(episodes, score_episodes(forecast, episodes, cfg), name=f"{month} {key} pool")


def threshold_at(train_cfg: TrainConfig, progress: float, ceiling: float = np.inf) -> float:
    """The score threshold at `progress` (0 at the start of training, 1 at the end), at most `ceiling`
    (`curriculum_ceiling`).

    Without a curriculum it is `score_threshold`; with one it falls linearly from
    `score_threshold` to `curriculum_final_threshold` over `curriculum_fraction` of training.
    """
    final = train_cfg.curriculum_final_threshold
    if final is None:
        return train_cfg.score_threshold
    frac = min(max(progress, 0.0) / train_cfg.curriculum_fraction, 1.0)
    return min(train_cfg.score_threshold + (final - train_cfg.score_threshold) * frac, ceiling)


def curriculum_ceiling(train_cfg: TrainConfig, pool: EpisodePool) -> float:
    """The highest threshold a curriculum uses on `pool`: no limit (inf) when a candidate clears its
    starting threshold, or without a curriculum (a fixed threshold no candidate clears stays an error).

    The fallback: when no candidate clears the start (the authors' reset redraws windows until one
    does; a finite pool may hold none, e.g. the paper profile's 0.8 in an offline April), just below
    the `train.n_envs`-th best score, so training starts on the pool's `n_envs` best windows until
    the falling threshold passes below them (never below `curriculum_final_threshold`)."""
    final = train_cfg.curriculum_final_threshold
    if final is None or pool.mask(threshold_at(train_cfg, 0.0)).any():
        return float("inf")
    best = np.sort(pool.scores[np.isfinite(pool.scores)])[::-1]
    if best.size == 0:
        return float("inf")
    kth = float(best[min(train_cfg.n_envs, best.size) - 1])
    return max(float(np.nextafter(kth, -np.inf)), final)


def lowest_threshold(train_cfg: TrainConfig) -> float:
    """The lowest threshold training will use (the pool must hold episodes above it)."""
    final = train_cfg.curriculum_final_threshold
    return train_cfg.score_threshold if final is None else min(final, train_cfg.score_threshold)
