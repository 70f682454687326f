"""Evaluation: fixed seeded episodes -> per-episode results of every policy -> the paper's tables.

For a month, `evaluation_episodes` draws `cfg.eval.episodes` episodes from
`hab.rng.generator(cfg.seed, "eval", month)`: the same episodes for every policy. They run in
batches of `cfg.eval.batch_size` through the batched simulator, one policy call per step for the
whole batch. The simulator's vertical-speed noise of batch `b` comes from
`hab.rng.generator(cfg.seed, "eval", month, "sim", b)` (and a random policy's draws from
`(..., "policy", name, b)`), so rerunning one batch (to record trajectories) gives the very same
flights.

Metrics of an episode (docs/evaluation.md): TWR_r is the share of its steps whose distance to
the target after the step is at most r km (r = 25, 50, 75); the total reward is the sum of the
simulator's rewards; final and maximum distance in km.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike, NDArray

from hab.config import Config
from hab.io import atomic_path, write_table_atomic
from hab.rng import generator

TWR_RADII_KM: tuple[float, ...] = (25.0, 50.0, 75.0)
EVAL_COLUMNS: tuple[str, ...] = (
    "seed", "lat", "lon", "start_time", "initial_altitude_m", "fs_forecast", "fs_synthetic",
    "twr25", "twr50", "twr75", "total_reward", "final_distance_km", "max_distance_km",
)
METRICS: tuple[str, ...] = ("twr25", "twr50", "twr75")


# ---------------------------------------------------------------------------------------------
# Metrics (pure)
# ---------------------------------------------------------------------------------------------


def time_within(distance_km: ArrayLike, radius_km: float) -> NDArray[np.float64]:
    """Share of steps (axis 0) with distance <= `radius_km`: (T, ...) km -> (...) in [0, 1]."""
    d = np.asarray(distance_km, dtype=np.float64)
    if d.shape[0] == 0:
        raise ValueError("time_within: an episode needs at least one step")
    return np.mean(d <= radius_km, axis=0)


class EpisodeStats:
    """Per-episode accumulators of a batch of N episodes, updated once per step."""

    def __init__(self, n: int, radii_km: Sequence[float] = TWR_RADII_KM) -> None:
        self.radii_km = tuple(float(r) for r in radii_km)
        self.steps = np.zeros(n, dtype=np.int64)
        self.within = np.zeros((len(self.radii_km), n), dtype=np.int64)
        self.total_reward = np.zeros(n, dtype=np.float64)
        self.final_distance_km = np.full(n, np.nan)
        self.max_distance_km = np.zeros(n, dtype=np.float64)

    def update(self, reward: ArrayLike, distance_km: ArrayLike, active: ArrayLike | None = None) -> None:
        """Add one step: reward and distance after the step (km) of each episode, `active`
        masking episodes that had already ended."""
        r = np.asarray(reward, dtype=np.float64)
        d = np.asarray(distance_km, dtype=np.float64)
        a = np.ones(d.shape, dtype=bool) if active is None else np.asarray(active, dtype=bool)
        self.steps += a
        for k, radius in enumerate(self.radii_km):
            self.within[k] += a & (d <= radius)
        self.total_reward += np.where(a, r, 0.0)
        self.final_distance_km = np.where(a, d, self.final_distance_km)
        self.max_distance_km = np.where(a, np.maximum(self.max_distance_km, d), self.max_distance_km)

    def result(self) -> dict[str, NDArray]:
        """twr{r} (share of steps), total_reward, final_distance_km, max_distance_km, each (N,)."""
        if np.any(self.steps == 0):
            raise ValueError("EpisodeStats.result: some episodes have no step")
        out: dict[str, NDArray] = {
            f"twr{int(r)}": self.within[k] / self.steps for k, r in enumerate(self.radii_km)
        }
        out["total_reward"] = self.total_reward.copy()
        out["final_distance_km"] = self.final_distance_km.copy()
        out["max_distance_km"] = self.max_distance_km.copy()
        return out


def real_start_times(t0_s: ArrayLike, cube_t_s: ArrayLike, real_time: ArrayLike) -> NDArray[np.datetime64]:
    """Real UTC time of warped cube times `t0_s` (s since the cube's first time), interpolated
    linearly between the snapshots' real times (`real_time` on `cube_t_s`)."""
    real = np.asarray(real_time).astype("datetime64[ns]")
    base = real[0]
    real_s = (real - base) / np.timedelta64(1, "s")
    s = np.interp(np.asarray(t0_s, dtype=np.float64), np.asarray(cube_t_s, dtype=np.float64), real_s)
    return base + np.round(s * 1e9).astype("timedelta64[ns]")


# ---------------------------------------------------------------------------------------------
# Running policies through the simulator
# ---------------------------------------------------------------------------------------------


@dataclass
class Tracks:
    """Recorded positions of a batch: (T + 1, N) arrays, row 0 the start (deg, deg, m, s)."""

    lat: NDArray[np.float64]
    lon: NDArray[np.float64]
    alt: NDArray[np.float64]
    t: NDArray[np.float64]


def run_batch(policy: Any, sim: Any, episodes: Any, record: bool = False) -> tuple[dict[str, NDArray], Tracks | None]:
    """Fly `episodes` (a `hab.sim.Episodes` of the simulator's batch size) with `policy` until
    every episode is done; return the per-episode metrics and, with `record`, the tracks."""
    obs = sim.reset(episodes=episodes)
    policy.reset(sim)
    n = len(episodes)
    stats = EpisodeStats(n)
    active = np.ones(n, dtype=bool)
    rows: list[tuple[NDArray, ...]] = []
    if record:
        rows.append(_position(sim))
    while active.any():
        actions = policy.act(obs, sim)
        obs, reward, done, info = sim.step(actions)
        stats.update(reward, info["distance_km"], active)
        if record:
            rows.append(_position(sim))
        active &= ~np.asarray(done, dtype=bool)
    tracks = None
    if record:
        lat, lon, alt, t = (np.stack(c) for c in zip(*rows, strict=True))
        tracks = Tracks(lat, lon, alt, t)
    return stats.result(), tracks


def _position(sim: Any) -> tuple[NDArray, ...]:
    return tuple(np.array(getattr(sim, k), dtype=np.float64) for k in ("lat", "lon", "alt", "t"))


PolicyFactory = Callable[[int], Any]  # batch index -> policy


def batch_slices(n: int, batch_size: int) -> list[slice]:
    """Consecutive index slices of at most `batch_size` covering range(n)."""
    if batch_size < 1:
        raise ValueError(f"batch_size must be >= 1, got {batch_size}")
    return [slice(i, min(i + batch_size, n)) for i in range(0, n, batch_size)]


def simulate_policy(
    make_policy: PolicyFactory,
    synthetic: Any,
    forecast: Any,
    episodes: Any,
    cfg: Config,
    month: str,
    batches: Sequence[int] | None = None,
    record: bool = False,
    progress: bool = False,
) -> tuple[dict[str, NDArray], dict[int, Tracks]]:
    """Run every batch (or the listed `batches`) of `episodes` with the policy built by
    `make_policy(batch_index)`; return metrics (over the batches run, in episode order) and the
    recorded tracks per batch index."""
    from hab.sim import BatchSimulator

    slices = batch_slices(len(episodes), cfg.eval.batch_size)
    chosen = range(len(slices)) if batches is None else sorted(set(batches))
    parts: list[dict[str, NDArray]] = []
    tracks: dict[int, Tracks] = {}
    it: Any = chosen
    if progress:
        from tqdm import tqdm

        it = tqdm(chosen, desc=f"eval {month}", unit="batch")
    for b in it:
        sl = slices[b]
        idx = np.arange(sl.start, sl.stop)
        rng = generator(cfg.seed, "eval", month, "sim", b)
        sim = BatchSimulator(synthetic, forecast, cfg.sim, len(idx), rng)
        result, tr = run_batch(make_policy(b), sim, episodes.take(idx), record=record)
        parts.append(result)
        if tr is not None:
            tracks[b] = tr
    merged = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    return merged, tracks


# ---------------------------------------------------------------------------------------------
# Episodes, scores and per-episode frames
# ---------------------------------------------------------------------------------------------


def evaluation_episodes(month: str, cfg: Config, synthetic: Any) -> Any:
    """The month's fixed evaluation episodes (`cfg.eval.episodes`, seeded by (seed, "eval", month))."""
    from hab.sim import Episodes

    return Episodes.sample(synthetic, cfg.sim, cfg.eval.episodes, generator(cfg.seed, "eval", month))


def episode_window_hours(cfg: Config) -> float:
    """Simulated length of an episode (h): steps * dt."""
    return cfg.sim.steps * cfg.sim.dt_s / 3600.0


def episode_scores(
    episodes: Any, synthetic: Any, forecast_ds: Any, synthetic_ds: Any, cfg: Config
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Forecast Score of each episode on the forecast and the synthetic cube, over the episode's
    window (warped time, `episode_window_hours`) at its target."""
    from hab.score import window_scores

    start = warped_start_times(episodes, synthetic)
    hours = episode_window_hours(cfg)
    lat, lon = np.asarray(episodes.target_lat), np.asarray(episodes.target_lon)
    fs_f = window_scores(forecast_ds, lat, lon, start, hours, cfg.score)
    fs_s = window_scores(synthetic_ds, lat, lon, start, hours, cfg.score)
    return fs_f, fs_s


def warped_start_times(episodes: Any, synthetic: Any) -> NDArray[np.datetime64]:
    """Episode starts on the cubes' (warped) time axis."""
    t0 = np.asarray(episodes.t0_s, dtype=np.float64)
    return synthetic.start_time + np.round(t0 * 1e9).astype("timedelta64[ns]")


def episode_start_times(episodes: Any, synthetic: Any) -> NDArray[np.datetime64]:
    """Real UTC start of each episode where the cube has `real_time`, else the warped time."""
    if synthetic.real_time is None:
        return warped_start_times(episodes, synthetic)
    return real_start_times(episodes.t0_s, synthetic.t_s, synthetic.real_time)


def episode_frame(
    episodes: Any,
    metrics: Mapping[str, NDArray],
    start_time: ArrayLike,
    fs_forecast: ArrayLike,
    fs_synthetic: ArrayLike,
    seeds: ArrayLike | None = None,
) -> pd.DataFrame:
    """The per-episode table of docs/formats.md (columns `EVAL_COLUMNS`)."""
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
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"evaluation file {p} does not exist")
    df = pd.read_csv(p)
    missing = [c for c in EVAL_COLUMNS if c not in df]
    if missing:
        raise ValueError(f"evaluation file {p} lacks columns {missing} (has {list(df.columns)})")
    df["start_time"] = pd.to_datetime(df["start_time"]).astype("datetime64[ns]")
    return df


# ---------------------------------------------------------------------------------------------
# Tables (pure)
# ---------------------------------------------------------------------------------------------


def _sd(x: pd.Series) -> float:
    """Sample standard deviation (ddof = 1; NaN for one value)."""
    return float(x.std(ddof=1)) if len(x) > 1 else float("nan")


def twr50_table(frames: Mapping[str, pd.DataFrame]) -> pd.DataFrame:
    """The paper's Table 6 from the DQN's per-episode frames by month: episodes, mean and SD of
    TWR50 and of the forecast score (forecast cube), over all episodes, plus the same score
    statistics over the episodes with a score above 0 (the paper's filtered view)."""
    rows = []
    for month, df in frames.items():
        fs = df["fs_forecast"].astype(float)
        pos = fs[fs > 0]
        rows.append(
            {
                "month": month,
                "episodes": len(df),
                "twr50_mean": float(df["twr50"].mean()),
                "twr50_sd": _sd(df["twr50"]),
                "fs_mean": float(fs.mean()),
                "fs_sd": _sd(fs),
                "episodes_fs_gt0": len(pos),
                "fs_gt0_mean": float(pos.mean()) if len(pos) else float("nan"),
                "fs_gt0_sd": _sd(pos),
            }
        )
    return pd.DataFrame(rows)


def policies_table(frames: Mapping[tuple[str, str], pd.DataFrame]) -> pd.DataFrame:
    """Per (month, policy): episodes, mean and SD of TWR25/50/75, mean total reward and mean
    final distance (km)."""
    rows = []
    for (month, policy), df in frames.items():
        row: dict[str, Any] = {"month": month, "policy": policy, "episodes": len(df)}
        for m in METRICS:
            row[f"{m}_mean"] = float(df[m].mean())
            row[f"{m}_sd"] = _sd(df[m])
        row["total_reward_mean"] = float(df["total_reward"].mean())
        row["final_distance_km_mean"] = float(df["final_distance_km"].mean())
        rows.append(row)
    return pd.DataFrame(rows)


def write_table(df: pd.DataFrame, path: str | Path) -> None:
    """Write a results table to CSV atomically."""
    with atomic_path(path) as tmp:
        df.to_csv(tmp, index=False, float_format="%.4f")


def _month_policy(path: Path) -> tuple[str, str]:
    """(month, policy) of `results/eval/{month}/{policy}.csv`."""
    return path.parent.name, path.stem


def run_twr50_table(eval_paths: Sequence[str | Path], out_path: str | Path) -> pd.DataFrame:
    """Read the DQN's `results/eval/{month}/dqn.csv` files and write Table 6."""
    frames = {_month_policy(Path(p))[0]: read_eval(p) for p in eval_paths}
    table = twr50_table(frames)
    write_table(table, out_path)
    return table


def run_policies_table(eval_paths: Sequence[str | Path], out_path: str | Path) -> pd.DataFrame:
    """Read every `results/eval/{month}/{policy}.csv` and write the per-policy table."""
    frames = {_month_policy(Path(p)): read_eval(p) for p in eval_paths}
    table = policies_table(frames)
    write_table(table, out_path)
    return table


# ---------------------------------------------------------------------------------------------
# Stage entry points (thin I/O around the above)
# ---------------------------------------------------------------------------------------------


def make_policy_factory(
    name: str, month: str, cfg: Config, synthetic: Any, forecast: Any, model_path: str | Path | None = None
) -> PolicyFactory:
    """A `batch index -> policy` factory for the policy `name` (dqn, stay, random, greedy, oracle)."""
    from hab.agents import policies as P

    if name == "dqn":
        if model_path is None:
            raise ValueError(f"policy dqn for {month} needs a model path (results/models/{month}/dqn.zip)")
        dqn = P.DQNPolicy.load(model_path, torch_threads=cfg.train.torch_threads)
        return lambda b: dqn
    if name == "stay":
        return lambda b: P.StayPolicy()
    if name == "random":
        return lambda b: P.RandomPolicy(generator(cfg.seed, "eval", month, "policy", "random", b))
    if name == "greedy":
        s = cfg.sim
        return lambda b: P.GreedyPolicy(s.altitude_min_m, s.altitude_max_m, cfg.eval.greedy_tolerance_m)
    if name == "oracle":
        from hab.agents.oracle import OraclePolicy

        oracle = OraclePolicy(synthetic, forecast, cfg.sim, cfg.eval.oracle)
        return lambda b: oracle
    raise ValueError(f"unknown policy {name!r}; choose one of dqn, stay, random, greedy, oracle")


@dataclass
class MonthData:
    """A month's cubes, loaded once: fast readers for the simulator, datasets for the score."""

    month: str
    synthetic: Any
    forecast: Any
    synthetic_ds: Any
    forecast_ds: Any

    @classmethod
    def load(cls, month: str, synthetic_path: str | Path, forecast_path: str | Path) -> MonthData:
        """Read both cubes of `month` (FileNotFoundError / CubeLayoutError naming the file)."""
        from hab.winds.cube import open_cube
        from hab.winds.lookup import ForecastWinds, SyntheticWinds

        syn_ds = open_cube(synthetic_path, kind="synthetic")
        fc_ds = open_cube(forecast_path, kind="forecast")
        return cls(
            month,
            SyntheticWinds.from_dataset(syn_ds, source=str(synthetic_path)),
            ForecastWinds.from_dataset(fc_ds, source=str(forecast_path)),
            syn_ds,
            fc_ds,
        )


def evaluate_policy(
    policy: str, data: MonthData, cfg: Config, model_path: str | Path | None = None, progress: bool = False
) -> pd.DataFrame:
    """The per-episode frame of `policy` on the month's fixed evaluation episodes."""
    episodes = evaluation_episodes(data.month, cfg, data.synthetic)
    factory = make_policy_factory(policy, data.month, cfg, data.synthetic, data.forecast, model_path)
    metrics, _ = simulate_policy(factory, data.synthetic, data.forecast, episodes, cfg, data.month, progress=progress)
    fs_f, fs_s = episode_scores(episodes, data.synthetic, data.forecast_ds, data.synthetic_ds, cfg)
    return episode_frame(episodes, metrics, episode_start_times(episodes, data.synthetic), fs_f, fs_s)


def run_evaluate(
    month: str,
    policy: str,
    cfg: Config,
    synthetic_path: str | Path,
    forecast_path: str | Path,
    out_path: str | Path,
    model_path: str | Path | None = None,
    progress: bool = True,
) -> pd.DataFrame:
    """Evaluate `policy` on `month` and write `results/eval/{month}/{policy}.csv`."""
    data = MonthData.load(month, synthetic_path, forecast_path)
    df = evaluate_policy(policy, data, cfg, model_path, progress=progress)
    write_eval(df, out_path)
    return df


def record_flights(
    policy: str, data: MonthData, cfg: Config, rows: Sequence[int], model_path: str | Path | None = None
) -> tuple[list[Tracks], dict[str, NDArray]]:
    """Rerun the batches holding evaluation episodes `rows` (positions in the month's episode
    list) with `policy`, recording positions; return one single-episode `Tracks` per row (in
    order) and the rerun's metrics of those rows (equal to the evaluation's)."""
    episodes = evaluation_episodes(data.month, cfg, data.synthetic)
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
