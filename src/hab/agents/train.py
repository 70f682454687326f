"""DQN training of one month's station-keeping agent, with checkpoints that resume.

`train_month` trains a stable-baselines3 DQN ("MlpPolicy") on the batched VecEnv of a month's
cubes. The exploration schedule is SB3's linear one: epsilon goes from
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
a stream apart from training's and from hab.evaluate's episodes). The score goes into the
learning curve (`val_twr50`) and the log; the best-scoring model so far is kept in the checkpoint
directory (its file, steps and score are in `state.json`, so the choice survives a resume), and
the written final model is the best one (the earliest on ties), not the last snapshot.
"""

from __future__ import annotations

import datetime
import fcntl
import inspect
import json
import logging
import os
import shutil
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from sb3_contrib import QRDQN
from stable_baselines3 import DQN
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecEnv

from hab.agents.callbacks import (
    LearningCurve,
    LearningCurveCallback,
    PeriodicCallback,
    TqdmCallback,
)
from hab.agents.validation import validation_objective
from hab.config import Config, ConfigError
from hab.errors import HabError
from hab.io import atomic_path, write_text_atomic
from hab.rng import generator
from hab.winds.month import MonthData

log = logging.getLogger(__name__)

# Train keys that may change between a checkpoint and its resumption.
_RESUMABLE_KEYS = ("device", "torch_threads", "checkpoint_every_steps", "curve_every_steps")


def run_seed(cfg: Config, month: str, *keys: object) -> int:
    """A 31-bit seed for SB3/torch/the VecEnv, derived from `cfg.seed`, the month and `keys`."""
    return int(generator(cfg.seed, "train", month, *keys).integers(0, 2**31 - 1))


def dqn_kwargs(cfg: Config) -> dict[str, Any]:
    """The keyword arguments of the learner (`stable_baselines3.DQN`, or `sb3_contrib.QRDQN` for
    `train.algorithm: qrdqn`) from `cfg.train.dqn` (net_arch -> policy_kwargs)."""
    kwargs = dict(cfg.train.dqn)
    net_arch = kwargs.pop("net_arch", None)
    cls = QRDQN if cfg.train.algorithm == "qrdqn" else DQN
    allowed = set(inspect.signature(cls.__init__).parameters) - {"self", "policy", "env"}
    unknown = sorted(set(kwargs) - allowed)
    if unknown:
        raise ConfigError(f"config train.dqn: unknown {cls.__name__} argument(s) {unknown}")
    policy_kwargs = dict(kwargs.pop("policy_kwargs", None) or {})
    if net_arch is not None:
        policy_kwargs["net_arch"] = [int(n) for n in net_arch]
    kwargs["policy_kwargs"] = policy_kwargs
    return kwargs


def training_fingerprint(cfg: Config, month: str) -> str:
    """A hash of everything that makes a checkpoint of `month` resumable under `cfg`."""
    data = cfg.to_dict()
    train = {k: v for k, v in data["train"].items() if k not in _RESUMABLE_KEYS}
    blob = {"month": month, "seed": data["seed"], "source": data["source"], "sim": data["sim"],
            "score": data["score"], "train": train}
    import hashlib

    return hashlib.sha256(json.dumps(blob, sort_keys=True).encode()).hexdigest()[:16]


@dataclass(frozen=True)
class Best:
    """The best-validating model so far: its env steps, mean validation TWR50 (0-1) and file."""

    steps: int
    score: float
    model: Path


@dataclass(frozen=True)
class Checkpoint:
    """A complete checkpoint: step count, its files and the best model so far (None: no selection)."""

    steps: int
    model: Path
    replay_buffer: Path
    curve: Path
    best: Best | None = None
    # the run's segments so far: one per process (start, end steps, wall seconds), see `run_record`
    history: tuple[dict[str, Any], ...] = ()


def require_device(device: str) -> None:
    """ConfigError if `device` (cpu, cuda, auto, cuda:N) names a GPU that torch cannot see here."""
    if not device.startswith("cuda"):
        return
    if not torch.cuda.is_available():
        raise ConfigError(f"config train.device: {device!r} but torch sees no CUDA GPU on this machine "
                          "(torch.cuda.is_available() is False); use auto (a GPU when present) or cpu")
    index = int(device.split(":", 1)[1]) if ":" in device else 0
    if index >= torch.cuda.device_count():
        raise ConfigError(f"config train.device: {device!r} but this machine has {torch.cuda.device_count()} "
                          f"GPU(s) (cuda:0..cuda:{torch.cuda.device_count() - 1})")


class TrainingLocked(HabError, RuntimeError):
    """Another process is training into the same checkpoint directory (the message names it and its pid)."""


class CheckpointStore:
    """Checkpoints of one training run in a directory, tagged with the run's fingerprint.

    `lock()` takes an exclusive `fcntl.flock` on `.lock` in the directory, held until `unlock()`
    (or the process ends): a second trainer of the same folder stops with `TrainingLocked` before
    it reads or writes anything there. The learning curve so far is kept here as
    `learning_curve.partial.csv`; the curve's final path is written once, at the end.
    """

    STATE = "state.json"
    LOCK = ".lock"
    PARTIAL_CURVE = "learning_curve.partial.csv"

    def __init__(self, directory: str | Path, fingerprint: str) -> None:
        self.directory = Path(directory)
        self.fingerprint = fingerprint
        self._lock_fd: int | None = None

    @property
    def partial_curve(self) -> Path:
        """Where the learning curve so far is rewritten during training (beside the checkpoints)."""
        return self.directory / self.PARTIAL_CURVE

    def lock(self) -> None:
        """Take the directory's training lock (non-blocking); TrainingLocked naming the holder's pid if held."""
        self.directory.mkdir(parents=True, exist_ok=True)
        path = self.directory / self.LOCK
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 200, 0).decode(errors="replace").strip() or "unknown"
            os.close(fd)
            raise TrainingLocked(
                f"{self.directory} is in use by another training run (pid {holder}, lock {path}); nothing was "
                "changed. Wait for it to finish (or stop that process), then rerun to resume from its checkpoints"
            ) from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        self._lock_fd = fd

    def unlock(self) -> None:
        """Release the training lock (if held)."""
        if self._lock_fd is not None:
            fcntl.flock(self._lock_fd, fcntl.LOCK_UN)
            os.close(self._lock_fd)
            self._lock_fd = None

    def best_path(self, steps: int) -> Path:
        """Where the best model found at `steps` env steps is kept."""
        return self.directory / f"best_model_{steps}.zip"

    def save(self, model: DQN, curve: LearningCurve, best: Best | None = None,
             history: Sequence[dict[str, Any]] = ()) -> Checkpoint:
        """Write model, replay buffer and curve at `model.num_timesteps`, then the state naming them.

        `best` (its model file already written, in this directory) and the run's `history`
        (segments, see `run_record`) are recorded in the state.
        """
        steps = int(model.num_timesteps)
        ckpt = Checkpoint(
            steps=steps,
            model=self.directory / f"model_{steps}.zip",
            replay_buffer=self.directory / f"replay_buffer_{steps}.pkl",
            curve=self.directory / f"learning_curve_{steps}.csv",
            best=best,
            history=tuple(history),
        )
        with atomic_path(ckpt.model) as tmp:
            model.save(tmp)
        with atomic_path(ckpt.replay_buffer) as tmp:
            model.save_replay_buffer(tmp)
        curve.write_csv(ckpt.curve)
        state = {"fingerprint": self.fingerprint, "steps": steps, "model": ckpt.model.name,
                 "replay_buffer": ckpt.replay_buffer.name, "curve": ckpt.curve.name}
        if best is not None:
            state["best"] = {"steps": best.steps, "score": best.score, "model": best.model.name}
        state["history"] = [dict(h) for h in history]
        write_text_atomic(self.directory / self.STATE, json.dumps(state, indent=1))
        self._remove_except(ckpt)
        log.info("checkpoint at %d steps in %s", steps, self.directory)
        return ckpt

    def latest(self) -> Checkpoint | None:
        """The last complete checkpoint of this run, or None (none, or another configuration's)."""
        path = self.directory / self.STATE
        if not path.exists():
            return None
        try:
            state = json.loads(path.read_text())
            b = state.get("best")
            best = None if b is None else Best(int(b["steps"]), float(b["score"]), self.directory / b["model"])
            ckpt = Checkpoint(int(state["steps"]), self.directory / state["model"],
                              self.directory / state["replay_buffer"], self.directory / state["curve"], best,
                              tuple(dict(h) for h in state.get("history", [])))
        except (ValueError, KeyError, TypeError) as exc:
            log.warning("ignoring unreadable checkpoint state %s: %s", path, exc)
            return None
        if state.get("fingerprint") != self.fingerprint:
            log.warning("ignoring checkpoint %s: made with another training configuration", path)
            return None
        files = [ckpt.model, ckpt.replay_buffer, ckpt.curve] + ([] if ckpt.best is None else [ckpt.best.model])
        if not all(p.exists() for p in files):
            log.warning("ignoring incomplete checkpoint %s", path)
            return None
        return ckpt

    def clear(self) -> None:
        """Remove the checkpoint directory."""
        shutil.rmtree(self.directory, ignore_errors=True)

    def _remove_except(self, keep: Checkpoint) -> None:
        keep_names = {keep.model.name, keep.replay_buffer.name, keep.curve.name, self.STATE, self.PARTIAL_CURVE}
        if keep.best is not None:
            keep_names.add(keep.best.model.name)
        for p in self.directory.iterdir():
            if p.is_file() and p.name not in keep_names and not p.name.startswith("."):
                p.unlink()


class _BatchedActions:
    """Batched action selection for many parallel envs, shared by the DQN and QR-DQN learners.

    `predict` on an (N, obs_dim) batch evaluates the network once and, when exploring, takes a
    random action for each env independently with probability `exploration_rate` (SB3 draws one
    coin for the whole batch), from a generator seeded by `set_random_seed`. It skips SB3's
    per-call `set_training_mode` walk over the modules (the MLP has no dropout or batch norm, so
    the mode changes nothing). `_update_info_buffer` reads only the finished envs' infos. The
    saved zip is the plain algorithm's (`DQN.load` / `QRDQN.load` read it).
    """

    _eps_rng: np.random.Generator | None = None

    def q_values(self, obs: torch.Tensor) -> torch.Tensor:
        """(N, n_actions) action values of an observation batch."""
        raise NotImplementedError

    def set_random_seed(self, seed: int | None = None) -> None:
        """Seed SB3 (python, numpy, torch, the env) and this model's exploration generator."""
        super().set_random_seed(seed)  # type: ignore[misc]
        self._eps_rng = generator(0 if seed is None else seed, "explore")

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "_eps_rng"]  # type: ignore[misc]

    def predict(
        self,
        observation: np.ndarray | dict[str, np.ndarray],
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        """Greedy actions for an observation batch, epsilon-greedy per env unless `deterministic`."""
        if isinstance(observation, dict) or np.ndim(observation) != 2:
            return super().predict(observation, state, episode_start, deterministic)  # type: ignore[misc]
        with torch.no_grad():
            obs = torch.as_tensor(observation, device=self.device, dtype=torch.float32)
            actions = self.q_values(obs).argmax(dim=1).cpu().numpy()
        if not deterministic and self.exploration_rate > 0.0:
            if self._eps_rng is None:
                self._eps_rng = generator(0 if self.seed is None else self.seed, "explore")
            explore = self._eps_rng.random(actions.shape[0]) < self.exploration_rate
            n = int(explore.sum())
            if n:
                actions[explore] = self._eps_rng.integers(0, int(self.action_space.n), n)
        return actions, state

    def _update_info_buffer(self, infos: list[dict[str, Any]], dones: np.ndarray | None = None) -> None:
        if dones is None:
            super()._update_info_buffer(infos, dones)  # type: ignore[misc]
            return
        ended = np.flatnonzero(dones)
        if ended.size:
            super()._update_info_buffer([infos[i] for i in ended], np.asarray(dones)[ended])  # type: ignore[misc]


class HabDQN(_BatchedActions, DQN):
    """stable-baselines3's DQN with batched action selection (`_BatchedActions`)."""

    def q_values(self, obs: torch.Tensor) -> torch.Tensor:
        """The Q-network's values."""
        return self.q_net(obs)


class HabQRDQN(_BatchedActions, QRDQN):
    """sb3-contrib's QR-DQN (quantile regression, the distributional learner Loon flew) with
    batched action selection; an action's value is the mean of its quantiles."""

    def q_values(self, obs: torch.Tensor) -> torch.Tensor:
        """The mean over quantiles of the quantile network: (N, n_quantiles, n_actions) -> (N, n_actions)."""
        return self.quantile_net(obs).mean(dim=1)


LEARNERS: dict[str, type] = {"dqn": HabDQN, "qrdqn": HabQRDQN}


def learner_class(cfg: Config) -> type:
    """The learner of `cfg.train.algorithm` (HabDQN or HabQRDQN)."""
    return LEARNERS[cfg.train.algorithm]


def new_model(cfg: Config, env: VecEnv, seed: int, tb_dir: str | Path | None) -> DQN:
    """A fresh learner (`train.algorithm`) with the configured hyperparameters on `env`."""
    return learner_class(cfg)(
        "MlpPolicy",
        env,
        seed=seed,
        device=cfg.train.device,
        tensorboard_log=None if tb_dir is None else str(tb_dir),
        verbose=0,
        **dqn_kwargs(cfg),
    )


def run_record(run_key: str, fingerprint: str, total_timesteps: int, steps: int,
               history: Sequence[dict[str, Any]], best: Best | None, model: Path) -> dict[str, Any]:
    """The metadata of a finished run (written beside the model as `<model stem>.run.json`).

    `history` has one segment per process that trained: ``start_steps``, ``end_steps``,
    ``wall_s`` (seconds) and ``started_at`` (ISO 8601 UTC); more than one segment means the run
    was resumed from a checkpoint (`resumed_from`: the step counts it resumed at).
    """
    segments = [dict(h) for h in history]
    return {
        "run_key": run_key,
        "fingerprint": fingerprint,
        "model": model.name,
        "total_timesteps": int(total_timesteps),
        "steps": int(steps),
        "resumed": len(segments) > 1,
        "resumed_from": [int(h["start_steps"]) for h in segments[1:]],
        "segments": segments,
        "wall_s": round(sum(float(h["wall_s"]) for h in segments), 3),
        "best": None if best is None else {"steps": best.steps, "val_twr50": best.score},
    }


def run_json_path(out_model: str | Path) -> Path:
    """Where the run metadata of `out_model` is written: `<stem>.run.json` beside it."""
    out_model = Path(out_model)
    return out_model.with_name(f"{out_model.stem}.run.json")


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
) -> Path:
    """Train (or resume) a DQN on the VecEnv `make_env(seed)` for cfg.train.total_timesteps env steps.

    `run_key` names the run in seeds and checkpoints (the month). With `cfg.train.select_best`
    and `validate` (`model -> mean validation TWR50`, 0-1), the model is scored at every
    checkpoint and at the end and the best one is written. Returns `out_model`.

    The checkpoint directory is locked for the whole run (`CheckpointStore.lock`: a second
    trainer of it stops with `TrainingLocked`, touching nothing). During training the curve is
    kept beside the checkpoints; `curve_csv`, `out_model` and its `run_json_path` appear only
    at the end, each atomically.
    """
    tc = cfg.train
    require_device(tc.device)
    out_model, curve_csv = Path(out_model), Path(curve_csv)
    store = CheckpointStore(checkpoint_dir, training_fingerprint(cfg, run_key))
    store.lock()
    try:
        return _train_locked(cfg, tc, make_env, out_model, curve_csv, store, run_key=run_key, tb_dir=tb_dir,
                             callbacks=callbacks, progress=progress, validate=validate)
    finally:
        store.unlock()


def _train_locked(cfg: Config, tc: Any, make_env: Callable[[int], VecEnv], out_model: Path, curve_csv: Path,
                  store: CheckpointStore, *, run_key: str, tb_dir: str | Path | None,
                  callbacks: Sequence[BaseCallback], progress: bool, validate: Callable[[DQN], float] | None) -> Path:
    """`train` once the store's lock is held."""
    torch.set_num_threads(tc.torch_threads)
    ckpt = store.latest()
    select = tc.select_best and validate is not None
    best: Best | None = None
    history: list[dict[str, Any]] = []
    if ckpt is None:
        env = make_env(run_seed(cfg, run_key, "env", 0))
        model = new_model(cfg, env, run_seed(cfg, run_key, "model"), tb_dir)
        curve = LearningCurve()
        start = 0
    else:
        start = ckpt.steps
        log.info("resuming %s from the checkpoint at %d steps", run_key, start)
        env = make_env(run_seed(cfg, run_key, "env", start))
        model = learner_class(cfg).load(ckpt.model, env=env, device=tc.device,
                         tensorboard_log=None if tb_dir is None else str(tb_dir))
        model.load_replay_buffer(ckpt.replay_buffer)
        model.set_random_seed(run_seed(cfg, run_key, "model", start))
        curve = LearningCurve.read_csv(ckpt.curve)
        curve.truncate(start)
        best = ckpt.best
        history = [dict(h) for h in ckpt.history]
        if model.num_timesteps != start:
            raise RuntimeError(f"checkpoint {ckpt.model}: holds {model.num_timesteps} steps, state says {start}")
    t0 = time.monotonic()
    segment = {"start_steps": start, "end_steps": start, "wall_s": 0.0,
               "started_at": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")}

    def segments(steps: int) -> list[dict[str, Any]]:
        segment.update(end_steps=int(steps), wall_s=round(time.monotonic() - t0, 3))
        return [*history, dict(segment)]

    partial = store.partial_curve
    curve.write_csv(partial)
    curve_cb = LearningCurveCallback(curve, partial, tc.curve_every_steps, tc.curve_window_episodes)

    def score(m: DQN) -> float:
        assert validate is not None
        steps = int(m.num_timesteps)
        curve_cb.add_row(force=True)  # the training metrics beside the validation score
        value = float(validate(m))
        curve.set_validation(steps, value, float(getattr(m, "exploration_rate", np.nan)))
        curve.write_csv(partial)
        m.logger.record("eval/val_twr50", value)
        prev = "none" if best is None else f"{best.score:.3f} at {best.steps}"
        log.info("%s: validation TWR50 %.3f at %d steps (best so far %s)", run_key, value, steps, prev)
        return value

    def checkpoint(m: DQN, _steps: int) -> None:
        nonlocal best
        if select:
            value = score(m)
            if best is None or value > best.score:
                path = store.best_path(int(m.num_timesteps))
                with atomic_path(path) as tmp:
                    m.save(tmp)
                best = Best(int(m.num_timesteps), value, path)
        store.save(m, curve, best if select else None, segments(int(m.num_timesteps)))

    ckpt_cb = PeriodicCallback(tc.checkpoint_every_steps, checkpoint)
    cbs: list[BaseCallback] = [curve_cb, ckpt_cb]
    if progress:
        cbs.append(TqdmCallback(tc.total_timesteps, desc=f"train {run_key}"))
    cbs.extend(callbacks)
    remaining = max(tc.total_timesteps - start, 0)
    try:
        model.learn(
            total_timesteps=remaining,
            callback=cbs,
            reset_num_timesteps=start == 0,
            log_interval=max(env.num_envs, 1),
            tb_log_name="dqn",
        )
        curve_cb.add_row()
    finally:
        env.close()
    if select and (best is None or best.steps != int(model.num_timesteps)):
        value = score(model)
        if best is None or value > best.score:
            best = Best(int(model.num_timesteps), value, out_model)
    if select and best is not None and best.model != out_model:
        log.info("%s: writing the best model, %.3f validation TWR50 at %d of %d steps", run_key, best.score,
                 best.steps, int(model.num_timesteps))
        with atomic_path(out_model) as tmp:
            shutil.copyfile(best.model, tmp)
    else:
        with atomic_path(out_model) as tmp:
            model.save(tmp)
    curve.write_csv(curve_csv)
    record = run_record(run_key, store.fingerprint, tc.total_timesteps, int(model.num_timesteps),
                        segments(int(model.num_timesteps)), best if select else None, out_model)
    write_text_atomic(run_json_path(out_model), json.dumps(record, indent=1) + "\n")
    store.clear()
    return out_model


# ---------------------------------------------------------------------------------------------
# A month's training on its cubes
# ---------------------------------------------------------------------------------------------


def load_month(month: str, results_dir: str | Path = "results", cfg: Config | None = None) -> Any:
    """The month's cubes (`hab.winds.month.MonthData`: fast readers and datasets), read once; with
    `cfg`, read in time as `winds.time_interpolation` says."""
    from hab.sim.loading import cube_paths

    mode = "linear" if cfg is None else cfg.winds.time_interpolation
    return MonthData.load(month, *cube_paths(month, results_dir), time_interpolation=mode)


def month_env_factory(
    cfg: Config,
    month: str,
    winds: tuple[Any, Any],
    episodes: Any,
    results_dir: str | Path = "results",
) -> Callable[[int], VecEnv]:
    """`seed -> HabVecEnv` of `cfg.train.n_envs` balloons whose resets draw from `episodes`."""
    from hab.sim import make_vec_env

    def make(seed: int) -> VecEnv:
        return make_vec_env(month, cfg.train.n_envs, config=cfg, seed=seed, results_dir=results_dir,
                            episodes=episodes, winds=winds)

    return make


def set_env_episodes(env: VecEnv, episodes: Any) -> None:
    """Make `env`'s future resets draw from `episodes` (a `hab.sim.Episodes` pool)."""
    setter = getattr(env, "set_episodes", None)
    if setter is not None:
        setter(episodes)
    else:
        env.sim.pool = episodes


class CurriculumCallback(BaseCallback):
    """Lower the pool's score threshold during training (`hab.agents.pool.threshold_at`)."""

    def __init__(self, pool: Any, cfg: Config, every_steps: int) -> None:
        super().__init__()
        self.pool = pool
        self.train_cfg = cfg.train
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

        threshold = threshold_at(self.train_cfg, self.num_timesteps / self.train_cfg.total_timesteps)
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
    from hab.agents.pool import build_pool, lowest_threshold, threshold_at

    if cubes is None:
        data = load_month(month, results_dir, cfg)
    else:
        data = MonthData.load(month, *cubes, time_interpolation=cfg.winds.time_interpolation)
    winds = (data.synthetic, data.forecast)
    pool = build_pool(cfg, month, winds, data.forecast_ds)
    pool.above(lowest_threshold(cfg.train))  # fail early, naming the month, if nothing qualifies
    frame = pool.to_frame()
    with atomic_path(Path(curve_csv).parent / "episode_pool.csv") as tmp:
        frame.to_csv(tmp, index=False)
    first = pool.above(threshold_at(cfg.train, 0.0))
    log.info("%s: %d of %d candidate episodes score above %.3f", month, len(first), len(pool),
             threshold_at(cfg.train, 0.0))
    cbs = list(callbacks)
    if cfg.train.curriculum_final_threshold is not None:
        cbs.append(CurriculumCallback(pool, cfg, every_steps=cfg.train.curve_every_steps))
    make_env = month_env_factory(cfg, month, winds, first, results_dir)
    validate = None
    if cfg.train.select_best:
        validate = validation_objective(cfg, month, data, cfg.train.validation_episodes, stream="validation")
    run_key = month if seed_index == 0 else f"{month}-seed{seed_index}"
    return train(cfg, make_env, out_model, curve_csv, checkpoint_dir, run_key=run_key, tb_dir=tb_dir,
                 callbacks=cbs, progress=progress, validate=validate)
