"""Optuna hyperparameter search of the month's DQN (the paper's tuning, section 3.6).

TPE sampler with a median pruner over learning rate, exploration schedule (initial and final
epsilon, decay fraction), network size, batch size, train frequency, gamma and target update
interval. Each trial trains `tune.timesteps_per_trial` env steps with the train profile's other
settings and reports, `tune.reports_per_trial` times, the objective: the mean TWR50 of the
deterministic policy on a fixed, seeded set of `tune.validation_episodes` validation episodes
(drawn, like training's, above `train.score_threshold`, but from their own stream), flown in
one batch through the BatchSimulator. A pruned trial stops training at once.

The study lives in `tune.storage` (an Optuna storage URL: SQLite by default, any RDB URL such as
PostgreSQL lets several workers or cluster jobs share one study); a rerun continues the study. The
workers fill it to exactly `n_trials` finished (complete or pruned) trials: a trial asked for once
the study is full is not run (marked FAIL, user attribute `not_run`), and a worker whose trials
cannot fill it waits for the others' running ones. Each running trial beats a heartbeat into the
storage; a killed worker's trial goes stale after two missed beats, is marked FAIL by the next
worker (`fail_stale_trials`) and its parameters are queued again (`RetryFailedTrialCallback`), so
nothing is left RUNNING and no trial is lost. `results/tuning/{month}/best.yaml` holds the best trial's
parameters in the shape of the config's `train:` section, to be fed back with `--configfile`.
"""

from __future__ import annotations

import inspect
import logging
import os
import socket
import time
import warnings
from collections.abc import Callable
from datetime import datetime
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
from hab.core.errors import HabError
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
    return cfg.with_("train.dqn", {**cfg.train.dqn, **dqn_overrides},
                     "train.total_timesteps", cfg.tune.timesteps_per_trial)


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


# Seconds between a running trial's heartbeats; a trial is stale after GRACE_BEATS missed beats.
HEARTBEAT_S = 60
GRACE_BEATS = 2
FINISHED = (optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.PRUNED)
# The trials that hold (or will hold) one of the study's `n_trials` places.
LIVE = (*FINISHED, optuna.trial.TrialState.RUNNING, optuna.trial.TrialState.WAITING)


class StorageError(HabError):
    """An Optuna storage that cannot be opened (the message names the URL, never its password)."""


class StudyFull(Exception):
    """A trial asked for after the study held its `n_trials`: it is not run."""


def redact_url(url: str) -> str:
    """`url` with its password (if any) replaced by ***."""
    from sqlalchemy.engine import make_url

    try:
        return make_url(url).render_as_string(hide_password=True)
    except Exception:  # not a URL SQLAlchemy can parse: nothing to hide that it could find
        return url.split("@", 1)[-1] if "@" in url else url


def open_storage(url: str, heartbeat_s: int = HEARTBEAT_S) -> optuna.storages.RDBStorage:
    """The RDB storage at `url` with heartbeats every `heartbeat_s` seconds (a trial is stale after
    `GRACE_BEATS` missed ones; its parameters are retried once). Raises StorageError naming the
    URL without its password when the database cannot be reached or the URL is wrong."""
    from sqlalchemy.engine import make_url
    from sqlalchemy.exc import SQLAlchemyError

    ensure_storage_dir(url)
    engine_kwargs = {"connect_args": {"connect_timeout": 10}} if url.startswith("postgresql") else {}
    # Optuna 4.9 renamed the stale trial's callback (and its retrying one)
    named = "heartbeat_stale_trial_callback" if "heartbeat_stale_trial_callback" in inspect.signature(
        optuna.storages.RDBStorage).parameters else "failed_trial_callback"
    retry = getattr(optuna.storages, "RetryHeartbeatStaleTrialCallback", None) or optuna.storages.RetryFailedTrialCallback
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            return optuna.storages.RDBStorage(
                url, engine_kwargs=engine_kwargs, heartbeat_interval=heartbeat_s,
                grace_period=GRACE_BEATS * heartbeat_s,
                **{named: retry(max_retry=1)})
    except (SQLAlchemyError, ImportError, ValueError) as exc:
        reason = str(getattr(exc, "orig", None) or exc).strip().splitlines()[0]
        try:
            password = make_url(url).password
        except Exception:
            password = None
        if password:
            reason = reason.replace(str(password), "***")
        raise StorageError(f"Optuna storage {redact_url(url)}: cannot open it ({type(exc).__name__}: {reason}); "
                           "is the database server running and the URL right (tune.storage, hab tune --storage)?"
                           ) from None


def ensure_storage_dir(storage: str) -> None:
    """Create the folder of a relative or absolute SQLite storage file (other URLs untouched)."""
    prefix = "sqlite:///"
    if storage.startswith(prefix):
        Path(storage[len(prefix):]).parent.mkdir(parents=True, exist_ok=True)


def create_study(cfg: Config, storage: str, study_name: str, heartbeat_s: int = HEARTBEAT_S) -> optuna.Study:
    """Create or load the study (maximising TWR50) in `storage` (`open_storage`) with a seeded TPE
    sampler and the median pruner. The worker that creates the study samples with the study's seed
    (one worker: reproducible); one that joins an existing study (another worker, a rerun) with a
    seed of its own (host and pid), else two workers would draw the same start-up trials."""
    rdb = open_storage(storage, heartbeat_s)
    pruner = optuna.pruners.MedianPruner(n_startup_trials=cfg.tune.startup_trials, n_warmup_steps=0)

    def sampler(*keys: object) -> optuna.samplers.TPESampler:
        seed = int(generator(cfg.seed, "tune", study_name, *keys).integers(0, 2**31 - 1))
        return optuna.samplers.TPESampler(seed=seed, n_startup_trials=cfg.tune.startup_trials)

    try:  # the database's unique study name decides which worker creates it
        return optuna.create_study(storage=rdb, study_name=study_name, direction="maximize", sampler=sampler(),
                                   pruner=pruner)
    except optuna.exceptions.DuplicatedStudyError:
        return optuna.load_study(study_name=study_name, storage=rdb, pruner=pruner,
                                 sampler=sampler("worker", socket.gethostname(), os.getpid()))


def holds_place(trial: optuna.trial.FrozenTrial, now: datetime, grace_s: float) -> bool:
    """Whether `trial` holds one of a study's places: finished, queued, or running in a worker that
    beats a heartbeat (user attribute `worker`; a trial younger than `grace_s` seconds may not have
    set it yet). A RUNNING trial left by a worker without heartbeats holds none."""
    if trial.state in FINISHED or trial.state == optuna.trial.TrialState.WAITING:
        return True
    if trial.state != optuna.trial.TrialState.RUNNING:
        return False
    young = trial.datetime_start is not None and (now - trial.datetime_start).total_seconds() < grace_s
    return "worker" in trial.user_attrs or young


def optimize(
    study: optuna.Study,
    cfg: Config,
    month: str,
    make_env: Callable[[int], VecEnv],
    objective: Callable[[DQN], float],
    n_trials: int,
    poll_s: float = 5.0,
    grace_s: float = GRACE_BEATS * HEARTBEAT_S,
) -> optuna.Study:
    """Run trials until the study holds exactly `n_trials` finished (complete or pruned) ones, beside
    any other workers on the same storage. While the others' running trials would fill it, wait
    (`poll_s` seconds between looks) in case their worker dies (its trial is stale after `grace_s` s)."""
    from hab.agents.update_kernel import learner_threads

    worker = f"{socket.gethostname()}:{os.getpid()}"

    def run(trial: optuna.Trial) -> float:
        trial.set_user_attr("worker", worker)
        now = datetime.now()
        ahead = [t for t in study.get_trials(deepcopy=False)
                 if t.number < trial.number and holds_place(t, now, grace_s)]
        if len(ahead) >= n_trials:
            trial.set_user_attr("not_run", f"the study already held {n_trials} trials")
            raise StudyFull(f"trial {trial.number}: the study already holds {n_trials} trials")
        return run_trial(trial, cfg, month, make_env, objective)

    while True:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            optuna.storages.fail_stale_trials(study)  # a dead worker's trial: FAIL, its parameters queued again
        now = datetime.now()
        trials = study.get_trials(deepcopy=False)
        finished = sum(t.state in FINISHED for t in trials)
        if finished >= n_trials:
            return study
        waiting = any(t.state == optuna.trial.TrialState.WAITING for t in trials)
        if sum(holds_place(t, now, grace_s) for t in trials) >= n_trials and not waiting:
            time.sleep(poll_s)
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            with learner_threads(cfg.train.torch_threads):
                study.optimize(run, n_trials=1, catch=(StudyFull,))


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


def tuned_config(cfg: Config, best_yaml: str | Path) -> Config:
    """`cfg` with a study's best parameters (`write_best`'s `train:` overlay in `best_yaml`) over it."""
    from hab.core.config import ConfigError

    overlay = yaml.safe_load(Path(best_yaml).read_text())
    if not isinstance(overlay, dict) or set(overlay) != {"train"}:
        raise ConfigError(f"{best_yaml}: not a study's best parameters (a mapping with only a `train:` section)")
    try:
        return cfg.with_(overlay, validate=True)
    except ConfigError as exc:
        raise ConfigError(f"{best_yaml}: {exc}") from None


def tune_month(
    cfg: Config,
    month: str,
    storage: str,
    study_name: str,
    n_trials: int,
    results_dir: str | Path = "results",
    out_yaml: str | Path | None = None,
    cubes: tuple[str | Path, str | Path] | None = None,
    heartbeat_s: int = HEARTBEAT_S,
) -> optuna.Study:
    """Tune `month`'s DQN on its cubes (`cubes` = (synthetic, forecast) paths, else those in
    `results_dir`); write best.yaml to `out_yaml` when given. The storage is opened first, so an
    unreachable database fails before the cubes are read."""
    study = create_study(cfg, storage, study_name, heartbeat_s)
    data = load_month(month, results_dir, cfg, cubes)
    winds = (data.synthetic, data.forecast)
    train_pool = build_pool(cfg, month, winds, data.forecast_ds)
    objective = validation_objective(cfg, month, data, cfg.tune.validation_episodes, stream="tune")
    make_env = month_env_factory(cfg, month, winds, train_pool.above(cfg.train.score_threshold), results_dir)
    optimize(study, cfg, month, make_env, objective, n_trials, poll_s=min(5.0, heartbeat_s),
             grace_s=GRACE_BEATS * heartbeat_s)
    if out_yaml is not None:
        write_best(study, out_yaml)
    return study
