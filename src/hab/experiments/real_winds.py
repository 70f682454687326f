"""Station keeping on real winds: each calendar month's DQN trained on past years, flown on the next.

The real-winds profile (config/tucson.yaml, docs/real-winds.md) names months of one station's held
UWyo pages (`real.soundings_dir`). `real_plan` groups them by calendar month: the months of
`real_winds.test_years` are flown out of sample, every other year of that calendar month is a
training year. `train_past_years` trains one model per calendar month and seed on the training
years' cubes joined along time (`hab.experiments.pooled.pooled_winds`: one snapshot step between
years, so no episode crosses a junction), each year's training pool (the pipeline's
`hab.agents.pool.build_pool`) shifted to its offset, and selects the best checkpoint on validation
episodes of the training years only (the mean of each year's `validation_objective`, a stream apart
from training's and from the evaluation sets). Every policy is then flown on each month's own
evaluation set by the pipeline's evaluation (`hab.evaluation.episodes.run_evaluate_each`).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hab.core.config import Config
from hab.core.errors import ConfigError
from hab.core.layout import Layout
from hab.experiments.pooled import joined_pool

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class CalendarMonth:
    """One calendar month of the profile: its key (MM), training months and test months (YYYY-MM)."""

    key: str
    train: tuple[str, ...]
    test: tuple[str, ...]


def real_plan(cfg: Config, pages_dir: str | Path | None = None) -> dict[str, CalendarMonth]:
    """The profile's calendar months (MM -> `CalendarMonth`), from `months` and `real_winds.test_years`.

    ConfigError, before anything is built, when a test year has no month in `months`, when a
    calendar month has no training year or no test month, and (`hab.sources.held_pages.month_pages`)
    when a month asked for has no page in `pages_dir` (default `real.soundings_dir`)."""
    from hab.sources.held_pages import month_pages

    months = sorted(cfg.months)
    test_years = {int(y) for y in cfg.real_winds.test_years}
    years = {int(m[:4]) for m in months}
    absent = sorted(test_years - years)
    if absent:
        raise ConfigError(f"real_winds.test_years: year(s) {absent} have no month in months ({months[0]}..{months[-1]}); "
                          "add the year's months (and their pages in real.soundings_dir)")
    month_pages(cfg.real.soundings_dir if pages_dir is None else pages_dir, months)
    plan: dict[str, CalendarMonth] = {}
    for key in sorted({m[5:] for m in months}):
        of = [m for m in months if m[5:] == key]
        train = tuple(m for m in of if int(m[:4]) not in test_years)
        test = tuple(m for m in of if int(m[:4]) in test_years)
        if not train or not test:
            what = "no training year (every year of it is a test year)" if not train else \
                f"no month in the test year(s) {sorted(test_years)}"
            raise ConfigError(f"real-winds profile: calendar month {key} ({', '.join(of)}) has {what}")
        plan[key] = CalendarMonth(key, train, test)
    return plan


def model_key(calendar: str) -> str:
    """The month key of a calendar month's past-years models in the results layout (e.g. "past-07")."""
    return f"past-{calendar}"


def validation_split(total: int, years: int) -> int:
    """Validation episodes per training year for `total` in all (at least one each)."""
    return max(1, math.ceil(total / max(years, 1)))


def train_past_years(cfg: Config, cubes: Mapping[str, tuple[str | Path, str | Path]], out_model: str | Path,
                     curve_csv: str | Path, checkpoint_dir: str | Path, *, calendar: str, seed_index: int = 0,
                     progress: bool = False) -> Path:
    """Train one DQN on the training years' `cubes` (month -> (truth, forecast) paths) joined along time.

    Budget `train.total_timesteps`; with `train.select_best` the written model is the best on
    `train.validation_episodes` validation episodes spread evenly over the training years (their
    mean TWR50). The joined pool (each year's episodes, score and offset) is written beside the curve.
    No curriculum (a warning if one is configured)."""
    from hab.agents.train import train
    from hab.agents.validation import validation_objective
    from hab.core.rng import generator
    from hab.sim.gym_vector import build_simulator
    from hab.sim.vec_env import HabVecEnv

    datas, syn, fc, episodes = joined_pool(cfg, cubes, Path(curve_csv).parent / "episode_pool.csv", "real-winds")
    validate = None
    if cfg.train.select_best:
        n = validation_split(cfg.train.validation_episodes, len(datas))
        each = [validation_objective(cfg, m, d, n, stream="validation") for m, d in datas.items()]

        def validate(model: object) -> float:
            return float(np.mean([v(model) for v in each]))

    run_key = f"{model_key(calendar)}-seed{seed_index}"

    def make_env(seed: int) -> HabVecEnv:
        sim = build_simulator(syn, fc, cfg, cfg.train.n_envs, generator(seed, "vec_env", run_key), episodes=episodes)
        return HabVecEnv(sim)

    return train(cfg, make_env, out_model, curve_csv, checkpoint_dir, run_key=run_key, progress=progress,
                 validate=validate)


def model_paths(layout: Layout, month: str, seeds: Sequence[int]) -> list[str]:
    """Every training seed's past-years model of `month`'s (YYYY-MM) calendar month under `layout`."""
    return [str(layout.model(model_key(month[5:]), k)) for k in seeds]


def evaluation_files(cfg: Config, layout: Layout, seeds: Sequence[int], policies: Sequence[str],
                     pages_dir: str | Path | None = None) -> list[tuple[str, str, list[str]]]:
    """(month, policy, evaluation files) of every month of the profile's plan (training and test
    years) and every one of `policies` (`hab.evaluation.registry.eval_files`: one file per seed for the DQN)."""
    from hab.evaluation import registry

    rows = []
    for cal in real_plan(cfg, pages_dir).values():
        for m in (*cal.train, *cal.test):
            rows += [(m, p, registry.eval_files(p, m, layout, seeds)) for p in policies]
    return rows
