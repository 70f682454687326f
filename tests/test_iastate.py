"""Iowa State RAOB soundings: recorded responses replayed through siphon's session, bulk split, the UWyo comparison."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
import vcr
import yaml

from hab.core.config import Station
from hab.sources import iastate, raw, soundings
from hab.sources.http import SpacedGetter
from hab.sources.soundings import KNOT_MS, NoSounding, RejectedAscent, ServiceFormatError, SoundingError

OUN = Station(id="OUN", wmo=72357, name="Norman, OK", lat=35.18, lon=-97.44, elevation_m=345)
BOI = Station(id="BOI", wmo=72681, name="Boise, ID", lat=43.57, lon=-116.22, elevation_m=874)
NOWHERE = Station(id="ZZZ", wmo=99999, name="not a station", lat=0.0, lon=0.0)
T_OUN = pd.Timestamp("1999-05-04 00:00")


@pytest.fixture
def replay(fixtures_dir):
    """vcrpy replaying the recorded Iowa State service; an unrecorded request is an error (no network)."""
    return vcr.VCR(cassette_library_dir=str(fixtures_dir / "iastate"), record_mode="none")


@pytest.fixture
def fast(cfg):
    return cfg.soundings.with_("request_delay_s", 0.0, "retries", 1, "backoff_s", 0.0, "service", "iastate")


def _body(fixtures_dir, name: str) -> str:
    data = yaml.safe_load((fixtures_dir / "iastate" / name).read_text())
    return data["interactions"][0]["response"]["body"]["string"]


def test_one_station_agrees_with_siphon_and_converts_knots(replay, fast, fixtures_dir):
    from siphon.simplewebservice.iastate import IAStateUpperAir

    with replay.use_cassette("iastate_sounding.yaml"):
        ours = iastate.IastateFetcher(fast, bulk=False)(OUN, T_OUN)
    with replay.use_cassette("iastate_sounding.yaml"):
        theirs = IAStateUpperAir.request_data(T_OUN.to_pydatetime(), "OUN")
    assert theirs.units["speed"] == "knot"
    # siphon keeps the 1000 hPa row below ground only when it has data; both drop rows without measurements
    theirs = theirs[theirs["pressure"].isin(ours["pressure_hpa"])].reset_index(drop=True)
    assert len(ours) == len(theirs) == 59
    np.testing.assert_allclose(ours["height_m"], theirs["height"])
    np.testing.assert_allclose(ours["speed_ms"], theirs["speed"] * KNOT_MS)  # knots -> m/s
    np.testing.assert_allclose(ours["u_ms"], theirs["u_wind"] * KNOT_MS, atol=1e-9)
    raw_levels = json.loads(_body(fixtures_dir, "iastate_sounding.yaml"))["profiles"][0]["profile"]
    first = next(p for p in raw_levels if p["sknt"] is not None)
    assert ours["speed_ms"].iloc[0] == pytest.approx(first["sknt"] * 0.514444)  # 18 kt = 9.26 m/s
    assert (ours["station"] == "OUN").all() and (ours["time"] == T_OUN).all() and (ours["wmo"] == 72357).all()


def test_the_bulk_response_is_split_into_the_configured_stations(replay, fast, fixtures_dir):
    """Every station at one time in one request (here cut to 500 hPa, the recorded bulk form)."""
    body = json.loads(_body(fixtures_dir, "iastate_all_data_single_pressure.yaml"))
    koun = next(p for p in body["profiles"] if p["station"] == "KOUN")["profile"][0]
    with replay.use_cassette("iastate_all_data_single_pressure.yaml"):
        fetch = iastate.IastateFetcher(fast, pressure_hpa=500)
        oun = fetch(OUN, T_OUN)
        boi = fetch(BOI, T_OUN)
        with pytest.raises(NoSounding, match=r"has no station ZZZ \(115 stations in it\)"):
            fetch(NOWHERE, T_OUN)
    assert fetch.getter.requests_sent == 1  # three stations, one request
    assert list(oun["pressure_hpa"]) == [500.0] and oun["height_m"].iloc[0] == koun["hght"] == 5674.0
    assert boi["station"].iloc[0] == "BOI" and boi["height_m"].iloc[0] != oun["height_m"].iloc[0]
    assert iastate.match_code(OUN, ["KOUN", "CWPL"]) == "KOUN"
    assert iastate.match_code(Station(id="CWPL", wmo=71845, name="x", lat=0, lon=0), ["KOUN", "CWPL"]) == "CWPL"


def test_bare_nan_tokens_are_missing_values_and_a_profile_without_wind_is_rejected(replay, fast, fixtures_dir):
    assert "NaN" in _body(fixtures_dir, "iastate_sounding_with_nans.yaml")
    with replay.use_cassette("iastate_sounding_with_nans.yaml"):
        df = iastate.IastateFetcher(fast, bulk=False)(OUN, pd.Timestamp("2011-04-14 18:00"))
    assert df["speed_ms"].isna().sum() == 37 and df["speed_ms"].notna().sum() == 44
    assert (np.diff(df["height_m"]) > 0).all()
    # KYXY's only level in the bulk body has "drct": NaN, "sknt": NaN: no wind at all
    yxy = Station(id="YXY", wmo=71964, name="Whitehorse", lat=60.7, lon=-135.1)
    with replay.use_cassette("iastate_all_data_single_pressure.yaml"):
        with pytest.raises(RejectedAscent, match="KYXY 1999-05-04 00Z: no level with a wind") as info:
            iastate.IastateFetcher(fast, pressure_hpa=500)(yxy, T_OUN)
    assert info.value.reason == "no_wind" and info.value.qc.levels_in == 1


def test_no_data_and_empty_bodies_are_missing_ascents(replay, fast):
    with replay.use_cassette("iastate_no_data.yaml"):  # {"profile": []} for KBOI
        with pytest.raises(NoSounding, match="no levels for KBOI"):
            iastate.IastateFetcher(fast, bulk=False)(BOI, pd.Timestamp("2010-12-09 01:00"))
    with replay.use_cassette("iastate_no_future_data_with_pressure.yaml"):  # an empty body
        with pytest.raises(NoSounding, match=r"no station BOI \(0 stations"):
            iastate.IastateFetcher(fast, pressure_hpa=850.0)(BOI, pd.Timestamp("2999-12-09 12:00"))


def test_a_body_that_is_not_the_service_json_is_an_error_naming_the_request():
    with pytest.raises(ServiceFormatError, match="Iowa State 1999: not JSON"):
        iastate.parse_profiles("<html>busy</html>", "Iowa State 1999")
    with pytest.raises(ServiceFormatError, match="without a 'profiles' list"):
        iastate.parse_profiles('{"error": "x"}', "Iowa State 1999")
    prof = {"station": "KOUN", "valid": "1999-05-04T12:00:00Z", "profile": [{"pres": 500, "hght": 5600, "drct": 1, "sknt": 2}]}
    with pytest.raises(SoundingError, match="valid at 1999-05-04T12:00:00Z, not 1999-05-04 00Z"):
        iastate.profile_frame(prof, OUN, T_OUN, "Iowa State KOUN")


def test_a_month_through_the_pipeline_writes_the_uwyo_layout(cfg, replay, fast, tmp_path):
    """fetcher_for(service iastate) and build_soundings_month: same CSVs, manifest and markers as UWyo."""
    one = cfg.with_("source", "real", "stations", (OUN,), "soundings", fast, "months", ("1999-05",))
    with replay.use_cassette("iastate_sounding.yaml"):
        fetch = raw.fetcher_for(one)
        assert isinstance(fetch, iastate.IastateFetcher) and not fetch.bulk  # one station: its own request
        manifest = raw.build_soundings_month(one, "1999-05", tmp_path, fetch, progress=False, times=[T_OUN])
    # the ascent is written, but its top (10517 m) is below the flight layer: rejected, never in a cube
    assert list(manifest.columns) == soundings.MANIFEST_COLUMNS and list(manifest["status"]) == ["rejected"]
    assert list(manifest["reason"]) == ["top_below_layer"]
    df = soundings.read_canonical(tmp_path / "OUN" / "1999050400.csv")
    assert len(df) == 59 and manifest["rows"].iloc[0] == 59 and manifest["file"].iloc[0] == "OUN/1999050400.csv"
    assert manifest["levels_kept"].iloc[0] == 59 and manifest["levels_in"].iloc[0] == 59 + 1  # 1000 hPa: no data
    assert manifest["dropped_incomplete"].iloc[0] == 1
    assert (tmp_path / "provenance.txt").read_text() == "real: Iowa State RAOB archive\n"

    several = one.with_("stations", (OUN, BOI, NOWHERE))
    out = tmp_path / "bulk"
    with replay.use_cassette("iastate_all_data_single_pressure.yaml"):
        fetch = iastate.IastateFetcher(fast, getter=SpacedGetter(fast), pressure_hpa=500)
        manifest = raw.build_soundings_month(several, "1999-05", out, fetch, progress=False, times=[T_OUN])
    assert fetch.getter.requests_sent == 1
    assert list(manifest["station"]) == ["OUN", "BOI", "ZZZ"]
    assert list(manifest["status"]) == ["rejected", "rejected", "missing"]  # one level at 500 hPa each
    assert list(manifest["reason"]) == ["top_below_layer", "top_below_layer", ""]
    assert "has no station ZZZ" in (out / "ZZZ" / "1999050400.missing").read_text()
    uwyo_dir = tmp_path / "uwyo"
    uwyo_dir.mkdir()
    (uwyo_dir / "provenance.txt").write_text(raw.provenance(one.with_("soundings", fast.with_("service", "uwyo"))))
    with pytest.raises(raw.SoundingFetchError, match="University of Wyoming.*not 'real: Iowa State RAOB archive'.*move it away"):
        raw.build_soundings_month(one, "1999-05", uwyo_dir, fetch, progress=False, times=[T_OUN])


def test_one_ascent_from_uwyo_and_iowa_state(fixtures_dir, fast):
    """OUN 1999-05-04 00Z from both services, canonical: the numbers docs/soundings-services.md quotes."""
    from hab.sources.uwyo import UwyoFetcher

    with vcr.use_cassette(str(fixtures_dir / "iastate/iastate_sounding.yaml"), record_mode="none"):
        ia = iastate.IastateFetcher(fast, bulk=False)(OUN, T_OUN)
    with vcr.use_cassette(str(fixtures_dir / "uwyo-csv/wyoming_sounding.yaml"), record_mode="none"):
        uw = UwyoFetcher(fast)(OUN, T_OUN)
    assert (len(ia), len(uw)) == (59, 31)  # Iowa State: every significant level; UWyo: its own selection
    assert ia["height_m"].iloc[-1] == 10517.0 and uw["height_m"].iloc[-1] == 10505.0
    common = ia.merge(uw, on="pressure_hpa", suffixes=("_ia", "_uw"))
    assert list(common["pressure_hpa"]) == [959.0, 925.0, 850.0, 700.0, 500.0, 400.0, 300.0]
    assert (common["height_m_ia"] - common["height_m_uw"]).abs().max() == 17.0
    assert (common["speed_ms_ia"] - common["speed_ms_uw"]).abs().max() < 0.06  # whole knots vs 0.1 m/s
    assert (common["direction_deg_ia"] - common["direction_deg_uw"]).abs().max() == 2.0
    wind = np.hypot(common["u_ms_ia"] - common["u_ms_uw"], common["v_ms_ia"] - common["v_ms_uw"])
    assert 0.5 < wind.max() < 0.8
    # the whole profile: Iowa State's winds interpolated in height onto UWyo's levels
    both = uw[uw["speed_ms"].notna()]
    ok = ia[ia["speed_ms"].notna()]
    du = both["u_ms"] - np.interp(both["height_m"], ok["height_m"], ok["u_ms"])
    dv = both["v_ms"] - np.interp(both["height_m"], ok["height_m"], ok["v_ms"])
    diff = np.hypot(du, dv)
    assert len(diff) == 30 and np.median(diff) < 0.6 and np.sqrt(np.mean(diff**2)) < 1.4
    assert 3.5 < diff.max() < 4.5 and both["height_m"].to_numpy()[np.argmax(diff.to_numpy())] == 10058.0
