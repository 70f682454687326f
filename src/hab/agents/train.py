"""Training of one month's station-keeping agent, with checkpoints that resume.

`train_month` trains the configured learner (`hab.agents.learners`: stable-baselines3's DQN or
sb3-contrib's QR-DQN, "MlpPolicy") on the batched VecEnv of a month's cubes; the checkpoint
store, the folder lock and the run record are `hab.agents.checkpoints`. The exploration schedule is SB3's linear one: epsilon goes from
`exploration_initial_eps` to `exploration_final_eps` over the first `exploration_fraction` of
`total_timesteps` (the paper: 0.25-0.5 down to 0.1-0.2 over about a third) and stays there.

Every `checkpoint_every_steps` env steps the model, its replay buffer and the learning curve so
far are written (each atomically; a `state.json` naming them is written last, so a checkpoint
is either complete or ignored). Rerunning a killed run loads the last checkpoint and continues
with `reset_num_timesteps=False`: the step counter, the exploration and learning-rate schedules
and the learning curve carry on where they stopped. A checkpoint whose training configuration
differs from the current one is ignored (training restarts). The final model is written
atomically and the checkpoints are then removed.

With `train.select_best` (and a validation function, as `train_month` gives) the model is also
scored at every checkpoint and at the end: the deterministic policy's mean TWR50 on a fixed,
seeded set of `train.validation_episodes` validation episodes (`hab.agents.validation.validation_objective`,
a stream apart from training's and from hab.evaluation.episodes's episodes). The score goes into the
learning curve (`val_twr50`) and the log; the best-scoring model so far is kept in the checkpoint
directory (its file, steps and score are in `state.json`, so the choice survives a resume), and
the written final model is the best one (the earliest on ties), not the last snapshot.
"""

from __future__ import annotations

import json
import logging
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from stable_baselines3 import DQN
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecEnv

from hab.agents.callbacks import LearningCurve, LearningCurveCallback, TqdmCallback
from hab.agents.checkpoints import (
    BestCheckpointCallback,
    Checkpoint,
    CheckpointStore,
    run_json_path,
    run_record,
    training_fingerprint,
)
from hab.agents.demonstrations import planner_teacher
from hab.agents.learners import learner_class, new_model, quiet_logger, require_device, with_update
from hab.agents.update_kernel import learner_threads
from hab.agents.validation import validation_objective
from hab.core.config import Config
from hab.core.io import atomic_path, write_text_atomic
from hab.core.rng import generator
from hab.winds.month import MonthData

log = logging.getLogger(__name__)


def run_seed(cfg: Config, month: str, *keys: object) -> int:
    """A 31-bit seed for SB3/torch/the VecEnv, derived from `cfg.seed`, the month and `keys`."""
    return int(generator(cfg.seed, "train", month, *keys).integers(0, 2**31 - 1))


def train(
    cfg: Config,
    make_env: Callable[[int], VecEnv],
    out_model: str | Path,
    curve_csv: str | Path,
    checkpoint_dir: str | Path,
    *,
    run_key: str,
    tb_dir: str | Path | None = None,
    callbacks: Sequence[BaseCallback] = (),
    progress: bool = True,
    validate: Callable[[DQN], float] | None = None,
    teacher: Callable[[DQN, VecEnv], object] | None = None,
) -> Path:
    """Train (or resume) a DQN on the VecEnv `make_env(seed)` for cfg.train.total_timesteps env steps.

    `run_key` names the run in seeds and checkpoints (the month). With `cfg.train.select_best`
    and `validate` (`model -> mean validation TWR50`, 0-1), the model is scored at every
    checkpoint and at the end and the best one is written. Returns `out_model`.

    The checkpoint directory is locked for the whole run (`CheckpointStore.lock`: a second
    trainer of it stops with `TrainingLocked`, touching nothing). During training the curve is
    kept beside the checkpoints; `curve_csv`, `out_model` and its `run_json_path` appear only
    at the end, each atomically. A new learner (not a resumed one, whose replay buffer holds them
    already) is first given to `teacher(learner, env)` (`hab.agents.demonstrations.planner_teacher`).
    """
    tc = cfg.train
    require_device(tc.device)
    store = CheckpointStore(checkpoint_dir, training_fingerprint(cfg, run_key))
    store.lock()
    try:
        with learner_threads(tc.torch_threads):
            return _train_locked(cfg, make_env, Path(out_model), Path(curve_csv), store, run_key, tb_dir,
                                 callbacks, progress, validate if tc.select_best else None, teacher)
    finally:
        store.unlock()


def _train_locked(cfg: Config, make_env: Callable[[int], VecEnv], out_model: Path, curve_csv: Path,
                  store: CheckpointStore, run_key: str, tb_dir: str | Path | None, callbacks: Sequence[BaseCallback],
                  progress: bool, validate: Callable[[DQN], float] | None,
                  teacher: Callable[[DQN, VecEnv], object] | None = None) -> Path:
    """`train` once the store's lock is held (`validate` None: no best-model selection)."""
    tc = cfg.train
    ckpt = store.latest()
    start = 0 if ckpt is None else ckpt.steps
    env = make_env(run_seed(cfg, run_key, "env", start))
    model = _resumed_model(cfg, env, ckpt, run_key, tb_dir)
    if ckpt is None and teacher is not None:
        log.info("%s: the teacher's demonstrations: %s", run_key, teacher(model, env))
    curve = LearningCurve() if ckpt is None else LearningCurve.read_csv(ckpt.curve)
    curve.truncate(start)
    curve.write_csv(store.partial_curve)
    curve_cb = LearningCurveCallback(curve, store.partial_curve, tc.curve_every_steps, tc.curve_window_episodes)
    ckpt_cb = BestCheckpointCallback(store, curve_cb, tc.checkpoint_every_steps, validate, ckpt, run_key)
    bar = [TqdmCallback(tc.total_timesteps, desc=f"train {run_key}")] if progress else []
    try:
        model.learn(total_timesteps=max(tc.total_timesteps - start, 0), callback=[curve_cb, ckpt_cb, *bar, *callbacks],
                    reset_num_timesteps=start == 0, log_interval=max(env.num_envs, 1), tb_log_name="dqn")
        curve_cb.add_row()
    finally:
        env.close()
    ckpt_cb.write_final(model, out_model)
    curve.write_csv(curve_csv)
    steps = int(model.num_timesteps)
    record = run_record(run_key, store.fingerprint, tc.total_timesteps, steps, ckpt_cb.segments(steps), ckpt_cb.best,
                        out_model)
    write_text_atomic(run_json_path(out_model), json.dumps(record, indent=1) + "\n")
    store.clear()
    return out_model


def _resumed_model(cfg: Config, env: VecEnv, ckpt: Checkpoint | None, run_key: str, tb_dir: str | Path | None) -> DQN:
    """A new learner on `env` (no checkpoint), else the checkpoint's, with its replay buffer and
    generators seeded for the steps it resumes at."""
    if ckpt is None:
        return new_model(cfg, env, run_seed(cfg, run_key, "model"), tb_dir)
    log.info("resuming %s from the checkpoint at %d steps", run_key, ckpt.steps)
    model = learner_class(cfg).load(ckpt.model, env=env, device=cfg.train.device,
                                    tensorboard_log=None if tb_dir is None else str(tb_dir))
    model = quiet_logger(with_update(model, cfg), tb_dir)
    model.load_replay_buffer(ckpt.replay_buffer)
    model.set_random_seed(run_seed(cfg, run_key, "model", ckpt.steps))
    if model.num_timesteps != ckpt.steps:
        raise RuntimeError(f"checkpoint {ckpt.model}: holds {model.num_timesteps} steps, state says {ckpt.steps}")
    return model


# ---------------------------------------------------------------------------------------------
# A month's training on its cubes
# ---------------------------------------------------------------------------------------------


def load_month(month: str, results_dir: str | Path = "results", cfg: Config | None = None,
               cubes: tuple[str | Path, str | Path] | None = None) -> Any:
    """The month's cubes (`hab.winds.month.MonthData`: fast readers and datasets), read once from
    `cubes` = (synthetic, forecast) paths, else from `results_dir`'s layout; with `cfg`, read in
    time as `winds.time_interpolation` says."""
    from hab.sim.loading import cube_paths

    mode = "linear" if cfg is None else cfg.winds.time_interpolation
    paths = cube_paths(month, results_dir) if cubes is None else cubes
    return MonthData.load(month, *paths, time_interpolation=mode)


def month_env_factory(
    cfg: Config,
    month: str,
    winds: tuple[Any, Any],
    episodes: Any,
    results_dir: str | Path = "results",
) -> Callable[[int], VecEnv]:
    """`seed -> HabVecEnv` of `cfg.train.n_envs` balloons whose resets draw from `episodes` (with the
    forecast planner's advice in the observations when `train.planner_advice`)."""
    from hab.agents.planner_advice import advised_env
    from hab.sim import make_vec_env

    def make(seed: int) -> VecEnv:
        return advised_env(cfg, make_vec_env(month, cfg.train.n_envs, config=cfg, seed=seed, results_dir=results_dir,
                                             episodes=episodes, winds=winds), winds[1])

    return make


def set_env_episodes(env: VecEnv, episodes: Any) -> None:
    """Make `env`'s future resets draw from `episodes` (a `hab.sim.Episodes` pool)."""
    setter = getattr(env, "set_episodes", None)
    if setter is not None:
        setter(episodes)
    else:
        env.sim.pool = episodes


class CurriculumCallback(BaseCallback):
    """Lower the pool's score threshold during training (`hab.agents.pool.threshold_at`, at most
    `curriculum_ceiling`)."""

    def __init__(self, pool: Any, cfg: Config, every_steps: int) -> None:
        from hab.agents.pool import curriculum_ceiling

        super().__init__()
        self.pool = pool
        self.train_cfg = cfg.train
        self.ceiling = curriculum_ceiling(cfg.train, pool)
        self.every_steps = max(int(every_steps), 1)
        self.threshold: float | None = None
        self._next = 0

    def _on_training_start(self) -> None:
        self._next = self.num_timesteps
        self._on_step()

    def _on_step(self) -> bool:
        if self.num_timesteps < self._next:
            return True
        self._next = self.num_timesteps + self.every_steps
        from hab.agents.pool import threshold_at

        threshold = threshold_at(self.train_cfg, self.num_timesteps / self.train_cfg.total_timesteps, self.ceiling)
        if threshold != self.threshold:
            self.threshold = threshold
            set_env_episodes(self.training_env, self.pool.above(threshold))
            self.logger.record("train/score_threshold", threshold)
        return True


def train_month(
    cfg: Config,
    month: str,
    out_model: str | Path,
    curve_csv: str | Path,
    checkpoint_dir: str | Path,
    results_dir: str | Path = "results",
    tb_dir: str | Path | None = None,
    *,
    seed_index: int = 0,
    cubes: tuple[str | Path, str | Path] | None = None,
    callbacks: Sequence[BaseCallback] = (),
    progress: bool = True,
) -> Path:
    """Train (or resume) the DQN of `month`, training seed `seed_index` (0, 1, ...), on its cubes
    (`cubes` = (synthetic, forecast) paths, else those in `results_dir`); returns `out_model`.

    Seeds differ in the network's initialisation, the exploration and the simulator's noise (all
    from `run_seed(cfg, run_key, ...)`, run_key the month for seed 0 and "MONTH-seedK" for seed K);
    the episode pool and the validation episodes are the month's, shared by every seed.

    With `train.select_best` the written model is the best on `train.validation_episodes`
    validation episodes (see the module docstring). Resets draw from the month's episode pool above `train.score_threshold` (lowered by the
    curriculum when configured); the pool, with each episode's forecast score, is written
    beside the learning curve as `episode_pool.csv`.
    """
    from hab.agents.pool import build_pool, curriculum_ceiling, lowest_threshold, threshold_at

    data = load_month(month, results_dir, cfg, cubes)
    winds = (data.synthetic, data.forecast)
    pool = build_pool(cfg, month, winds, data.forecast_ds)
    pool.above(lowest_threshold(cfg.train))  # fail early, naming the month, if nothing qualifies
    frame = pool.to_frame()
    with atomic_path(Path(curve_csv).parent / "episode_pool.csv") as tmp:
        frame.to_csv(tmp, index=False)
    start = threshold_at(cfg.train, 0.0, curriculum_ceiling(cfg.train, pool))
    first = pool.above(start)
    log.info("%s: %d of %d candidate episodes score above %.3f", month, len(first), len(pool), start)
    cbs = list(callbacks)
    if cfg.train.curriculum_final_threshold is not None:
        cbs.append(CurriculumCallback(pool, cfg, every_steps=cfg.train.curve_every_steps))
    make_env = month_env_factory(cfg, month, winds, first, results_dir)
    validate = None
    if cfg.train.select_best:
        validate = validation_objective(cfg, month, data, cfg.train.validation_episodes, stream="validation")
    run_key = month if seed_index == 0 else f"{month}-seed{seed_index}"
    return train(cfg, make_env, out_model, curve_csv, checkpoint_dir, run_key=run_key, tb_dir=tb_dir,
                 callbacks=cbs, progress=progress, validate=validate, teacher=planner_teacher(cfg, data.forecast))
