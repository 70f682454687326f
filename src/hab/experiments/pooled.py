"""One model trained on every month at once: the months' cubes joined along time.

The transfer experiment's pooled model. `pooled_winds` concatenates the months' (synthetic,
forecast) readers along time, each month one snapshot step after the one before, so that no
training episode crosses a junction; `train_pooled` trains on every month's training pool with
its start times shifted to its month's offset.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from hab.core.config import Config

if TYPE_CHECKING:
    from hab.sim.episodes import Episodes
    from hab.winds.lookup import ForecastWinds, SyntheticWinds
    from hab.winds.month import MonthData

log = logging.getLogger(__name__)

# The variant name of the pooled model (its results folder and its run key).
POOLED = "pooled"


def _snapshot_step(t_s: np.ndarray, where: str) -> float:
    if t_s.size < 2:
        raise ValueError(f"{where}: a cube of one snapshot cannot be pooled")
    return float(np.median(np.diff(t_s)))


def pooled_offsets(durations_s: Sequence[float], steps_s: Sequence[float]) -> np.ndarray:
    """Start (s) of each month on the pooled time axis: month k follows month k - 1 one snapshot
    step (of month k - 1) after its last snapshot, so the junction is one step no episode crosses."""
    out = np.zeros(len(durations_s))
    for k in range(1, len(durations_s)):
        out[k] = out[k - 1] + float(durations_s[k - 1]) + float(steps_s[k - 1])
    return out


def pooled_winds(parts: Mapping[str, tuple[SyntheticWinds, ForecastWinds]]
                 ) -> tuple[SyntheticWinds, ForecastWinds, dict[str, float]]:
    """The months' (synthetic, forecast) cubes (`SyntheticWinds`, `ForecastWinds`) as one pair along
    time, and each month's offset (s). The grids (altitudes, levels, latitudes, longitudes) must be
    equal: ValueError naming the month otherwise. For training only: the junctions hold no episode."""
    from hab.winds.lookup import ForecastWinds, SyntheticWinds

    months = list(parts)
    if not months:
        raise ValueError("pooled winds: no month")
    s0, f0 = parts[months[0]]
    for m in months[1:]:
        s, f = parts[m]
        for name, a, b in (("altitude", s.alt_m, s0.alt_m), ("latitude", s.lat, s0.lat), ("longitude", s.lon, s0.lon),
                           ("forecast level", f.level_hpa, f0.level_hpa), ("forecast latitude", f.lat, f0.lat),
                           ("forecast longitude", f.lon, f0.lon)):
            if a.shape != b.shape or not np.allclose(a, b):
                raise ValueError(f"pooled winds: {m}'s {name} grid differs from {months[0]}'s; pooled training "
                                 "needs the same grid in every month")
    for m in months:
        s, f = parts[m]
        if not (np.array_equal(s.t_s, f.t_s)):
            raise ValueError(f"pooled winds: {m}'s synthetic and forecast cubes have different times")
    steps = [_snapshot_step(parts[m][0].t_s, m) for m in months]
    durations = [float(parts[m][0].t_s[-1] - parts[m][0].t_s[0]) for m in months]
    offsets = pooled_offsets(durations, steps)
    t = np.concatenate([parts[m][0].t_s - parts[m][0].t_s[0] + o for m, o in zip(months, offsets, strict=True)])
    syn = SyntheticWinds(t, s0.alt_m, s0.lat, s0.lon, np.concatenate([parts[m][0].u for m in months]),
                         np.concatenate([parts[m][0].v for m in months]), start_time=s0.start_time,
                         source=f"pooled synthetic {'+'.join(months)}")
    fc = ForecastWinds(t, f0.level_hpa, f0.lat, f0.lon, np.concatenate([parts[m][1].u for m in months]),
                       np.concatenate([parts[m][1].v for m in months]),
                       np.concatenate([parts[m][1].altitude for m in months]), start_time=f0.start_time,
                       source=f"pooled forecast {'+'.join(months)}")
    # the months' time interpolation (linear or previous) carries over
    for pooled, src in ((syn, s0), (fc, f0)):
        pooled.prm[0, 4] = src.prm[0, 4]
    return syn, fc, {m: float(o) for m, o in zip(months, offsets, strict=True)}


def shift_episodes(episodes: Episodes, offset_s: float) -> Episodes:
    """`episodes` (hab.sim.Episodes) with their start times moved by `offset_s` seconds."""
    from hab.sim.episodes import Episodes

    return Episodes(episodes.target_lat, episodes.target_lon, episodes.t0_s + float(offset_s), episodes.alt0_m)


def joined_pool(cfg: Config, cubes: Mapping[str, tuple[str | Path, str | Path]], pool_csv: str | Path,
                what: str) -> tuple[dict[str, MonthData], SyntheticWinds, ForecastWinds, Episodes]:
    """The months of `cubes` (month -> (synthetic, forecast) paths) loaded and joined along time
    (`pooled_winds`), and their training pool: each month's pool of the main pipeline
    (`hab.agents.pool.build_pool`, above `train.score_threshold`) shifted by the month's offset, so
    no episode crosses a junction. The joined pool (each episode's score, month and offset) is
    written to `pool_csv`. Returns (month -> MonthData, synthetic, forecast, Episodes); `what` names
    the training in the log (no curriculum: a warning if one is configured)."""
    from hab.agents.pool import build_pool
    from hab.core.io import atomic_path
    from hab.sim.episodes import Episodes
    from hab.winds.month import MonthData

    if cfg.train.curriculum_final_threshold is not None:
        log.warning("%s training ignores the curriculum (train.curriculum_final_threshold)", what)
    datas = {m: MonthData.load(m, *p, time_interpolation=cfg.winds.time_interpolation) for m, p in cubes.items()}
    syn, fc, offsets = pooled_winds({m: (d.synthetic, d.forecast) for m, d in datas.items()})
    parts, frames = [], []
    for m, d in datas.items():
        pool = build_pool(cfg, m, (d.synthetic, d.forecast), d.forecast_ds)
        parts.append(shift_episodes(pool.above(cfg.train.score_threshold), offsets[m]))
        frames.append(pool.to_frame()[pool.mask(cfg.train.score_threshold)].assign(month=m, offset_s=offsets[m]))
    episodes = Episodes.concat(parts)
    with atomic_path(pool_csv) as tmp:
        pd.concat(frames, ignore_index=True).to_csv(tmp, index=False)
    log.info("%s %s: %d training episodes", what, "+".join(cubes), len(episodes))
    return datas, syn, fc, episodes


def train_pooled(cfg: Config, cubes: Mapping[str, tuple[str | Path, str | Path]], out_model: str | Path,
                 curve_csv: str | Path, checkpoint_dir: str | Path, *, seed_index: int = 0,
                 progress: bool = True) -> Path:
    """Train one DQN on every month of `cubes` (month -> (synthetic, forecast) paths) at once.

    The cubes are joined along time (`pooled_winds`); each month's training pool is the main
    pipeline's (`hab.agents.pool.build_pool`, above `train.score_threshold`), its start times
    shifted by the month's offset, so resets draw from every month and no episode crosses a
    junction. Same budget as a month's model (`train.total_timesteps`); no best-model selection
    (the written model is the last one) and no curriculum. The pool is written beside the curve.
    """
    from hab.agents.train import train
    from hab.core.rng import generator
    from hab.sim.gym_vector import build_simulator
    from hab.sim.vec_env import HabVecEnv

    _datas, syn, fc, episodes = joined_pool(cfg, cubes, Path(curve_csv).parent / "episode_pool.csv", "pooled")
    tcfg = cfg.with_("train.select_best", False)
    run_key = f"{POOLED}-seed{seed_index}"

    def make_env(seed: int) -> HabVecEnv:
        sim = build_simulator(syn, fc, tcfg, tcfg.train.n_envs, generator(seed, "vec_env", POOLED), episodes=episodes)
        return HabVecEnv(sim)

    return train(tcfg, make_env, out_model, curve_csv, checkpoint_dir, run_key=run_key, progress=progress)
