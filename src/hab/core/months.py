"""Months as `YYYY-MM` strings and the UTC times inside them."""

from __future__ import annotations

import re

import numpy as np
import pandas as pd

from hab.core.errors import ConfigError

_MONTH = re.compile(r"^(\d{4})-(0[1-9]|1[0-2])$")


def parse_month(month: str) -> tuple[pd.Timestamp, pd.Timestamp]:
    """First instant of `month` and of the month after it (UTC, tz-naive)."""
    if not isinstance(month, str) or not _MONTH.match(month):
        raise ConfigError(f"bad month {month!r}: expected YYYY-MM, e.g. 2023-07")
    start = pd.Timestamp(f"{month}-01")
    return start, start + pd.offsets.MonthBegin(1)


def month_times(month: str, hours_utc: tuple[int, ...] | list[int]) -> pd.DatetimeIndex:
    """Every nominal time of `month` at the given hours (UTC), sorted."""
    start, end = parse_month(month)
    days = pd.date_range(start, end, freq="D", inclusive="left")
    times = [d + pd.Timedelta(hours=h) for d in days for h in sorted(hours_utc)]
    return pd.DatetimeIndex(times)


def days_in_month(month: str) -> int:
    """Number of days of `month`."""
    start, end = parse_month(month)
    return int((end - start) / np.timedelta64(1, "D"))


def same_month_of(month: str, year: int) -> str:
    """The calendar month of `month` in `year` (`same_month_of("2023-07", 2022)` is "2022-07")."""
    parse_month(month)
    if not 1000 <= int(year) <= 9999:
        raise ConfigError(f"bad year {year!r}: expected four digits, e.g. 2022")
    return f"{int(year):04d}-{month[5:]}"
