"""The tuning-importance experiment: a small Optuna study per month and its parameter importances.

`tuning_config` sets the study's budget (`experiments.tuning_trials` random-search trials of
`experiments.tuning_timesteps` steps), `run_importance` runs or resumes the study in the RDB
storage `tune.storage` (so several workers can share it) and writes PED-ANOVA importances;
`run_importance_table` stacks the months into the experiment's table and figure.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from hab.core.config import Config
from hab.evaluation.tables import write_table


def importance_frame(month: str, importances: Mapping[str, float], n_complete: int, best: float) -> pd.DataFrame:
    """One month's parameter importances (normalised to sum to 1) as rows,
    most important first, with the study's completed trials and best mean validation TWR50."""
    items = sorted(importances.items(), key=lambda kv: -kv[1])
    return pd.DataFrame({"month": month, "param": [k for k, _ in items], "importance": [float(v) for _, v in items],
                         "rank": np.arange(1, len(items) + 1), "trials_complete": int(n_complete),
                         "best_twr50": float(best)})


def tuning_config(cfg: Config) -> Config:
    """`cfg` with the importance study's budget: `experiments.tuning_trials` trials of
    `experiments.tuning_timesteps` steps, all random-search start-up trials (so none is pruned and
    every trial's parameters are drawn independently, which the importance estimate needs)."""
    ex = cfg.experiments
    return cfg.with_("tune.trials", ex.tuning_trials, "tune.timesteps_per_trial", ex.tuning_timesteps,
                     "tune.startup_trials", ex.tuning_trials)


def importance_study(cfg: Config, month: str) -> str:
    """The Optuna study of `month`'s importance experiment under `cfg` (apart from the `tune` rule's:
    its own prefix, and the hash of the experiment's tuning budget)."""
    from hab.agents.studies import study_name

    return study_name(tuning_config(cfg), month, prefix="hab-experiments-importance")


# Share of the best trials whose parameter distribution PED-ANOVA compares with all trials'
# (Optuna's default is 0.1: too few of 8 trials; a quarter keeps two).
IMPORTANCE_QUANTILE = 0.25


def run_importance(cfg: Config, month: str, cubes: tuple[str | Path, str | Path], out_csv: str | Path,
                   study: str | None = None) -> pd.DataFrame:
    """Run (or continue) `month`'s importance study (named `study`, by default `importance_study`) on
    its `cubes` ((synthetic, forecast) paths) in `tune.storage` and write its parameter importances to `out_csv`: `optuna.importance.get_param_importances` with PED-ANOVA (Optuna's
    default, fANOVA, needs scikit-learn, which hab does not depend on), comparing the best
    `IMPORTANCE_QUANTILE` of the completed trials with all of them; importances sum to 1."""
    import optuna

    from hab.agents.tune import tune_month

    tcfg = tuning_config(cfg)
    name = study or importance_study(cfg, month)
    result = tune_month(tcfg, month, tcfg.tune.storage, name, tcfg.tune.trials, cubes=cubes)
    complete = result.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))
    if len(complete) < 2:
        raise ValueError(f"{month}: the importance study {name!r} holds {len(complete)} completed "
                         "trial(s); at least 2 are needed (raise experiments.tuning_trials)")
    evaluator = optuna.importance.PedAnovaImportanceEvaluator(target_quantile=IMPORTANCE_QUANTILE)
    imp = optuna.importance.get_param_importances(result, evaluator=evaluator, normalize=True)
    frame = importance_frame(month, imp, len(complete), float(result.best_value))
    write_table(frame, out_csv)
    return frame


def run_importance_table(paths: Sequence[str | Path], out_csv: str | Path, out_png: str | Path) -> pd.DataFrame:
    """Every month's importance CSV stacked into one table, and its figure."""
    from hab.report.plots.experiments import plot_importance

    table = pd.concat([pd.read_csv(p) for p in paths], ignore_index=True)
    write_table(table, out_csv)
    trials = table.groupby("month", sort=False)["trials_complete"].first().tolist()
    plot_importance(table, out_png, trials)
    return table
