"""The RadioWinds direction tables: one station's year of wind directions by altitude, radiosonde or ERA5.

The paper's authors keep, per station and year, two CSV tables (tkschuler/RadioWinds,
`Pictures/Data-Hovmoller/{STN}-{YYYY}-radiosonde.csv` and `...-era5.csv`):

- the first row holds an empty cell, then the column heights (m above sea level, ascending):
  500 m bins for the radiosonde table (a bin labelled `h` holds the levels in (h - 500, h]),
  the heights of ERA5's column over the station for the ERA5 table (not evenly spaced);
- each further row holds an ascent time (``YYYY-MM-DD HH:MM:SS``, UTC) and one direction per
  column: the meteorological direction the wind blows FROM (deg), blank where no level had a wind.

Directions only: no speeds. `read_direction_table` checks the whole file before any value is used
(header, row widths, every cell) and raises `SoundingError` naming the file, row and column.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from hab.sources.soundings import SoundingError

KINDS = ("radiosonde", "era5")
_NAME = re.compile(r"^(?P<station>[A-Za-z0-9]+)-(?P<year>\d{4})-(?P<kind>radiosonde|era5)\.csv$")
_TIME = re.compile(r"^\d{4}-\d{2}-\d{2} \d{2}:\d{2}:\d{2}$")


@dataclass(frozen=True)
class DirectionTable:
    """One RadioWinds table: `direction_deg[i, j]` (deg, FROM, NaN = none) at `times[i]` (UTC),
    `heights_m[j]` (m above sea level)."""

    station: str
    kind: str
    source: str
    times: pd.DatetimeIndex
    heights_m: NDArray[np.float64]
    direction_deg: NDArray[np.float64]

    def month(self, month: str) -> DirectionTable:
        """The rows of one month YYYY-MM."""
        keep = np.asarray(self.times.strftime("%Y-%m") == month)
        return DirectionTable(self.station, self.kind, self.source, self.times[keep], self.heights_m,
                              self.direction_deg[keep])


def table_name(path: str | Path) -> tuple[str, int, str]:
    """(station, year, kind) from a file name such as ``SLC-2023-era5.csv``; SoundingError otherwise."""
    m = _NAME.match(Path(path).name)
    if m is None:
        raise SoundingError(f"{path}: not a RadioWinds table name (expected STATION-YYYY-radiosonde.csv "
                            "or STATION-YYYY-era5.csv)")
    return m["station"].upper(), int(m["year"]), m["kind"]


def _number(cell: str, where: str) -> float:
    try:
        value = float(cell)
    except ValueError:
        raise SoundingError(f"{where}: non-numeric value {cell!r}") from None
    if not np.isfinite(value):
        raise SoundingError(f"{where}: non-finite value {cell!r}")
    return value


def parse_direction_table(text: str, source: str, station: str, kind: str) -> DirectionTable:
    """Parse the text of one RadioWinds direction table (see the module docstring).

    Errors (SoundingError, naming `source`, the 1-based line and the column's height): an empty
    file; a header that is not an empty cell followed by ascending heights (a shifted header);
    a row with more or fewer cells than the header (a missing column, or a file cut mid-row);
    a time that is not ``YYYY-MM-DD HH:MM:SS``; a cell that is not a number (or blank), or a
    direction outside [0, 360].
    """
    if kind not in KINDS:
        raise SoundingError(f"{source}: unknown table kind {kind!r} (expected one of {KINDS})")
    lines = text.splitlines()
    if not lines or not lines[0].strip():
        raise SoundingError(f"{source}: empty file, no header row")
    header = lines[0].split(",")
    if header[0].strip() != "":
        raise SoundingError(f"{source}, line 1: the header must start with an empty cell before the heights, "
                            f"found {header[0]!r} (a shifted header?)")
    heights = np.array([_number(c, f"{source}, line 1, column {j + 1} (header)") for j, c in enumerate(header[1:], 1)])
    if heights.size == 0:
        raise SoundingError(f"{source}, line 1: no height columns")
    if np.any(np.diff(heights) <= 0):
        j = int(np.flatnonzero(np.diff(heights) <= 0)[0]) + 2
        raise SoundingError(f"{source}, line 1: heights are not ascending at column {j + 1} "
                            f"({heights[j - 2]:g} then {heights[j - 1]:g} m)")
    times: list[pd.Timestamp] = []
    rows: list[NDArray[np.float64]] = []
    for i, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        cells = line.split(",")
        if len(cells) != heights.size + 1:
            raise SoundingError(f"{source}, line {i}: {len(cells)} cells where the header has {heights.size + 1} "
                                "(a missing column, or a file cut mid-row)")
        stamp = cells[0].strip()
        if not _TIME.match(stamp):
            raise SoundingError(f"{source}, line {i}, column 1: {stamp!r} is not a time YYYY-MM-DD HH:MM:SS")
        row = np.full(heights.size, np.nan)
        for j, cell in enumerate(cells[1:]):
            cell = cell.strip()
            if cell:
                where = f"{source}, line {i}, column {j + 2} ({heights[j]:g} m)"
                row[j] = _number(cell, where)
                if not 0.0 <= row[j] <= 360.0:
                    raise SoundingError(f"{where}: direction {row[j]:g} deg is outside [0, 360]")
        times.append(pd.Timestamp(stamp))
        rows.append(row)
    if not rows:
        raise SoundingError(f"{source}: a header but no ascent row")
    index = pd.DatetimeIndex(times)
    if index.has_duplicates:
        raise SoundingError(f"{source}: time {index[index.duplicated()][0]} appears twice")
    return DirectionTable(station, kind, source, index, heights, np.vstack(rows))


def read_direction_table(path: str | Path) -> DirectionTable:
    """Read ``STATION-YYYY-{radiosonde,era5}.csv`` (station and kind from the name)."""
    station, _year, kind = table_name(path)
    return parse_direction_table(Path(path).read_text(), str(path), station, kind)


def find_tables(folder: str | Path) -> dict[tuple[str, int], dict[str, Path]]:
    """The RadioWinds tables in `folder`: (station, year) -> {kind: path}. Other files are ignored."""
    out: dict[tuple[str, int], dict[str, Path]] = {}
    for path in sorted(Path(folder).glob("*.csv")):
        try:
            station, year, kind = table_name(path)
        except SoundingError:
            continue
        out.setdefault((station, year), {})[kind] = path
    return out
