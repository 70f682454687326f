"""The canonical sounding CSV: round trip, validation on read, atomic writes, manifest, import CLI."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from hab.cli import main
from hab.core.config import Station
from hab.sources import qc, soundings, uwyo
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


# --------------------------------------------------------------------------- the canonical frame by hand


def _frame(speed_unit="m/s", **cols):
    """`canonical_frame` of hand-made levels (five rising levels with a wind from the east, unless given)."""
    levels = {"pressure_hpa": [900.0, 700.0, 500.0, 300.0, 100.0], "height_m": [1000.0, 3000.0, 5600.0, 9200.0, 16000.0],
              "temperature_c": [10.0, 0.0, -20.0, -45.0, -70.0], "dewpoint_c": [5.0, -5.0, -30.0, -60.0, -85.0],
              "direction_deg": [90.0] * 5, "speed": [10.0] * 5}
    levels.update(cols)
    return soundings.canonical_frame(levels, station="TUS", wmo=72274, latitude=32.23, longitude=-110.96,
                                     time=pd.Timestamp("2023-07-01 12:00"), launch_time=pd.Timestamp("2023-07-01 11:02"),
                                     speed_unit=speed_unit, source="hand.csv")


def test_wind_components_are_the_meteorological_convention():
    # from the north blows toward the south; from the east toward the west; from 225 toward the north-east
    u, v = soundings.wind_components(np.array([10.0, 10.0, 10.0, 0.0]), np.array([0.0, 90.0, 225.0, 30.0]))
    np.testing.assert_allclose(u, [0.0, -10.0, 10.0 / np.sqrt(2), 0.0], atol=1e-12)
    np.testing.assert_allclose(v, [-10.0, 0.0, 10.0 / np.sqrt(2), 0.0], atol=1e-12)


def test_canonical_frame_of_hand_made_levels():
    df = _frame()
    assert list(df.columns) == soundings.COLUMNS and len(df) == 5
    assert df["time"].iloc[0] == pd.Timestamp("2023-07-01 12:00") and df["launch_time"].iloc[4] == pd.Timestamp(
        "2023-07-01 11:02")
    assert df["station"].tolist() == ["TUS"] * 5 and df["wmo"].tolist() == [72274] * 5
    assert df["latitude"].tolist() == [32.23] * 5 and df["longitude"].tolist() == [-110.96] * 5
    np.testing.assert_allclose(df["u_ms"], -10.0) and np.testing.assert_allclose(df["v_ms"], 0.0, atol=1e-12)
    assert df["dewpoint_c"].tolist() == [5.0, -5.0, -30.0, -60.0, -85.0]
    assert df.attrs["qc"].levels_in == 5 and df.attrs["qc"].levels_kept == 5
    none = soundings.canonical_frame({"pressure_hpa": [900.0, 800.0], "height_m": [1000.0, 2000.0],
                                      "direction_deg": [90.0, 90.0], "speed": [1.0, 1.0]}, station="X", wmo=None,
                                     latitude=0.0, longitude=0.0, time=pd.Timestamp("2023-07-01"), launch_time=None,
                                     speed_unit="m/s", source="x")
    assert none["launch_time"].isna().all() and none["wmo"].isna().all() and none["temperature_c"].isna().all()


def test_knots_are_converted_and_fractional_knots_refused():
    df = _frame("knot", speed=[10.0, 20.0, 30.0, 40.0, 50.0])
    np.testing.assert_allclose(df["speed_ms"], np.array([10.0, 20.0, 30.0, 40.0, 50.0]) * 1852.0 / 3600.0, rtol=1e-6)
    np.testing.assert_allclose(df["u_ms"], -df["speed_ms"])
    # two of five speeds with fractions is no mislabelling; three of five is
    assert len(_frame("knot", speed=[10.5, 20.5, 30.0, 40.0, 50.0])) == 5
    with pytest.raises(SoundingError, match=r"hand.csv: wind speeds labelled knots have decimal fractions \(e.g. 10.5\)"):
        _frame("knot", speed=[10.5, 20.5, 30.5, 40.0, 50.0])
    assert len(_frame("knot", speed=[10.5, 20.5, 30.0, 40.0, np.nan])) == 5  # half of the given: not more than half
    with pytest.raises(SoundingError, match="unknown wind speed unit 'kmh'"):
        _frame("kmh")


def test_a_scaled_profile_is_a_wrong_unit_and_wild_levels_among_calm_ones_are_spikes():
    n = 40
    levels = {"pressure_hpa": np.linspace(1000.0, 10.0, n), "height_m": np.linspace(100.0, 30000.0, n),
              "direction_deg": np.full(n, 90.0), "speed": np.full(n, 10.0), "temperature_c": np.full(n, -20.0),
              "dewpoint_c": np.full(n, -30.0)}
    speed = levels["speed"].copy()
    speed[[3, 7, 9, 10, 11, 20]] = 500.0  # 6 of 40 (15 %) wild among 10 m/s neighbours: glitches, not a unit
    df = _frame(**{**levels, "speed": speed})
    report = df.attrs["qc"]
    assert df["speed_ms"].isna().sum() == 6 and (report.winds_blanked, report.wind_spikes) == (6, 6)
    assert df["speed_ms"].notna().sum() == 34 and len(df) == n
    jet = 60.0 + 60.0 * np.exp(-(((levels["height_m"] - 12000.0) / 3000.0) ** 2))  # 60-120 m/s: in bounds
    assert len(_frame(**{**levels, "speed": jet})) == n
    fast = jet.copy()
    fast[[18, 19]] = 125.0  # 2 of 40 (5 %, not more) beyond the bound among fast neighbours: blanked
    df = _frame(**{**levels, "speed": fast})
    assert df["speed_ms"].isna().sum() == 2 and df.attrs["qc"].wind_spikes == 0
    with pytest.raises(soundings.RejectedAscent, match=r"hand.csv: \d+ of 40 wind levels .* wrong unit") as err:
        _frame(**{**levels, "speed": jet * 1.94})  # the whole profile scaled: rejected, an ascent, not an error
    assert err.value.reason == "wrong_unit" and err.value.station == "TUS" and err.value.qc.unit_suspects > 2
    assert not isinstance(err.value, SoundingError)
    one = levels["speed"][:5].copy()
    one[0] = 500.0  # one of five is a glitch, blanked
    assert _frame(speed=one)["speed_ms"].isna().tolist() == [True, False, False, False, False]
    with pytest.raises(soundings.RejectedAscent, match="no level with a wind") as err:
        _frame(speed=[np.nan] * 5)
    assert err.value.reason == "no_wind" and err.value.station == "TUS"
    with pytest.raises(soundings.RejectedAscent, match=r"hand.csv: no usable level \(of 5\)") as err:
        _frame(height_m=[np.nan] * 5)
    assert err.value.reason == "no_levels"


def test_a_manifest_cut_short_is_an_error_naming_it(tmp_path):
    manifest = pd.DataFrame({"station": ["TUS", "TUS"], "wmo": [72274, 72274],
                             "time": pd.to_datetime(["2023-07-01 00:00", "2023-07-01 12:00"]),
                             "status": ["ok", "missing"], "rows": [10, 0], "top_height_m": [26000.0, np.nan],
                             "file": ["TUS/2023070100.csv", "TUS/2023070112.missing"]})
    path = tmp_path / "manifest.csv"
    soundings.write_manifest(manifest, path)
    assert len(soundings.read_manifest(path)) == 2
    path.write_text(path.read_text()[:-5])
    with pytest.raises(SoundingError, match=rf"manifest {path}: its last line is cut short.*rebuild the month"):
        soundings.read_manifest(path)


def test_a_numeric_zero_is_a_value_not_missing():
    calm = [0, 0.0, 5, 10.0, 0]  # ints and floats, as a fetcher may hand them over in a list
    df = _frame(speed=calm, direction_deg=[0, 90, 0.0, 180, 360], temperature_c=[0, 0.0, -1, -2, 0])
    assert df["speed_ms"].tolist() == [0.0, 0.0, 5.0, 10.0, 0.0] and df["speed_ms"].notna().all()
    assert df["direction_deg"].tolist() == [0.0, 90.0, 0.0, 180.0, 360.0] and df["temperature_c"].iloc[0] == 0.0
    assert np.isnan(_frame(speed=["0", "", None, "5", "0"])["speed_ms"].to_numpy()[[1, 2]]).all()


def test_numeric_fields_may_be_strings_blanks_or_none():
    df = _frame(temperature_c=["10", "", None, " -45.5 ", "-70"], speed=["10", "10", "10", "10", "10"])
    np.testing.assert_array_equal(df["temperature_c"].to_numpy(), [10.0, np.nan, np.nan, -45.5, -70.0])
    with pytest.raises(SoundingError, match="hand.csv: non-numeric temperature_c 'warm' in data row 3"):
        _frame(temperature_c=["10", "0", "warm", "-45", "-70"])
    # a column of objects (a parser's mixed cells): a number 0 is 0 deg C, a blank or None missing
    mixed = pd.Series([0, "5", None, "", -45.0], dtype=object)
    np.testing.assert_array_equal(_frame(temperature_c=mixed)["temperature_c"].to_numpy(), [0.0, 5.0, np.nan, np.nan, -45.0])
    levels = pd.DataFrame({"pressure_hpa": [900, 800], "height_m": [1000, 2000], "direction_deg": [90, 90],
                           "speed": [5, 5]})  # integer columns, no temperature column at all
    df = soundings.canonical_frame(levels, station="X", wmo=None, latitude=0.0, longitude=0.0,
                                   time=pd.Timestamp("2023-07-01"), launch_time=None, speed_unit="m/s", source="x")
    assert df["pressure_hpa"].tolist() == [900.0, 800.0] and df["dewpoint_c"].isna().all()


def _valid(**cols) -> pd.DataFrame:
    df = _frame()
    for k, v in cols.items():
        df[k] = v
    return df


@pytest.mark.parametrize(("cols", "message"), [
    ({"pressure_hpa": [900.0, 700.0, 500.0, 300.0, 0.0]}, r"pressure_hpa outside \(0, 1100\] hPa: 0"),
    ({"pressure_hpa": [1100.1, 700.0, 500.0, 300.0, 0.0]}, r"pressure_hpa outside \(0, 1100\] hPa: 1100.1"),
    ({"height_m": [1000.0, 3000.0, 3000.0, 9200.0, 16000.0]}, r"duplicated height_m at data rows 2-3 \(3000 m then 3000 m\)"),
    ({"height_m": [1000.0, 3000.0, 5600.0, 9200.0, 9100.0]}, r"decreasing height_m at data rows 4-5 \(9200 m then 9100 m\)"),
    ({"pressure_hpa": [900.0, 700.0, 710.0, 300.0, 100.0]},
     r"pressure_hpa rises with height at data rows 2-3 \(700 hPa at 3000 m, then 710 hPa at 5600 m\)"),
    ({"speed_ms": [10.0, 10.0, -0.5, 10.0, 10.0]}, "negative speed_ms -0.5"),
    ({"speed_ms": [10.0, 10.0, 10.0, 120.5, 10.0]}, r"speed_ms 120.5 m/s at 9200 m is faster than any upper-air wind"),
    ({"direction_deg": [90.0, 90.0, 360.5, 90.0, 90.0]}, r"direction_deg outside \[0, 360\]: 360.5"),
    ({"direction_deg": [90.0, -0.5, 90.0, 90.0, 90.0]}, r"direction_deg outside \[0, 360\]: -0.5"),
    ({"direction_deg": [0.0, 90.0, 400.0, 90.0, -3.0]}, r"direction_deg outside \[0, 360\]: 400$"),
    ({"u_ms": [-10.0, -10.0, -10.0, -10.0, -10.06]}, "u_ms/v_ms in data row 5 disagree"),
    ({"v_ms": [0.0, 0.06, 0.0, 0.0, 0.0]}, "u_ms/v_ms in data row 2 disagree"),
])
def test_validate_names_the_first_offending_row(cols, message):
    with pytest.raises(SoundingError, match=f"^where: {message}"):
        soundings.validate(_valid(**cols), "where")


def test_validate_accepts_the_bounds():
    soundings.validate(_valid(pressure_hpa=[1100.0, 700.0, 700.0, 300.0, 0.1]), "x")  # equal pressures: kept
    df = _valid(direction_deg=[0.0, 360.0, 90.0, 90.0, 90.0], speed_ms=[0.0, 120.0, 10.0, 10.0, 10.0])
    df["u_ms"], df["v_ms"] = soundings.wind_components(df["speed_ms"].to_numpy(), df["direction_deg"].to_numpy())
    df.loc[2, "u_ms"] += 0.04  # within the 0.05 m/s of rounding
    soundings.validate(df, "x")
    with pytest.raises(SoundingError, match=r"x: missing column\(s\) \['dewpoint_c'\]"):
        soundings.validate(df.drop(columns="dewpoint_c"), "x")
    with pytest.raises(SoundingError, match="x: height_m missing in data row 2"):
        soundings.validate(_valid(height_m=[1000.0, np.nan, 5600.0, 9200.0, 16000.0]), "x")


def test_csv_fields_and_a_file_read_back(tmp_path):
    df = _frame(temperature_c=[10.123456789, 0.0, np.nan, -45.0, -70.0])
    text = soundings.format_csv(df, ["time", "launch_time", "station", "wmo", "temperature_c", "height_m"])
    lines = text.split("\n")
    assert lines[0] == "time,launch_time,station,wmo,temperature_c,height_m" and lines[-1] == ""
    assert lines[1] == "2023-07-01T12:00:00,2023-07-01T11:02:00,TUS,72274,10.12346,1000"
    assert lines[3] == "2023-07-01T12:00:00,2023-07-01T11:02:00,TUS,72274,,5600"
    mixed = pd.DataFrame({"s": ["a", "b", None], "t": pd.to_datetime([pd.Timestamp("2023-07-01"), None, pd.Timestamp("2023-07-02 06:00")])})
    assert soundings.format_csv(mixed, ["s", "t"]) == "s,t\na,2023-07-01T00:00:00\nb,\n,2023-07-02T06:00:00\n"
    path = tmp_path / "TUS" / "2023070112.csv"
    assert soundings.ascent_path(tmp_path, "TUS", pd.Timestamp("2023-07-01 12:00")) == path
    soundings.write_canonical(df, path)
    back = soundings.read_canonical(path)
    assert back["temperature_c"].iloc[0] == pytest.approx(10.12346, abs=1e-9) and np.isnan(back["temperature_c"].iloc[2])
    assert back["wmo"].iloc[0] == 72274 and back["station"].iloc[0] == "TUS"
    bad = path.read_text().replace("TUS,72274,32.23", "TUS,72274,north", 1)
    path.write_text(bad)
    with pytest.raises(SoundingError, match=r"2023070112.csv: non-numeric latitude 'north' in data row 1"):
        soundings.read_canonical(path)
    path.write_text("time,station\n2023-07-01T12:00:00,TUS\n")
    with pytest.raises(SoundingError, match=r"missing column\(s\) \['launch_time', 'wmo'"):
        soundings.read_canonical(path)


def test_markers_beside_an_ascent(tmp_path):
    t = pd.Timestamp("2023-07-01 00:00")
    assert soundings.ascent_stem(t) == "2023070100"
    assert soundings.rejected_path(tmp_path, "TUS", t) == tmp_path / "TUS" / "2023070100.rejected"
    assert soundings.missing_path(tmp_path, "TUS", t) == tmp_path / "TUS" / "2023070100.missing"
    assert soundings.qc_path(tmp_path / "TUS" / "2023070100.csv") == tmp_path / "TUS" / "2023070100.qc.json"
    report = qc.LevelQc(levels_in=9, winds_blanked=1)
    report.dropped["descent"] = 2
    rej = soundings.rejected_path(tmp_path, "TUS", t)
    soundings.write_rejected(rej, "no_wind", "no  level\nwith a wind", report)
    assert soundings.read_rejected(rej) == ("no_wind", "no level with a wind", report.as_row())
    soundings.write_rejected(rej, "invalid", "bad", None)
    assert soundings.read_rejected(rej) == ("invalid", "bad", None)
    rej.write_text("{}")
    with pytest.raises(SoundingError, match="not a rejected-ascent marker"):
        soundings.read_rejected(rej)
    q = soundings.qc_path(tmp_path / "TUS" / "2023070100.csv")
    assert soundings.read_qc(q) is None
    soundings.write_qc(q, report)
    assert soundings.read_qc(q) == report.as_row() and soundings.read_qc(q)["levels_kept"] == 7
    for text in ("[1, 2]", "{", '{"levels_in": "many"}'):  # not a mapping; not JSON; not a count
        q.write_text(text)
        with pytest.raises(SoundingError, match="not a level-count file"):
            soundings.read_qc(q)
    assert soundings.relpath(tmp_path / "TUS" / "a.csv", tmp_path) == "TUS/a.csv"


def test_a_manifest_with_a_bad_status_or_without_a_column_is_refused(tmp_path):
    path = tmp_path / "manifest.csv"
    path.write_text("station,wmo,time,status,rows,top_height_m,file\nTUS,,2023-07-01T00:00:00,lost,0,,x\n")
    with pytest.raises(SoundingError, match="bad status 'lost'"):
        soundings.read_manifest(path)
    path.write_text("station,wmo,time,status,rows,file\nTUS,,2023-07-01T00:00:00,ok,3,x\n")
    with pytest.raises(SoundingError, match=r"missing column\(s\) \['top_height_m'\]"):
        soundings.read_manifest(path)
    old = pd.DataFrame([{"station": "TUS", "wmo": 1, "time": "2023-07-01", "status": "ok", "rows": 12,
                         "top_height_m": 1.0, "file": "x", "reason": None}])
    full = soundings.with_qc_columns(old)
    assert (full["levels_in"].iloc[0], full["levels_kept"].iloc[0], full["winds_blanked"].iloc[0]) == (12, 12, 0)
    assert full["reason"].iloc[0] == "" and full["dropped_sentinel"].iloc[0] == 0
    assert old["reason"].iloc[0] is None  # the manifest given is not changed
