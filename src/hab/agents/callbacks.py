"""stable-baselines3 callbacks of the training loop: learning curve, checkpoints, progress.

The learning curve is the paper's Figure 2: at regular step intervals, the mean episode reward
and the mean time within 25, 50 and 75 km (TWR, fraction of the episode's steps) of the
episodes that finished most recently, read from the VecEnv's end-of-episode infos. Rows at a
checkpoint may also hold `val_twr50`, the deterministic policy's mean TWR50 on the fixed
validation episodes (NaN elsewhere; see `hab.agents.train`).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from stable_baselines3.common.callbacks import BaseCallback

from hab.core.io import atomic_path

CURVE_COLUMNS = ("steps", "mean_reward", "twr25", "twr50", "twr75", "episodes", "exploration_rate", "val_twr50")
# Columns a curve file may lack (curves written before they existed): read as NaN.
OPTIONAL_COLUMNS = ("val_twr50",)
TWR_KEYS = ("twr25", "twr50", "twr75")


def episode_record(info: dict[str, Any]) -> tuple[float, float, float, float] | None:
    """(reward, twr25, twr50, twr75) of an end-of-episode info, None for a mid-episode info.

    The TWRs are read from the info itself or, failing that, from its "episode" dict.
    """
    ep = info.get("episode")
    if ep is None:
        return None
    twr = []
    for key in TWR_KEYS:
        value = info.get(key, ep.get(key) if isinstance(ep, dict) else None)
        twr.append(float("nan") if value is None else float(value))
    return (float(ep["r"]), twr[0], twr[1], twr[2])


@dataclass
class LearningCurve:
    """Rows of the learning curve (see CURVE_COLUMNS; a row without `val_twr50` has NaN there), with CSV I/O."""

    rows: list[dict[str, float]] = field(default_factory=list)

    def add(self, steps: int, records: Iterable[tuple[float, float, float, float]], exploration_rate: float) -> bool:
        """Append the means of `records` at `steps`; nothing (False) when there are none."""
        arr = np.asarray(list(records), dtype=np.float64).reshape(-1, 4)
        if len(arr) == 0:
            return False
        with np.errstate(all="ignore"):
            means = np.nanmean(arr, axis=0) if np.isfinite(arr).any() else np.full(4, np.nan)
        self.rows.append(
            {
                "steps": int(steps),
                "mean_reward": float(means[0]),
                "twr25": float(means[1]),
                "twr50": float(means[2]),
                "twr75": float(means[3]),
                "episodes": len(arr),
                "exploration_rate": float(exploration_rate),
            }
        )
        return True

    def set_validation(self, steps: int, val_twr50: float, exploration_rate: float = math.nan) -> None:
        """Record the validation TWR50 (0-1) at `steps` on the row there (a new row if there is none)."""
        if not self.rows or self.rows[-1]["steps"] != int(steps):
            if self.rows and self.rows[-1]["steps"] > int(steps):
                raise ValueError(f"learning curve: validation at {steps} steps, after a row at {self.rows[-1]['steps']}")
            nan = math.nan
            self.rows.append({"steps": int(steps), "mean_reward": nan, "twr25": nan, "twr50": nan, "twr75": nan,
                              "episodes": 0, "exploration_rate": float(exploration_rate)})
        self.rows[-1]["val_twr50"] = float(val_twr50)

    def truncate(self, steps: int) -> None:
        """Drop the rows after `steps` (env steps), e.g. those written after the last checkpoint."""
        self.rows = [r for r in self.rows if r["steps"] <= steps]

    def to_frame(self) -> pd.DataFrame:
        """The curve as a DataFrame with CURVE_COLUMNS."""
        frame = pd.DataFrame(self.rows, columns=list(CURVE_COLUMNS))
        return frame.astype({"steps": "int64", "episodes": "int64", "val_twr50": "float64"})

    def write_csv(self, path: str | Path) -> None:
        """Write the curve to `path` atomically."""
        with atomic_path(path) as tmp:
            self.to_frame().to_csv(tmp, index=False, float_format="%.6g")

    @classmethod
    def read_csv(cls, path: str | Path) -> LearningCurve:
        """Read a curve written by `write_csv` (ValueError naming the file if columns are missing)."""
        frame = pd.read_csv(path)
        for c in OPTIONAL_COLUMNS:
            if c not in frame.columns:
                frame[c] = math.nan
        missing = [c for c in CURVE_COLUMNS if c not in frame.columns]
        if missing:
            raise ValueError(f"learning curve {path}: missing column(s) {missing}")
        rows = [
            {c: (int(row[c]) if c in ("steps", "episodes") else float(row[c])) for c in CURVE_COLUMNS
             if not (c in OPTIONAL_COLUMNS and pd.isna(row[c]))}
            for row in frame.to_dict("records")
        ]
        return cls(rows)


class LearningCurveCallback(BaseCallback):
    """Every `every_steps` env steps, add a curve row over the last `window` finished episodes.

    No row is added when no episode has finished since the previous one (the balloons of a
    VecEnv start together, so their episodes often end together). The row is also logged to TensorBoard (rollout/twr25 ...), and the curve is rewritten to
    `csv_path` (atomically) each time it grows.
    """

    def __init__(self, curve: LearningCurve, csv_path: str | Path | None, every_steps: int, window: int) -> None:
        super().__init__()
        if every_steps < 1 or window < 1:
            raise ValueError(f"learning curve: every_steps ({every_steps}) and window ({window}) must be >= 1")
        self.curve = curve
        self.csv_path = None if csv_path is None else Path(csv_path)
        self.every_steps = int(every_steps)
        self.recent: deque[tuple[float, float, float, float]] = deque(maxlen=int(window))
        self._next = 0
        self._new = 0

    def _on_training_start(self) -> None:
        self._next = (self.num_timesteps // self.every_steps + 1) * self.every_steps

    def _on_step(self) -> bool:
        infos = self.locals["infos"]
        for i in np.flatnonzero(self.locals["dones"]):
            rec = episode_record(infos[i])
            if rec is not None:
                self.recent.append(rec)
                self._new += 1
        if self.num_timesteps >= self._next:
            self._next = (self.num_timesteps // self.every_steps + 1) * self.every_steps
            self.add_row()
        return True

    def add_row(self, force: bool = False) -> None:
        """Add a row at the current step count (when some episode has finished) and write it.

        `force` adds it over the last window even when no episode has finished since the last row.
        """
        if (self._new == 0 and not (force and self.recent)) or (
                self.curve.rows and self.curve.rows[-1]["steps"] >= self.num_timesteps):
            return
        self._new = 0
        eps = float(getattr(self.model, "exploration_rate", math.nan))
        if self.curve.add(self.num_timesteps, self.recent, eps):
            row = self.curve.rows[-1]
            for key in ("mean_reward", *TWR_KEYS):
                self.logger.record(f"rollout/{key}", row[key])
            if self.csv_path is not None:
                self.curve.write_csv(self.csv_path)


class PeriodicCallback(BaseCallback):
    """Call `action(model, num_timesteps)` each time the env step count passes a multiple of `every_steps`."""

    def __init__(self, every_steps: int, action: Callable[[Any, int], None]) -> None:
        super().__init__()
        if every_steps < 1:
            raise ValueError(f"periodic callback: every_steps must be >= 1, got {every_steps}")
        self.every_steps = int(every_steps)
        self.action = action
        self._next = 0

    def _on_training_start(self) -> None:
        self._next = (self.num_timesteps // self.every_steps + 1) * self.every_steps

    def _on_step(self) -> bool:
        if self.num_timesteps >= self._next:
            self._next = (self.num_timesteps // self.every_steps + 1) * self.every_steps
            self.action(self.model, self.num_timesteps)
        return True


class TqdmCallback(BaseCallback):
    """Progress in env steps (stable-baselines3's own bar needs `rich`): a tqdm bar on a terminal,
    a plain line every `log_every_s` seconds in a log (`hab.core.progress`)."""

    def __init__(self, total_steps: int, desc: str = "train", mininterval_s: float = 1.0,
                 log_every_s: float = 30.0) -> None:
        super().__init__()
        self.total_steps = int(total_steps)
        self.desc = desc
        self.mininterval_s = mininterval_s
        self.log_every_s = log_every_s
        self._bar: Any = None
        self._shown = 0

    def _on_training_start(self) -> None:
        from hab.core.progress import progress

        self._shown = self.num_timesteps
        self._bar = progress(total=self.total_steps, initial=self._shown, desc=self.desc, unit="step",
                             every_s=self.log_every_s, unit_scale=True, mininterval=self.mininterval_s,
                             dynamic_ncols=True)

    def _on_step(self) -> bool:
        self._bar.update(self.num_timesteps - self._shown)
        self._shown = self.num_timesteps
        return True

    def _on_training_end(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None

