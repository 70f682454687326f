"""IGRA2 soundings: the recorded period-of-record zip replayed through siphon's URL and session, kept in the store."""

from __future__ import annotations

import dataclasses
import io
import zipfile

import numpy as np
import pandas as pd
import pytest
import vcr
import yaml

from hab.core.config import Station
from hab.core.errors import ConfigError
from hab.sources import igra2, raw, soundings
from hab.sources.soundings import NoSounding, SoundingError
from hab.sources.stations import UNKNOWN_WMO

BRW = Station(id="BRW", wmo=70026, name="Utqiagvik, AK", lat=71.29, lon=-156.78, elevation_m=12)
T0 = pd.Timestamp("2010-06-01 00:00")


@pytest.fixture
def replay(fixtures_dir):
    """vcrpy replaying the recorded IGRA2 archive; an unrecorded request is an error (no network)."""
    return vcr.VCR(cassette_library_dir=str(fixtures_dir / "igra2"), record_mode="none")


@pytest.fixture
def fast(cfg):
    return cfg.soundings.with_("request_delay_s", 0.0, "retries", 1, "backoff_s", 0.0, "service", "igra2")


def _lines(fixtures_dir) -> list[str]:
    data = yaml.safe_load((fixtures_dir / "igra2/igra2_sounding.yaml").read_text())
    body = data["interactions"][0]["response"]["body"]["string"]
    with zipfile.ZipFile(io.BytesIO(body)) as zf:
        return zf.read(zf.namelist()[0]).decode().splitlines(keepends=True)


def test_igra2_ids_from_wmo_numbers_or_the_config():
    assert igra2.igra2_id(BRW) == "USM00070026"
    tus = Station(id="TUS", wmo=72274, name="Tucson", lat=32.2, lon=-111.0)
    assert igra2.igra2_id(tus) == "USM00072274"
    assert igra2.igra2_id(tus, {"TUS": "USW00023160"}) == "USW00023160"
    with pytest.raises(ConfigError, match="station X: no WMO number .*soundings.igra2_ids"):
        igra2.igra2_id(Station(id="X", wmo=UNKNOWN_WMO, name="x", lat=0, lon=0))
    assert igra2.por_url("USM00070026") == "https://www1.ncdc.noaa.gov/pub/data/igra/data/data-por/USM00070026-data.txt.zip"


def test_units_agree_with_siphon_on_the_recorded_ascent(replay, fixtures_dir):
    """Raw IGRA2 speed is tenths of m/s ("51" = 5.1 m/s), pressure Pa, temperature tenths of deg C."""
    from siphon.simplewebservice.igra2 import IGRAUpperAir

    with replay.use_cassette("igra2_sounding.yaml"):
        theirs, header = IGRAUpperAir.request_data(T0.to_pydatetime(), "USM00070026")
    assert theirs.units["speed"] == "meter / second" and header["number_levels"].iloc[0] == 158
    ascents = igra2.month_ascents(iter(_lines(fixtures_dir)), "2010-06", "fixture")
    first_line = ascents[T0].lines[0]
    assert first_line[46:51].strip() == "51" and first_line[9:15].strip() == "100980"
    ours = igra2.ascent_frame(ascents[T0], BRW, "fixture")
    assert ours["speed_ms"].iloc[0] == 5.1 and ours["pressure_hpa"].iloc[0] == 1009.8
    assert ours["launch_time"].iloc[0] == pd.Timestamp("2010-05-31 23:03")  # RELTIME 2303 for 00Z
    assert ours["latitude"].iloc[0] == 71.2889 and ours["longitude"].iloc[0] == -156.7833
    # every level with a pressure and a height agrees with siphon's table, value for value
    them = theirs.dropna(subset=["pressure"]).set_index("pressure")
    mine = ours.set_index("pressure_hpa")
    common = mine.index.intersection(them.index)
    assert len(common) >= 55
    np.testing.assert_allclose(mine.loc[common, "height_m"], them.loc[common, "height"])
    np.testing.assert_allclose(mine.loc[common, "speed_ms"], them.loc[common, "speed"])
    np.testing.assert_allclose(mine.loc[common, "temperature_c"], them.loc[common, "temperature"])
    # the wind levels given by height only (type 3, listed after the pressure levels) are sorted in
    assert (np.diff(ours["height_m"]) > 0).all() and len(ours) > len(common)
    assert ours["height_m"].iloc[-1] == 31966.0 and ours["speed_ms"].max() == pytest.approx(40.6)


def test_a_month_is_one_download_kept_in_the_store(cfg, replay, fast, tmp_path):
    one = cfg.with_("source", "real", "stations", (BRW,), "months", ("2010-06",), "soundings", fast,
                    "soundings.igra2_ids", {})
    out = tmp_path / "2010-06"
    store_root = tmp_path / "store"
    times = [T0, pd.Timestamp("2010-06-01 12:00"), pd.Timestamp("2010-06-03 00:00")]
    with replay.use_cassette("igra2_sounding.yaml"):
        fetch = raw.fetcher_for(one, store_root=store_root)
        manifest = raw.build_soundings_month(one, "2010-06", out, fetch, progress=False, times=times)
    assert fetch.getter.requests_sent == 1
    assert list(manifest["status"]) == ["ok", "ok", "missing"]
    # each kept ascent's manifest row count is its canonical file's, read back apart from the builder
    assert list(manifest["rows"][:2]) == [len(soundings.read_canonical(out / f"BRW/{t:%Y%m%d%H}.csv")) for t in times[:2]]
    assert len(manifest) == len(times)
    assert "has no ascent at 2010-06-03 00Z" in (out / "BRW/2010060300.missing").read_text()
    assert (out / "provenance.txt").read_text() == "real: NOAA IGRA2 period-of-record archive\n"
    entry = store_root / "igra2/USM00070026-data.txt.zip"
    assert zipfile.is_zipfile(entry) and "data-por/USM00070026" in entry.with_name(entry.name + ".request.json").read_text()
    # a rerun of the month after its files are gone reads the stored zip: no request at all
    (out / "BRW/2010060100.csv").unlink()
    with vcr.use_cassette(str(tmp_path / "none.yaml"), record_mode="none"):
        again = raw.fetcher_for(one, store_root=store_root)
        raw.build_soundings_month(one, "2010-06", out, again, progress=False, times=times)
    assert again.getter.requests_sent == 0 and (out / "BRW/2010060100.csv").is_file()
    with pytest.raises(NoSounding, match="0 in 2011-01 in .*USM00070026-data.txt.zip, stored .*move it away"):
        again(BRW, pd.Timestamp("2011-01-01 00:00"))


def test_a_truncated_ascent_is_rejected_naming_it_and_the_month_completes(cfg, replay, fast, tmp_path):
    """The recorded zip is cut after the header of 2010-06-02 00Z (147 levels declared, none there)."""
    one = cfg.with_("source", "real", "stations", (BRW,), "soundings", fast)
    with replay.use_cassette("igra2_sounding.yaml"):
        fetch = raw.fetcher_for(one, store_root=tmp_path / "store")
        manifest = raw.build_soundings_month(one, "2010-06", tmp_path / "m", fetch, progress=False,
                                             times=[T0, pd.Timestamp("2010-06-02 00:00")])
    assert list(manifest["status"]) == ["ok", "rejected"] and list(manifest["reason"]) == ["", "invalid"]
    reason, message, _ = soundings.read_rejected(tmp_path / "m/BRW/2010060200.rejected")
    assert reason == "invalid" and "2010-06-02 00Z declares 147 levels, the file has 0" in message
    assert (tmp_path / "m/BRW/2010060100.csv").is_file() and (tmp_path / "m/manifest.csv").is_file()


def test_a_download_that_is_not_a_zip_stops_the_month_naming_it(cfg, fast, tmp_path):
    one = cfg.with_("source", "real", "stations", (BRW,), "soundings", fast)
    fetch = raw.fetcher_for(one, store_root=tmp_path / "store")
    entry = fetch.entry("USM00070026")
    entry.parent.mkdir(parents=True)
    entry.write_text("<html><body>Service unavailable</body></html>")
    with pytest.raises(raw.SoundingFetchError, match=r"BRW \(70026\) 2010-06-01 00Z: .*USM00070026-data.txt.zip: not a zip"):
        raw.build_soundings_month(one, "2010-06", tmp_path / "m", fetch, progress=False, times=[T0])
    assert not (tmp_path / "m/manifest.csv").exists()


def test_a_garbled_level_line_is_an_error_naming_ascent_and_level(fixtures_dir):
    ascent = igra2.month_ascents(iter(_lines(fixtures_dir)), "2010-06", "fixture")[T0]
    lines = list(ascent.lines)
    lines[3] = lines[3][:46] + "  x1 " + lines[3][51:]
    with pytest.raises(SoundingError, match=r"USM00070026 2010-06-01 00Z: level 4: 'x1' in columns 47-51 is not a number"):
        igra2.ascent_frame(dataclasses.replace(ascent, lines=tuple(lines)), BRW, "USM00070026 2010-06-01 00Z")


def test_a_station_igra2_does_not_have_is_missing(replay, fast, tmp_path):
    nosuch = fast.with_("igra2_ids", {"NOS": "NOSUCHSTATION"})
    with replay.use_cassette("igra2_nodata.yaml"):
        fetch = igra2.Igra2Fetcher(nosuch, store_root=tmp_path)
        with pytest.raises(NoSounding, match=r"has no station NOSUCHSTATION \(HTTP 404"):
            fetch(Station(id="NOS", wmo=1, name="none", lat=0, lon=0), T0)
    assert not list(tmp_path.rglob("*.zip"))


def test_a_stored_file_that_is_not_a_zip_is_an_error_naming_it(fast, tmp_path):
    fetch = igra2.Igra2Fetcher(fast, store_root=tmp_path)
    bad = fetch.entry("USM00070026")
    bad.parent.mkdir(parents=True)
    bad.write_text("<html>maintenance</html>")
    with pytest.raises(SoundingError, match="USM00070026-data.txt.zip: not a zip file"):
        fetch(BRW, T0)

