"""UWyo soundings: recorded service responses replayed at the HTTP layer, legacy pages, RadioWinds."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import requests
import vcr

from hab.core.config import Station
from hab.sources import uwyo
from hab.sources.retry import DownloadError
from hab.sources.soundings import KNOT_MS, NoSounding, RejectedAscent, SoundingError
from hab.sources.stations import resolve_station

OUN = Station(id="OUN", wmo=72357, name="Norman, OK", lat=35.18, lon=-97.44, elevation_m=345)
BOI = Station(id="BOI", wmo=72681, name="Boise, ID", lat=43.57, lon=-116.22, elevation_m=874)
SANTAREM = Station(id="82244", wmo=82244, name="Santarem", lat=-2.43, lon=-54.72, elevation_m=72)

# cassette -> (station, nominal time) of the request it recorded (see the cassettes' URIs)
CASSETTES = {
    "wyoming_sounding.yaml": (OUN, "1999-05-04 00:00"),
    "wyoming_sounding_heights.yaml": (OUN, "2023-05-22 12:00"),
    "wyoming_high_alt_sounding.yaml": (BOI, "2010-12-09 12:00"),
    "wyoming_missing_station_info.yaml": (SANTAREM, "2012-01-01 00:00"),
}


@pytest.fixture
def replay(fixtures_dir):
    """vcrpy replaying the recorded UWyo CSV service; any unrecorded request is an error (no network)."""
    return vcr.VCR(cassette_library_dir=str(fixtures_dir / "uwyo-csv"), record_mode="none")


@pytest.fixture
def fast(cfg):
    return cfg.soundings.with_("request_delay_s", 0.0, "retries", 2, "backoff_s", 0.5)


def _body(fixtures_dir: Path, name: str) -> str:
    return (fixtures_dir / "uwyo-csv" / "extracted" / name).read_text()


# --------------------------------------------------------------------------- replayed downloads


@pytest.mark.parametrize("cassette", list(CASSETTES))
def test_our_fetch_agrees_with_siphon_request_data_on_every_recorded_response(replay, fast, cassette):
    from siphon.simplewebservice.wyoming import WyomingUpperAir

    station, when = CASSETTES[cassette]
    t = pd.Timestamp(when)
    with replay.use_cassette(cassette):
        ours = uwyo.UwyoFetcher(fast)(station, t)
    with replay.use_cassette(cassette):
        theirs = WyomingUpperAir.request_data(t.to_pydatetime(), station.id)
    assert theirs.units["speed"] == "m/s"
    # siphon keeps levels without a height (Santarem's 1002 hPa); the canonical ascent cannot
    theirs = theirs.dropna(subset=["height"]).reset_index(drop=True)
    assert len(ours) == len(theirs) > 20
    np.testing.assert_allclose(ours["pressure_hpa"], theirs["pressure"])
    np.testing.assert_allclose(ours["height_m"], theirs["height"])
    np.testing.assert_allclose(ours["speed_ms"], theirs["speed"])
    np.testing.assert_allclose(ours["u_ms"], theirs["u_wind"], atol=1e-9)
    np.testing.assert_allclose(ours["v_ms"], theirs["v_wind"], atol=1e-9)
    np.testing.assert_allclose(ours["temperature_c"], theirs["temperature"])
    assert (ours["time"] == t).all() and (ours["station"] == station.id).all()
    assert (ours["launch_time"] == theirs["time"].iloc[0]).all()


def test_oun_2023_05_22_12z_reaches_5_8_hpa(replay, fast):
    with replay.use_cassette("wyoming_sounding_heights.yaml"):
        df = uwyo.UwyoFetcher(fast)(OUN, pd.Timestamp("2023-05-22 12:00"))
    assert df["pressure_hpa"].iloc[0] == 977.0 and df["pressure_hpa"].iloc[-1] == 5.8
    assert df["height_m"].iloc[-1] == 34988.0 and (np.diff(df["height_m"]) > 0).all()
    assert df["launch_time"].iloc[0] == pd.Timestamp("2023-05-22 11:04")
    assert (df["latitude"] == 35.18).all() and (df["longitude"] == -97.44).all() and (df["wmo"] == 72357).all()
    # a wind FROM 151 deg (SSE) blows toward the NNW: u < 0, v > 0
    row = df[df["pressure_hpa"] == 966.0].iloc[0]
    assert row["direction_deg"] == 151 and row["speed_ms"] == 6.3
    assert row["u_ms"] == pytest.approx(-6.3 * math.sin(math.radians(151)))
    assert row["u_ms"] < 0 and row["v_ms"] > 0


def test_service_without_a_station_location_takes_the_config_coordinates(replay, fast):
    with replay.use_cassette("wyoming_missing_station_info.yaml"):
        df = uwyo.UwyoFetcher(fast)(SANTAREM, pd.Timestamp("2012-01-01 00:00"))
    assert (df["latitude"] == SANTAREM.lat).all() and (df["longitude"] == SANTAREM.lon).all()


def test_the_404_becomes_no_sounding_with_the_service_reason(replay, fast):
    from siphon.simplewebservice.wyoming import WyomingUpperAir

    t = pd.Timestamp("2010-12-09 01:00")
    with replay.use_cassette("wyoming_no_data.yaml"), pytest.raises(NoSounding) as info:
        uwyo.UwyoFetcher(fast)(BOI, t)
    assert "HTTP 404" in info.value.reason and "Unable to retrieve the data for BOI" in info.value.reason
    with replay.use_cassette("wyoming_no_data.yaml"), pytest.raises(ValueError):
        WyomingUpperAir.request_data(t.to_pydatetime(), "BOI")  # what siphon does with the same answer


def test_an_unrecorded_request_fails_rather_than_touching_the_network(replay, fast):
    from vcr.errors import CannotOverwriteExistingCassetteException

    with replay.use_cassette("wyoming_sounding.yaml"), pytest.raises(CannotOverwriteExistingCassetteException):
        uwyo.UwyoFetcher(fast)(OUN, pd.Timestamp("2001-01-01 00:00"))


# --------------------------------------------------------------------------- retries, delay


def _response(status: int, text: str = "") -> requests.Response:
    r = requests.Response()
    r.status_code, r._content, r.reason, r.url = status, text.encode(), "reason", "http://x"
    return r


class FakeSession:
    """Answers each GET with the next item: an exception is raised, a response returned."""

    def __init__(self, answers):
        self.answers, self.urls = list(answers), []

    def get(self, url, timeout=None):
        assert timeout is not None
        self.urls.append(url)
        a = self.answers.pop(0)
        if isinstance(a, BaseException):
            raise a
        return a


def test_network_errors_are_retried_with_backoff_then_parsed(fixtures_dir, fast):
    body = _body(fixtures_dir, "wyoming_sounding.csv")
    session = FakeSession([requests.ConnectionError("reset"), _response(503, "busy"), _response(200, body)])
    sleeps: list[float] = []
    df = uwyo.UwyoFetcher(fast, session=session, sleep=sleeps.append)(OUN, pd.Timestamp("1999-05-04 00:00"))
    assert sleeps == [0.5, 1.0] and len(df) == 31
    assert session.urls[0] == "http://weather.uwyo.edu/wsgi/sounding?type=TEXT%3ACSV&datetime=1999-05-04 00:00:00&id=OUN"


def test_after_the_last_retry_the_error_names_station_and_time(fast):
    session = FakeSession([requests.Timeout("slow")] * 3)
    with pytest.raises(DownloadError, match="UWyo sounding TUS 2023-07-01 00Z: giving up after 3 attempts"):
        uwyo.UwyoFetcher(fast, session=session, sleep=lambda s: None)(
            Station("TUS", 72274, "Tucson", 32.23, -110.96), pd.Timestamp("2023-07-01 00:00"))


def test_requests_are_spaced_by_the_configured_delay(fixtures_dir, fast):
    body = _body(fixtures_dir, "wyoming_sounding.csv")
    config = fast.with_("request_delay_s", 2.0)
    now = [100.0]
    sleeps: list[float] = []

    def sleep(s):
        sleeps.append(s)
        now[0] += s

    f = uwyo.UwyoFetcher(config, session=FakeSession([_response(200, body)] * 3), sleep=sleep, clock=lambda: now[0])
    f(OUN, pd.Timestamp("1999-05-04 00:00"))
    now[0] += 0.5
    f(OUN, pd.Timestamp("1999-05-04 00:00"))
    now[0] += 5.0
    f(OUN, pd.Timestamp("1999-05-04 00:00"))
    assert sleeps == [1.5]  # only the second request came too early


def test_an_html_page_where_csv_was_expected_is_an_error(fast):
    page = "<!DOCTYPE HTML><html><head><title>503 Service Unavailable</title></head><body>down</body></html>"
    f = uwyo.UwyoFetcher(fast, session=FakeSession([_response(200, page)]), sleep=lambda s: None)
    with pytest.raises(SoundingError, match="OUN 1999-05-04 00Z: an HTML page where CSV was expected.*503"):
        f(OUN, pd.Timestamp("1999-05-04 00:00"))


# --------------------------------------------------------------------------- units


def test_knots_and_m_per_s_services_agree_on_the_same_ascent(fixtures_dir):
    """OUN 1999-05-04 00Z from the legacy page (knots) and the current CSV (m/s): a 1.94 mix-up fails."""
    legacy = uwyo.parse_file(fixtures_dir / "uwyo-legacy-html/extracted/wyoming_sounding.html")[0]
    current = uwyo.parse_csv_text(_body(fixtures_dir, "wyoming_sounding.csv"), OUN, pd.Timestamp("1999-05-04"))
    both = legacy.merge(current, on="pressure_hpa", suffixes=("_kt", "_ms"))
    assert len(both) >= 25
    assert np.abs(both["speed_ms_kt"] - both["speed_ms_ms"]).max() < 0.35  # knot rounding: 0.26 m/s
    assert np.abs(both["u_ms_kt"] - both["u_ms_ms"]).max() < 0.6
    ratio = both["speed_ms_kt"].sum() / both["speed_ms_ms"].sum()
    assert ratio == pytest.approx(1.0, abs=0.02)
    first = legacy.iloc[0]
    assert first["pressure_hpa"] == 959.0 and first["speed_ms"] == pytest.approx(18 * KNOT_MS)


def test_knots_in_the_csv_header_are_converted(fixtures_dir):
    text = _body(fixtures_dir, "wyoming_sounding.csv")
    ms = uwyo.parse_csv_text(text, OUN, None)
    rows = text.splitlines()
    # the same ascent re-expressed in whole knots, labelled so
    kt_rows = [rows[0].replace("wind speed_m/s", "wind speed_knot")]
    for r in rows[1:]:
        f = r.split(",")
        f[-1] = f"{round(float(f[-1]) / KNOT_MS)}" if f[-1].strip() else ""
        kt_rows.append(",".join(f))
    kt = uwyo.parse_csv_text("\n".join(kt_rows), OUN, None)
    np.testing.assert_allclose(kt["speed_ms"], ms["speed_ms"], atol=0.26)


def test_m_per_s_values_labelled_knots_are_an_error(fixtures_dir):
    text = _body(fixtures_dir, "wyoming_sounding.csv").replace("wind speed_m/s", "wind speed_knot")
    with pytest.raises(SoundingError, match="labelled knots have decimal fractions"):
        uwyo.parse_csv_text(text, OUN, None, source="mislabelled.csv")


def test_one_impossible_wind_is_blanked_and_a_scaled_profile_is_a_rejected_unit_error(fixtures_dir):
    rows = _body(fixtures_dir, "wyoming_high_alt_sounding.csv").splitlines()
    good = uwyo.parse_csv_text("\n".join(rows), BOI, None, source="boise.csv")
    f = rows[60].split(",")
    f[-1] = "140.0"  # a 140 m/s glitch at one level: its wind is blanked, the level and the ascent stay
    one = [*rows[:60], ",".join(f), *rows[61:]]
    df = uwyo.parse_csv_text("\n".join(one), BOI, None, source="boise.csv")
    assert df.attrs["qc"].winds_blanked == 1 and len(df) == len(good)
    assert np.isnan(df["speed_ms"].iloc[59]) and np.isnan(df["u_ms"].iloc[59]) and df["speed_ms"].iloc[58] > 0
    assert df.drop(index=59).equals(good.drop(index=59))
    assert df["temperature_c"].iloc[59] == good["temperature_c"].iloc[59]
    # every speed 3.6 times too large (km/h read as m/s): the fastest exceed 120 m/s in many levels
    def in_kmh(row: str) -> str:
        *rest, speed = row.split(",")
        return ",".join([*rest, f"{float(speed) * 3.6:.1f}" if speed.strip() else speed])

    kmh = [rows[0], *(in_kmh(r) for r in rows[1:])]
    with pytest.raises(RejectedAscent, match=r"boise.csv: \d+ of \d+ wind levels are faster .* wrong unit") as err:
        uwyo.parse_csv_text("\n".join(kmh), BOI, None, source="boise.csv")
    assert err.value.reason == "wrong_unit" and err.value.station == BOI.id  # it costs the ascent, never the page


# --------------------------------------------------------------------------- CSV bad input


def test_csv_bad_inputs_are_errors_naming_the_source(fixtures_dir):
    text = _body(fixtures_dir, "wyoming_sounding.csv")
    header, *rows = text.splitlines()
    cases = {
        "": "empty response",
        header + "\n": "header only",
        "\n".join([header, *rows[:3], rows[3].replace(" 899.3", " 89x.3"), *rows[4:]]): "non-numeric pressure_hpa '89x.3' in data row 4",
        "PRES,whatever\n1,2\n": "not a UWyo CSV sounding",
    }
    for body, message in cases.items():
        with pytest.raises(SoundingError, match=f"^bad.csv: .*{message}"):
            uwyo.parse_csv_text(body, OUN, None, source="bad.csv")


def test_exact_duplicate_rows_are_dropped(fixtures_dir):
    header, *rows = _body(fixtures_dir, "wyoming_sounding.csv").splitlines()
    df = uwyo.parse_csv_text("\n".join([header, rows[0], *rows]), OUN, None)
    assert len(df) == len(rows) and df.attrs["qc"].dropped["duplicate"] == 1


def test_levels_that_do_not_rise_are_dropped_and_the_ascent_kept(fixtures_dir):
    header, *rows = _body(fixtures_dir, "wyoming_sounding.csv").splitlines()
    good = uwyo.parse_csv_text("\n".join([header, *rows]), OUN, None, source="good.csv")
    back = uwyo.parse_csv_text("\n".join([header, *rows[:6], rows[3].replace(" 18.4,", " 18.5,"), *rows[6:]]), OUN, None,
                              source="b.csv")  # 914 m again after 1219 m
    same_height = uwyo.parse_csv_text("\n".join([header, rows[3], rows[4].replace(" 984,", " 914,"), *rows[5:]]),
                                      OUN, None, source="c.csv")
    assert back.attrs["qc"].dropped["not_rising"] == 1 and back.equals(good)
    assert same_height.attrs["qc"].dropped["not_rising"] == 1
    assert len(good) == len(rows)
    assert same_height.equals(good.iloc[[3, *range(5, len(good))]].reset_index(drop=True))


def test_launch_time_rounds_to_the_nominal_synoptic_time(fixtures_dir):
    df = uwyo.parse_csv_text(_body(fixtures_dir, "wyoming_sounding.csv"), OUN, None)
    assert df["time"].iloc[0] == pd.Timestamp("1999-05-04 00:00")  # launched 1999-05-03 23:02
    assert df["launch_time"].iloc[0] == pd.Timestamp("1999-05-03 23:02")


# --------------------------------------------------------------------------- legacy pages


def test_legacy_html_pages_parse_with_station_from_the_page(fixtures_dir, cfg):
    folder = fixtures_dir / "uwyo-legacy-html" / "extracted"
    oun = uwyo.parse_file(folder / "wyoming_sounding_heights.html", cfg.stations)
    assert len(oun) == 1
    df = oun[0]
    assert df["station"].iloc[0] == "OUN" and df["wmo"].iloc[0] == 72357
    assert df["time"].iloc[0] == pd.Timestamp("2023-05-22 12:00") and df["launch_time"].isna().all()
    assert df["pressure_hpa"].iloc[-1] == 5.8 and df["latitude"].iloc[0] == 35.18
    boi = uwyo.parse_file(folder / "wyoming_high_alt_sounding.html", cfg.stations)[0]
    config_boi = cfg.station("BOI")
    assert boi["station"].iloc[0] == "BOI" and boi["wmo"].iloc[0] == config_boi.wmo
    assert boi["height_m"].iloc[-1] > 32000


def test_legacy_page_without_station_identifier_uses_the_wmo_number(fixtures_dir):
    df = uwyo.parse_file(fixtures_dir / "uwyo-legacy-html/extracted/wyoming_sounding_no_station.html")[0]
    assert df["station"].iloc[0] == "72349" and df["wmo"].iloc[0] == 72349
    assert df["time"].iloc[0] == pd.Timestamp("1976-03-04 00:00")


def test_legacy_no_data_page_is_an_error_with_the_service_reason(fixtures_dir):
    with pytest.raises(SoundingError, match="no sounding in this page: Can't get 72681 BOI"):
        uwyo.parse_file(fixtures_dir / "uwyo-legacy-html/extracted/wyoming_no_data.html")


def test_the_tucson_month_parses_all_60_ascents(fixtures_dir, cfg):
    frames = uwyo.parse_file(fixtures_dir / "uwyo-text/TUS_72274_2019-09.txt", cfg.stations)
    assert len(frames) == 60
    times = pd.DatetimeIndex([f["time"].iloc[0] for f in frames])
    assert times.is_unique and (times.month == 9).all() and (times.year == 2019).all()
    hours = pd.Series(times.hour).value_counts().to_dict()
    assert hours == {12: 30, 0: 27, 18: 2, 6: 1}
    assert all((f["station"] == "TUS").all() and (f["wmo"] == 72274).all() for f in frames)
    assert all((np.diff(f["height_m"]) > 0).all() for f in frames)
    assert sum(f["pressure_hpa"].min() <= 30 for f in frames) >= 45  # most reach 30 hPa or higher
    first = frames[0]
    assert first["time"].iloc[0] == pd.Timestamp("2019-09-01 00:00")
    assert first["pressure_hpa"].iloc[0] == 925.0  # the 1000 hPa below-ground line has no data
    # the 90 kft wind level repeated at 17.2 hPa a few metres lower is dropped, not an error
    assert (first["pressure_hpa"] == 17.2).sum() == 1


def test_a_height_that_steps_back_in_a_legacy_page_costs_that_level(fixtures_dir, tmp_path):
    text = (fixtures_dir / "uwyo-text/TUS_72274_2019-09.txt").read_text()
    good = uwyo.parse_file(fixtures_dir / "uwyo-text/TUS_72274_2019-09.txt")[0]
    bad = text.replace("  850.0   1511 ", "  850.0   1011 ", 1)
    path = tmp_path / "tus.txt"
    path.write_text(bad)
    first = uwyo.parse_file(path)[0]
    assert first.attrs["qc"].dropped["not_rising"] == good.attrs["qc"].dropped["not_rising"] + 1
    assert 850.0 not in set(first["pressure_hpa"]) and len(first) == len(good) - 1
    assert first.equals(good[good["pressure_hpa"] != 850.0].reset_index(drop=True))


# --------------------------------------------------------------------------- RadioWinds


def test_radiowinds_table_in_knots_with_station_from_the_flag(fixtures_dir):
    path = fixtures_dir / "radiowinds/HILO-Nov-1-2023-00z-WYOMING.csv"
    hilo = resolve_station([], station_id="ITO", wmo=91285)
    with pytest.raises(SoundingError, match="names no station: give --station"):
        uwyo.parse_file(path)
    df = uwyo.parse_file(path, station=hilo)[0]
    assert df["time"].iloc[0] == pd.Timestamp("2023-11-01 00:00")
    assert df["station"].iloc[0] == "ITO" and df["wmo"].iloc[0] == 91285
    assert df["speed_ms"].iloc[0] == pytest.approx(11 * KNOT_MS)
    assert df["pressure_hpa"].iloc[-1] == 6 and df["height_m"].iloc[-1] == 34405


def test_radiowinds_header_only_and_html_are_errors(tmp_path):
    st = Station("TUS", 72274, "Tucson", 32.23, -110.96)
    with pytest.raises(SoundingError, match="x.csv: header only"):
        uwyo.parse_radiowinds_csv(",".join(uwyo.RADIOWINDS_COLUMNS) + "\n", st, pd.Timestamp("2023-01-01"), "x.csv")
    (tmp_path / "page.csv").write_text("<html><body>Not found</body></html>")
    with pytest.raises(SoundingError, match="page.csv: an HTML page without a sounding"):
        uwyo.parse_file(tmp_path / "page.csv", station=st)
