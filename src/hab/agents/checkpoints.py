"""Checkpoints of a training run that resume: the store (model, replay buffer, curve so far and
the best model, named by a `state.json` written last), the lock a run holds on its folder, the
run's fingerprint (what makes a checkpoint resumable), the callback that validates the model, keeps
the best one and writes the checkpoints during training, and the run record beside the model."""

from __future__ import annotations

import datetime
import fcntl
import hashlib
import json
import logging
import math
import os
import shutil
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from stable_baselines3 import DQN

from hab.agents.callbacks import LearningCurve, LearningCurveCallback, PeriodicCallback
from hab.agents.studies import model_keys
from hab.core.config import Config, keys_with
from hab.core.errors import HabError
from hab.core.io import atomic_path, write_text_atomic

log = logging.getLogger(__name__)

# Model keys that may change between a checkpoint and its resumption (how often to save and log).
_RESUMABLE_KEYS = keys_with("resumable")


def training_fingerprint(cfg: Config, month: str) -> str:
    """A hash of everything that makes a checkpoint of `month` resumable under `cfg`: the month and
    the model's keys (`hab.agents.studies.model_keys`) but how often it checkpoints and logs."""
    keys = [k for k in model_keys(cfg) if k not in _RESUMABLE_KEYS]
    blob = json.dumps({"month": month, **cfg.values(*keys)}, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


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


class BestCheckpointCallback(PeriodicCallback):
    """Every `every_steps` env steps: with `validate` (`model -> mean validation TWR50`, 0-1), score
    the model (`val_twr50` in `curve_cb`'s curve, TensorBoard's `eval/val_twr50`, the log) and keep
    it when it beats the best so far (strictly: the earliest of equal scores stays), written once
    as `store.best_path(steps)`; then write a checkpoint to `store` whose state names the best
    (its file, steps and score) and the run's segments, so that both survive a resume.

    `resumed` is the checkpoint the run resumes from (None: a fresh run), whose best and segments
    carry on. `write_final` ends the run: it scores the last model (unless the best is the
    checkpoint at its steps) and writes the best one (without `validate`, the last) to the final path.
    """

    def __init__(self, store: CheckpointStore, curve_cb: LearningCurveCallback, every_steps: int,
                 validate: Callable[[DQN], float] | None, resumed: Checkpoint | None, run_key: str) -> None:
        super().__init__(every_steps, lambda model, _steps: self.checkpoint(model))
        self.store = store
        self.curve_cb = curve_cb
        self.validate = validate
        self.run_key = run_key
        self.best: Best | None = resumed.best if resumed is not None and validate is not None else None
        self.history = [] if resumed is None else [dict(h) for h in resumed.history]
        start = 0 if resumed is None else resumed.steps
        self.segment: dict[str, Any] = {
            "start_steps": start, "end_steps": start, "wall_s": 0.0,
            "started_at": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")}
        self.t0 = time.monotonic()

    def segments(self, steps: int) -> list[dict[str, Any]]:
        """The run's segments (see `run_record`), this process's ending at `steps` env steps now."""
        self.segment.update(end_steps=int(steps), wall_s=round(time.monotonic() - self.t0, 3))
        return [*self.history, dict(self.segment)]

    def checkpoint(self, model: DQN) -> None:
        """Validate `model` (keeping it when best), then write a checkpoint of it."""
        if self.validate is not None:
            self.consider(model, self.store.best_path(int(model.num_timesteps)), save=True)
        self.store.save(model, self.curve_cb.curve, self.best, self.segments(int(model.num_timesteps)))

    def consider(self, model: DQN, path: Path, save: bool) -> None:
        """Score `model`; when it beats the best so far it becomes the best, kept at `path`
        (written there atomically when `save`)."""
        assert self.validate is not None
        steps = int(model.num_timesteps)
        self.curve_cb.add_row(force=True)  # the training metrics beside the validation score
        value = float(self.validate(model))
        self.curve_cb.curve.set_validation(steps, value, float(getattr(model, "exploration_rate", math.nan)))
        self.curve_cb.curve.write_csv(self.store.partial_curve)
        model.logger.record("eval/val_twr50", value)
        prev = "none" if self.best is None else f"{self.best.score:.3f} at {self.best.steps}"
        log.info("%s: validation TWR50 %.3f at %d steps (best so far %s)", self.run_key, value, steps, prev)
        if self.best is None or value > self.best.score:
            if save:
                with atomic_path(path) as tmp:
                    model.save(tmp)
            self.best = Best(steps, value, path)

    def write_final(self, model: DQN, out_model: Path) -> None:
        """Write the run's model to `out_model` atomically: the best on validation, the last model
        without `validate`. The last model is scored first unless the best is the checkpoint at its
        steps: SB3 takes the run's last gradient steps after the callbacks of its last env step, so
        the model that ends the run is not the one its last checkpoint scored."""
        steps = int(model.num_timesteps)
        if self.validate is not None and (self.best is None or self.best.steps != steps):
            self.consider(model, out_model, save=False)  # when best, the last model is written below
        with atomic_path(out_model) as tmp:
            if self.best is not None and self.best.model != out_model:
                log.info("%s: writing the best model, %.3f validation TWR50 at %d of %d steps", self.run_key,
                         self.best.score, self.best.steps, steps)
                shutil.copyfile(self.best.model, tmp)
            else:
                model.save(tmp)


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
