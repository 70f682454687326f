"""The canonical sounding CSV: round trip, validation on read, atomic writes, manifest, import CLI."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from hab.cli import main
from hab.core.config import Station
from hab.sources import soundings, uwyo
from hab.sources.soundings import SoundingError

OUN = Station(id="OUN", wmo=72357, name="Norman, OK", lat=35.18, lon=-97.44)


@pytest.fixture
def ascent(fixtures_dir) -> pd.DataFrame:
    text = (fixtures_dir / "uwyo-csv/extracted/wyoming_sounding_heights.csv").read_text()
    return uwyo.parse_csv_text(text, OUN, pd.Timestamp("2023-05-22 12:00"))


def test_write_then_read_gives_back_the_same_ascent(ascent, tmp_path):
    path = soundings.ascent_path(tmp_path, "OUN", ascent["time"].iloc[0])
    assert path == tmp_path / "OUN" / "2023052212.csv"
    soundings.write_canonical(ascent, path)
    back = soundings.read_canonical(path)
    assert list(back.columns) == soundings.COLUMNS
    assert back["time"].dtype == np.dtype("datetime64[ns]") or str(back["time"].dtype).startswith("datetime64")
    pd.testing.assert_series_equal(back["launch_time"], ascent["launch_time"], check_dtype=False)
    for col in ("pressure_hpa", "height_m", "speed_ms", "direction_deg", "temperature_c"):
        np.testing.assert_allclose(back[col], ascent[col], rtol=1e-6)
    np.testing.assert_allclose(back["u_ms"], ascent["u_ms"], atol=1e-5)  # 7 significant digits
    assert back["wmo"].iloc[0] == 72357 and back["station"].iloc[0] == "OUN"
    first = path.read_text().splitlines()[1]
    assert first.startswith("2023-05-22T12:00:00,2023-05-22T11:04:00,OUN,72357,35.18,-97.44,977,345,")


def test_missing_values_are_empty_fields(ascent, tmp_path):
    path = tmp_path / "a.csv"
    soundings.write_canonical(ascent, path)
    last = path.read_text().splitlines()[-1].split(",")
    assert last[soundings.COLUMNS.index("direction_deg")] == ""  # the top level has no wind
    assert np.isnan(soundings.read_canonical(path)["u_ms"].iloc[-1])


def _corrupt(path, column, row, value):
    df = pd.read_csv(path, dtype=str, keep_default_na=False)
    df.loc[row, column] = value
    df.to_csv(path, index=False)


def test_reading_a_cache_file_with_speeds_in_knots_is_an_error(ascent, tmp_path):
    """A 1.94 mix-up in the cache: speed_ms in knots but u, v in m/s."""
    path = tmp_path / "a.csv"
    soundings.write_canonical(ascent, path)
    _corrupt(path, "speed_ms", 10, f"{ascent['speed_ms'].iloc[10] / soundings.KNOT_MS:.1f}")
    with pytest.raises(SoundingError, match="a.csv: u_ms/v_ms in data row 11 disagree"):
        soundings.read_canonical(path)


@pytest.mark.parametrize(
    "column, value, message",
    [("height_m", "abc", "non-numeric height_m 'abc' in data row 4"),
     ("height_m", "100", "decreasing height_m at data rows 3-4"),
     ("time", "yesterday", "bad or missing time"),
     ("pressure_hpa", "", "pressure_hpa missing in data row 4")],
)
def test_reading_a_bad_cache_file_is_an_error_naming_the_file(ascent, tmp_path, column, value, message):
    path = tmp_path / "a.csv"
    soundings.write_canonical(ascent, path)
    _corrupt(path, column, 3, value)
    with pytest.raises(SoundingError, match=f"a.csv: {message}"):
        soundings.read_canonical(path)


def test_empty_and_header_only_files_are_errors(tmp_path):
    (tmp_path / "empty.csv").write_text("")
    with pytest.raises(SoundingError, match="empty.csv: empty file"):
        soundings.read_canonical(tmp_path / "empty.csv")
    (tmp_path / "header.csv").write_text(",".join(soundings.COLUMNS) + "\n")
    with pytest.raises(SoundingError, match="header.csv: no data rows"):
        soundings.read_canonical(tmp_path / "header.csv")


def test_an_invalid_frame_is_never_written(ascent, tmp_path):
    bad = ascent.copy()
    bad.loc[5, "height_m"] = bad.loc[4, "height_m"]
    with pytest.raises(SoundingError, match="duplicated height_m"):
        soundings.write_canonical(bad, tmp_path / "x.csv")
    assert list(tmp_path.iterdir()) == []


def test_a_write_that_fails_midway_leaves_no_partial_file(ascent, tmp_path, monkeypatch):
    path = tmp_path / "OUN" / "2023052212.csv"
    soundings.write_canonical(ascent, path)
    before = path.read_bytes()

    real_write = Path.write_text

    def broken(self, text, *args, **kw):
        real_write(self, text[: len(text) // 2])
        raise OSError("disk full")

    monkeypatch.setattr(Path, "write_text", broken)
    with pytest.raises(OSError, match="disk full"):
        soundings.write_canonical(ascent, path)
    assert path.read_bytes() == before  # the old complete file is untouched
    assert [p.name for p in path.parent.iterdir()] == ["2023052212.csv"]  # no temporary left
    with pytest.raises(OSError):
        soundings.write_canonical(ascent, tmp_path / "new.csv")
    assert not (tmp_path / "new.csv").exists()


def test_missing_file_and_manifest_round_trip(tmp_path):
    t = pd.Timestamp("2023-07-01 12:00")
    miss = soundings.missing_path(tmp_path, "TUS", t)
    soundings.write_missing(miss, "UWyo has no data\n(HTTP 404)")
    assert miss.read_text() == "UWyo has no data (HTTP 404)\n"
    manifest = pd.DataFrame([
        {"station": "TUS", "wmo": 72274, "time": t, "status": "missing", "rows": 0,
         "top_height_m": np.nan, "file": "TUS/2023070112.missing"},
        {"station": "TUS", "wmo": 72274, "time": t + pd.Timedelta("12h"), "status": "ok", "rows": 120,
         "top_height_m": 31000.0, "file": "TUS/2023070200.csv"},
    ])
    soundings.write_manifest(manifest, tmp_path / "manifest.csv")
    back = soundings.read_manifest(tmp_path / "manifest.csv")
    assert list(back.columns) == soundings.MANIFEST_COLUMNS
    assert back["time"].iloc[1] == pd.Timestamp("2023-07-02 00:00") and back["wmo"].iloc[0] == 72274
    assert list(back["status"]) == ["missing", "ok"]


# --------------------------------------------------------------------------- hab soundings import


def test_import_writes_canonical_csvs_for_all_three_formats(fixtures_dir, tmp_path, capsys):
    out = tmp_path / "raw"
    legacy = fixtures_dir / "uwyo-legacy-html/extracted/wyoming_sounding_heights.html"
    month = fixtures_dir / "uwyo-text/TUS_72274_2019-09.txt"
    assert main(["soundings", "import", str(legacy), str(month), "--out", str(out)]) == 0
    # 60 ascents, of which 3 special ones (23 Sep 18Z, 24 Sep 06Z and 18Z) are off the config's 00Z/12Z
    assert len(list((out / "TUS").glob("*.csv"))) == 57
    err = capsys.readouterr().err
    assert err.count("not a sounding hour of the config (00Z, 12Z): not imported") == 3
    assert "ascent TUS 2019-09-24 06Z is at 06:00Z" in err
    oun = soundings.read_canonical(out / "OUN" / "2023052212.csv")
    assert oun["pressure_hpa"].iloc[-1] == 5.8
    csv = fixtures_dir / "uwyo-csv/extracted/wyoming_high_alt_sounding.csv"
    assert main(["soundings", "import", str(csv), "--out", str(out), "--station", "BOI"]) == 0
    boi = soundings.read_canonical(out / "BOI" / "2010120912.csv")
    assert boi["wmo"].iloc[0] == 72681 and boi["launch_time"].iloc[0] == pd.Timestamp("2010-12-09 11:06")
    rw = fixtures_dir / "radiowinds/HILO-Nov-1-2023-00z-WYOMING.csv"
    assert main(["soundings", "import", str(rw), "--out", str(out), "--station", "ITO"]) == 0
    ito = soundings.read_canonical(out / "ITO" / "2023110100.csv")
    assert ito["speed_ms"].iloc[0] == pytest.approx(11 * soundings.KNOT_MS, abs=1e-4)
    assert "imported 1 ascent(s)" in capsys.readouterr().out


def test_import_of_a_bad_file_writes_nothing_and_names_the_file(fixtures_dir, tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text((fixtures_dir / "uwyo-csv/extracted/wyoming_sounding.csv").read_text().splitlines()[0] + "\n")
    good = fixtures_dir / "uwyo-legacy-html/extracted/wyoming_sounding.html"
    out = tmp_path / "raw"
    assert main(["soundings", "import", str(good), str(bad), "--out", str(out), "--station", "OUN"]) == 2
    err = capsys.readouterr().err
    assert "bad.csv: header only" in err
    assert not out.exists()
