"""The RadioWinds direction-table reader, on the real 2023 tables and on broken copies of them."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hab.sources.radiowinds import find_tables, parse_direction_table, read_direction_table, table_name
from hab.sources.soundings import SoundingError

REAL = Path(__file__).resolve().parents[1] / "resources" / "real" / "radiowinds"


def _independent_read(path: Path) -> tuple[list[float], list[str], list[list[str]]]:
    lines = path.read_text().splitlines()
    return [float(h) for h in lines[0].split(",")[1:]], [ln.split(",")[0] for ln in lines[1:]], \
        [ln.split(",")[1:] for ln in lines[1:]]


@pytest.mark.parametrize("name", sorted(p.name for p in REAL.glob("*.csv")))
def test_every_real_table_reads_as_an_independent_split_does(name: str) -> None:
    path = REAL / name
    t = read_direction_table(path)
    heights, times, cells = _independent_read(path)
    assert t.heights_m.tolist() == heights
    assert [f"{x:%Y-%m-%d %H:%M:%S}" for x in t.times] == times
    rng = np.random.default_rng(len(name))
    for i in rng.integers(0, len(times), 20):
        want = [float(c) if c else np.nan for c in cells[i]]
        np.testing.assert_array_equal(t.direction_deg[i], want)
    assert t.station == name.split("-")[0] and t.kind == name.split("-")[2].removesuffix(".csv")


def test_the_folder_has_both_tables_for_four_stations_and_the_radiosonde_one_for_abq() -> None:
    found = find_tables(REAL)
    assert {k: sorted(v) for k, v in found.items()} == {
        ("ABQ", 2023): ["radiosonde"], **{(s, 2023): ["era5", "radiosonde"] for s in ("MFL", "PAFA", "PHTO", "SLC")}}


def _text() -> str:
    return (REAL / "SLC-2023-radiosonde.csv").read_text()


def test_a_shifted_header_is_an_error_naming_file_and_line() -> None:
    text = _text()
    header, rest = text.split("\n", 1)
    with pytest.raises(SoundingError, match=r"x\.csv, line 1: the header must start with an empty cell"):
        parse_direction_table(header.lstrip(",") + "\n" + rest, "x.csv", "SLC", "radiosonde")


def test_a_text_cell_is_an_error_naming_line_column_and_height() -> None:
    lines = _text().splitlines()
    cells = lines[5].split(",")
    cells[3] = "NW"
    lines[5] = ",".join(cells)
    with pytest.raises(SoundingError, match=r"x\.csv, line 6, column 4 \(16000 m\): non-numeric value 'NW'"):
        parse_direction_table("\n".join(lines), "x.csv", "SLC", "radiosonde")


def test_a_missing_column_or_a_row_cut_short_is_an_error_naming_the_line() -> None:
    lines = _text().splitlines()
    lines[10] = ",".join(lines[10].split(",")[:-1])
    with pytest.raises(SoundingError, match=r"x\.csv, line 11: 27 cells where the header has 28"):
        parse_direction_table("\n".join(lines), "x.csv", "SLC", "radiosonde")
    text = _text()
    with pytest.raises(SoundingError, match=r"line \d+: \d+ cells where the header has 28 \(a missing column, or a file cut"):
        parse_direction_table(text[: len(text) // 2], "x.csv", "SLC", "radiosonde")


def test_a_direction_outside_the_compass_and_a_bad_time_are_errors() -> None:
    lines = _text().splitlines()
    bad = lines[:]
    cells = bad[2].split(",")
    cells[1] = "400"
    bad[2] = ",".join(cells)
    with pytest.raises(SoundingError, match=r"line 3, column 2 \(15000 m\): direction 400 deg is outside"):
        parse_direction_table("\n".join(bad), "x.csv", "SLC", "radiosonde")
    bad = lines[:]
    bad[2] = "2023/01/02 00Z" + bad[2][19:]
    with pytest.raises(SoundingError, match=r"line 3, column 1: .* is not a time"):
        parse_direction_table("\n".join(bad), "x.csv", "SLC", "radiosonde")


def test_an_empty_file_and_a_bad_name_are_errors(tmp_path: Path) -> None:
    with pytest.raises(SoundingError, match="empty file"):
        parse_direction_table("", "x.csv", "SLC", "radiosonde")
    with pytest.raises(SoundingError, match="not a RadioWinds table name"):
        table_name(tmp_path / "slc.csv")
