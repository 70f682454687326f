"""Optuna hyperparameter search of the month's DQN (the paper's tuning, section 3.6).

TPE sampler with a median pruner over learning rate, exploration schedule (initial and final
epsilon, decay fraction), network size, batch size, train frequency, gamma and target update
interval. Each trial trains `tune.timesteps_per_trial` env steps with the train profile's other
settings and reports, `tune.reports_per_trial` times, the objective: the mean TWR50 of the
deterministic policy on a fixed, seeded set of `tune.validation_episodes` validation episodes
(drawn, like training's, above `train.score_threshold`, but from their own stream), flown in
one batch through the BatchSimulator. A pruned trial stops training at once.

The study lives in `tune.storage` (an Optuna storage URL: SQLite by default, any RDB URL lets
several workers or cluster jobs share one study); a rerun continues the study and stops once it
holds `n_trials` finished trials. `results/tuning/{month}/best.yaml` holds the best trial's
parameters in the shape of the config's `train:` section, to be fed back with `--configfile`.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Callable
from pathlib import Path
from typing import Any

import optuna
import yaml
from stable_baselines3 import DQN
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecEnv

from hab.agents.learners import new_model
from hab.agents.pool import build_pool
from hab.agents.studies import NET_ARCHS, SEARCH_SPACE
from hab.agents.train import load_month, month_env_factory, run_seed
from hab.agents.validation import validation_objective
from hab.core.config import Config
from hab.core.io import write_text_atomic
from hab.core.rng import generator

log = logging.getLogger(__name__)

def suggest_dqn(trial: optuna.Trial) -> dict[str, Any]:
    """The DQN arguments of a trial (the keys of the config's `train.dqn`), drawn from `SEARCH_SPACE`."""
    out: dict[str, Any] = {}
    for name, (kind, *args) in SEARCH_SPACE.items():
        if kind == "float":
            low, high, log_scale = args
            out[name] = trial.suggest_float(name, low, high, log=log_scale)
        else:
            out[name] = trial.suggest_categorical(name, list(args[0]))
    out["net_arch"] = list(NET_ARCHS[out["net_arch"]])
    return out


def params_to_dqn(params: dict[str, Any]) -> dict[str, Any]:
    """A study's `best_params` (as suggested by `suggest_dqn`) as `train.dqn` config values."""
    out = dict(params)
    if "net_arch" in out:
        out["net_arch"] = list(NET_ARCHS[out["net_arch"]])
    return out


def trial_config(cfg: Config, dqn_overrides: dict[str, Any]) -> Config:
    """`cfg` with the trial's DQN arguments over train.dqn and the tuning budget as total_timesteps."""
    dqn = {**cfg.train.dqn, **dqn_overrides}
    train = dataclasses.replace(cfg.train, dqn=dqn, total_timesteps=cfg.tune.timesteps_per_trial)
    return dataclasses.replace(cfg, train=train)


class ReportCallback(BaseCallback):
    """Report the objective to the trial every `every_steps`; stop training when it is pruned."""

    def __init__(self, trial: optuna.Trial, every_steps: int, objective: Callable[[DQN], float]) -> None:
        super().__init__()
        self.trial = trial
        self.every_steps = max(int(every_steps), 1)
        self.objective = objective
        self._next = self.every_steps
        self.last_value: float | None = None
        self.last_step: int | None = None
        self.pruned = False

    def _on_step(self) -> bool:
        if self.num_timesteps < self._next:
            return True
        self._next += self.every_steps
        return self.report()

    def report(self) -> bool:
        """Evaluate and report at the current step; False (stop) when the trial should be pruned."""
        self.last_value = self.objective(self.model)
        self.last_step = self.num_timesteps
        self.trial.report(self.last_value, self.num_timesteps)
        if self.trial.should_prune():
            self.pruned = True
            return False
        return True


def run_trial(
    trial: optuna.Trial,
    cfg: Config,
    month: str,
    make_env: Callable[[int], VecEnv],
    objective: Callable[[DQN], float],
) -> float:
    """Train one trial's DQN and return its final objective (raising TrialPruned when pruned)."""
    tcfg = trial_config(cfg, suggest_dqn(trial))
    env = make_env(run_seed(tcfg, month, "tune", "env", trial.number))
    try:
        model = new_model(tcfg, env, run_seed(tcfg, month, "tune", "model", trial.number), None)
        every = tcfg.train.total_timesteps // cfg.tune.reports_per_trial
        cb = ReportCallback(trial, every, objective)
        model.learn(total_timesteps=tcfg.train.total_timesteps, callback=cb)
    finally:
        env.close()
    if cb.pruned:
        raise optuna.TrialPruned(f"pruned at {model.num_timesteps} steps (TWR50 {cb.last_value:.3f})")
    if cb.last_step != model.num_timesteps:
        cb.report()
        if cb.pruned:
            raise optuna.TrialPruned(f"pruned at {model.num_timesteps} steps (TWR50 {cb.last_value:.3f})")
    return float(cb.last_value)


def ensure_storage_dir(storage: str) -> None:
    """Create the folder of a relative or absolute SQLite storage file (other URLs untouched)."""
    prefix = "sqlite:///"
    if storage.startswith(prefix):
        Path(storage[len(prefix):]).parent.mkdir(parents=True, exist_ok=True)


def create_study(cfg: Config, storage: str, study_name: str) -> optuna.Study:
    """Create or load the study (maximising TWR50) with the seeded TPE sampler and median pruner."""
    ensure_storage_dir(storage)
    seed = int(generator(cfg.seed, "tune", study_name).integers(0, 2**31 - 1))
    sampler = optuna.samplers.TPESampler(seed=seed, n_startup_trials=cfg.tune.startup_trials)
    pruner = optuna.pruners.MedianPruner(n_startup_trials=cfg.tune.startup_trials, n_warmup_steps=0)
    return optuna.create_study(storage=storage, study_name=study_name, direction="maximize",
                               sampler=sampler, pruner=pruner, load_if_exists=True)


def optimize(
    study: optuna.Study,
    cfg: Config,
    month: str,
    make_env: Callable[[int], VecEnv],
    objective: Callable[[DQN], float],
    n_trials: int,
) -> optuna.Study:
    """Run trials until the study holds `n_trials` finished (complete or pruned) ones."""
    import torch

    torch.set_num_threads(cfg.train.torch_threads)
    states = (optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.PRUNED)
    done = len(study.get_trials(deepcopy=False, states=states))
    if done < n_trials:
        stop = optuna.study.MaxTrialsCallback(n_trials, states=states)
        study.optimize(lambda t: run_trial(t, cfg, month, make_env, objective), n_trials=n_trials - done,
                       callbacks=[stop])
    return study


def best_train_section(study: optuna.Study) -> dict[str, Any]:
    """The best completed trial's parameters as a config overlay `{"train": {"dqn": {...}}}`."""
    try:
        best = study.best_trial
    except ValueError:
        raise ValueError(f"study {study.study_name!r}: no completed trial yet") from None
    return {"train": {"dqn": params_to_dqn(best.params)}}


def write_best(study: optuna.Study, path: str | Path) -> None:
    """Write the best parameters to `path` (YAML, atomically), with the score in a header comment."""
    best = study.best_trial
    head = (f"# Best of Optuna study {study.study_name!r}: trial {best.number}, mean TWR50 "
            f"{best.value:.4f} on the validation episodes ({len(study.trials)} trials).\n"
            f"# Feed back with: snakemake --configfile config/config.yaml {Path(path).as_posix()}\n")
    write_text_atomic(path, head + yaml.safe_dump(best_train_section(study), sort_keys=True))


def tune_month(
    cfg: Config,
    month: str,
    storage: str,
    study_name: str,
    n_trials: int,
    results_dir: str | Path = "results",
    out_yaml: str | Path | None = None,
    cubes: tuple[str | Path, str | Path] | None = None,
) -> optuna.Study:
    """Tune `month`'s DQN on its cubes (`cubes` = (synthetic, forecast) paths, else those in
    `results_dir`); write best.yaml to `out_yaml` when given."""
    data = load_month(month, results_dir, cfg, cubes)
    winds = (data.synthetic, data.forecast)
    train_pool = build_pool(cfg, month, winds, data.forecast_ds)
    objective = validation_objective(cfg, month, data, cfg.tune.validation_episodes, stream="tune")
    make_env = month_env_factory(cfg, month, winds, train_pool.above(cfg.train.score_threshold), results_dir)
    study = create_study(cfg, storage, study_name)
    optimize(study, cfg, month, make_env, objective, n_trials)
    if out_yaml is not None:
        write_best(study, out_yaml)
    return study
