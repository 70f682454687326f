"""Evaluation: a month's seeded evaluation set -> per-episode results of every policy.

For a month, `evaluation_set` draws episodes from `hab.core.rng.generator(cfg.seed, stream, month)`
(`stream` is `hab.core.rng.TEST_STREAM`, "eval", for the reported tables; design comparisons use
`VALIDATION_STREAM`, episodes drawn the same way that no table reports) until `cfg.eval.episodes`
of them have a forecast score above `cfg.eval.score_threshold` (the
episodes the paper's Table 5 counts), keeping the others before the last for the all-episode
view: the same episodes for every policy. The tables are in `hab.evaluation.tables`. They run in
batches of `cfg.eval.batch_size` through the batched simulator, one policy call per step for the
whole batch. The simulator's vertical-speed noise of batch `b` comes from
`hab.core.rng.generator(cfg.seed, stream, month, "sim", b)` (and a random policy's draws from
`(..., "policy", name, b)`), so rerunning one batch (to record trajectories) gives the very same
flights.

Metrics of an episode (docs/evaluation.md): TWR_r is the share of its steps whose distance to
the target after the step is at most r km (r = 25, 50, 75); the total reward is the sum of the
simulator's rewards; final and maximum distance in km.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike, NDArray

from hab.agents.pool import score_episodes
from hab.agents.rollout import PolicyFactory, Tracks, batch_slices, run_batch, simulate_policy
from hab.core.config import Config
from hab.core.io import read_table_checked, write_table_atomic
from hab.core.rng import TEST_STREAM, generator
from hab.evaluation import registry
from hab.evaluation.registry import FactoryContext, ModelPaths
from hab.sim import Episodes
from hab.winds.month import MonthData

if TYPE_CHECKING:
    from hab.winds.lookup import ForecastWinds, SyntheticWinds

__all__ = [
    "EVAL_COLUMNS", "EvaluationSet", "MonthData", "Tracks", "batch_slices", "episode_frame", "evaluate_policy",
    "evaluation_set", "make_policy_factory", "read_eval", "real_start_times", "record_flights", "run_batch",
    "run_evaluate", "simulate_policy", "write_eval",
]

EVAL_COLUMNS: tuple[str, ...] = (
    "seed", "lat", "lon", "start_time", "initial_altitude_m", "fs_forecast", "fs_synthetic", "counted",
    "twr25", "twr50", "twr75", "total_reward", "final_distance_km", "max_distance_km",
)


def real_start_times(t0_s: ArrayLike, cube_t_s: ArrayLike, real_time: ArrayLike) -> NDArray[np.datetime64]:
    """Real UTC time of warped cube times `t0_s` (s since the cube's first time), interpolated
    linearly between the snapshots' real times (`real_time` on `cube_t_s`)."""
    real = np.asarray(real_time).astype("datetime64[ns]")
    base = real[0]
    real_s = (real - base) / np.timedelta64(1, "s")
    s = np.interp(np.asarray(t0_s, dtype=np.float64), np.asarray(cube_t_s, dtype=np.float64), real_s)
    return base + np.round(s * 1e9).astype("timedelta64[ns]")


# ---------------------------------------------------------------------------------------------
# Episodes, scores and per-episode frames
# ---------------------------------------------------------------------------------------------


# Candidates drawn per round from a month's evaluation stream: a constant, so that the stream (and
# so every episode's identity) does not depend on eval.episodes; 5 000 counted episodes extend 512.
EVAL_CHUNK = 1024
# Give up (naming the month) when this many candidates per wanted episode have been drawn.
MAX_CANDIDATES_PER_EPISODE = 200


@dataclass(frozen=True)
class EvaluationSet:
    """A month's evaluation episodes (in stream order) with their forecast scores.

    `counted` marks the episodes of the paper's protocol (forecast score above
    `eval.score_threshold`: Table 5); there are exactly `eval.episodes` of them. With
    `eval.all_episodes` the set also holds every episode of the stream before the last counted
    one that does not count, so that the same flights give the all-episode statistics; `index`
    is each episode's position in the month's stream (its identity across policies and runs).
    """

    episodes: Episodes
    index: NDArray[np.int64]
    fs_forecast: NDArray[np.float64]
    fs_synthetic: NDArray[np.float64]
    counted: NDArray[np.bool_]

    def __len__(self) -> int:
        return len(self.episodes)


def evaluation_set(month: str, cfg: Config, data: MonthData, stream: str = TEST_STREAM) -> EvaluationSet:
    """Draw the month's seeded evaluation stream (`generator(seed, stream, month)`) until it holds
    `cfg.eval.episodes` episodes whose forecast score is above `cfg.eval.score_threshold`, and
    keep the prefix up to the last of them (only those with `eval.all_episodes` false).

    This is what the authors' resets do (a score-0 episode is drawn again), with the rejected
    episodes kept aside for the all-episode view. ValueError naming the month when the forecast
    hardly ever scores above the threshold.
    """
    want, thr = cfg.eval.episodes, cfg.eval.score_threshold
    rng = generator(cfg.seed, stream, month)
    parts, scores = [], []
    n_counted = drawn = 0
    while n_counted < want:
        if drawn >= want * MAX_CANDIDATES_PER_EPISODE:
            raise ValueError(f"{month}: only {n_counted} of {drawn} drawn evaluation episodes have a forecast score "
                             f"above eval.score_threshold={thr}; {want} wanted (lower eval.episodes or the threshold)")
        ep = Episodes.sample((data.synthetic, data.forecast), cfg.sim, EVAL_CHUNK, rng)
        fs = score_episodes(data.forecast_ds, ep, cfg)
        parts.append(ep)
        scores.append(fs)
        drawn += EVAL_CHUNK
        with np.errstate(invalid="ignore"):
            n_counted += int((fs > thr).sum())
    fs_all = np.concatenate(scores)
    with np.errstate(invalid="ignore"):
        ok = fs_all > thr
    last = int(np.flatnonzero(ok)[want - 1])
    keep = np.arange(last + 1) if cfg.eval.all_episodes else np.flatnonzero(ok[: last + 1])
    episodes = Episodes.concat(parts).take(keep)
    fs_syn = score_episodes(data.synthetic_ds, episodes, cfg)
    return EvaluationSet(episodes, keep.astype(np.int64), fs_all[keep], fs_syn, ok[keep])


def warped_start_times(episodes: Episodes, synthetic: SyntheticWinds) -> NDArray[np.datetime64]:
    """Episode starts on the cubes' (warped) time axis."""
    t0 = np.asarray(episodes.t0_s, dtype=np.float64)
    return synthetic.start_time + np.round(t0 * 1e9).astype("timedelta64[ns]")


def episode_start_times(episodes: Episodes, synthetic: SyntheticWinds) -> NDArray[np.datetime64]:
    """Real UTC start of each episode where the cube has `real_time`, else the warped time."""
    if synthetic.real_time is None:
        return warped_start_times(episodes, synthetic)
    return real_start_times(episodes.t0_s, synthetic.t_s, synthetic.real_time)


def episode_frame(
    episodes: Episodes,
    metrics: Mapping[str, NDArray],
    start_time: ArrayLike,
    fs_forecast: ArrayLike,
    fs_synthetic: ArrayLike,
    seeds: ArrayLike | None = None,
    counted: ArrayLike | None = None,
) -> pd.DataFrame:
    """The per-episode table of docs/formats.md (columns `EVAL_COLUMNS`); `counted` (default: a
    forecast score above 0) marks the episodes of the paper's protocol."""
    n = len(episodes)
    df = pd.DataFrame(
        {
            "seed": np.arange(n) if seeds is None else np.asarray(seeds),
            "lat": np.asarray(episodes.target_lat, dtype=np.float64),
            "lon": np.asarray(episodes.target_lon, dtype=np.float64),
            "start_time": pd.DatetimeIndex(np.asarray(start_time).astype("datetime64[ns]")),
            "initial_altitude_m": np.asarray(episodes.alt0_m, dtype=np.float64),
            "fs_forecast": np.asarray(fs_forecast, dtype=np.float64),
            "fs_synthetic": np.asarray(fs_synthetic, dtype=np.float64),
            "counted": np.asarray(fs_forecast, dtype=np.float64) > 0 if counted is None else np.asarray(counted, bool),
        }
    )
    for k in ("twr25", "twr50", "twr75", "total_reward", "final_distance_km", "max_distance_km"):
        df[k] = np.asarray(metrics[k], dtype=np.float64)
    return df[list(EVAL_COLUMNS)]


def write_eval(df: pd.DataFrame, path: str | Path) -> None:
    """Write a per-episode frame to CSV atomically (start_time ISO 8601 UTC)."""
    write_table_atomic(df, path, EVAL_COLUMNS, "evaluation frame")


def read_eval(path: str | Path) -> pd.DataFrame:
    """Read a per-episode CSV written by `write_eval` (columns checked, start_time parsed)."""
    return read_table_checked(path, EVAL_COLUMNS, "evaluation file")


# ---------------------------------------------------------------------------------------------
# Stage entry points (thin I/O around the above)
# ---------------------------------------------------------------------------------------------


def make_policy_factory(
    name: str, month: str, cfg: Config, synthetic: SyntheticWinds, forecast: ForecastWinds,
    model_path: ModelPaths = None, stream: str = TEST_STREAM,
) -> PolicyFactory:
    """A `batch index -> policy` factory for the registered policy `name` (`hab.evaluation.registry`:
    its builder; a learned policy flies the model of `model_path`, an ensemble the list of every
    seed's as one controller); a policy's own draws of batch b come from
    `generator(cfg.seed, stream, month, "policy", key, b)` (key: "dqn" for the learned policies,
    else the policy's name)."""
    return registry.get(name).build(FactoryContext(name, month, cfg, synthetic, forecast, model_path, stream))


def evaluate_policy(
    policy: str, data: MonthData, cfg: Config, model_path: ModelPaths = None, progress: bool = False,
    stream: str = TEST_STREAM,
) -> pd.DataFrame:
    """The per-episode frame of `policy` on the month's evaluation set of `stream` (`evaluation_set`)."""
    es = evaluation_set(data.month, cfg, data, stream)
    factory = make_policy_factory(policy, data.month, cfg, data.synthetic, data.forecast, model_path, stream)
    metrics, _ = simulate_policy(factory, data.synthetic, data.forecast, es.episodes, cfg, data.month,
                                 progress=progress, stream=stream)
    return episode_frame(es.episodes, metrics, episode_start_times(es.episodes, data.synthetic), es.fs_forecast,
                         es.fs_synthetic, seeds=es.index, counted=es.counted)


def run_evaluate(
    month: str,
    policy: str,
    cfg: Config,
    synthetic_path: str | Path,
    forecast_path: str | Path,
    out_path: str | Path,
    model_path: ModelPaths = None,
    progress: bool = True,
    stream: str = TEST_STREAM,
) -> pd.DataFrame:
    """Evaluate `policy` on `month`'s episodes of `stream` and write `out_path` (the pipeline:
    `results/eval/{month}/{policy}.csv`, the test stream)."""
    return run_evaluate_each(month, policy, cfg, synthetic_path, forecast_path, [(model_path, out_path)],
                             progress, stream)[0]


def run_evaluate_each(
    month: str,
    policy: str,
    cfg: Config,
    synthetic_path: str | Path,
    forecast_path: str | Path,
    runs: Sequence[tuple[ModelPaths, str | Path]],
    progress: bool = True,
    stream: str = TEST_STREAM,
) -> list[pd.DataFrame]:
    """`run_evaluate` for each (model, output file) of `runs` in turn, with the month's cubes loaded
    once (the pipeline flies a learned policy's training seeds in one job); each file is written as
    soon as its flights end."""
    data = MonthData.load(month, synthetic_path, forecast_path, cfg.winds.time_interpolation)
    frames = []
    for model_path, out_path in runs:
        df = evaluate_policy(policy, data, cfg, model_path, progress=progress, stream=stream)
        write_eval(df, out_path)
        frames.append(df)
    return frames


def record_flights(
    policy: str, data: MonthData, cfg: Config, rows: Sequence[int], model_path: ModelPaths = None
) -> tuple[list[Tracks], dict[str, NDArray]]:
    """Rerun the batches holding evaluation episodes `rows` (positions in the month's episode
    list) with `policy`, recording positions; return one single-episode `Tracks` per row (in
    order) and the rerun's metrics of those rows (equal to the evaluation's)."""
    episodes = evaluation_set(data.month, cfg, data).episodes
    factory = make_policy_factory(policy, data.month, cfg, data.synthetic, data.forecast, model_path)
    bs = cfg.eval.batch_size
    rows = [int(r) for r in rows]
    batches = sorted({r // bs for r in rows})
    metrics, tracks = simulate_policy(
        factory, data.synthetic, data.forecast, episodes, cfg, data.month, batches=batches, record=True
    )
    # metrics are concatenated over the batches run, in order
    offset = {b: k * bs for k, b in enumerate(batches)}
    out, pos = [], []
    for r in rows:
        b, j = divmod(r, bs)
        tr = tracks[b]
        out.append(Tracks(tr.lat[:, j], tr.lon[:, j], tr.alt[:, j], tr.t[:, j]))
        pos.append(offset[b] + j)
    return out, {k: v[pos] for k, v in metrics.items()}
