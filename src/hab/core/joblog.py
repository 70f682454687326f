"""A Snakemake job's log file: where the thin scripts of workflow/scripts send what a job prints.

    with job_log(snakemake.log[0]):
        ...

sends stdout and stderr (and, with `log_format`, the `logging` module's INFO records) to the job's
log. `append` keeps what earlier runs of the job wrote (a resumed training adds to its log).
"""

from __future__ import annotations

import contextlib
import logging
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Literal

FORMATS = {"plain": logging.BASIC_FORMAT, "timed": "%(asctime)s %(name)s: %(message)s"}


@contextlib.contextmanager
def job_log(path: str | Path, append: bool = False,
            log_format: Literal["plain", "timed"] | None = None) -> Iterator[IO[str]]:
    """Redirect stdout and stderr to the log file `path` (truncated, or appended to with `append`)
    for the block; with `log_format`, the root logger writes INFO records there too ("plain":
    level:name:message, "timed": time name: message)."""
    with open(path, "a" if append else "w") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
        if log_format is not None:
            logging.basicConfig(stream=log, level=logging.INFO, format=FORMATS[log_format], force=True)
        yield log
