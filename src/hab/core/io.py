"""Atomic file output: write to a temporary name beside the target, then rename; and the checks that
a table read back is whole.

A reader (or a rerun after a crash) never sees a half-written file under its final name; a file
cut short elsewhere (an interrupted copy) is refused when read (`check_not_cut`,
`check_row_widths`), naming the file and the line.
"""

from __future__ import annotations

import contextlib
import io
import os
import shutil
import uuid
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING

from hab.core.errors import DataError

if TYPE_CHECKING:
    import pandas as pd


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside `path`; on success rename it onto `path`.

    Works for files and for directories (e.g. Zarr stores): an existing target is replaced
    only once the new one is complete. On error the temporary is removed and the old target
    (if any) is left untouched.
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_name(f".{target.name}.{uuid.uuid4().hex[:8]}.tmp")
    try:
        yield tmp
        if tmp.is_dir():
            old = None
            if target.exists():
                old = target.with_name(f".{target.name}.{uuid.uuid4().hex[:8]}.old")
                os.replace(target, old)
            os.replace(tmp, target)
            if old is not None:
                shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(tmp, target)
    finally:
        if tmp.is_dir():
            shutil.rmtree(tmp, ignore_errors=True)
        elif tmp.exists():
            tmp.unlink()


def write_text_atomic(path: str | Path, text: str) -> None:
    """Write `text` to `path` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def write_bytes_atomic(path: str | Path, data: bytes) -> None:
    """Write `data` to `path` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)


def write_table_atomic(
    df: "pd.DataFrame",
    path: str | Path,
    columns: tuple[str, ...] | list[str],
    what: str,
    float_format: str = "%.6g",
    time_columns: tuple[str, ...] = ("start_time",),
) -> None:
    """Write `columns` of `df` to a CSV at `path` atomically, times as ISO 8601 UTC.

    `what` names the table in the error raised when a column is missing.
    """
    import pandas as pd

    missing = [c for c in columns if c not in df]
    if missing:
        raise ValueError(f"{what} for {path} lacks columns {missing}")
    out = df[list(columns)].copy()
    for c in time_columns:
        out[c] = pd.DatetimeIndex(out[c]).strftime("%Y-%m-%dT%H:%M:%S")
    with atomic_path(path) as tmp:
        out.to_csv(tmp, index=False, float_format=float_format)


def read_table_checked(
    path: str | Path,
    columns: tuple[str, ...] | list[str],
    what: str,
    time_columns: tuple[str, ...] = ("start_time",),
) -> "pd.DataFrame":
    """Read a CSV written by `write_table_atomic`: every one of `columns` must be there (a
    `ValueError` naming `what`, the file and the missing columns otherwise), times parsed (UTC,
    naive datetime64[ns]). A missing file is a `FileNotFoundError` naming it; a file cut short
    (`check_not_cut`) or with a row of another width than the header (`check_row_widths`) a
    `DataError` naming the file and the line, before any value is used."""
    import pandas as pd

    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"{what} {p} does not exist")
    text = p.read_text()
    check_not_cut(text, p, what)
    check_row_widths(text, p, what)
    df = pd.read_csv(io.StringIO(text))
    missing = [c for c in columns if c not in df]
    if missing:
        raise ValueError(f"{what} {p} lacks columns {missing} (has {list(df.columns)})")
    for c in time_columns:
        df[c] = pd.to_datetime(df[c]).astype("datetime64[ns]")
    return df


def check_not_cut(text: str, path: str | Path, what: str) -> None:
    """A `DataError` naming `what`, `path` and the line when `text` (a file's whole content) is
    empty or does not end with a line end: every table and CSV hab writes ends with one, so a
    file without it was cut short inside its last line (an interrupted write or copy)."""
    if not text:
        raise DataError(f"{what} {path}: empty file (not even a header)")
    if not text.endswith("\n"):
        line = text.count("\n") + 1
        raise DataError(f"{what} {path}: line {line} is cut short (the file does not end with a line end: "
                        f"{text.rsplit(chr(10), 1)[-1][-40:]!r}); truncated by an interrupted write or copy?")


def check_row_widths(text: str, path: str | Path, what: str) -> None:
    """A `DataError` naming `what`, `path` and the line of the first CSV row whose number of fields
    differs from the header's (a row cut short, or rows glued together by a partial copy)."""
    import csv

    rows = csv.reader(io.StringIO(text))
    header = next(rows, [])
    for line, row in enumerate(rows, start=2):
        if row and len(row) != len(header):
            raise DataError(f"{what} {path}: line {line} has {len(row)} field(s), the header {len(header)}; "
                            "the file was cut short or damaged (an interrupted write or copy?)")


def check_file_not_cut(path: str | Path, what: str) -> None:
    """`check_not_cut` on a file without reading it whole: only its last byte is read."""
    p = Path(path)
    with open(p, "rb") as f:
        f.seek(0, os.SEEK_END)
        if f.tell() == 0:
            raise DataError(f"{what} {p}: empty file (not even a header)")
        f.seek(-1, os.SEEK_END)
        if f.read(1) != b"\n":
            raise DataError(f"{what} {p}: its last line is cut short (the file does not end with a line end); "
                            "truncated by an interrupted write or copy?")
