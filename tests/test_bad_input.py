"""Bad input at every edge: each case ends in a clear error (or a reported, consistent outcome), never a
silently wrong result, and nothing appears at a final path. docs/reliability.md lists the cases.

The inputs are the recorded real files of tests/fixtures/, damaged the way real files get damaged.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from hab.cli import main
from hab.core.config import ConfigError, load_config
from hab.sources import sounding_import, uwyo
from hab.sources.era5 import Era5Error, open_canonical
from hab.sources.soundings import SoundingError
from hab.winds.cube import CubeLayoutError, open_cube, read_store, write_cube
from hab.winds.lookup import SyntheticWinds

REPO = Path(__file__).resolve().parents[1]
LEVELS = [20, 30, 50, 70, 100, 125, 150]


def hab(*args: str, cwd: Path = REPO) -> subprocess.CompletedProcess:
    """Run `python -m hab.cli ARGS` as a user would; the result has rc, stdout and stderr."""
    env = {**os.environ, "PYTHONWARNINGS": "ignore"}
    return subprocess.run([sys.executable, "-m", "hab.cli", *args], cwd=cwd, capture_output=True, text=True,
                          env=env, timeout=300)


def no_traceback(proc: subprocess.CompletedProcess) -> None:
    assert "Traceback" not in proc.stderr, proc.stderr


# --------------------------------------------------------------------------- ERA5


@pytest.fixture(scope="module")
def euroc_raw(fixtures_dir) -> xr.Dataset:
    """The real ERA5 file (new CDS layout), as read from disk, before canonicalisation."""
    with xr.open_dataset(fixtures_dir / "era5" / "euroc_2022_all_windows.nc") as ds:
        return ds.load()


def write_nc(ds: xr.Dataset, path: Path, **encoding: dict) -> Path:
    ds.to_netcdf(path, encoding=encoding)
    return path


def test_era5_z_in_metres_labelled_geopotential_is_refused(euroc_raw, tmp_path):
    bad = euroc_raw.copy()
    bad["z"] = (bad["z"] / 9.80665).assign_attrs(bad["z"].attrs)  # metres, still labelled m**2 s**-2
    path = write_nc(bad, tmp_path / "z_metres.nc")
    with pytest.raises(Era5Error, match=r"z_metres\.nc: variable z at 150 hPa gives geopotential heights 14\d\d\.\.14\d\d m"
                                        r".*Is z in metres"):
        open_canonical(path, LEVELS)
    proc = hab("era5", "check", str(path), "--levels", "20,30,50,70,100,125,150")
    assert proc.returncode == 2 and "z_metres.nc: variable z at 150 hPa" in proc.stderr
    no_traceback(proc)


def test_era5_fill_values_without_fill_attribute_are_refused(euroc_raw, tmp_path):
    bad = euroc_raw.copy(deep=True)
    u = bad["u"].values
    u[3, list(bad["pressure_level"].values).index(50.0)] = 9.999e20  # one snapshot of 50 hPa never filled in
    path = write_nc(bad, tmp_path / "filled.nc", u={"_FillValue": None})
    with pytest.raises(Era5Error, match=r"filled\.nc: variable u at 50 hPa holds 25 fill value\(s\) \(9\.999e\+20\) "
                                        "that no _FillValue attribute marks as missing"):
        open_canonical(path, LEVELS)


def test_era5_missing_values_and_impossible_winds_are_refused(euroc_raw, tmp_path):
    nan = euroc_raw.copy(deep=True)
    nan["v"].values[0, list(nan["pressure_level"].values).index(20.0), 0, 0] = np.nan
    with pytest.raises(Era5Error, match=r"nan\.nc: variable v at 20 hPa has 1 missing value\(s\)"):
        open_canonical(write_nc(nan, tmp_path / "nan.nc"), LEVELS)
    fast = euroc_raw.copy(deep=True)
    fast["u"].values[1, list(fast["pressure_level"].values).index(70.0), 2, 2] = 171.0
    with pytest.raises(Era5Error, match=r"fast\.nc: variable u at 70 hPa reaches 171 m/s"):
        open_canonical(write_nc(fast, tmp_path / "fast.nc"), LEVELS)


def test_era5_levels_whose_heights_do_not_rise_are_refused(euroc_raw, tmp_path):
    bad = euroc_raw.copy(deep=True)
    levels = list(bad["pressure_level"].values)
    i, j = levels.index(100.0), levels.index(70.0)
    z = bad["z"].values
    z[:, [i, j]] = z[:, [j, i]]  # 100 and 70 hPa swapped: mislabelled levels
    with pytest.raises(Era5Error, match=r"swapped\.nc: variable z does not rise from 100 hPa to 70 hPa at 1000 point"):
        open_canonical(write_nc(bad, tmp_path / "swapped.nc"), LEVELS)


def test_the_real_era5_files_pass_every_plausibility_check(fixtures_dir):
    for name in ("euroc_2022_all_windows.nc", "ndrt_2020_weather_data_ERA5_new.nc"):
        ds = open_canonical(fixtures_dir / "era5" / name, LEVELS)
        assert ds.sizes["level"] == 7


# --------------------------------------------------------------------------- soundings


@pytest.fixture(scope="module")
def tus_lines(fixtures_dir) -> list[str]:
    return (fixtures_dir / "uwyo-text" / "TUS_72274_2019-09.txt").read_text().splitlines()


def test_a_row_cut_inside_its_wind_speed_is_refused_not_read_as_2_kt(tus_lines, tmp_path):
    k = next(i for i, ln in enumerate(tus_lines) if ln.startswith("   50.3  20833"))
    assert tus_lines[k][49:56] == "     25"  # SKNT 25 kt at 50.3 hPa
    lines = [*tus_lines[:k], tus_lines[k][:55], *tus_lines[k + 1:]]  # the row now ends "...     2"
    path = tmp_path / "cut.txt"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(SoundingError, match=r"cut\.txt \(72274 TUS Tucson Observations at 00Z 01 Sep 2019\): table "
                                            r"row \d+ \('50\.3  20833.*'\) ends after 55 characters, inside column SKNT"):
        uwyo.parse_file(path)
    out = tmp_path / "2019-09"
    assert main(["soundings", "import", str(path), "--out", str(out)]) == 2
    assert not out.exists()  # no ascent of the file was written


def test_a_row_cut_in_a_page_with_trailing_blanks_stripped_is_refused(tus_lines, tmp_path):
    k = next(i for i, ln in enumerate(tus_lines) if ln.startswith("   50.3  20833"))
    lines = [ln.rstrip() for ln in tus_lines]
    lines[k] = lines[k][:55]
    with pytest.raises(SoundingError, match="inside column SKNT"):
        uwyo.parse_text_list("\n".join(lines), "stripped.txt")
    assert len(uwyo.parse_text_list("\n".join(ln.rstrip() for ln in tus_lines), "stripped.txt")) == 60  # intact


def _title_index(lines: list[str], title: str) -> int:
    return next(i for i, ln in enumerate(lines) if title in ln)


@pytest.mark.parametrize("cut", ["after_table", "mid_row", "mid_table"])
def test_a_page_cut_short_keeps_its_complete_ascents_and_rejects_the_cut_one(cut, tus_lines, tmp_path, capsys):
    start = _title_index(tus_lines, "Observations at 00Z 03 Sep 2019")  # the 5th ascent of the page
    block = next(i for i in range(start, len(tus_lines)) if tus_lines[i].startswith("Station information"))
    end = {"after_table": block, "mid_row": start + 40, "mid_table": start + 60}[cut]
    text = "\n".join(tus_lines[:end])
    if cut == "mid_row":
        text = text[:-30]  # the download stopped inside a row
    path = tmp_path / "cut.txt"
    path.write_text(text)
    rejected: list = []
    frames = uwyo.parse_file(path, rejected=rejected)
    assert len(frames) == 4 and [f["time"].iloc[0].day for f in frames] == [1, 1, 2, 2]
    (exc,) = rejected
    assert (exc.reason, exc.station, exc.time) == ("truncated", "TUS", pd.Timestamp("2019-09-03 00:00"))
    assert "cut.txt (72274 TUS Tucson Observations at 00Z 03 Sep 2019): the ascent ends before its station" in str(exc)
    whole = uwyo.parse_file(REPO / "tests/fixtures/uwyo-text/TUS_72274_2019-09.txt")
    assert all(f.equals(w) for f, w in zip(frames, whole[:4]))  # the complete ones exactly as in the whole page
    out = tmp_path / "2019-09"
    assert main(["soundings", "import", str(path), "--out", str(out)]) == 0
    assert sorted(p.name for p in (out / "TUS").glob("*.csv")) == ["2019090100.csv", "2019090112.csv",
                                                                  "2019090200.csv", "2019090212.csv"]
    assert (out / "TUS" / "2019090300.rejected").is_file() and not (out / "TUS" / "2019090300.csv").exists()
    printed = capsys.readouterr()
    assert "cut.txt: 5 ascent(s) of TUS: 4 written, 0 unchanged, 1 rejected (1 cut short in its file)" in printed.out
    assert "2019-09-03 00Z rejected" in printed.err and "cut.txt" in printed.err


def test_an_ascent_without_its_station_block_inside_a_page_is_refused(tus_lines, tmp_path):
    start = _title_index(tus_lines, "Observations at 00Z 03 Sep 2019")
    block = next(i for i in range(start, len(tus_lines)) if tus_lines[i].startswith("Station information"))
    nxt = _title_index(tus_lines, "Observations at 12Z 03 Sep 2019")
    path = tmp_path / "glued.txt"
    path.write_text("\n".join([*tus_lines[:block], *tus_lines[nxt - 1:]]) + "\n")  # one block lost mid-page
    with pytest.raises(SoundingError, match=r"glued\.txt \(72274 TUS .*00Z 03 Sep 2019\): the ascent ends before its "
                                            "station-information block .* put together wrongly"):
        uwyo.parse_file(path, rejected=[])
    out = tmp_path / "2019-09"
    assert main(["soundings", "import", str(path), "--out", str(out)]) == 2 and not out.exists()


def _two_station_page(tus_lines: list[str]) -> str:
    """The first two ascents of the Tucson page, the second relabelled as Albuquerque (72365 ABQ)."""
    second = _title_index(tus_lines, "Observations at 12Z 01 Sep 2019")
    third = _title_index(tus_lines, "Observations at 00Z 02 Sep 2019")
    abq = "\n".join(tus_lines[second:third]).replace("72274 TUS Tucson", "72365 ABQ Albuquerque")
    abq = abq.replace("Station identifier: TUS", "Station identifier: ABQ").replace("Station number: 72274",
                                                                                    "Station number: 72365")
    return "\n".join([*tus_lines[:second], abq]) + "\n"


def test_a_page_of_two_stations_imports_both_and_names_both(tus_lines, tmp_path, capsys):
    path = tmp_path / "two.txt"
    path.write_text(_two_station_page(tus_lines))
    out = tmp_path / "2019-09"
    assert main(["soundings", "import", str(path), "--out", str(out)]) == 0
    assert [p.name for p in (out / "TUS").glob("*.csv")] == ["2019090100.csv"]
    assert [p.name for p in (out / "ABQ").glob("*.csv")] == ["2019090112.csv"]
    assert "two.txt: 2 ascent(s) of TUS, ABQ: 2 written" in capsys.readouterr().out


def test_a_page_of_another_station_than_the_given_one_is_an_error_naming_both(tus_lines, tmp_path, capsys):
    path = tmp_path / "two.txt"
    path.write_text(_two_station_page(tus_lines))
    out = tmp_path / "2019-09"
    assert main(["soundings", "import", str(path), "--out", str(out), "--station", "TUS"]) == 2
    err = capsys.readouterr().err
    assert ("two.txt (72365 ABQ Albuquerque Observations at 12Z 01 Sep 2019): the page holds an ascent of station "
            "72365 ABQ, not of the given --station TUS (72274)") in err
    assert not out.exists()  # nothing half-written: the TUS ascent before it neither
    with pytest.raises(SoundingError, match="not of the given --station ABQ"):
        sounding_import.plan_import([path], out, load_config().stations, [0, 12],
                                    station=load_config().station("ABQ"))


def test_the_services_no_data_page_is_an_error_naming_the_file_and_the_answer(tmp_path, capsys):
    path = tmp_path / "TUS_72274_2016-02.txt"  # what UWyo serves for a month it has no ascent of
    path.write_text("University of Wyoming - Radiosonde Data\n\nCan't get 72274 TUS Tucson Observations at 00Z 01 "
                    "Feb 2016.\n")
    out = tmp_path / "2016-02"
    assert main(["soundings", "import", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "TUS_72274_2016-02.txt: no sounding in this page: Can't get 72274 TUS Tucson Observations at 00Z" in err
    assert "the service's answer when it holds no ascent" in err and not out.exists()


def test_gzipped_pages_import_directly_and_a_cut_gzip_is_an_error_naming_it(tmp_path, capsys):
    page = REPO / "resources/real/tucson/TUS_72274_2017-04.txt.gz"
    out = tmp_path / "2017-04"
    assert main(["soundings", "import", str(page), "--out", str(out)]) == 0
    assert len(list((out / "TUS").glob("*.csv"))) == 50
    assert "TUS_72274_2017-04.txt.gz: 50 ascent(s) of TUS: 50 written" in capsys.readouterr().out
    data = page.read_bytes()
    for cut in (len(data) // 3, len(data) - 9):  # inside the stream; inside its 8-byte trailer
        part = tmp_path / f"part{cut}.gz"
        part.write_bytes(data[:cut])
        with pytest.raises(SoundingError, match=f"part{cut}.gz: a gzip file that cannot be read to its end"):
            uwyo.parse_file(part)
        assert main(["soundings", "import", str(part), "--out", str(tmp_path / "x" / "2017-04")]) == 2
        assert not (tmp_path / "x").exists()


def test_two_files_for_one_station_and_time_are_an_error_unless_replace(fixtures_dir, tus_lines, tmp_path, capsys):
    one = tmp_path / "in" / "a.txt"
    one.parent.mkdir()
    first = tus_lines[: next(i for i, ln in enumerate(tus_lines) if "Observations at 12Z 01 Sep" in ln)]
    one.write_text("\n".join(first) + "\n")
    two = tmp_path / "in" / "b.txt"
    two.write_text("\n".join(first).replace("  850.0   1511 ", "  850.0   1512 ") + "\n")  # another version
    out = tmp_path / "2019-09"
    with pytest.raises(SoundingError, match=r"TUS 2019-09-01 00Z is in both .*a\.txt and .*b\.txt: two ascents for "
                                            "one station and time; give --replace"):
        sounding_import.plan_import([one, two], out, [], [0, 12])
    assert main(["soundings", "import", str(one), str(two), "--out", str(out)]) == 2
    assert not out.exists()
    assert main(["soundings", "import", str(one), "--out", str(out)]) == 0
    target = out / "TUS" / "2019090100.csv"
    kept = target.read_text()
    # the same station-time with other values, on disk already: an error, the file untouched
    assert main(["soundings", "import", str(two), "--out", str(out)]) == 2
    assert target.read_text() == kept
    assert main(["soundings", "import", str(one), "--out", str(out)]) == 0  # the same ascent again: unchanged
    (out / "manifest.csv").write_text("station,wmo,time,status,rows,top_height_m,file\n")  # the month was read
    assert main(["soundings", "import", str(two), "--out", str(out), "--replace"]) == 0
    assert target.read_text() != kept and ",1512," in target.read_text()
    assert "manifest.csv was written before this import and does not list the new ascents" in capsys.readouterr().err


def test_ascents_outside_the_month_or_hours_are_reported_not_silently_dropped(fixtures_dir, tmp_path, capsys):
    month = fixtures_dir / "uwyo-text" / "TUS_72274_2019-09.txt"
    out = tmp_path / "2019-09"
    assert main(["soundings", "import", str(month), "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert err.count("not a sounding hour of the config (00Z, 12Z): not imported") == 3
    assert "TUS 2019-09-23 18Z is at 18:00Z" in err
    assert len(list((out / "TUS").glob("*.csv"))) == 57
    other = tmp_path / "2023-07"
    assert main(["soundings", "import", str(month), "--out", str(other)]) == 1
    captured = capsys.readouterr().err
    assert "ascent TUS 2019-09-01 00Z is outside the month 2023-07" in captured
    assert "no ascent of 1 path(s) fits" in captured and not other.exists()


def test_a_directory_imports_its_files_and_a_missing_path_is_named(fixtures_dir, tmp_path, capsys):
    folder = tmp_path / "held"
    folder.mkdir()
    shutil.copy(fixtures_dir / "uwyo-text" / "TUS_72274_2019-09.txt", folder)
    (folder / ".hidden").write_text("not a sounding")
    out = tmp_path / "2019-09"
    assert main(["soundings", "import", str(folder), "--out", str(out)]) == 0
    assert "imported 57 ascent(s)" in capsys.readouterr().out
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(SoundingError, match=r"empty: a directory without any file to import"):
        sounding_import.expand_paths([empty])
    proc = hab("soundings", "import", str(tmp_path / "nope.txt"), "--out", str(tmp_path / "x"))
    assert proc.returncode == 2 and "nope.txt: no such file or directory" in proc.stderr
    no_traceback(proc)


def test_a_level_whose_pressure_rises_with_height_costs_that_level(fixtures_dir, tmp_path):
    text = (fixtures_dir / "uwyo-csv" / "extracted" / "wyoming_sounding.csv").read_text()
    good = tmp_path / "good.csv"
    good.write_text(text)
    bad = text.replace(" 925.0,  671,", " 935.0,  671,", 1)  # a mistyped pressure: 935 hPa above 931.3 hPa
    path = tmp_path / "oun.csv"
    path.write_text(bad)
    oun = uwyo.resolve_station([], station_id="OUN", wmo=72357)
    df = uwyo.parse_file(path, station=oun)[0]
    ref = uwyo.parse_file(good, station=oun)[0]
    assert df.attrs["qc"].dropped["not_rising"] == 1 and 671.0 not in set(df["height_m"])
    assert df.equals(ref[ref["height_m"] != 671.0].reset_index(drop=True))
    # a canonical file read back stays strict: pressure that rises with height is refused
    soundings_csv = tmp_path / "cache.csv"
    from hab.sources import soundings

    soundings.write_canonical(ref, soundings_csv)
    lines = soundings_csv.read_text().splitlines()
    lines[3] = lines[3].replace(",925,", ",935,")
    soundings_csv.write_text("\n".join(lines) + "\n")
    with pytest.raises(SoundingError, match=r"cache\.csv: pressure_hpa rises with height at data rows 2-3"):
        soundings.read_canonical(soundings_csv)


# --------------------------------------------------------------------------- tables cut short


def test_a_table_cut_mid_row_is_an_error_naming_the_file_and_line(tmp_path):
    from hab.core.errors import DataError
    from hab.core.io import read_table_checked, write_table_atomic

    table = pd.DataFrame({"month": ["2023-07"] * 4, "policy": ["dqn", "greedy", "stay", "random"],
                          "twr50_mean": [0.51234, 0.4, 0.1, 0.05]})
    path = tmp_path / "policies.csv"
    write_table_atomic(table, path, list(table.columns), "policies table", time_columns=())
    text = path.read_text()
    assert read_table_checked(path, list(table.columns), "policies table", time_columns=()).equals(table)
    cut = tmp_path / "cut.csv"
    cut.write_text(text[: text.index("0.1") + 2])  # "...,stay,0." : 0.1 would be read as 0
    with pytest.raises(DataError, match=r"policies table .*cut\.csv: line 4 is cut short \(the file does not end with "
                                        r"a line end: '2023-07,stay,0\.'\)"):
        read_table_checked(cut, list(table.columns), "policies table", time_columns=())
    short = tmp_path / "short.csv"
    short.write_text(text.replace("greedy,0.4\n", "greedy\n"))  # a row that lost its last field
    with pytest.raises(DataError, match=r"short\.csv: line 3 has 2 field\(s\), the header 3"):
        read_table_checked(short, list(table.columns), "policies table", time_columns=())
    (tmp_path / "empty.csv").write_text("")
    with pytest.raises(DataError, match=r"empty\.csv: empty file"):
        read_table_checked(tmp_path / "empty.csv", list(table.columns), "policies table", time_columns=())


def test_a_canonical_sounding_and_held_csv_cut_mid_row_are_errors_naming_them(fixtures_dir, tmp_path, capsys):
    from hab.sources import soundings

    page = fixtures_dir / "uwyo-text/TUS_72274_2019-09.txt"
    out = tmp_path / "2019-09"
    assert main(["soundings", "import", str(page), "--out", str(out)]) == 0
    csv = out / "TUS" / "2019090100.csv"
    text = csv.read_text()
    csv.write_text(text[:-4])  # the last row's dewpoint cut short
    with pytest.raises(SoundingError, match=rf"canonical sounding {csv}: line {text.count(chr(10))} is cut short"):
        soundings.read_canonical(csv)
    from hab.core.errors import DataError
    from hab.winds.synthetic import read_ascent_columns

    with pytest.raises(DataError, match=rf"canonical sounding {csv}: its last line is cut short"):
        read_ascent_columns(csv)  # the synthetic cube's fast reader
    held = fixtures_dir / "uwyo-csv/extracted/wyoming_high_alt_sounding.csv"
    cut = tmp_path / "held.csv"
    cut.write_text(held.read_text()[:-3])  # the last wind speed "x.y" cut to "x"
    capsys.readouterr()
    assert main(["soundings", "import", str(cut), "--station", "BOI", "--out", str(tmp_path / "2010-12")]) == 2
    assert "held.csv: line 133 is cut short (the uwyo-csv file does not end with a line end" in capsys.readouterr().err
    assert not (tmp_path / "2010-12").exists()
    rw = tmp_path / "HILO-Nov-1-2023-00z-WYOMING.csv"
    rw.write_text((fixtures_dir / "radiowinds/HILO-Nov-1-2023-00z-WYOMING.csv").read_text()[:-20])
    with pytest.raises(SoundingError, match=r"HILO-Nov-1-2023-00z-WYOMING\.csv: line \d+ is cut short"):
        uwyo.parse_file(rw, station=uwyo.resolve_station([], station_id="ITO", wmo=91285))


# --------------------------------------------------------------------------- wind cubes


def small_cube() -> xr.Dataset:
    """A complete synthetic cube of the documented layout: 6 snapshots, 5 altitudes, 4 x 5 cells."""
    rng = np.random.default_rng(7)
    time = pd.date_range("2023-07-01", periods=6, freq="3h").to_numpy().astype("datetime64[ns]")
    alt = np.arange(15000.0, 16001.0, 250.0)
    lat, lon = np.arange(33.0, 34.0, 0.25), np.arange(-111.0, -109.9, 0.25)
    dims = ("time", "altitude", "latitude", "longitude")
    shape = (time.size, alt.size, lat.size, lon.size)
    return xr.Dataset(
        {"u": (dims, rng.normal(0, 8, shape).astype(np.float32), {"units": "m s-1"}),
         "v": (dims, rng.normal(0, 8, shape).astype(np.float32), {"units": "m s-1"})},
        coords={"time": time, "altitude": ("altitude", alt, {"units": "m"}),
                "latitude": ("latitude", lat, {"units": "degrees_north"}),
                "longitude": ("longitude", lon, {"units": "degrees_east"}), "real_time": ("time", time)},
        attrs={"source": "test", "stations_used": "{}", "filled_from_previous": "[]", "timewarp_hours": 3.0,
               "config_hash": "test"})


def test_a_cube_with_a_missing_chunk_is_refused_by_every_reader(tmp_path):
    store = tmp_path / "2023-07.zarr"
    write_cube(small_cube(), store)
    chunk = store / "u" / "c" / "4" / "0" / "0" / "0"
    assert chunk.is_file()
    chunk.unlink()  # an interrupted copy
    msg = r"2023-07\.zarr: variable 'u' lacks 1 of its 6 chunk\(s\), the first at chunk \(4, 0, 0, 0\) .*time index 4"
    with pytest.raises(CubeLayoutError, match=msg):
        open_cube(store, kind="synthetic")
    with pytest.raises(CubeLayoutError, match=msg):
        open_cube(store, load=False)
    with pytest.raises(CubeLayoutError, match=msg):
        SyntheticWinds.from_zarr(store)  # the simulator's reader: the same check
    proc = hab("forecast-score", str(store), "--lat", "33.5", "--lon", "-110.5")
    assert proc.returncode == 2 and "lacks 1 of its 6 chunk(s)" in proc.stderr
    no_traceback(proc)


@pytest.mark.parametrize("keep", [0, 5, 20, "half", "all_but_one"])
def test_a_cube_with_a_chunk_cut_short_is_refused_not_read_as_garbage(tmp_path, keep):
    store = tmp_path / "2023-07.zarr"
    write_cube(small_cube(), store)
    chunk = store / "v" / "c" / "2" / "0" / "0" / "0"
    data = chunk.read_bytes()
    size = {"half": len(data) // 2, "all_but_one": len(data) - 1}.get(keep, keep)
    chunk.write_bytes(data[:size])  # an interrupted copy: Blosc itself would decode it into wrong values
    said = f"its Blosc header declares {len(data)}" if size >= 16 else "shorter than a Blosc header"
    msg = (rf"2023-07\.zarr: variable 'v' chunk \(2, 0, 0, 0\) \(one chunk per time step: time index 2\) is {size} "
           rf"bytes, {said}")
    with pytest.raises(CubeLayoutError, match=msg):
        open_cube(store, kind="synthetic")
    with pytest.raises(CubeLayoutError, match=msg):
        SyntheticWinds.from_zarr(store)


def test_a_cube_whose_coordinate_chunk_is_cut_is_refused(tmp_path):
    store = tmp_path / "2023-07.zarr"
    write_cube(small_cube(), store)
    chunk = store / "time" / "c" / "0"
    chunk.write_bytes(chunk.read_bytes()[:-3])
    with pytest.raises(CubeLayoutError, match=r"2023-07\.zarr: not a readable Zarr store \(.*[Dd]ecompression"):
        open_cube(store)


def test_a_cube_with_nan_winds_written_by_other_tools_is_refused(tmp_path):
    ds = small_cube()
    ds["v"].values[2, 1, 0, 0] = np.nan
    store = tmp_path / "nan.zarr"
    ds.to_zarr(store, mode="w", consolidated=False)  # not through write_cube, which refuses NaN
    with pytest.raises(CubeLayoutError, match=r"nan\.zarr: variable 'v' has 1 non-finite value\(s\), the first at "
                                              "time index 2"):
        open_cube(store)
    assert read_store(store).sizes["time"] == 6  # the store itself is complete


# --------------------------------------------------------------------------- configuration


def test_cross_field_rules_of_the_config():
    with pytest.raises(ConfigError, match=r"config sim\.inner_radius_km: 50 km must be below sim\.radius_km \(50 km\)"):
        load_config(overrides={"sim": {"inner_radius_km": 50.0}})
    with pytest.raises(ConfigError, match=r"config eval\.policies: \[\] should be non-empty"):
        load_config(overrides={"eval": {"policies": []}})
    with pytest.raises(ConfigError, match=r"config train\.device: 'gpu0' does not match .*\(expected cpu, cuda, auto or "
                                          r"cuda:N\)"):
        load_config(overrides={"train": {"device": "gpu0"}})
    for ok in ("cpu", "cuda", "auto", "cuda:1"):
        assert load_config(overrides={"train": {"device": ok}}).train.device == ok


def test_a_yaml_error_names_the_file_line_and_column(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("train:\n  device: cpu\n   total_timesteps: 5\n")
    with pytest.raises(ConfigError, match=r"bad\.yaml is not valid YAML at line 3, column 19: mapping values are not "
                                          "allowed here"):
        load_config(bad)
    proc = hab("train", "2023-07", "--config", str(bad))
    assert proc.returncode == 2 and "bad.yaml is not valid YAML at line 3, column 19" in proc.stderr
    no_traceback(proc)


def test_a_bad_packaged_default_names_its_file_line_and_column_without_traceback(tmp_path):
    """config/config.yaml holds every default of the dataclasses: a bad one there stops every command
    with the file, line, column and key (here in a copy of the package, its config.yaml broken)."""
    shutil.copytree(REPO / "src" / "hab", tmp_path / "hab", ignore=shutil.ignore_patterns("__pycache__", "*.nb*"))
    packaged = tmp_path / "hab" / "data" / "config.yaml"
    text = packaged.read_text()
    packaged.write_text(text.replace("\n  steps: 1200\n", "\n  steps: 12OO\n"))
    line = packaged.read_text().splitlines().index("  steps: 12OO") + 1
    env = {**os.environ, "PYTHONWARNINGS": "ignore", "PYTHONPATH": str(tmp_path)}
    proc = subprocess.run([sys.executable, "-m", "hab.cli", "config", "check"], cwd=tmp_path, capture_output=True,
                          text=True, env=env, timeout=300)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.strip() == (f"hab: error: config file {packaged} at line {line}, column 10: sim.steps: "
                                   "expected an integer, got '12OO'")


def test_a_missing_or_directory_config_path_is_named_without_traceback(tmp_path):
    proc = hab("config", "check", str(tmp_path / "nope.yaml"))
    assert proc.returncode == 2 and proc.stderr.strip() == f"hab config: error: config file {tmp_path / 'nope.yaml'} does not exist"
    with pytest.raises(ConfigError, match="is a directory; give a YAML file"):
        load_config(tmp_path)


def test_an_overlay_alone_says_to_merge_it_over_the_base(capsys):
    assert main(["config", "check", "config/paper.yaml"]) == 2
    err = capsys.readouterr().err
    assert "config/paper.yaml looks like an overlay. Overlays merge over the base config/config.yaml" in err
    assert "--config config/config.yaml --config config/paper.yaml" in err
    assert main(["config", "check", "--overlay", "config/paper.yaml"]) == 0


def test_snakemake_reports_a_bad_config_key_by_name(tmp_path):
    overlay = tmp_path / "gpu.yaml"
    overlay.write_text("train:\n  device: gpu0\n")
    proc = subprocess.run([sys.executable, "-m", "snakemake", "-n", "-c1", "--configfile", str(overlay)], cwd=REPO,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 1
    assert "config train.device: 'gpu0' does not match" in proc.stdout + proc.stderr


# --------------------------------------------------------------------------- command-line values


def test_a_bad_month_says_the_format(capsys, tmp_path):
    with pytest.raises(SystemExit) as exc:
        main(["train", "23-07", "--results", str(tmp_path)])
    assert exc.value.code == 2
    assert "argument MONTH: '23-07' is not a month: expected YYYY-MM, e.g. 2023-07" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())


def test_train_options_are_checked_by_the_config_rules_before_anything_is_written(capsys, tmp_path):
    assert main(["train", "2023-07", "--steps", "0", "--results", str(tmp_path)]) == 2
    assert ("config train.total_timesteps: 0 is less than the minimum of 1 (the value given on the command line)"
            in capsys.readouterr().err)
    assert main(["train", "2023-07", "--device", "gpu0", "--results", str(tmp_path)]) == 2
    assert "config train.device: 'gpu0' does not match" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())  # no model, no curve, no folder
    assert main(["tune", "2023-07", "--trials", "0", "--results", str(tmp_path)]) == 2  # before: 0 meant the default
    assert "config tune.trials: 0 is less than the minimum of 1" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["simulate", "--frames", "0", "--out", str(tmp_path / "sim.gif"), "--results", str(tmp_path)])
    assert "argument --frames: 0 must be at least 1" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())


def test_longitude_352_is_wrapped_as_the_library_wraps_it_and_latitude_99_refused(fixtures_dir, capsys):
    path = str(fixtures_dir / "era5" / "euroc_2022_all_windows.nc")
    assert main(["forecast-score", path, "--lat", "39.5", "--lon", "352"]) == 0
    wrapped = capsys.readouterr().out
    assert main(["forecast-score", path, "--lat", "39.5", "--lon", "-8"]) == 0
    assert capsys.readouterr().out == wrapped and "column: 39.5000 N, -8.0000 E" in wrapped
    with pytest.raises(SystemExit):
        main(["forecast-score", path, "--lat", "99", "--lon", "-8"])
    assert "latitude 99 is outside [-90, 90] deg N" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["forecast-score", path, "--lat", "39.5", "--lon", "-8", "--hours", "-1"])
    assert "window of -1 hours: must be a finite number >= 0" in capsys.readouterr().err


# --------------------------------------------------------------------------- training folder


def test_a_held_training_folder_is_refused_naming_it_and_the_pid(tmp_path):
    from hab.agents.checkpoints import CheckpointStore, TrainingLocked

    first = CheckpointStore(tmp_path / "ck", "a")
    first.lock()
    try:
        with pytest.raises(TrainingLocked, match=rf"{tmp_path / 'ck'} is in use by another training run "
                                                 rf"\(pid {os.getpid()}, lock .*\.lock\); nothing was changed"):
            CheckpointStore(tmp_path / "ck", "b").lock()
    finally:
        first.unlock()
    second = CheckpointStore(tmp_path / "ck", "b")
    second.lock()  # released: the next run may take it
    second.unlock()


def test_a_gpu_device_this_machine_lacks_is_refused_before_training():
    import torch

    from hab.agents.learners import require_device

    require_device("cpu")
    require_device("auto")
    if torch.cuda.is_available():
        n = torch.cuda.device_count()
        with pytest.raises(ConfigError, match=rf"'cuda:{n}' but this machine has {n} GPU"):
            require_device(f"cuda:{n}")
    else:
        with pytest.raises(ConfigError, match=r"train\.device: 'cuda' but torch sees no CUDA GPU on this machine"):
            require_device("cuda")
