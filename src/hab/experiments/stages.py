"""The paper's other findings: rewards, perfect forecasts, transfer across months, tuning.

Each experiment trains or evaluates variants of the main pipeline and tabulates them beside it:

- rewards: the DQN trained with each of `sim.reward`'s rewards (piecewise = the main pipeline's
  models and evaluations; google and euclidean trained here), all scored by TWR50.
- perfect forecasts: models trained and evaluated with `sim.observe: synthetic` (the observed
  column's winds read from the synthetic cube at the forecast levels' altitudes: the same 7-level
  observation, not the full 250 m synthetic column) beside the main `observe: forecast` models,
  per forecast-score bin.
- transfer: every month's model on every month's evaluation set, and a model trained on all
  months at once (`hab.experiments.pooled`). The tables are `hab.experiments.tables`, the study `hab.experiments.importance`.
- tuning: a small Optuna study per month and `optuna.importance.get_param_importances`.

A variant is the loaded Config with an overlay (`variant_config`); its results live under
`results/experiments/<variant>/` with `hab.core.layout.Layout`'s naming (`ExperimentLayout`). Every
variant is trained with the first `experiments.seeds` training seeds and evaluated on the same
evaluation sets as the main pipeline (the set depends only on the seed, the month and the sim and
score settings that draw and score episodes, none of which a variant changes). The tables reuse
`hab.evaluation.tables`' uncertainty rules: with two or more seeds a 95 % Student-t interval over seed
means, with one over episodes; paired differences are per seed index on the same episodes.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from hab.core.config import Config, ConfigError
from hab.core.layout import Layout
from hab.evaluation.tables import write_table
from hab.experiments.pooled import POOLED
from hab.experiments.tables import MAIN_REWARD, rewards_table, score_bin_table, transfer_table
from hab.report.timings import benchmark_summary

if TYPE_CHECKING:
    from hab.winds.month import MonthData

log = logging.getLogger(__name__)

REWARD_VARIANTS: dict[str, dict[str, Any]] = {
    "reward-google": {"sim": {"reward": "google"}},
    "reward-euclidean": {"sim": {"reward": "euclidean"}},
}
PERFECT = "observe-synthetic"
VARIANTS: dict[str, dict[str, Any]] = {**REWARD_VARIANTS, PERFECT: {"sim": {"observe": "synthetic"}}}
# The month key of the pooled model's paths (it was trained on every month).
POOLED_KEY = "all"


# ---------------------------------------------------------------------------------------------
# Configuration and paths
# ---------------------------------------------------------------------------------------------


def variant_config(cfg: Config, variant: str) -> Config:
    """`cfg` with the overlay of `variant` (a key of `VARIANTS`; `POOLED` and "main" give `cfg`)."""
    if variant in (POOLED, "main"):
        return cfg
    if variant not in VARIANTS:
        raise ConfigError(f"unknown experiment variant {variant!r}; choose one of {sorted(VARIANTS)} or {POOLED}")
    return cfg.with_(VARIANTS[variant])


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
# Stage entry points (thin I/O around the above)
# ---------------------------------------------------------------------------------------------


def evaluate_models(data: MonthData, cfg: Config, models: Sequence[str | Path], out_paths: Sequence[str | Path]
                    ) -> list[pd.DataFrame]:
    """Fly each DQN model on `data`'s month's evaluation set (built once) and write one
    per-episode frame each (the same frames `hab.evaluation.episodes.run_evaluate` writes for that model)."""
    from hab.evaluation.episodes import (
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
    from hab.evaluation.episodes import MonthData

    data = MonthData.load(month, *cubes, time_interpolation=cfg.winds.time_interpolation)
    return evaluate_models(data, cfg, models, out_paths)


def read_variant_frames(paths: Mapping[str, Mapping[str, Sequence[str | Path]]]) -> dict[str, dict[str, list]]:
    """`paths[a][b]` (lists of evaluation CSVs) read as frames (`hab.evaluation.episodes.read_eval`)."""
    from hab.evaluation.episodes import read_eval

    return {a: {b: [read_eval(p) for p in ps] for b, ps in inner.items()} for a, inner in paths.items()}


PathsByMonth = Mapping[str, Mapping[str, Sequence[str | Path]]]


def run_rewards(paths: PathsByMonth, out_csv: str | Path, out_png: str | Path, source: str = "",
                reference: str = MAIN_REWARD) -> pd.DataFrame:
    """The rewards table and figure from `paths[reward][month]` (evaluation CSVs, one per seed),
    differences paired to the `reference` reward's frames."""
    from hab.report.plots.experiments import plot_rewards

    table = rewards_table(read_variant_frames(paths), reference=reference)
    write_table(table, out_csv)
    plot_rewards(table, out_png, source)
    return table


PERFECT_LABELS = {"forecast": "observe: forecast (main models)",
                  "synthetic": "observe: synthetic winds at the forecast levels"}


def run_perfect_forecast(paths: PathsByMonth, cfg: Config, out_csv: str | Path, out_png: str | Path) -> pd.DataFrame:
    """The perfect-forecast table (per score bin) and the side-by-side heatmaps (every month's
    first-seed episodes) from `paths[model][month]`, model `forecast` or `synthetic`."""
    from hab.report.plots.experiments import plot_perfect_forecast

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
    from hab.report.plots.experiments import plot_transfer

    table = transfer_table(read_variant_frames(paths))
    write_table(table, out_csv)
    plot_transfer(table, out_png, source)
    return table


def run_benchmark_summary(files: Mapping[str, Sequence[str | Path]], out_csv: str | Path) -> pd.DataFrame:
    """Write `benchmark_summary` of the parts' benchmark TSVs (files that do not exist are left out:
    a job that did not run here, e.g. the main pipeline's, has none)."""
    present = {part: [p for p in ps if Path(p).is_file()] for part, ps in files.items()}
    table = benchmark_summary(present)
    write_table(table, out_csv)
    return table
