"""The paper's other findings: rewards, perfect forecasts, transfer across months, tuning.

Each experiment trains or evaluates variants of the main pipeline and tabulates them beside it:

- rewards: the DQN trained with each of `sim.reward`'s rewards (piecewise = the main pipeline's
  models and evaluations; google and euclidean trained here), all scored by TWR50.
- perfect forecasts: models trained and evaluated with `sim.observe: synthetic` (the observed
  column's winds read from the synthetic cube at the forecast levels' altitudes: the same 7-level
  observation, not the full 250 m synthetic column) beside the main `observe: forecast` models,
  per forecast-score bin.
- transfer: every month's model on every month's evaluation set, and a model trained on all
  months at once (`pooled_winds` concatenates the months' cubes along time).
- tuning: a small Optuna study per month and `optuna.importance.get_param_importances`.

A variant is the loaded Config with an overlay (`variant_config`); its results live under
`results/experiments/<variant>/` with `hab.layout.Layout`'s naming (`ExperimentLayout`). Every
variant is trained with the first `experiments.seeds` training seeds and evaluated on the same
evaluation sets as the main pipeline (the set depends only on the seed, the month and the sim and
score settings that draw and score episodes, none of which a variant changes). The tables reuse
`hab.tables`' uncertainty rules: with two or more seeds a 95 % Student-t interval over seed
means, with one over episodes; paired differences are per seed index on the same episodes.
"""

from __future__ import annotations

import itertools
import logging
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from hab.config import Config, ConfigError, deep_merge, from_dict
from hab.layout import Layout
from hab.tables import episode_mask, summary, t_interval, write_table

log = logging.getLogger(__name__)

# The main pipeline's reward and observation (what the variants are compared with).
MAIN_REWARD = "piecewise"
REWARD_VARIANTS: dict[str, dict[str, Any]] = {
    "reward-google": {"sim": {"reward": "google"}},
    "reward-euclidean": {"sim": {"reward": "euclidean"}},
}
PERFECT = "observe-synthetic"
VARIANTS: dict[str, dict[str, Any]] = {**REWARD_VARIANTS, PERFECT: {"sim": {"observe": "synthetic"}}}
POOLED = "pooled"
# The month key of the pooled model's paths (it was trained on every month).
POOLED_KEY = "all"
ALL_MONTHS = "all"


# ---------------------------------------------------------------------------------------------
# Configuration and paths
# ---------------------------------------------------------------------------------------------


def variant_config(cfg: Config, variant: str) -> Config:
    """`cfg` with the overlay of `variant` (a key of `VARIANTS`; `POOLED` and "main" give `cfg`)."""
    if variant in (POOLED, "main"):
        return cfg
    if variant not in VARIANTS:
        raise ConfigError(f"unknown experiment variant {variant!r}; choose one of {sorted(VARIANTS)} or {POOLED}")
    return from_dict(deep_merge(cfg.to_dict(), VARIANTS[variant]), validate=False)


def reward_variant(reward: str) -> str:
    """The variant name of a reward (`sim.reward`): reward-google, reward-euclidean."""
    name = f"reward-{reward}"
    if name not in REWARD_VARIANTS:
        raise ConfigError(f"config experiments.rewards: {reward!r} is not one of "
                          f"{sorted(v.split('-', 1)[1] for v in REWARD_VARIANTS)}")
    return name


def experiment_seeds(cfg: Config) -> list[int]:
    """The training seeds of every variant: the first `experiments.seeds` of `train.seeds`."""
    n = cfg.train.seeds if cfg.experiments.seeds is None else cfg.experiments.seeds
    if not 1 <= n <= cfg.train.seeds:
        raise ConfigError(f"config experiments.seeds: {n} must be between 1 and train.seeds ({cfg.train.seeds}): "
                          "the reward table pairs each variant seed with the main model of the same seed")
    return list(range(n))


def score_bin_edges(cfg: Config) -> np.ndarray:
    """`experiments.score_bins` checked: strictly ascending forecast-score edges in [0, 1]."""
    edges = np.asarray(cfg.experiments.score_bins, dtype=np.float64)
    if edges.size < 2 or not np.all(np.diff(edges) > 0) or edges[0] < 0 or edges[-1] > 1:
        raise ConfigError(f"config experiments.score_bins: {edges.tolist()} must be at least two strictly "
                          "ascending edges in [0, 1]")
    return edges


@dataclass(frozen=True)
class ExperimentLayout:
    """Where the experiments' results live under the results folder `root` (wildcards allowed)."""

    root: Path = Path("results")

    def __post_init__(self) -> None:
        object.__setattr__(self, "root", Path(self.root))

    def variant(self, variant: str) -> Layout:
        """A variant's own results folder (models, training, eval) with the main layout's naming."""
        return Layout(self.root / "experiments" / str(variant))

    def evaluations(self, variant: str, month: str, seeds: Sequence[int]) -> list[str]:
        """The DQN evaluation files of `variant` in `month` ("main": the main pipeline's), one per seed."""
        lay = Layout(self.root) if variant == "main" else self.variant(variant)
        return [str(lay.evaluation(month, "dqn", k)) for k in seeds]

    def models(self, variant: str, month: str, seeds: Sequence[int]) -> list[str]:
        """The models of `variant` in `month`, one per seed (the pooled variant's span every month)."""
        if variant == POOLED:
            return [str(self.pooled_model(k)) for k in seeds]
        return [str(self.variant(variant).model(month, k)) for k in seeds]

    def pooled_model(self, seed: int | str) -> Path:
        """The model trained on every month at once."""
        return self.variant(POOLED).model(POOLED_KEY, seed)

    def pooled_curve(self, seed: int | str) -> Path:
        """Its learning curve."""
        return self.variant(POOLED).curve(POOLED_KEY, seed)

    def transfer_evaluation(self, source: str, month: str, seed: int | str) -> Path:
        """Month `source`'s main model (training seed `seed`) evaluated on `month`'s evaluation set."""
        return Layout(self.root / "experiments" / "transfer" / f"from-{source}").evaluation(month, "dqn", seed)

    def importance(self, month: str) -> Path:
        """A month's tuning study's parameter importances (CSV)."""
        return self.root / "experiments" / "tuning" / str(month) / "importance.csv"

    def benchmarks(self) -> Path:
        """The folder of the experiment rules' benchmark TSVs."""
        return self.root / "benchmarks" / "rules" / "experiments"


def flat_paths(paths: Mapping[str, Mapping[str, Sequence[str]]]) -> list[str]:
    """Every path of nested `paths[a][b]` lists, in order (a rule's input)."""
    return [p for inner in paths.values() for ps in inner.values() for p in ps]


# ---------------------------------------------------------------------------------------------
# Tables (pure: per-episode frames in, tables out)
# ---------------------------------------------------------------------------------------------

Frames = Sequence[pd.DataFrame]


def _same_episodes(frames: Frames, what: str) -> None:
    first = frames[0]["seed"].to_numpy()
    for df in frames[1:]:
        if not np.array_equal(df["seed"].to_numpy(), first):
            raise ValueError(f"{what}: the evaluation frames do not hold the same episodes (rerun the evaluation)")


def paired_seeds(frames: Frames, base: Frames, metric: str, which: str) -> dict[str, float]:
    """Mean and 95 % CI of `frames` minus `base`, seed k paired with seed k on the same episodes:
    t over the per-seed mean differences with two or more pairs, over episodes with one."""
    if len(frames) != len(base):
        raise ValueError(f"paired difference: {len(frames)} frames against {len(base)} reference frames "
                         "(pair seed k with seed k)")
    _same_episodes([*base, *frames], "paired difference")
    m = episode_mask(base[0], which)
    diffs = [df[metric].to_numpy()[m] - b[metric].to_numpy()[m] for df, b in zip(frames, base, strict=True)]
    values = np.array([d.mean() for d in diffs]) if len(diffs) >= 2 else diffs[0]
    mean, lo, hi = t_interval(values)
    return {"mean": mean, "ci_lo": lo, "ci_hi": hi}


def concat_months(frames: Mapping[str, Frames]) -> list[pd.DataFrame]:
    """Per seed, the frames of every month stacked (the all-months episode set); `seed` made unique."""
    counts = {len(v) for v in frames.values()}
    if len(counts) != 1:
        raise ValueError(f"months have different numbers of seeds: { {m: len(v) for m, v in frames.items()} }")
    out = []
    for k in range(counts.pop()):
        parts = [fr[k].assign(seed=f"{m}/" + fr[k]["seed"].astype(str)) for m, fr in frames.items()]
        out.append(pd.concat(parts, ignore_index=True))
    return out


def _with_all_months(frames: Mapping[str, Frames]) -> dict[str, list[pd.DataFrame]]:
    out = {m: list(fr) for m, fr in frames.items()}
    if len(out) > 1:
        out[ALL_MONTHS] = concat_months(frames)
    return out


def rewards_table(frames: Mapping[str, Mapping[str, Frames]], reference: str = MAIN_REWARD) -> pd.DataFrame:
    """TWR50 per (month, reward) from `frames[reward][month]` (one frame per seed): per episode set
    the mean with its 95 % CI and the paired difference to `reference` (seed k minus seed k).
    An `all` month row stacks every month's episodes."""
    if reference not in frames:
        raise ValueError(f"rewards table: no frames of the reference reward {reference!r}")
    by_reward = {r: _with_all_months(f) for r, f in frames.items()}
    rows = []
    for month in by_reward[reference]:
        base = by_reward[reference][month]
        for reward, fr in by_reward.items():
            if month not in fr:
                raise ValueError(f"rewards table: reward {reward!r} has no evaluation of {month}")
            row: dict[str, Any] = {"month": month, "reward": reward, "seeds": len(fr[month])}
            for which in ("counted", "all"):
                s = summary(fr[month], "twr50", which)
                d = paired_seeds(fr[month], base, "twr50", which)
                row |= {
                    f"{which}_episodes": int(episode_mask(fr[month][0], which).sum()),
                    f"{which}_twr50_mean": s["mean"], f"{which}_twr50_ci_lo": s["ci_lo"],
                    f"{which}_twr50_ci_hi": s["ci_hi"],
                    f"{which}_minus_{reference}": d["mean"], f"{which}_minus_{reference}_ci_lo": d["ci_lo"],
                    f"{which}_minus_{reference}_ci_hi": d["ci_hi"],
                }
            row["ci_method"] = summary(fr[month], "twr50", "counted")["ci_method"]
            rows.append(row)
    return pd.DataFrame(rows)


def _bin_difference(fr: Frames, base: Frames, m: np.ndarray, perfect: bool) -> dict[str, float]:
    """Paired difference (seed k minus seed k) over the episodes `m` of the share of TWR50 = 1
    (`perfect`) or of TWR50: t over seed means with two or more pairs, over episodes with one."""
    def values(df: pd.DataFrame) -> np.ndarray:
        x = df["twr50"].to_numpy(dtype=np.float64)[m]
        return (x >= 1.0).astype(np.float64) if perfect else x

    diffs = [values(a) - values(b) for a, b in zip(fr, base, strict=True)]
    mean, lo, hi = t_interval(np.array([d.mean() for d in diffs]) if len(diffs) >= 2 else diffs[0])
    return {"mean": mean, "ci_lo": lo, "ci_hi": hi}


def score_bin_table(frames: Mapping[str, Mapping[str, Frames]], edges: Sequence[float],
                    reference: str | None = None) -> pd.DataFrame:
    """Per (model, month, forecast-score bin) from `frames[model][month]` (one frame per seed): the
    episodes in the bin (per seed; bins open below, closed above, so score-0 episodes fall in none),
    the share with TWR50 = 1 and the mean TWR50, each the mean over seeds. An `all` month row
    stacks every month's episodes. With a `reference` model, each model's paired difference to it
    on the bin's episodes (`p_minus_ref`, `twr50_minus_ref`, with 95 % CIs)."""
    e = np.asarray(edges, dtype=np.float64)
    if reference is not None and reference not in frames:
        raise ValueError(f"score-bin table: no frames of the reference model {reference!r}")
    ref = None if reference is None else _with_all_months(frames[reference])
    rows = []
    for model, by_month in frames.items():
        for month, fr in _with_all_months(by_month).items():
            _same_episodes(fr, f"{model} {month}")
            fs = fr[0]["fs_forecast"].to_numpy(dtype=np.float64)
            for lo, hi in itertools.pairwise(e):
                with np.errstate(invalid="ignore"):
                    m = (fs > lo) & (fs <= hi)
                n = int(m.sum())
                perfect = [float((df["twr50"].to_numpy()[m] >= 1.0).mean()) if n else np.nan for df in fr]
                mean = [float(df["twr50"].to_numpy()[m].mean()) if n else np.nan for df in fr]
                row = {"model": model, "month": month, "fs_lo": float(lo), "fs_hi": float(hi), "seeds": len(fr),
                       "episodes": n, "p_twr50_is_1": float(np.mean(perfect)), "twr50_mean": float(np.mean(mean))}
                if ref is not None:
                    if month not in ref or len(ref[month]) != len(fr):
                        raise ValueError(f"score-bin table: {model} {month} has no reference frames of as many seeds")
                    _same_episodes([*ref[month], *fr], f"{model} {month} against {reference}")
                    for name, flag in (("p", True), ("twr50", False)):
                        d = (_bin_difference(fr, ref[month], m, flag) if n else
                             {"mean": np.nan, "ci_lo": np.nan, "ci_hi": np.nan})
                        row |= {f"{name}_minus_ref": d["mean"], f"{name}_minus_ref_ci_lo": d["ci_lo"],
                                f"{name}_minus_ref_ci_hi": d["ci_hi"]}
                rows.append(row)
    return pd.DataFrame(rows)


def transfer_table(frames: Mapping[str, Mapping[str, Frames]]) -> pd.DataFrame:
    """TWR50 of each training month's models (`frames[train][eval month]`, one frame per seed; the
    `pooled` model is a training "month" too) on each month's evaluation set: counted and all
    episode means with the 95 % CI, and the difference to the evaluated month's own models."""
    rows = []
    for train_month, by_month in frames.items():
        for month, fr in by_month.items():
            _same_episodes(fr, f"{train_month} on {month}")
            row: dict[str, Any] = {"train_month": train_month, "eval_month": month, "seeds": len(fr)}
            for which in ("counted", "all"):
                s = summary(fr, "twr50", which)
                row |= {f"{which}_twr50_mean": s["mean"], f"{which}_twr50_ci_lo": s["ci_lo"],
                        f"{which}_twr50_ci_hi": s["ci_hi"]}
            row["ci_method"] = summary(fr, "twr50", "counted")["ci_method"]
            rows.append(row)
    table = pd.DataFrame(rows)
    own = table[table["train_month"] == table["eval_month"]].set_index("eval_month")
    for which in ("counted", "all"):
        ref = table["eval_month"].map(own[f"{which}_twr50_mean"])
        table[f"{which}_minus_own"] = table[f"{which}_twr50_mean"] - ref
    return table


def importance_frame(month: str, importances: Mapping[str, float], n_complete: int, best: float) -> pd.DataFrame:
    """One month's parameter importances (normalised to sum to 1) as rows,
    most important first, with the study's completed trials and best mean validation TWR50."""
    items = sorted(importances.items(), key=lambda kv: -kv[1])
    return pd.DataFrame({"month": month, "param": [k for k, _ in items], "importance": [float(v) for _, v in items],
                         "rank": np.arange(1, len(items) + 1), "trials_complete": int(n_complete),
                         "best_twr50": float(best)})


def benchmark_summary(files: Mapping[str, Sequence[str | Path]]) -> pd.DataFrame:
    """Wall seconds per experiment part from Snakemake benchmark TSVs (`files[part]`): jobs, the
    sum of their seconds and the longest job."""
    rows = []
    for part, paths in files.items():
        secs = [float(pd.read_csv(p, sep="\t")["s"].iloc[-1]) for p in paths]
        rows.append({"part": part, "jobs": len(secs), "job_s_sum": float(np.sum(secs)) if secs else 0.0,
                     "job_s_max": float(np.max(secs)) if secs else 0.0})
    return pd.DataFrame(rows)


# ---------------------------------------------------------------------------------------------
# Pooled training: every month's cubes as one (pure array work)
# ---------------------------------------------------------------------------------------------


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


def pooled_winds(parts: Mapping[str, tuple[Any, Any]]) -> tuple[Any, Any, dict[str, float]]:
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


def shift_episodes(episodes: Any, offset_s: float) -> Any:
    """`episodes` (hab.sim.Episodes) with their start times moved by `offset_s` seconds."""
    from hab.sim.episodes import Episodes

    return Episodes(episodes.target_lat, episodes.target_lon, episodes.t0_s + float(offset_s), episodes.alt0_m)


# ---------------------------------------------------------------------------------------------
# Stage entry points (thin I/O around the above)
# ---------------------------------------------------------------------------------------------


def evaluate_models(data: Any, cfg: Config, models: Sequence[str | Path], out_paths: Sequence[str | Path]
                    ) -> list[pd.DataFrame]:
    """Fly each DQN model on `data`'s month's evaluation set (built once) and write one
    per-episode frame each (the same frames `hab.evaluate.run_evaluate` writes for that model)."""
    from hab.evaluate import (
        episode_frame,
        episode_start_times,
        evaluation_set,
        make_policy_factory,
        simulate_policy,
        write_eval,
    )

    if len(models) != len(out_paths):
        raise ValueError(f"{len(models)} models for {len(out_paths)} output files")
    es = evaluation_set(data.month, cfg, data)
    start = episode_start_times(es.episodes, data.synthetic)
    out = []
    for model, path in zip(models, out_paths, strict=True):
        factory = make_policy_factory("dqn", data.month, cfg, data.synthetic, data.forecast, model)
        metrics, _ = simulate_policy(factory, data.synthetic, data.forecast, es.episodes, cfg, data.month)
        df = episode_frame(es.episodes, metrics, start, es.fs_forecast, es.fs_synthetic, seeds=es.index,
                           counted=es.counted)
        write_eval(df, path)
        c = df["counted"].to_numpy(bool)
        log.info("%s on %s: TWR50 %.3f counted, %.3f all -> %s", model, data.month, df["twr50"][c].mean(),
                 df["twr50"].mean(), path)
        out.append(df)
    return out


def run_evaluate_models(month: str, cfg: Config, cubes: tuple[str | Path, str | Path], models: Sequence[str | Path],
                        out_paths: Sequence[str | Path]) -> list[pd.DataFrame]:
    """Load `month`'s cubes and `evaluate_models`."""
    from hab.evaluate import MonthData

    data = MonthData.load(month, *cubes, time_interpolation=cfg.winds.time_interpolation)
    return evaluate_models(data, cfg, models, out_paths)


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
    import dataclasses

    from hab.agents.pool import build_pool
    from hab.agents.train import train
    from hab.evaluate import MonthData
    from hab.io import atomic_path
    from hab.rng import generator
    from hab.sim.episodes import Episodes
    from hab.sim.gym_vector import build_simulator
    from hab.sim.vec_env import HabVecEnv

    if cfg.train.curriculum_final_threshold is not None:
        log.warning("pooled training ignores the curriculum (train.curriculum_final_threshold)")
    datas = {m: MonthData.load(m, *p, time_interpolation=cfg.winds.time_interpolation) for m, p in cubes.items()}
    syn, fc, offsets = pooled_winds({m: (d.synthetic, d.forecast) for m, d in datas.items()})
    parts, frames = [], []
    for m, d in datas.items():
        pool = build_pool(cfg, m, (d.synthetic, d.forecast), d.forecast_ds)
        keep = pool.mask(cfg.train.score_threshold)
        parts.append(shift_episodes(pool.above(cfg.train.score_threshold), offsets[m]))
        frames.append(pool.to_frame()[keep].assign(month=m, offset_s=offsets[m]))
    episodes = Episodes.concat(parts)
    with atomic_path(Path(curve_csv).parent / "episode_pool.csv") as tmp:
        pd.concat(frames, ignore_index=True).to_csv(tmp, index=False)
    log.info("pooled %s: %d training episodes", "+".join(cubes), len(episodes))
    tcfg = dataclasses.replace(cfg, train=dataclasses.replace(cfg.train, select_best=False))
    run_key = f"{POOLED}-seed{seed_index}"

    def make_env(seed: int) -> HabVecEnv:
        sim = build_simulator(syn, fc, tcfg, tcfg.train.n_envs, generator(seed, "vec_env", POOLED), episodes=episodes)
        return HabVecEnv(sim)

    return train(tcfg, make_env, out_model, curve_csv, checkpoint_dir, run_key=run_key, progress=progress)


def tuning_config(cfg: Config) -> Config:
    """`cfg` with the importance study's budget: `experiments.tuning_trials` trials of
    `experiments.tuning_timesteps` steps, all random-search start-up trials (so none is pruned and
    every trial's parameters are drawn independently, which the importance estimate needs)."""
    ex = cfg.experiments
    return from_dict(deep_merge(cfg.to_dict(), {"tune": {"trials": ex.tuning_trials,
                                                         "timesteps_per_trial": ex.tuning_timesteps,
                                                         "startup_trials": ex.tuning_trials}}), validate=False)


def study_name(month: str) -> str:
    """The Optuna study of a month's importance experiment (apart from the `tune` rule's study)."""
    return f"hab-experiments-importance-{month}"


# Share of the best trials whose parameter distribution PED-ANOVA compares with all trials'
# (Optuna's default is 0.1: too few of 8 trials; a quarter keeps two).
IMPORTANCE_QUANTILE = 0.25


def run_importance(cfg: Config, month: str, results_dir: str | Path, out_csv: str | Path) -> pd.DataFrame:
    """Run (or continue) `month`'s importance study in `tune.storage` and write its parameter
    importances to `out_csv`: `optuna.importance.get_param_importances` with PED-ANOVA (Optuna's
    default, fANOVA, needs scikit-learn, which hab does not depend on), comparing the best
    `IMPORTANCE_QUANTILE` of the completed trials with all of them; importances sum to 1."""
    import optuna

    from hab.agents.tune import tune_month

    tcfg = tuning_config(cfg)
    study = tune_month(tcfg, month, tcfg.tune.storage, study_name(month), tcfg.tune.trials, results_dir=results_dir)
    complete = study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))
    if len(complete) < 2:
        raise ValueError(f"{month}: the importance study {study_name(month)!r} holds {len(complete)} completed "
                         "trial(s); at least 2 are needed (raise experiments.tuning_trials)")
    evaluator = optuna.importance.PedAnovaImportanceEvaluator(target_quantile=IMPORTANCE_QUANTILE)
    imp = optuna.importance.get_param_importances(study, evaluator=evaluator, normalize=True)
    frame = importance_frame(month, imp, len(complete), float(study.best_value))
    write_table(frame, out_csv)
    return frame


def read_variant_frames(paths: Mapping[str, Mapping[str, Sequence[str | Path]]]) -> dict[str, dict[str, list]]:
    """`paths[a][b]` (lists of evaluation CSVs) read as frames (`hab.evaluate.read_eval`)."""
    from hab.evaluate import read_eval

    return {a: {b: [read_eval(p) for p in ps] for b, ps in inner.items()} for a, inner in paths.items()}


PathsByMonth = Mapping[str, Mapping[str, Sequence[str | Path]]]


def run_rewards(paths: PathsByMonth, out_csv: str | Path, out_png: str | Path, source: str = "",
                reference: str = MAIN_REWARD) -> pd.DataFrame:
    """The rewards table and figure from `paths[reward][month]` (evaluation CSVs, one per seed),
    differences paired to the `reference` reward's frames."""
    from hab.plots.experiments import plot_rewards

    table = rewards_table(read_variant_frames(paths), reference=reference)
    write_table(table, out_csv)
    plot_rewards(table, out_png, source)
    return table


PERFECT_LABELS = {"forecast": "observe: forecast (main models)",
                  "synthetic": "observe: synthetic winds at the forecast levels"}


def run_perfect_forecast(paths: PathsByMonth, cfg: Config, out_csv: str | Path, out_png: str | Path) -> pd.DataFrame:
    """The perfect-forecast table (per score bin) and the side-by-side heatmaps (every month's
    first-seed episodes) from `paths[model][month]`, model `forecast` or `synthetic`."""
    from hab.plots.experiments import plot_perfect_forecast

    frames = read_variant_frames(paths)
    table = score_bin_table(frames, score_bin_edges(cfg), reference="forecast" if "forecast" in frames else None)
    write_table(table, out_csv)
    first = {model: pd.concat([fr[0] for fr in by_month.values()], ignore_index=True)
             for model, by_month in frames.items()}
    edges = score_bin_edges(cfg)
    plot_perfect_forecast(first, out_png, PERFECT_LABELS, cfg.eval.heatmap_bins, cfg.eval.heatmap_min_count,
                          top_bin=float(edges[-2]))
    return table


def run_transfer(paths: PathsByMonth, out_csv: str | Path, out_png: str | Path, source: str = "") -> pd.DataFrame:
    """The transfer table and matrix figure from `paths[train month][eval month]`."""
    from hab.plots.experiments import plot_transfer

    table = transfer_table(read_variant_frames(paths))
    write_table(table, out_csv)
    plot_transfer(table, out_png, source)
    return table


def run_importance_table(paths: Sequence[str | Path], out_csv: str | Path, out_png: str | Path) -> pd.DataFrame:
    """Every month's importance CSV stacked into one table, and its figure."""
    from hab.plots.experiments import plot_importance

    table = pd.concat([pd.read_csv(p) for p in paths], ignore_index=True)
    write_table(table, out_csv)
    trials = table.groupby("month", sort=False)["trials_complete"].first().tolist()
    plot_importance(table, out_png, trials)
    return table


def run_benchmark_summary(files: Mapping[str, Sequence[str | Path]], out_csv: str | Path) -> pd.DataFrame:
    """Write `benchmark_summary` of the parts' benchmark TSVs (files that do not exist are left out:
    a job that did not run here, e.g. the main pipeline's, has none)."""
    present = {part: [p for p in ps if Path(p).is_file()] for part, ps in files.items()}
    table = benchmark_summary(present)
    write_table(table, out_csv)
    return table
