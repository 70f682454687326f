"""Level and ascent QC (hab.sources.qc): each rule, every recorded real response through its route and
the month builder, a multi-station bulk body with the flaws of real archives, the offline quirks."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import vcr
import yaml

from hab.core.config import Station
from hab.sources import iastate, offline, qc, raw, sounding_import, soundings, uwyo
from hab.sources.soundings import RejectedAscent

OUN = Station(id="OUN", wmo=72357, name="Norman, OK", lat=35.18, lon=-97.44, elevation_m=345)
BOI = Station(id="BOI", wmo=72681, name="Boise, ID", lat=43.57, lon=-116.22, elevation_m=874)
SANTAREM = Station(id="82244", wmo=82244, name="Santarem", lat=-2.43, lon=-54.72, elevation_m=72)
BRW = Station(id="BRW", wmo=70026, name="Utqiagvik, AK", lat=71.29, lon=-156.78, elevation_m=12)
TUS = Station(id="TUS", wmo=72274, name="Tucson, AZ", lat=32.23, lon=-110.96, elevation_m=751)
MONETT = Station(id="UMN", wmo=72349, name="Monett, MO", lat=36.88, lon=-93.90, elevation_m=438)
ITO = Station(id="ITO", wmo=91285, name="Hilo, HI", lat=19.72, lon=-155.05, elevation_m=10)
LAYER = (15000.0, 26250.0)
QC_COLS = ["levels_in", "levels_kept", *(f"dropped_{r}" for r in qc.LEVEL_RULES), "winds_blanked", "wind_spikes"]


def _levels(**cols) -> dict[str, np.ndarray]:
    n = len(next(iter(cols.values())))
    base = {c: np.full(n, np.nan) for c in ("pressure_hpa", "height_m", "temperature_c", "dewpoint_c",
                                            "direction_deg", "speed")}
    base.update({k: np.asarray(v, dtype=float) for k, v in cols.items()})
    return base


# --------------------------------------------------------------------------- the rules, one by one


def test_sentinels_of_pressure_or_height_drop_the_level_elsewhere_blank_the_field():
    lv = _levels(pressure_hpa=[900, 9999.9, 800, 700], height_m=[1000, 1500, 2000, -9999],
                 temperature_c=[10, np.nan, -9999, 0], direction_deg=[90, 90, 90, 90], speed=[5, 5, 5, 5])
    after = qc.sentinel_values(lv, qc.SENTINELS["iastate"])
    assert np.isnan(after["pressure_hpa"][1]) and np.isnan(after["height_m"][3]) and np.isnan(after["temperature_c"][2])
    assert list(qc.keep_not_sentinel(lv, after)) == [True, False, True, False]
    # out of the physical range is missing whatever the service: 1200 hPa, 70 km
    odd = _levels(pressure_hpa=[1200, 500], height_m=[100, 70000])
    assert list(qc.keep_not_sentinel(odd, qc.sentinel_values(odd, ()))) == [False, False]
    assert qc.sentinel_values(lv, ())["pressure_hpa"][1] != qc.sentinel_values(lv, ())["pressure_hpa"][1]  # 9999.9 > 1100


def test_incomplete_duplicate_descent_and_not_rising_each_drop_only_their_levels():
    lv = _levels(pressure_hpa=[1000, 950, 900, 900], height_m=[50, np.nan, 900, 900], speed=[np.nan, 3, 4, 4],
                 direction_deg=[np.nan, 10, 20, 20])
    assert list(qc.keep_complete(lv)) == [False, False, True, True]  # no measurement; no height
    assert list(qc.keep_first_of_duplicates(lv)) == [True, True, True, False]
    up = _levels(pressure_hpa=[900, 500, 100, 30, 50, 80], height_m=[1000, 5500, 16000, 24000, 20500, 17800])
    assert list(qc.keep_before_descent(up)) == [True, True, True, True, False, False]
    # a spike in the middle is no descent: the levels after it are above it in pressure terms
    spike = _levels(pressure_hpa=[900, 500, 300, 100, 30], height_m=[1000, 30000, 9000, 16000, 24000])
    assert qc.keep_before_descent(spike).all()
    back = _levels(pressure_hpa=[100, 50, 50, 40, 45, 30], height_m=[16000, 20600, 20570, 21900, 22000, 24000])
    assert list(qc.keep_rising(back)) == [True, True, False, True, False, True]  # height back; pressure up
    same_p = _levels(pressure_hpa=[10.1, 10.1, 10.0], height_m=[31000, 31060, 31100])
    assert qc.keep_rising(same_p).all()  # 0.1 hPa resolution: neighbours may share a pressure


def test_impossible_winds_are_blanked_and_counted_and_the_levels_stay():
    lv = _levels(pressure_hpa=[900, 500, 100, 50], height_m=[1000, 5500, 16000, 20000], temperature_c=[10, -20, -60, -55],
                 direction_deg=[90, 400, 90, 90], speed=[5, 10, 130, 20])
    kept, report = qc.clean_levels(lv)
    assert report.winds_blanked == 2 and report.levels_kept == 4 and report.levels_in == 4
    assert np.isnan(kept["speed"][[1, 2]]).all() and np.isnan(kept["direction_deg"][[1, 2]]).all()
    assert list(kept["temperature_c"]) == [10, -20, -60, -55] and kept["speed"][3] == 20
    assert qc.wind_out_of_bounds(np.array([119.0, 121.0, -1.0]), np.array([0.0, 0.0, 360.0])).tolist() == [False, True, True]
    # in knots the bound is on m/s: 200 kt = 103 m/s is a jet, not a glitch
    _, knots = qc.clean_levels(_levels(pressure_hpa=[200], height_m=[12000], direction_deg=[270], speed=[200]),
                               speed_factor=soundings.KNOT_MS)
    assert knots.winds_blanked == 0


def test_a_wild_speed_within_the_bounds_among_calm_neighbours_is_a_spike():
    n = 30
    lv = _levels(pressure_hpa=np.linspace(950, 30, n), height_m=np.linspace(600, 24000, n),
                 direction_deg=np.full(n, 250.0), speed=np.full(n, 12.0))
    lv["speed"][[4, 5, 6, 7]] = [200.0, 250.0, 310.0, 230.0]  # knots: 103-159 m/s in a 6 m/s layer
    kept, report = qc.clean_levels(lv, speed_factor=soundings.KNOT_MS)
    assert np.isnan(kept["speed"][4:8]).all() and np.isnan(kept["direction_deg"][4:8]).all()
    assert (report.winds_blanked, report.wind_spikes, report.unit_suspects, report.levels_kept) == (4, 4, 0, n)
    assert qc.wrong_unit(report, n - 4) == ""
    # a jet core of 60 m/s above 20 m/s winds is no spike: neither 3 times its neighbours nor 30 m/s above them
    jet = np.full(n, 20.0)
    jet[14:17] = [45.0, 60.0, 45.0]
    assert not qc.wind_spikes(jet).any()
    calm = np.full(n, 2.0)
    calm[10] = 25.0  # a gust in a calm layer: 12 times its neighbours, but only 23 m/s above them
    assert not qc.wind_spikes(calm).any()
    assert qc.wind_spikes(np.array([np.nan, 5.0, 90.0, 5.0, np.nan])).tolist() == [False, False, True, False, False]


def test_clean_levels_counts_every_dropped_level_by_rule():
    lv = _levels(pressure_hpa=[1000, 950, 9999.9, 850, 850, 700, 700, 500, 600],
                 height_m=[100, 500, 1000, 1400, 1400, 3000, 2980, 5600, 4200],
                 temperature_c=[np.nan, 15, np.nan, 10, 10, 0, 0, -20, -10],
                 direction_deg=[np.nan, 90, 90, 90, 90, 90, 91, 90, 90], speed=[np.nan, 5, 5, 5, 5, 5, 6, 5, 5])
    kept, report = qc.clean_levels(lv, qc.SENTINELS["iastate"])
    assert report.dropped == {"sentinel": 1, "incomplete": 1, "duplicate": 1, "descent": 1, "not_rising": 1}
    assert report.levels_kept == 4 == len(kept["height_m"]) and list(kept["height_m"]) == [500, 1400, 3000, 5600]
    assert report.as_row()["dropped_descent"] == 1 and report.as_row()["levels_kept"] == 4


def test_assess_rejects_an_ascent_without_wind_below_or_thin_in_the_flight_layer():
    def frame(h, wind=True):
        n = len(h)
        u = np.full(n, 1.0) if wind else np.full(n, np.nan)
        return pd.DataFrame({"height_m": np.asarray(h, dtype=float), "u_ms": u})

    assert qc.assess(frame(np.linspace(500, 30000, 60)), LAYER) == ("", "")
    assert qc.assess(frame([500, 5000], wind=False), LAYER)[0] == "no_wind"
    assert qc.assess(frame([500, 5000, 14000]), LAYER)[0] == "top_below_layer"
    assert qc.assess(frame([500, 5000, 15500, 16000]), LAYER)[0] == "few_layer_levels"
    assert qc.assess(frame([500, 5000, 15500, 16000, 26000]), LAYER) == ("", "")


# --------------------------------------------------------------------------- every recorded response


def _month_from_cassette(service, station, when, cassette, fixtures_dir, tmp_path, cfg) -> pd.DataFrame:
    t = pd.Timestamp(when)
    one = cfg.with_({"source": "real", "stations": (station,),
                     "soundings": {"service": service, "request_delay_s": 0.0, "retries": 0, "backoff_s": 0.0}})
    out = tmp_path / service / f"{t:%Y-%m}"
    with vcr.use_cassette(str(fixtures_dir / cassette), record_mode="none"):
        return raw.build_soundings_month(one, f"{t:%Y-%m}", out, raw.fetcher_for(one, tmp_path / "store"),
                                         progress=False, times=[t])


def _never(station, time):
    raise AssertionError(f"the month should read {station.id} {time} from disk, not fetch it")


def _month_from_import(path, cfg, tmp_path, station=None) -> tuple[pd.DataFrame, sounding_import.ImportPlan]:
    """`hab soundings import` of `path` into its month folder, then the month builder over what it wrote."""
    frames = uwyo.parse_file(path, (), station, rejected=[])
    sites = {str(df["station"].iloc[0]) for df in frames}
    stations = tuple(s for s in (OUN, BOI, SANTAREM, TUS, ITO) if s.id in sites) or (station,)
    month = f"{pd.Timestamp(frames[0]['time'].iloc[0]):%Y-%m}"
    out = tmp_path / path.stem / month
    one = cfg.with_("source", "real", "stations", stations)
    plan = sounding_import.plan_import([path], out, stations, one.soundings.hours_utc, station=station)
    sounding_import.run_import(plan)
    times = sorted({pd.Timestamp(df["time"].iloc[0]) for _, _, df in plan.writes} | {e.time for _, _, e in plan.rejected})
    (out / raw.PROVENANCE).write_text(raw.provenance(one))
    return raw.build_soundings_month(one, month, out, _never, progress=False, times=times), plan


# (route, station, nominal time, cassette) -> (status, reason, levels in, levels kept, dropped incomplete,
# dropped not rising): the outcomes docs/soundings-qc.md lists
CASSETTE_OUTCOMES = {
    ("uwyo", OUN, "1999-05-04 00:00", "uwyo-csv/wyoming_sounding.yaml"): ("rejected", "top_below_layer", 31, 31, 0, 0),
    ("uwyo", OUN, "2023-05-22 12:00", "uwyo-csv/wyoming_sounding_heights.yaml"): ("ok", "", 256, 256, 0, 0),
    ("uwyo", BOI, "2010-12-09 12:00", "uwyo-csv/wyoming_high_alt_sounding.yaml"): ("ok", "", 132, 132, 0, 0),
    ("uwyo", SANTAREM, "2012-01-01 00:00", "uwyo-csv/wyoming_missing_station_info.yaml"): ("ok", "", 62, 61, 1, 0),
    ("uwyo", BOI, "2010-12-09 01:00", "uwyo-csv/wyoming_no_data.yaml"): ("missing", "", 0, 0, 0, 0),
    ("iastate", OUN, "1999-05-04 00:00", "iastate/iastate_sounding.yaml"): ("rejected", "top_below_layer", 60, 59, 1, 0),
    ("iastate", BOI, "2010-12-09 12:00", "iastate/iastate_high_alt_sounding.yaml"): ("ok", "", 132, 130, 2, 0),
    ("iastate", OUN, "2011-04-14 18:00", "iastate/iastate_sounding_with_nans.yaml"): ("ok", "", 83, 81, 1, 1),
    ("iastate", BOI, "2010-12-09 01:00", "iastate/iastate_no_data.yaml"): ("missing", "", 0, 0, 0, 0),
    ("igra2", BRW, "2010-06-01 00:00", "igra2/igra2_sounding.yaml"): ("ok", "", 158, 158, 0, 0),
}


@pytest.mark.parametrize("case", list(CASSETTE_OUTCOMES), ids=lambda c: c[3])
def test_every_recorded_service_response_completes_its_month_with_the_documented_outcome(case, cfg, fixtures_dir,
                                                                                         tmp_path):
    manifest = _month_from_cassette(*case, fixtures_dir, tmp_path, cfg)
    row = manifest.iloc[0]
    got = (row["status"], row["reason"], row["levels_in"], row["levels_kept"], row["dropped_incomplete"],
           row["dropped_not_rising"])
    assert got == CASSETTE_OUTCOMES[case]
    assert (tmp_path / case[0] / f"{pd.Timestamp(case[2]):%Y-%m}" / "manifest.csv").is_file()


def test_the_recorded_bulk_body_completes_a_month_of_every_station_in_it(cfg, fixtures_dir, tmp_path):
    """Iowa State's bulk form (every station at 500 hPa): 115 stations, one month, nothing stopped."""
    body = json.loads(_cassette_body(fixtures_dir, "iastate_all_data_single_pressure.yaml"))
    codes = [p["station"] for p in body["profiles"]]
    stations = tuple(Station(id=c, wmo=i + 1, name=c, lat=0.0, lon=0.0) for i, c in enumerate(codes))
    t = pd.Timestamp("1999-05-04 00:00")
    many = cfg.with_({"source": "real", "stations": stations,
                      "soundings": {"service": "iastate", "request_delay_s": 0.0}})
    with vcr.use_cassette(str(fixtures_dir / "iastate/iastate_all_data_single_pressure.yaml"), record_mode="none"):
        fetch = iastate.IastateFetcher(many.soundings, pressure_hpa=500)
        manifest = raw.build_soundings_month(many, "1999-05", tmp_path, fetch, progress=False, times=[t])
    assert fetch.getter.requests_sent == 1 and len(manifest) == 115
    # one level at 500 hPa is below the flight layer; the stations without a wind there are rejected for that
    reasons = manifest["reason"].value_counts().to_dict()
    assert reasons == {"top_below_layer": 110, "no_wind": 5} and (manifest["status"] == "rejected").all()
    assert set(manifest.loc[manifest["reason"] == "no_wind", "station"]) >= {"KYXY"}


@pytest.mark.parametrize("name, station, outcome", [
    ("wyoming_sounding.html", None, ("rejected", "top_below_layer")),
    ("wyoming_sounding_heights.html", None, ("ok", "")),
    ("wyoming_high_alt_sounding.html", None, ("ok", "")),
    ("wyoming_missing_station_info.html", None, ("ok", "")),
    ("wyoming_sounding_recalculate.html", None, ("rejected", "top_below_layer")),
    ("wyoming_sounding_no_station.html", MONETT, ("ok", "")),  # 1976-03-04 00Z, to 30 km; named by --station
])
def test_every_recorded_legacy_page_imports_into_a_month_with_the_documented_outcome(name, station, outcome, cfg,
                                                                                     fixtures_dir, tmp_path):
    manifest, _ = _month_from_import(fixtures_dir / "uwyo-legacy-html/extracted" / name, cfg, tmp_path, station)
    assert len(manifest) == 1 and (manifest["status"].iloc[0], manifest["reason"].iloc[0]) == outcome
    assert manifest["levels_in"].iloc[0] >= manifest["levels_kept"].iloc[0] > 0


def test_the_legacy_no_data_page_is_an_import_error_naming_the_service_reason(fixtures_dir, tmp_path):
    page = fixtures_dir / "uwyo-legacy-html/extracted/wyoming_no_data.html"
    with pytest.raises(soundings.SoundingError, match="wyoming_no_data.html: no sounding in this page: Can't get"):
        sounding_import.plan_import([page], tmp_path / "2010-12", (BOI,), (0, 12))


def test_the_tucson_month_and_the_radiowinds_table_complete_their_months(cfg, fixtures_dir, tmp_path):
    tus, plan = _month_from_import(fixtures_dir / "uwyo-text/TUS_72274_2019-09.txt", cfg, tmp_path)
    assert len(tus) == 57 and tus["status"].value_counts().to_dict() == {"ok": 56, "rejected": 1}
    sums = tus[QC_COLS].sum().to_dict()
    assert sums == {"levels_in": 7892, "levels_kept": 7735, "dropped_sentinel": 0, "dropped_incomplete": 69,
                    "dropped_duplicate": 6, "dropped_descent": 3, "dropped_not_rising": 79, "winds_blanked": 0,
                    "wind_spikes": 0}
    odd = tus[tus["status"] == "rejected"].iloc[0]
    assert (odd["time"], odd["reason"]) == (pd.Timestamp("2019-09-23 00:00"), "top_below_layer")
    df = soundings.read_canonical(tus_path := tmp_path / "TUS_72274_2019-09" / "2019-09" / odd["file"])
    assert df["u_ms"].notna().sum() > 0 and df.loc[df["u_ms"].notna(), "height_m"].max() < LAYER[0]
    assert tus_path.with_suffix(".qc.json").is_file()
    hilo, _ = _month_from_import(fixtures_dir / "radiowinds/HILO-Nov-1-2023-00z-WYOMING.csv", cfg, tmp_path, ITO)
    assert list(hilo["status"]) == ["ok"] and hilo[["levels_in", "levels_kept"]].iloc[0].tolist() == [162, 162]


# --------------------------------------------------------------------------- a bulk body with every flaw


def _cassette_body(fixtures_dir: Path, name: str) -> str:
    data = yaml.safe_load((fixtures_dir / "iastate" / name).read_text())
    return data["interactions"][0]["response"]["body"]["string"]


T_BULK = pd.Timestamp("2010-12-09 12:00")
BULK = {code: Station(id=code[1:], wmo=70000 + k, name=code, lat=40.0, lon=-100.0 - k, elevation_m=874)
        for k, code in enumerate(("KBOI", "KSNT", "KSTB", "KDSC", "KNWD", "KABS"))}


def _bulk_body(fixtures_dir: Path) -> tuple[str, dict[str, list[int]]]:
    """Iowa State's bulk body at 2010-12-09 12Z, built from the recorded responses.

    The recorded BOI ascent to 32 km (`iastate_high_alt_sounding.yaml`) is the profile of KBOI as
    recorded and, with one flaw each, of KSNT (a wind-only level whose pressure is the sentinel
    9999.9 hPa), KSTB (a level near the top at the previous pressure 30 m lower), KDSC (six levels
    of the descent after burst appended) and KNWD (direction and speed null everywhere: no wind);
    the recorded bulk body (every station at 500 hPa, 1999-05-04 00Z, its bare NaN tokens kept)
    supplies the other 115 stations, re-dated to 2010-12-09 12Z. KABS is configured but absent.
    Returns the body (bare NaN tokens, as the service writes them) and, per code, the indices of
    the profile's levels that came from the recorded ascent (the ones QC must keep).
    """
    boi = json.loads(_cassette_body(fixtures_dir, "iastate_high_alt_sounding.yaml"))["profiles"][0]
    bulk = json.loads(_cassette_body(fixtures_dir, "iastate_all_data_single_pressure.yaml"))
    levels = boi["profile"]
    n = len(levels)
    real = list(range(n))
    profiles, origin = [], {}

    def add(code, profile, kept):
        profiles.append({"station": code, "valid": "2010-12-09T12:00:00Z", "profile": profile})
        origin[code] = kept

    add("KBOI", copy.deepcopy(levels), real)
    k = 40  # a wind-only level between two recorded ones
    wind_only = {"pres": 9999.9, "hght": (levels[k]["hght"] + levels[k + 1]["hght"]) / 2, "tmpc": None, "dwpc": None,
                 "drct": 250.0, "sknt": 60.0}
    add("KSNT", [*copy.deepcopy(levels[:k + 1]), wind_only, *copy.deepcopy(levels[k + 1:])],
        [*range(k + 1), *range(k + 2, n + 1)])
    top = n - 6  # a level repeating the previous pressure, 30 m lower, near the top
    back = dict(levels[top], hght=levels[top]["hght"] - 30.0, drct=10.0, sknt=3.0)
    add("KSTB", [*copy.deepcopy(levels[:top + 1]), back, *copy.deepcopy(levels[top + 1:])],
        [*range(top + 1), *range(top + 2, n + 1)])
    descent = [dict(levels[n - 1 - j], hght=levels[n - 1 - j]["hght"] - 55.0, drct=200.0, sknt=20.0)
               for j in range(1, 7)]
    add("KDSC", [*copy.deepcopy(levels), *descent], real)
    add("KNWD", [dict(lv, drct=None, sknt=None) for lv in levels], [])
    for prof in bulk["profiles"]:
        if prof["station"] not in origin:
            add(prof["station"], prof["profile"], None)
    return json.dumps({"profiles": profiles}, allow_nan=True), origin


def _bulk_cassette(fixtures_dir: Path, tmp_path: Path, body: str) -> Path:
    """A cassette answering the bulk request at T_BULK with `body`, in the recorded cassette's form."""
    data = yaml.safe_load((fixtures_dir / "iastate" / "iastate_all_data_single_pressure.yaml").read_text())
    interaction = data["interactions"][0]
    interaction["request"]["uri"] = f"{iastate.endpoint_url()}?ts={T_BULK:%Y%m%d%H}00"
    interaction["response"]["body"]["string"] = body
    interaction["response"]["headers"].pop("Content-Length", None)
    path = tmp_path / "bulk.yaml"
    path.write_text(yaml.safe_dump({**data, "interactions": [interaction]}))
    return path


def _refused_cassette(fixtures_dir: Path, tmp_path: Path) -> Path:
    path = _bulk_cassette(fixtures_dir, tmp_path, '{"error": "authentication required"}')
    data = yaml.safe_load(path.read_text())
    data["interactions"][0]["response"]["status"] = {"code": 401, "message": "Unauthorized"}
    path.write_text(yaml.safe_dump(data))
    return path


def _bulk_cfg(cfg):
    return cfg.with_({"source": "real", "stations": tuple(BULK.values()),
                      "soundings": {"service": "iastate", "request_delay_s": 0.0, "retries": 0, "backoff_s": 0.0}})


def _independent_winds(profile: list[dict], kept: list[int]) -> pd.DataFrame:
    """Height (m), u and v (m/s) of the levels `kept` that have a height and a wind, straight from the JSON."""
    rows = [profile[i] for i in kept]
    rows = [r for r in rows if r["hght"] is not None and r["drct"] is not None and r["sknt"] is not None
            and r["drct"] == r["drct"] and r["sknt"] == r["sknt"]]
    speed = np.array([r["sknt"] for r in rows]) * 1852.0 / 3600.0
    rad = np.radians([r["drct"] for r in rows])
    return pd.DataFrame({"height_m": [float(r["hght"]) for r in rows], "u_ms": -speed * np.sin(rad),
                         "v_ms": -speed * np.cos(rad)})


def test_a_bulk_body_with_the_flaws_of_real_archives_completes_the_month(cfg, fixtures_dir, tmp_path, capsys):
    body, origin = _bulk_body(fixtures_dir)
    assert "NaN" in body and len(json.loads(body)["profiles"]) == 5 + 115 - 1  # KBOI replaces the 500 hPa one
    bulk_cfg = _bulk_cfg(cfg)
    out = tmp_path / "2010-12"
    with vcr.use_cassette(str(_bulk_cassette(fixtures_dir, tmp_path, body)), record_mode="none"):
        fetch = raw.fetcher_for(bulk_cfg)
        manifest = raw.build_soundings_month(bulk_cfg, "2010-12", out, fetch, progress=False, times=[T_BULK])
    assert fetch.getter.requests_sent == 1 and (out / "manifest.csv").is_file()
    m = manifest.set_index("station")
    assert m.loc["BOI", "status"] == "ok" and m.loc["BOI", "dropped_incomplete"] == 2
    assert (m.loc["SNT", "status"], m.loc["SNT", "dropped_sentinel"]) == ("ok", 1)
    assert (m.loc["STB", "status"], m.loc["STB", "dropped_not_rising"]) == ("ok", 1)
    assert (m.loc["DSC", "status"], m.loc["DSC", "dropped_descent"]) == ("ok", 6)
    assert (m.loc["NWD", "status"], m.loc["NWD", "reason"]) == ("rejected", "no_wind")
    assert m.loc["NWD", "file"] == "NWD/2010120912.rejected" and m.loc["NWD", "levels_in"] == 132
    assert m.loc["ABS", "status"] == "missing" and "has no station ABS" in (out / "ABS/2010120912.missing").read_text()
    for sid in ("SNT", "STB", "DSC"):
        assert m.loc[sid, "levels_kept"] == m.loc["BOI", "levels_kept"] and m.loc[sid, "levels_in"] > 132
    assert soundings.read_rejected(out / "NWD/2010120912.rejected")[0] == "no_wind"
    # the winds of every kept level equal an independent parse of the body
    profiles = {p["station"]: p["profile"] for p in json.loads(body)["profiles"]}
    reference = soundings.read_canonical(out / "BOI/2010120912.csv")
    for code in ("KBOI", "KSNT", "KSTB", "KDSC"):
        sid = BULK[code].id
        ours = soundings.read_canonical(out / sid / "2010120912.csv")
        want = _independent_winds(profiles[code], origin[code])
        got = ours[ours["u_ms"].notna()].reset_index(drop=True)
        np.testing.assert_array_equal(got["height_m"], want["height_m"])
        # 7 significant digits in the CSV; KNOT_MS 0.514444 is 1852/3600 to 9e-7
        np.testing.assert_allclose(got[["u_ms", "v_ms"]], want[["u_ms", "v_ms"]], rtol=2e-6, atol=1e-5)
        assert ours.drop(columns=["station", "wmo", "latitude", "longitude"]).equals(
            reference.drop(columns=["station", "wmo", "latitude", "longitude"]))
    assert "1 rejected (1 no wind), 1 missing of 6" in capsys.readouterr().out


def test_a_body_that_is_not_the_service_format_stops_the_month_naming_the_request(cfg, fixtures_dir, tmp_path):
    page = "<html><head><title>502 Bad Gateway</title></head><body>nginx</body></html>"
    bulk_cfg = _bulk_cfg(cfg)
    with vcr.use_cassette(str(_bulk_cassette(fixtures_dir, tmp_path, page)), record_mode="none"):
        with pytest.raises(raw.SoundingFetchError,
                           match=r"sounding BOI \(70000\) 2010-12-09 12Z: Iowa State RAOB archive 2010-12-09 12Z "
                                 r"\(all stations\) \(http.*raob.py\): not JSON"):
            raw.build_soundings_month(bulk_cfg, "2010-12", tmp_path / "m", raw.fetcher_for(bulk_cfg), progress=False,
                                      times=[T_BULK])
    assert not (tmp_path / "m/manifest.csv").exists() and not list((tmp_path / "m").glob("*/*"))


# --------------------------------------------------------------------------- the offline quirks


def _offline_text(cfg, rate, station, time):
    return offline.sounding_csv_text(cfg.with_("offline.sounding_quirk_rate", rate), station, time)


@pytest.mark.parametrize("kind", offline.QUIRKS)
def test_each_offline_quirk_is_undone_by_the_qc_on_the_levels_it_did_not_touch(cfg, kind):
    from hab.core.rng import generator

    station, time = cfg.stations[0], pd.Timestamp("2023-07-03 12:00")
    text = _offline_text(cfg, 0.0, station, time)
    clean = uwyo.parse_csv_text(text, station, time)
    quirked_text = offline.add_quirk(text, kind, generator(7, "quirk test", kind))
    assert quirked_text != text
    quirked = uwyo.parse_csv_text(quirked_text, station, time)
    report = quirked.attrs["qc"]
    if kind == "early_burst":
        assert qc.assess(quirked, LAYER)[0] == "top_below_layer"
        assert quirked.equals(clean[clean["height_m"] < offline.EARLY_BURST_M].reset_index(drop=True))
        return
    assert qc.assess(quirked, LAYER) == ("", "") and len(quirked) == len(clean)
    touched = quirked.index[quirked["u_ms"].isna() & clean["u_ms"].notna()]
    assert len(touched) == (1 if kind == "wind_spike" else 0) and report.winds_blanked == len(touched)
    assert quirked.drop(index=touched).equals(clean.drop(index=touched))
    rule = {"duplicate": "duplicate", "step_back": "not_rising", "descent": "descent", "sentinel": "sentinel"}.get(kind)
    if rule:
        assert report.dropped[rule] >= 1 and sum(report.dropped.values()) == report.dropped[rule]


def test_offline_quirks_come_at_their_rate_from_their_own_generator(cfg):
    station = cfg.stations[1]
    times = pd.date_range("2023-07-01", periods=80, freq="12h")
    plain = [_offline_text(cfg, 0.0, station, t) for t in times]
    always = [_offline_text(cfg, 1.0, station, t) for t in times]
    default = [_offline_text(cfg, cfg.offline.sounding_quirk_rate, station, t) for t in times]
    assert cfg.offline.sounding_quirk_rate == 0.03
    present = [i for i, t in enumerate(plain) if t is not None]
    assert all(always[i] != plain[i] for i in present)  # rate 1: every ascent has one quirk
    assert [t is None for t in always] == [t is None for t in plain]  # quirks never change which ascents exist
    changed = sum(default[i] != plain[i] for i in present)
    assert 0 <= changed <= 8 and default == [_offline_text(cfg, 0.03, station, t) for t in times]
    assert offline.sounding_quirk(0.0, np.random.default_rng(0)) is None
    rng = np.random.default_rng(0)
    draws = [offline.sounding_quirk(0.5, rng) for _ in range(400)]
    assert 150 < sum(d is not None for d in draws) < 250 and set(draws) == {None, *offline.QUIRKS}


def test_an_offline_month_with_quirks_reports_them_in_the_manifest_table_and_summary(cfg, tmp_path, capsys):
    month = "2023-07"
    quirky = cfg.with_("stations", cfg.stations[:3], "offline.sounding_quirk_rate", 0.5)
    times = pd.date_range("2023-07-01", periods=12, freq="12h")
    manifest = raw.build_soundings_month(quirky, month, tmp_path, raw.fetcher_for(quirky), progress=False, times=times)
    ok = manifest["status"] == "ok"
    assert (manifest["levels_kept"] < manifest["levels_in"]).sum() > 3
    assert (manifest.loc[ok, "levels_kept"] == manifest.loc[ok, "rows"]).all()
    table = qc.station_table(soundings.read_manifest(tmp_path / "manifest.csv"), month)
    assert list(table.columns) == qc.TABLE_COLUMNS and list(table["station"]) == [s.id for s in quirky.stations]
    assert (table["ok"] + table["rejected"] + table["missing"] == table["ascents"]).all()
    assert table[[f"dropped_{r}" for r in qc.LEVEL_RULES]].to_numpy().sum() + table["winds_blanked"].sum() > 0
    assert int(table["rejected"].sum()) == int((manifest["status"] == "rejected").sum())
    assert "with levels dropped" in capsys.readouterr().out
    from hab.report.plots.soundings import plot_soundings_qc

    written, tops = raw.write_qc_table([tmp_path / "manifest.csv"], [month], tmp_path / "qc.csv")
    back = pd.read_csv(tmp_path / "qc.csv")
    assert list(back.columns) == qc.TABLE_COLUMNS and back["ascents"].tolist() == written["ascents"].tolist()
    assert len(tops) == int(ok.sum()) and tops.groupby("station")["top_height_m"].median().to_dict() == \
        dict(zip(written["station"], written["median_top_m"], strict=True))
    plot_soundings_qc(written, tops, LAYER, tmp_path / "qc.png")
    assert (tmp_path / "qc.png").read_bytes()[:4] == b"\x89PNG"


def test_the_summary_says_how_many_ascents_were_rejected_and_why():
    rows = [{"station": "TUS", "wmo": 1, "time": pd.Timestamp("2023-07-01") + pd.Timedelta(hours=12 * k),
             "status": s, "rows": 50, "top_height_m": 28000.0, "file": "x", "levels_in": 52, "levels_kept": lk,
             "reason": r} for k, (s, r, lk) in enumerate([("ok", "", 52), ("ok", "", 50), ("rejected", "no_wind", 50),
                                                           ("rejected", "top_below_layer", 50),
                                                           ("rejected", "no_wind", 50), ("missing", "", 0)])]
    text = raw.summary(pd.DataFrame(rows), "2023-07")
    assert text.splitlines()[0].startswith("soundings 2023-07: 2 ok (1 with levels dropped), 3 rejected "
                                           "(2 no wind, 1 top below the flight layer), 1 missing of 6")
    assert "TUS 2/6" in text


def test_a_manifest_from_before_the_qc_columns_still_reads(tmp_path):
    path = tmp_path / "manifest.csv"
    path.write_text("station,wmo,time,status,rows,top_height_m,file\n"
                    "TUS,72274,2023-07-01T00:00:00,ok,120,28000,TUS/2023070100.csv\n"
                    "TUS,72274,2023-07-01T12:00:00,missing,0,,TUS/2023070112.missing\n")
    df = soundings.read_manifest(path)
    assert df["levels_in"].tolist() == [120, 0] and df["dropped_descent"].tolist() == [0, 0]
    assert df["reason"].tolist() == ["", ""] and np.isnan(df["top_height_m"].iloc[1])
    with pytest.raises(RejectedAscent, match="no usable level"):
        soundings.canonical_frame(_levels(pressure_hpa=[9999.9], height_m=[100], speed=[1], direction_deg=[1]),
                                  station="TUS", wmo=None, latitude=0, longitude=0, time=pd.Timestamp("2023-07-01"),
                                  launch_time=None, speed_unit="m/s", source="x", sentinels=(9999.9,))


def test_a_refused_authentication_stops_the_month_naming_the_request(cfg, fixtures_dir, tmp_path):
    bulk_cfg = _bulk_cfg(cfg)
    with vcr.use_cassette(str(_refused_cassette(fixtures_dir, tmp_path)), record_mode="none"):
        with pytest.raises(raw.SoundingFetchError, match=r"sounding BOI \(70000\) 2010-12-09 12Z: .*401"):
            raw.build_soundings_month(bulk_cfg, "2010-12", tmp_path / "m", raw.fetcher_for(bulk_cfg), progress=False,
                                      times=[T_BULK])
    assert not (tmp_path / "m/manifest.csv").exists()


# --------------------------------------------------------------------------- the rules at their bounds


def test_the_physical_ranges_and_wind_bounds_are_inclusive_where_documented():
    lv = _levels(pressure_hpa=[0.0, 0.1, 1100.0, 1100.1, 500, 500, 500, 500],
                 height_m=[1000, 1000, 1000, 1000, -500.0, -500.1, 60000.0, 60000.1])
    after = qc.sentinel_values(lv, ())
    # pressure in (0, 1100] hPa, height in [-500, 60000] m
    assert qc.keep_not_sentinel(lv, after).tolist() == [False, True, True, False, True, False, True, False]
    # a sentinel blanks any field it is in, a value outside the ranges only pressure and height
    t = _levels(pressure_hpa=[900, 800], height_m=[1000, 2000], temperature_c=[-8888.0, 1200.0], speed=[-9999.0, 70000.0])
    got = qc.sentinel_values(t, qc.SENTINELS["igra2"])
    assert np.isnan(got["temperature_c"][0]) and got["temperature_c"][1] == 1200.0
    assert np.isnan(got["speed"][0]) and got["speed"][1] == 70000.0
    assert got["pressure_hpa"].tolist() == [900, 800] and got["height_m"].tolist() == [1000, 2000]
    # Iowa State's three sentinels (docs/soundings-qc.md) blank any field, the pressure's 9999.9 included
    ia = _levels(pressure_hpa=[900, 800, 700], height_m=[1000, 2000, 3000], temperature_c=[9999.9, 99999.0, -9999.0],
                 dewpoint_c=[9999.8, 99998.0, -9998.0])
    got = qc.sentinel_values(ia, qc.SENTINELS["iastate"])
    assert np.isnan(got["temperature_c"]).all() and got["dewpoint_c"].tolist() == [9999.8, 99998.0, -9998.0]
    speed = np.array([0.0, 120.0, 120.01, -0.01, 10.0, 10.0, 10.0, 10.0, np.nan])
    direction = np.array([0.0, 360.0, 10.0, 10.0, -0.01, 360.01, 180.0, np.nan, 90.0])
    assert qc.wind_out_of_bounds(speed, direction).tolist() == [False, False, True, True, True, True, False, False,
                                                                 False]


def test_duplicates_descent_and_rising_on_short_and_edge_cases():
    one = _levels(pressure_hpa=[900], height_m=[1000])
    for rule in (qc.keep_first_of_duplicates, qc.keep_before_descent, qc.keep_rising):
        assert rule(one).tolist() == [True]
        assert rule(_levels(pressure_hpa=[], height_m=[])).tolist() == []
    # NaN equals NaN for duplicates; the later of two equal levels goes, wherever it is
    dup = _levels(pressure_hpa=[900, 800, 900, 700], height_m=[1000, 2000, 1000, 3000], temperature_c=[1, 2, 1, 3])
    assert qc.keep_first_of_duplicates(dup).tolist() == [True, True, False, True]
    assert qc.keep_first_of_duplicates(_levels(pressure_hpa=[900, 800], height_m=[1000, 2000])).tolist() == [True, True]
    assert qc.keep_first_of_duplicates(_levels(pressure_hpa=[900, 900], height_m=[1000, 1000])).tolist() == [True, False]
    assert qc.keep_first_of_duplicates(_levels(pressure_hpa=[900, 800, 800], height_m=[1000, 2000, 2000])).tolist() == [
        True, True, False]
    # the highest level last: no tail, nothing dropped; a tail at the top's height or pressure is no descent
    assert qc.keep_before_descent(_levels(pressure_hpa=[900, 500, 100], height_m=[1000, 5000, 16000])).all()
    assert qc.keep_before_descent(_levels(pressure_hpa=[900, 100, 100], height_m=[1000, 16000, 15000])).tolist() == [
        True, True, False]  # the same pressure below the top: the descent begins
    assert qc.keep_before_descent(_levels(pressure_hpa=[900, 100, 90], height_m=[1000, 16000, 15000])).all()
    assert qc.keep_before_descent(_levels(pressure_hpa=[900, 100, 200], height_m=[1000, 16000, 16000])).all()
    two = _levels(pressure_hpa=[100, 200], height_m=[16000, 12000])  # two levels, the second the descent
    assert qc.keep_before_descent(two).tolist() == [True, False]
    # rising: a level at the last kept level's height is dropped, at its pressure kept
    flat = _levels(pressure_hpa=[900, 800, 800, 700], height_m=[1000, 2000, 2000, 3000])
    assert qc.keep_rising(flat).tolist() == [True, True, False, True]
    assert qc.keep_rising(_levels(pressure_hpa=[900, 910, 800], height_m=[1000, 1100, 2000])).tolist() == [True, False, True]
    assert qc.keep_rising(_levels(pressure_hpa=[900, 800], height_m=[2000, 1000])).tolist() == [True, False]
    # a pressure rising by half a hectopascal is still rising
    assert qc.keep_rising(_levels(pressure_hpa=[900, 900.5, 800], height_m=[1000, 1100, 2000])).tolist() == [True, False,
                                                                                                          True]
    # heights rising but every pressure rising too (mixed-up columns): only the first level stands
    assert qc.keep_rising(_levels(pressure_hpa=[900, 910, 920], height_m=[1000, 1100, 1200])).tolist() == [True, False,
                                                                                                          False]


def test_clean_levels_returns_speeds_unconverted_and_a_qc_row_in_order():
    lv = _levels(pressure_hpa=[900, 500, 300], height_m=[1000, 5500, 9000], direction_deg=[90, 90, 90],
                 speed=[150.0, 240.0, 170.0])  # among fast neighbours: no spike
    kept, report = qc.clean_levels(lv, speed_factor=0.5)  # 240 units at 0.5 m/s each: 120 m/s, the bound itself
    assert kept["speed"].tolist() == [150.0, 240.0, 170.0] and report.winds_blanked == 0
    kept, report = qc.clean_levels(lv, speed_factor=0.51)
    assert np.isnan(kept["speed"][1]) and kept["speed"][[0, 2]].tolist() == [150.0, 170.0] and report.winds_blanked == 1
    assert report.wind_spikes == 0 and report.unit_suspects == 1
    assert lv["speed"][1] == 240.0  # the input is not changed
    # by default the speeds are m/s: a 100 m/s jet is no glitch
    _, default = qc.clean_levels(_levels(pressure_hpa=[200], height_m=[12000], direction_deg=[270], speed=[100.0]))
    assert default.winds_blanked == 0
    report = qc.LevelQc(levels_in=10, dropped={"sentinel": 1, "incomplete": 2, "duplicate": 0, "descent": 3,
                                               "not_rising": 1}, winds_blanked=2)
    assert report.levels_kept == 3
    assert list(report.as_row().items()) == [("levels_in", 10), ("levels_kept", 3), ("dropped_sentinel", 1),
                                             ("dropped_incomplete", 2), ("dropped_duplicate", 0),
                                             ("dropped_descent", 3), ("dropped_not_rising", 1), ("winds_blanked", 2),
                                             ("wind_spikes", 0)]
    assert qc.LevelQc(levels_in=4).as_row()["levels_kept"] == 4 and qc.LevelQc(levels_in=4).winds_blanked == 0


def test_assess_at_the_layer_bounds_and_its_sentences():
    def frame(h, wind):
        return pd.DataFrame({"height_m": np.asarray(h, dtype=float), "u_ms": np.where(wind, 1.0, np.nan)})

    # the top exactly at the bottom of the layer is in it; levels at either bound count
    assert qc.assess(frame([500, 15000], [True, True]), LAYER) == (
        "few_layer_levels", "1 wind level(s) in the flight layer (15000-26250 m); at least 3 needed")
    assert qc.assess(frame([15000, 20000, 26250], [True, True, True]), LAYER) == ("", "")
    assert qc.assess(frame([15000, 20000, 26250, 26251], [True, False, True, True]), LAYER)[0] == "few_layer_levels"
    # the highest level WITH a wind decides the top
    assert qc.assess(frame([500, 14000, 20000], [True, True, False]), LAYER) == (
        "top_below_layer", "highest wind level 14000 m is below the flight layer (15000-26250 m)")
    assert qc.assess(frame([500, 5000], [False, False]), LAYER) == ("no_wind", "no level with a wind (of 2 levels)")
    assert qc.MIN_FLIGHT_LEVELS == 3


def test_station_table_of_a_hand_made_manifest():
    def row(station, status, levels_in, kept, top, reason="", **drops):
        return {"station": station, "status": status, "levels_in": levels_in, "levels_kept": kept, "top_height_m": top,
                "reason": reason, "winds_blanked": drops.pop("winds", 0), "wind_spikes": drops.pop("spikes", 0),
                **{f"dropped_{r}": drops.get(r, 0) for r in qc.LEVEL_RULES}}

    manifest = pd.DataFrame([
        row("TUS", "ok", 50, 50, 28000.0),
        row("TUS", "ok", 50, 47, 30000.0, descent=2, not_rising=1, winds=1, spikes=1),
        row("TUS", "rejected", 60, 60, np.nan, "wrong_unit", winds=9),
        row("TUS", "rejected", 40, 38, 14000.0, "top_below_layer", sentinel=2),
        row("TUS", "missing", 0, 0, np.nan),
        row("OUN", "rejected", 10, 10, np.nan, "no_wind", winds=3),
        row("OUN", "ok", 60, 59, 26000.0, duplicate=1),
        row("OUN", "rejected", 5, 0, np.nan, "no_levels", incomplete=5),
    ])
    t = qc.station_table(manifest, "2023-07")
    assert list(t.columns) == qc.TABLE_COLUMNS and t["station"].tolist() == ["TUS", "OUN"]  # the manifest's order
    tus, oun = t.iloc[0], t.iloc[1]
    assert (tus["month"], tus["ascents"], tus["ok"], tus["ok_with_drops"], tus["rejected"], tus["missing"]) == (
        "2023-07", 5, 2, 1, 2, 1)
    assert tus["usable_share"] == pytest.approx(0.4) and oun["usable_share"] == pytest.approx(1 / 3)
    assert oun["ok_with_drops"] == 1 and oun["ok"] == 1  # its one ok ascent lost a level
    assert (tus["rejected_top_below_layer"], tus["rejected_no_wind"], tus["rejected_no_levels"],
            tus["rejected_wrong_unit"]) == (1, 0, 0, 1)
    assert (oun["rejected_no_wind"], oun["rejected_no_levels"], oun["rejected_few_layer_levels"]) == (1, 1, 0)
    assert (tus["levels_in"], tus["levels_kept"], tus["dropped_sentinel"], tus["dropped_descent"],
            tus["dropped_not_rising"], tus["winds_blanked"], tus["wind_spikes"]) == (200, 195, 2, 2, 1, 10, 1)
    assert (oun["levels_in"], oun["levels_kept"], oun["dropped_duplicate"], oun["dropped_incomplete"],
            oun["winds_blanked"]) == (75, 69, 1, 5, 3)
    assert tus["median_top_m"] == 29000.0 and oun["median_top_m"] == 26000.0  # of the ok ascents only
    none_ok = qc.station_table(manifest[manifest["station"] == "TUS"].assign(status="missing"), "2023-07").iloc[0]
    assert none_ok["ok"] == 0 and np.isnan(none_ok["median_top_m"]) and none_ok["usable_share"] == 0.0
