"""Where one training's time goes: the real `train_month` (callbacks, validation flights, checkpoints)
on a month's cubes, timed by component.

    .venv/bin/python -m benchmarks.profile_train --month 2023-07 [--results results] [--config FILE ...]
        [--decisions 250000] [--out results/benchmarks/profile_train.csv]

`--decisions` scales the run: `train.total_timesteps` and `train.checkpoint_every_steps` are scaled
by the same factor, so validation flights and checkpoints keep their share of a full run; the
replay buffer's fill (`learning_starts`) does not scale. Times are CPU seconds of the training
thread (`time.thread_time`: torch on one thread and the serial simulator run on it), so other load
on a shared machine does not inflate them; wall time is printed beside. Each component's time is
exclusive (a timed call inside another is counted once, in the inner one):

| component | what is timed |
|---|---|
| env stepping | `HabVecEnv.step_wait` (the simulator's held steps, the infos, auto-reset) |
| action selection | `predict` of the learner (the Q-network on the obs batch, epsilon-greedy) |
| replay add | `ReplayBuffer.add` |
| replay sampling | `ReplayBuffer.sample` |
| gradient steps | the learner's `train` (forward, loss, backward, optimiser) less the sampling |
| target copies | `polyak_update` (the target network's copies) |
| validation flights | `hab.agents.validation.mean_twr50` (the greedy policy on the validation episodes) |
| checkpoints | `CheckpointStore.save` and the best model's `save` (model zip and replay buffer) |
| SB3 loop and the rest | the rest of `train_month`'s CPU time: SB3's loop, callbacks, logging, setup |

"""

from __future__ import annotations

import argparse
import functools
import tempfile
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pandas as pd

from hab.core.config import DEFAULT_CONFIG, Config, load_config
from hab.core.io import atomic_path

COMPONENTS = ("env stepping", "action selection", "replay add", "replay sampling", "gradient steps",
              "target copies", "validation flights", "checkpoints")


class Timers:
    """Exclusive CPU time of this thread per component of wrapped calls (nested timed calls counted
    once, inside)."""

    def __init__(self) -> None:
        self.seconds = dict.fromkeys(COMPONENTS, 0.0)
        self.calls = dict.fromkeys(COMPONENTS, 0)
        self._stack: list[list[float]] = []  # per open call: [start, time of nested timed calls]

    def wrap(self, name: str, fn: Callable[..., Any]) -> Callable[..., Any]:
        """`fn`, timed as `name`."""

        @functools.wraps(fn)
        def timed(*args: Any, **kwargs: Any) -> Any:
            frame = [time.thread_time(), 0.0]
            self._stack.append(frame)
            try:
                return fn(*args, **kwargs)
            finally:
                self._stack.pop()
                total = time.thread_time() - frame[0]
                self.seconds[name] += total - frame[1]
                self.calls[name] += 1
                if self._stack:
                    self._stack[-1][1] += total

        return timed


@contextmanager
def instrumented(timers: Timers) -> Iterator[None]:
    """Patch the timed calls (see the module docstring) for the duration of the block."""
    import stable_baselines3.dqn.dqn as sb3_dqn
    from stable_baselines3.common.base_class import BaseAlgorithm
    from stable_baselines3.common.buffers import ReplayBuffer

    import hab.agents.validation as validation
    from hab.agents.checkpoints import CheckpointStore
    from hab.agents.learners import LEARNERS
    from hab.sim.vec_env import HabVecEnv

    patches: list[tuple[Any, str, Any]] = [
        (HabVecEnv, "step_wait", "env stepping"),
        (ReplayBuffer, "add", "replay add"),
        (ReplayBuffer, "sample", "replay sampling"),
        (sb3_dqn, "polyak_update", "target copies"),
        (validation, "mean_twr50", "validation flights"),
        (CheckpointStore, "save", "checkpoints"),
        (BaseAlgorithm, "save", "checkpoints"),
    ]
    for cls in LEARNERS.values():
        patches += [(cls, "predict", "action selection"), (cls, "train", "gradient steps")]
    saved = []  # (owner, attribute, its own value or None when inherited)
    for owner, attr, name in patches:
        saved.append((owner, attr, vars(owner).get(attr)))
        setattr(owner, attr, timers.wrap(name, getattr(owner, attr)))
    try:
        yield
    finally:
        for owner, attr, original in reversed(saved):
            if original is None:
                delattr(owner, attr)
            else:
                setattr(owner, attr, original)


def scaled(cfg: Config, decisions: int) -> Config:
    """`cfg` with total_timesteps = `decisions` and the checkpoint interval scaled alike."""
    tc = cfg.train
    factor = decisions / tc.total_timesteps
    every = max(int(round(tc.checkpoint_every_steps * factor)), tc.n_envs)
    return cfg.with_("train.total_timesteps", int(decisions), "train.checkpoint_every_steps", every)


def profile_training(cfg: Config, month: str, results_dir: str | Path, decisions: int) -> pd.DataFrame:
    """One `train_month` of `decisions` env steps with its time split by component (a frame)."""
    import torch

    from hab.agents.train import train_month

    cfg = scaled(cfg, decisions)
    timers = Timers()
    with tempfile.TemporaryDirectory() as tmp, instrumented(timers):
        t0, c0 = time.perf_counter(), time.thread_time()
        train_month(cfg, month, Path(tmp) / "dqn.zip", Path(tmp) / "curve.csv", Path(tmp) / "ckpt",
                    results_dir=results_dir, progress=False)
        wall, cpu = time.perf_counter() - t0, time.thread_time() - c0
    rows = [{"component": k, "seconds": timers.seconds[k], "calls": timers.calls[k]} for k in COMPONENTS]
    rows.append({"component": "SB3 loop and the rest", "seconds": cpu - sum(timers.seconds.values()), "calls": 0})
    df = pd.DataFrame(rows)
    df["share"] = df["seconds"] / cpu
    df.attrs.update(wall_s=wall, cpu_s=cpu, decisions=decisions, decisions_per_cpu_s=decisions / cpu,
                    n_envs=cfg.train.n_envs, gradient_steps=cfg.train.dqn["gradient_steps"],
                    batch_size=cfg.train.dqn["batch_size"], interval=cfg.sim.control_interval_steps,
                    torch_threads=cfg.train.torch_threads, torch=torch.__version__)
    return df


def format_profile(df: pd.DataFrame) -> str:
    """A markdown table of the profile and its totals."""
    a = df.attrs
    lines = [f"{a['decisions']:,} decisions ({a['interval']} simulator steps each) on {a['n_envs']} envs, "
             f"{a['gradient_steps']} gradient step(s) of {a['batch_size']} per vec step, torch {a['torch']} on "
             f"{a['torch_threads']} thread(s): {a['cpu_s']:.1f} s CPU ({a['wall_s']:.1f} s wall), "
             f"{a['decisions_per_cpu_s']:,.0f} decisions per CPU second", "",
             "| component | CPU s | share | calls |", "|---|---|---|---|"]
    for r in df.itertuples():
        lines.append(f"| {r.component} | {r.seconds:.1f} | {100 * r.share:.1f} % | {r.calls:,} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    """Entry point of `python -m benchmarks.profile_train`."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--month", required=True)
    ap.add_argument("--results", default="results")
    ap.add_argument("--config", action="append", default=None, metavar="FILE",
                    help="overlays merged over config/config.yaml, in order (e.g. config/paper.yaml)")
    ap.add_argument("--decisions", type=int, default=250_000)
    ap.add_argument("--out", default=None, metavar="CSV")
    args = ap.parse_args(argv)
    cfg = load_config(DEFAULT_CONFIG, *(args.config or []))
    df = profile_training(cfg, args.month, args.results, args.decisions)
    print(format_profile(df), flush=True)
    if args.out:
        out = df.assign(**{k: v for k, v in df.attrs.items()})
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        with atomic_path(args.out) as tmp:
            out.to_csv(tmp, index=False)


if __name__ == "__main__":
    main()
