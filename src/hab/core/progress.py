"""Progress that reads well in a terminal and in a log file.

On a terminal (stderr is a TTY) `progress` is a tqdm bar. Otherwise (Snakemake logs, SLURM
output, CI) a bar's carriage returns make an unreadable log, so it writes a plain line every
`every_s` seconds and one at the end:

    train 2023-07: 250,000/1,000,000 steps (25 %), 12.3 s, 20,325 steps/s
"""

from __future__ import annotations

import sys
import time
from collections.abc import Iterable, Iterator
from typing import IO, TYPE_CHECKING, Any, Generic, TypeVar

if TYPE_CHECKING:
    from tqdm import tqdm

T = TypeVar("T")  # what the progress iterates over


class LineProgress(Generic[T]):
    """tqdm's `update`/`close`/iteration interface, printing one plain line per `every_s` seconds."""

    def __init__(self, iterable: Iterable[T] | None = None, total: int | None = None, desc: str = "",
                 unit: str = "it", initial: int = 0, every_s: float = 30.0, file: IO[str] | None = None) -> None:
        self.iterable = iterable
        if total is None and iterable is not None and hasattr(iterable, "__len__"):
            total = len(iterable)  # type: ignore[arg-type]
        self.total = total
        self.desc = desc
        self.unit = unit
        self.n = int(initial)
        self._start_n = self.n
        self.every_s = float(every_s)
        self.file = file if file is not None else sys.stderr
        self._t0 = self._last = time.monotonic()
        self._closed = False

    def line(self) -> str:
        """The current progress as one line (no newline)."""
        dt = time.monotonic() - self._t0
        done = f"{self.n:,}/{self.total:,}" if self.total else f"{self.n:,}"
        pct = f" ({100 * self.n / self.total:.0f} %)" if self.total else ""
        rate = (self.n - self._start_n) / dt if dt > 0 else 0.0
        head = f"{self.desc}: " if self.desc else ""
        return f"{head}{done} {self.unit}{pct}, {dt:.1f} s, {rate:,.0f} {self.unit}/s"

    def update(self, n: int = 1) -> None:
        """Advance by `n`; print a line when `every_s` seconds passed since the last one."""
        self.n += int(n)
        now = time.monotonic()
        if now - self._last >= self.every_s:
            self._last = now
            print(self.line(), file=self.file, flush=True)

    def close(self) -> None:
        """Print the final line (once)."""
        if not self._closed:
            self._closed = True
            print(self.line(), file=self.file, flush=True)

    def __iter__(self) -> Iterator[T]:
        if self.iterable is None:
            raise TypeError("LineProgress: nothing to iterate (give an iterable)")
        for item in self.iterable:
            yield item
            self.update(1)
        self.close()

    def __enter__(self) -> LineProgress[T]:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def progress(iterable: Iterable[T] | None = None, total: int | None = None, desc: str = "", unit: str = "it",
             initial: int = 0, every_s: float = 30.0, tty: bool | None = None, **tqdm_kwargs: Any
             ) -> tqdm[T] | LineProgress[T]:
    """A tqdm bar on a terminal, a `LineProgress` (a line every `every_s` s) otherwise.

    `tty` overrides the detection (`sys.stderr.isatty()`); `tqdm_kwargs` go to tqdm only.
    """
    if tty is None:
        tty = bool(getattr(sys.stderr, "isatty", lambda: False)())
    if tty:
        from tqdm import tqdm

        return tqdm(iterable, total=total, desc=desc, unit=unit, initial=initial, **tqdm_kwargs)
    return LineProgress(iterable, total=total, desc=desc, unit=unit, initial=initial, every_s=every_s)
