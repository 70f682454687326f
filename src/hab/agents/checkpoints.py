"""Checkpoints of a training run that resume: the store (model, replay buffer, curve so far and
the best model, named by a `state.json` written last), the lock a run holds on its folder, the
run's fingerprint (what makes a checkpoint resumable) and the run record beside the model."""

from __future__ import annotations

import fcntl
import hashlib
import json
import logging
import os
import shutil
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from stable_baselines3 import DQN

from hab.agents.callbacks import LearningCurve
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
