"""Building a month of raw data: resumable soundings with manifest, atomic ERA5, offline wiring."""

from __future__ import annotations

import json
import os
import shutil
import sys
import types

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from hab.core.months import month_times
from hab.sources import raw, soundings
from hab.sources.era5 import Era5Error, open_canonical
from hab.sources.retry import DownloadError
from hab.sources.soundings import NoSounding, canonical_frame

MONTH = "2023-02"  # 28 days x 2 hours = 56 ascents per station


@pytest.fixture
def small(cfg):
    return cfg.with_("stations", cfg.stations[:2], "months", (MONTH,))


def _ascent(station, time) -> pd.DataFrame:
    """A plain westerly ascent whose top depends on station and time (to tell files apart)."""
    n = 40 + (time.day % 5)
    h = np.linspace(800.0, 25000.0 + 100 * time.day, n)
    levels = pd.DataFrame({
        "pressure_hpa": 1013.25 * np.exp(-h / 7000.0), "height_m": h,
        "temperature_c": 15 - 0.0065 * np.minimum(h, 11000), "dewpoint_c": np.nan,
        "direction_deg": 270.0, "speed": 5 + h / 1000.0,
    })
    return canonical_frame(levels, station=station.id, wmo=station.wmo, latitude=station.lat,
                           longitude=station.lon, time=time, launch_time=time - pd.Timedelta("1h"),
                           speed_unit="m/s", source=f"test {station.id} {time}")


class Fetch:
    """A source whose ascents at 12Z on the 3rd are missing; `fail_at` makes call k break."""

    def __init__(self, fail_at: int | None = None):
        self.calls: list[tuple[str, pd.Timestamp]] = []
        self.fail_at = fail_at

    def __call__(self, station, time):
        self.calls.append((station.id, time))
        if self.fail_at is not None and len(self.calls) == self.fail_at:
            raise ConnectionError("network unreachable")
        if time.day == 3 and time.hour == 12:
            raise NoSounding(f"no ascent for {station.id} at {time}")
        return _ascent(station, time)


def _fake_offline(monkeypatch, **functions):
    """Stand in for hab.sources.offline with a few functions (to test OUR wiring, not the simulation)."""
    import hab.sources

    fake = types.ModuleType("hab.sources.offline")
    for name, fn in functions.items():
        setattr(fake, name, fn)
    monkeypatch.setitem(sys.modules, "hab.sources.offline", fake)
    monkeypatch.setattr(hab.sources, "offline", fake, raising=False)


def test_a_month_of_soundings_with_manifest_and_summary(small, tmp_path, capsys):
    out = tmp_path / MONTH
    fetch = Fetch()
    manifest = raw.build_soundings_month(small, MONTH, out, fetch, progress=False)
    assert len(fetch.calls) == 2 * 56
    assert len(manifest) == 2 * 56 and list(manifest.columns) == soundings.MANIFEST_COLUMNS
    assert (manifest["status"] == "missing").sum() == 2
    tus = small.stations[0]
    miss = out / tus.id / "2023020312.missing"
    assert miss.read_text().startswith("no ascent for TUS")
    df = soundings.read_canonical(out / tus.id / "2023020100.csv")
    row = manifest[(manifest["station"] == tus.id) & (manifest["time"] == pd.Timestamp("2023-02-01"))].iloc[0]
    assert row["status"] == "ok" and row["rows"] == len(df) and row["top_height_m"] == df["height_m"].iloc[-1]
    assert row["file"] == f"{tus.id}/2023020100.csv" and row["wmo"] == tus.wmo
    back = soundings.read_manifest(out / "manifest.csv")
    assert len(back) == len(manifest) and list(back["status"]) == list(manifest["status"])
    text = capsys.readouterr().out
    assert "soundings 2023-02: 110 ok (0 with levels dropped), 0 rejected, 2 missing of 112" in text
    assert f"{tus.id} 55/56" in text
    assert (back["levels_in"] == back["levels_kept"]).all() and (back.loc[back["status"] == "ok", "levels_kept"] >= 40).all()


def test_an_interrupted_month_resumes_without_asking_again(small, tmp_path):
    out = tmp_path / MONTH
    broken = Fetch(fail_at=70)
    # ascents are asked time by time, all stations of a time together: call 70 is FGZ on the 18th at 00Z
    with pytest.raises(raw.SoundingFetchError, match=r"sounding FGZ \(72376\) 2023-02-18 00Z: network unreachable"):
        raw.build_soundings_month(small, MONTH, out, broken, progress=False)
    assert not (out / "manifest.csv").exists()  # the month is not marked done
    done = list(out.glob("*/*.csv")) + list(out.glob("*/*.missing"))
    assert len(done) == 69
    assert not [p for p in out.rglob(".*") if p.name != "provenance.txt" and p.name.startswith(".")]
    again = Fetch()
    manifest = raw.build_soundings_month(small, MONTH, out, again, progress=False)
    assert len(again.calls) == 2 * 56 - 69 and again.calls[0] == ("FGZ", pd.Timestamp("2023-02-18 00:00"))
    assert len(manifest) == 112 and (manifest["status"] == "ok").sum() == 110
    third = Fetch()
    raw.build_soundings_month(small, MONTH, out, third, progress=False)
    assert third.calls == []  # everything on disk, the .missing ones included
    fourth = Fetch()
    raw.build_soundings_month(small, MONTH, out, fourth, refetch_missing=True, progress=False)
    assert len(fourth.calls) == 2 and all(t.day == 3 and t.hour == 12 for _, t in fourth.calls)


def test_an_invalid_ascent_from_the_source_stops_the_month_naming_it(small, tmp_path):
    def fetch(station, time):
        df = _ascent(station, time)
        if station.id == "FGZ":
            df.loc[3, "height_m"] = 10.0
        return df

    with pytest.raises(raw.SoundingFetchError, match="sounding FGZ .* 2023-02-01 00Z"):
        raw.build_soundings_month(small, MONTH, tmp_path, fetch, progress=False)
    assert not (tmp_path / "FGZ").exists()


def test_a_scaled_ascent_is_rejected_wrong_unit_and_a_spiky_one_kept_the_month_goes_on(small, tmp_path, capsys):
    def fetch(station, time):
        if time.day == 5 and time.hour == 0:  # the whole profile 5 times too large: a wrong unit
            df = _ascent(station, time)
            levels = df[["pressure_hpa", "height_m", "temperature_c", "dewpoint_c", "direction_deg"]].assign(
                speed=df["speed_ms"] * 5.0)
            return canonical_frame(levels, station=station.id, wmo=station.wmo, latitude=station.lat,
                                   longitude=station.lon, time=time, launch_time=None, speed_unit="m/s",
                                   source=f"scaled {station.id} {time}")
        if time.day == 6 and time.hour == 0:  # two wild levels among calm ones
            df = _ascent(station, time)
            levels = df[["pressure_hpa", "height_m", "temperature_c", "dewpoint_c", "direction_deg"]].assign(
                speed=df["speed_ms"].where(~df.index.isin([2, 3]), 150.0))
            return canonical_frame(levels, station=station.id, wmo=station.wmo, latitude=station.lat,
                                   longitude=station.lon, time=time, launch_time=None, speed_unit="m/s",
                                   source=f"spiky {station.id} {time}")
        return _ascent(station, time)

    out = tmp_path / MONTH
    manifest = raw.build_soundings_month(small, MONTH, out, fetch, progress=False)
    rejected = manifest[manifest["status"] == "rejected"]
    assert len(rejected) == 2 and set(rejected["reason"]) == {"wrong_unit"} and (rejected["time"].dt.day == 5).all()
    assert len(manifest[manifest["status"] == "ok"]) == 2 * 56 - 2
    reason, message, counts = soundings.read_rejected(out / small.stations[0].id / "2023020500.rejected")
    assert reason == "wrong_unit" and message.startswith("scaled TUS") and counts["levels_in"] >= 40
    spiky = manifest[manifest["time"] == pd.Timestamp("2023-02-06 00:00")]
    assert (spiky["status"] == "ok").all() and (spiky["wind_spikes"] == 2).all() and (spiky["winds_blanked"] == 2).all()
    assert "2 rejected (2 wrong wind unit)" in capsys.readouterr().out
    table, _ = raw.write_qc_table([out / "manifest.csv"], [MONTH], tmp_path / "qc.csv")
    assert table["rejected_wrong_unit"].tolist() == [1, 1] and table["wind_spikes"].tolist() == [2, 2]
    assert table["rejected"].tolist() == [1, 1]


def test_offline_ascents_made_with_another_seed_are_rebuilt(small, tmp_path):
    raw.build_soundings_month(small, MONTH, tmp_path, Fetch(), progress=False)
    other = small.with_("seed", small.seed + 1)
    fetch = Fetch()
    raw.build_soundings_month(other, MONTH, tmp_path, fetch, progress=False)
    assert len(fetch.calls) == 112
    real = small.with_("source", "real")
    with pytest.raises(raw.SoundingFetchError, match="move it away"):
        raw.build_soundings_month(real, MONTH, tmp_path, Fetch(), progress=False)


def test_offline_fetcher_parses_the_offline_text_with_the_csv_parser(small, fixtures_dir, monkeypatch):
    body = (fixtures_dir / "uwyo-csv/extracted/wyoming_high_alt_sounding.csv").read_text()
    _fake_offline(monkeypatch, sounding_csv_text=lambda cfg, station, time: None if time.hour == 12 else body)
    fetch = raw.fetcher_for(small)
    tus = small.stations[0]
    df = fetch(tus, pd.Timestamp("2023-02-01 00:00"))
    assert df["station"].iloc[0] == "TUS" and df["time"].iloc[0] == pd.Timestamp("2023-02-01")
    assert df["height_m"].iloc[-1] > 32000
    with pytest.raises(NoSounding, match="offline"):
        fetch(tus, pd.Timestamp("2023-02-01 12:00"))


def test_the_real_offline_source_goes_through_the_csv_parser(small):
    fetch = raw.offline_fetcher(small)
    tus = small.station("TUS")
    times = pd.date_range("2023-07-01", periods=6, freq="12h")
    got = []
    for t in times:
        try:
            got.append(fetch(tus, t))
        except NoSounding:
            continue
    assert got, "every ascent of three days missing"
    df = got[0]
    assert (df["station"] == "TUS").all() and (df["wmo"] == 72274).all()
    assert df["launch_time"].iloc[0] < df["time"].iloc[0]
    assert df["height_m"].iloc[-1] > 15000 and (np.diff(df["height_m"]) > 0).all()
    again = fetch(tus, df["time"].iloc[0])
    pd.testing.assert_frame_equal(df, again)  # deterministic from the seed


# --------------------------------------------------------------------------- ERA5




def test_offline_era5_month_is_checked_before_it_gets_its_name(small, fixtures_dir, tmp_path, monkeypatch):
    euroc = fixtures_dir / "era5/euroc_2022_all_windows.nc"
    _fake_offline(monkeypatch, write_era5_month=lambda cfg, month, path: shutil.copy(euroc, path))
    out = tmp_path / "era5" / f"{MONTH}.nc"
    raw.build_era5_month(small, MONTH, out)
    assert open_canonical(out).sizes["time"] == 40  # the euroc fixture, renamed into place

    def too_few_levels(cfg, month, path):
        with xr.open_dataset(euroc) as ds:
            ds.sel(pressure_level=[1000.0]).to_netcdf(path)

    _fake_offline(monkeypatch, write_era5_month=too_few_levels)
    out2 = tmp_path / "era5" / "2023-03.nc"
    with pytest.raises(Era5Error, match="offline ERA5 .*2023-03.nc: missing pressure level"):
        raw.build_era5_month(small, "2023-03", out2)
    assert not out2.exists() and sorted(p.name for p in out2.parent.iterdir()) == [f"{MONTH}.nc"]


class CopyingCds:
    """A CDS client object (what `era5.download_month` accepts): writes a real netCDF for the request.

    The file is the recorded euroc ERA5 fixture cut to the requested levels; `fail` makes every
    call raise as an unreachable CDS would (so a test sees whether the service was asked).
    """

    def __init__(self, source, fail: bool = False):
        self.source, self.fail, self.calls = source, fail, []

    def retrieve(self, name, request, target=None):
        self.calls.append((name, request))
        if self.fail:
            raise ConnectionError("the CDS is unreachable")
        levels = [float(p) for p in request["pressure_level"]]
        with xr.open_dataset(self.source) as ds:
            ds.sel(pressure_level=levels).to_netcdf(target)


def test_a_download_survives_a_changed_seed_and_a_rerun_with_a_failing_service(small, fixtures_dir, tmp_path):
    """The store keeps the CDS file; the declared output is re-derived, the CDS not asked again."""
    real = small.with_("source", "real")
    euroc = fixtures_dir / "era5/euroc_2022_all_windows.nc"
    out = tmp_path / "data/raw/era5" / f"{MONTH}.nc"
    store_root = tmp_path / "data/raw/store"
    first = CopyingCds(euroc)
    raw.build_era5_month(real, MONTH, out, client=first, store_root=store_root)
    assert len(first.calls) == 1 and first.calls[0][1]["month"] == ["02"]
    entry = raw.era5_store_entry(real, MONTH, store_root)
    assert entry.parent == store_root / "era5" and os.path.samefile(entry, out)
    assert json.loads(entry.with_name(entry.name + ".request.json").read_text()) == raw.era5_request(real, MONTH)
    data = entry.read_bytes()

    # what Snakemake does on a rerun (changed params, "Code has changed", --forcerun): delete the output
    reseeded = real.with_("seed", real.seed + 1, "soundings.request_delay_s", 9.0)
    assert raw.era5_params(reseeded, MONTH) == raw.era5_params(real, MONTH)  # the rule would not even rerun
    out.unlink()
    down = CopyingCds(euroc, fail=True)
    raw.build_era5_month(reseeded, MONTH, out, client=down, store_root=store_root)
    assert down.calls == [] and out.read_bytes() == data and entry.read_bytes() == data
    raw.build_era5_month(reseeded, MONTH, out, client=down, store_root=store_root)  # output still there: re-derived
    assert down.calls == [] and os.path.samefile(entry, out)

    # a different request is a new entry; when its download fails nothing is left under any name
    fewer = real.with_("era5.pressure_levels_hpa", (20, 30))
    assert raw.era5_params(fewer, MONTH) != raw.era5_params(real, MONTH)
    fast_fail = fewer.with_("era5.retries", 0)
    with pytest.raises(DownloadError, match="ERA5 2023-02 from the CDS: giving up .*the CDS is unreachable"):
        raw.build_era5_month(fast_fail, MONTH, tmp_path / "other.nc", client=down, store_root=store_root)
    assert sorted(p.name for p in (store_root / "era5").iterdir() if p.suffix != ".lock") == sorted([entry.name, entry.name + ".request.json",
                                                                              raw.era5_store_entry(fewer, MONTH, store_root).name + ".request.json"])
    assert not (tmp_path / "other.nc").exists() and entry.read_bytes() == data


def test_soundings_params_ignore_spacing_and_seed_for_real_data(small):
    real = small.with_("source", "real")
    slower = real.with_("seed", 1, "soundings.request_delay_s", 5.0, "soundings.retries", 9)
    assert raw.soundings_params(slower) == raw.soundings_params(real)
    other = real.with_("soundings.service", "iastate")
    assert raw.soundings_params(other) != raw.soundings_params(real)
    assert raw.soundings_params(small) != raw.soundings_params(small.with_("seed", 1))  # offline: an input


def _complete_month(path, month="2020-02", hours=(0, 12), levels=(150, 125, 100, 70, 50, 30, 20), seed=7):
    """A small ERA5 file in the OLD CDS layout (time, level) covering lat 35..36, lon -110..-109 every day."""
    rng = np.random.default_rng(seed)
    times = month_times(month, hours)
    lat = np.arange(36.0, 34.99, -0.25)
    lon = np.arange(-110.0, -108.99, 0.25)
    shape = (len(times), len(levels), len(lat), len(lon))
    height_m = -7200.0 * np.log(np.asarray(levels, dtype=float) / 1013.25)  # near the standard atmosphere's
    z = (height_m[None, :, None, None] + rng.normal(0, 50, shape)) * 9.80665
    ds = xr.Dataset(
        {"u": (("time", "level", "latitude", "longitude"), rng.normal(10, 5, shape).astype("f4"), {"units": "m s**-1"}),
         "v": (("time", "level", "latitude", "longitude"), rng.normal(0, 5, shape).astype("f4"), {"units": "m s**-1"}),
         "z": (("time", "level", "latitude", "longitude"), z.astype("f4"), {"units": "m**2 s**-2"})},
        coords={"time": times.values, "level": np.array(levels, dtype="i4"), "latitude": lat, "longitude": lon})
    ds.to_netcdf(path)
    return ds


@pytest.fixture
def held_cfg(small):
    region = small.region.with_("lat_min", 35.0, "lat_max", 36.0, "lon_min", -110.0, "lon_max", -109.0)
    return small.with_("source", "real", "region", region, "months", ("2020-02",))


def test_a_held_complete_file_is_used_not_downloaded(held_cfg, tmp_path):
    held = tmp_path / "mine.nc"
    _complete_month(held)
    before = held.read_bytes()
    cfg = held_cfg.with_("era5.files", {"2020-02": str(held)})
    out = tmp_path / "data/raw/era5/2020-02.nc"
    never = CopyingCds(held, fail=True)
    raw.build_era5_month(cfg, "2020-02", out, client=never, store_root=tmp_path / "store")
    assert never.calls == [] and held.read_bytes() == before and not (tmp_path / "store").exists()
    got = open_canonical(out, cfg.era5.pressure_levels_hpa)
    assert got.sizes == {"time": 58, "level": 7, "latitude": 5, "longitude": 5}
    assert raw.era5_params(cfg, "2020-02").startswith(f"held {held} {len(before)} ")


def _held_error(cfg, path, month, tmp_path):
    cfg = cfg.with_("months", (month,), "era5.files", {month: str(path)})
    out = tmp_path / f"out-{month}.nc"
    with pytest.raises(Era5Error) as info:
        raw.build_era5_month(cfg, month, out)
    assert not out.exists() and not [p for p in tmp_path.iterdir() if p.name.startswith(".")]
    return str(info.value)


def test_a_held_file_that_misses_a_level_a_day_or_an_hour_says_exactly_what(held_cfg, tmp_path):
    full = tmp_path / "full.nc"
    ds = _complete_month(full)
    no20 = tmp_path / "no20.nc"
    ds.sel(level=[150, 125, 100, 70, 50, 30]).to_netcdf(no20)
    msg = _held_error(held_cfg, no20, "2020-02", tmp_path)
    assert msg.startswith(f"era5.files[2020-02] {no20} does not cover 2020-02") and "levels: 20 hPa" in msg
    holes = tmp_path / "holes.nc"
    keep = [t for t in ds["time"].to_numpy() if pd.Timestamp(t).day not in (10, 11, 12, 20)
            or pd.Timestamp(t) == pd.Timestamp("2020-02-20 00:00")]
    ds.sel(time=keep).to_netcdf(holes)
    msg = _held_error(held_cfg, holes, "2020-02", tmp_path)
    assert "times: 3 of 29 days: 2020-02-10..12; 2020-02-20 at 12Z" in msg and "levels" not in msg


def test_the_recorded_era5_files_are_clear_missing_cases(held_cfg, fixtures_dir, tmp_path):
    """euroc: hourly windows on 2022-10-13..17 (12Z each day, no 00Z), 5x5 points at 39-40 N, 9-8 W; ndrt: 2020-02-23 16Z, 30-45 N, 100-80 W (the tests' subset)."""
    euroc = fixtures_dir / "era5/euroc_2022_all_windows.nc"
    wide = held_cfg.region.with_("lat_min", 38.0, "lat_max", 41.0, "lon_min", -10.0, "lon_max", -6.0)
    msg = _held_error(held_cfg.with_("region", wide), euroc, "2022-10", tmp_path)
    assert ("times: 26 of 31 days: 2022-10-01..12, 2022-10-18..31; 2022-10-13 at 00Z; 2022-10-14 at 00Z; "
            "2022-10-15 at 00Z; 2022-10-16 at 00Z; 2022-10-17 at 00Z") in msg
    assert ("region: north of 40 N (region to 41 N); south of 39 N (region from 38 N); "
            "west of -9 E (region from -10 E); east of -8 E (region to -6 E)") in msg
    ndrt = fixtures_dir / "era5/ndrt_2020_weather_data_ERA5_new.nc"
    west = held_cfg.region.with_("lat_min", 30.0, "lat_max", 45.0, "lon_min", -125.0, "lon_max", -100.0)
    msg = _held_error(held_cfg.with_("region", west), ndrt, "2020-02", tmp_path)
    assert "times: 29 of 29 days: 2020-02-01..29" in msg and "west of -100 E (region from -125 E)" in msg
    assert "levels" not in msg  # 37 levels, the configured seven among them


def test_three_services_write_one_layout(small, fixtures_dir, tmp_path):
    """Each service's real client code, replayed from its recorded responses, fills a month the same way."""
    import vcr

    from hab.core.config import Station

    oun = Station(id="OUN", wmo=72357, name="Norman, OK", lat=35.18, lon=-97.44, elevation_m=345)
    brw = Station(id="BRW", wmo=70026, name="Utqiagvik, AK", lat=71.29, lon=-156.78, elevation_m=12)
    cases = {"uwyo": (oun, "1999-05-04 00:00", "uwyo-csv/wyoming_sounding.yaml"),
             "iastate": (oun, "1999-05-04 00:00", "iastate/iastate_sounding.yaml"),
             "igra2": (brw, "2010-06-01 00:00", "igra2/igra2_sounding.yaml")}
    layouts = {}
    for service, (station, when, cassette) in cases.items():
        t = pd.Timestamp(when)
        cfg = small.with_({"source": "real", "stations": (station,),
                           "soundings": {"service": service, "request_delay_s": 0.0}})
        out = tmp_path / service / f"{t:%Y-%m}"
        with vcr.use_cassette(str(fixtures_dir / cassette), record_mode="none"):
            manifest = raw.build_soundings_month(cfg, f"{t:%Y-%m}", out, raw.fetcher_for(cfg, tmp_path / "store"),
                                                 progress=False, times=[t])
        csv = out / station.id / f"{t:%Y%m%d%H}.csv"
        df = soundings.read_canonical(csv)
        # OUN 1999-05-04 00Z tops out at 10.5 km: written, but rejected as below the flight layer
        want = ("ok", "") if service == "igra2" else ("rejected", "top_below_layer")
        assert (manifest["status"].iloc[0], manifest["reason"].iloc[0]) == want
        assert manifest["rows"].iloc[0] == manifest["levels_kept"].iloc[0] == len(df) > 20
        assert (out / "provenance.txt").read_text() == f"real: {raw.SERVICES[service]}\n"
        assert manifest["file"].iloc[0] == f"{station.id}/{t:%Y%m%d%H}.csv"
        layouts[service] = (list(manifest.columns), csv.read_text().splitlines()[0],
                            (out / "manifest.csv").read_text().splitlines()[0])
    assert layouts["uwyo"] == layouts["iastate"] == layouts["igra2"]


def test_an_era5_file_from_before_the_store_is_adopted_then_never_downloaded(held_cfg, tmp_path, capsys):
    from hab.cli import main

    old = tmp_path / "data/raw/era5/2020-02.nc"  # as an earlier version of the era5 rule left it
    old.parent.mkdir(parents=True)
    _complete_month(old)
    store_root = tmp_path / "data/raw/store"
    entry = raw.adopt_era5(held_cfg, "2020-02", old, store_root)
    assert entry == raw.era5_store_entry(held_cfg, "2020-02", store_root)
    old.unlink()  # what the rerun of the era5 rule does first
    down = CopyingCds(entry, fail=True)
    raw.build_era5_month(held_cfg, "2020-02", old, client=down, store_root=store_root)
    assert down.calls == [] and os.path.samefile(old, entry)
    assert open_canonical(old).sizes == {"time": 58, "level": 7, "latitude": 5, "longitude": 5}
    # a file that does not cover the request is refused, and nothing enters the store
    short = tmp_path / "short.nc"
    xr.open_dataset(entry).isel(time=slice(0, 10)).to_netcdf(short)
    march = held_cfg.with_("months", ("2020-03",))
    with pytest.raises(Era5Error, match="short.nc does not cover 2020-03"):
        raw.adopt_era5(march, "2020-03", short, store_root)
    assert not raw.era5_store_entry(march, "2020-03", store_root).exists()
    cfg_file = tmp_path / "cfg.yaml"
    import yaml

    data = held_cfg.to_dict()
    cfg_file.write_text(yaml.safe_dump(data))
    assert main(["raw", "adopt-era5", "2020-02", str(short), "--root", str(tmp_path / "elsewhere"),
                 "--config", str(cfg_file)]) == 2
    assert "does not cover 2020-02" in capsys.readouterr().err


# --------------------------------------------------------------------------- Snakemake


@pytest.mark.slow
def test_snakemake_raw_target_builds_offline_then_has_nothing_to_do(tmp_path):
    """The raw rules on one month and two stations; a rerun is a no-op, a lost ascent is refetched."""
    import subprocess

    import yaml

    from hab.core.config import DEFAULT_CONFIG, REPO_ROOT

    data = yaml.safe_load(DEFAULT_CONFIG.read_text())
    data.update(months=["2023-07"], stations=data["stations"][:2])
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(data))
    cmd = [sys.executable, "-m", "snakemake", "-s", str(REPO_ROOT / "Snakefile"), "--directory", str(tmp_path),
           "--configfile", str(tmp_path / "config.yaml"), "-c2", "raw"]
    first = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert first.returncode == 0, first.stderr[-4000:]
    assert "soundings 2023-07:" in first.stdout + first.stderr
    month = tmp_path / "data/raw/soundings/2023-07"
    manifest = soundings.read_manifest(month / "manifest.csv")
    assert len(manifest) == 124 and set(manifest["station"]) == {"TUS", "FGZ"}
    assert (manifest["status"] == "ok").sum() > 100
    again = subprocess.run([*cmd, "-n"], capture_output=True, text=True, timeout=300)
    assert "Nothing to be done" in again.stdout + again.stderr
    # an ascent lost after the run is rebuilt from the same seed, byte for byte, by the month's rule
    ok = manifest[manifest["status"] == "ok"].iloc[5]
    lost = month / ok["file"]
    before = lost.read_bytes()
    lost.unlink()
    (month / "manifest.csv").unlink()
    rerun = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert rerun.returncode == 0, rerun.stderr[-4000:]
    assert lost.read_bytes() == before


@pytest.mark.slow
def test_snakemake_reruns_of_a_real_era5_month_never_ask_the_cds_again(fixtures_dir, tmp_path):
    """Downloaded once; then seed changed, forced rerun (what changed code does): no service asked.

    ERA5: the month is in the store (bought once with a fake CDS client), the runs have no CDS key.
    Soundings: every ascent of the month is on disk, so the rule writes the manifest without a request,
    and a forced rerun deletes only the manifest: the ascents are kept, byte for byte.
    """
    import subprocess

    import yaml

    from hab.core.config import DEFAULT_CONFIG, REPO_ROOT, from_dict

    data = yaml.safe_load(DEFAULT_CONFIG.read_text())
    data.update(source="real", months=["2023-07"], stations=data["stations"][:1])
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(data))
    cfg = from_dict(data)
    target = "data/raw/era5/2023-07.nc"
    manifest = "data/raw/soundings/2023-07/manifest.csv"
    month = tmp_path / "data/raw/soundings/2023-07"
    month.mkdir(parents=True)
    (month / raw.PROVENANCE).write_text(raw.provenance(cfg))
    station = cfg.stations[0]
    for t in month_times("2023-07", cfg.soundings.hours_utc):
        soundings.write_canonical(_ascent(station, t), soundings.ascent_path(month, station.id, t))
    ascents = {p: p.read_bytes() for p in month.glob("*/*.csv")}
    first = CopyingCds(fixtures_dir / "era5/euroc_2022_all_windows.nc")
    raw.build_era5_month(cfg, "2023-07", tmp_path / "first.nc", client=first, store_root=tmp_path / "data/raw/store")
    assert len(first.calls) == 1
    entry = raw.era5_store_entry(cfg, "2023-07", tmp_path / "data/raw/store")
    env = {k: v for k, v in os.environ.items() if not k.startswith("CDSAPI")}
    env["CDSAPI_RC"] = str(tmp_path / "no-cdsapirc")  # any CDS request would fail: no key

    def snakemake(*extra, configfile="config.yaml"):
        cmd = [sys.executable, "-m", "snakemake", "-s", str(REPO_ROOT / "Snakefile"), "--directory", str(tmp_path),
               "--configfile", str(tmp_path / configfile), "-c1", target, manifest, *extra]
        return subprocess.run(cmd, capture_output=True, text=True, timeout=300, env=env)

    run = snakemake()
    assert run.returncode == 0, run.stderr[-3000:]
    assert os.path.samefile(tmp_path / target, entry)
    data["seed"] += 1
    data["soundings"]["request_delay_s"] = 7.5
    (tmp_path / "reseeded.yaml").write_text(yaml.safe_dump(data))
    dry = snakemake("-n", configfile="reseeded.yaml")
    assert "Nothing to be done" in dry.stdout + dry.stderr
    forced = snakemake("--forcerun", "era5", "soundings", configfile="reseeded.yaml")  # as after "Code has changed"
    assert forced.returncode == 0, forced.stderr[-3000:]
    log = (tmp_path / "logs/era5/2023-07.log").read_text()
    assert "already downloaded" in log and os.path.samefile(tmp_path / target, entry)
    assert {p: p.read_bytes() for p in month.glob("*/*.csv")} == ascents and len(ascents) == 62
    assert (soundings.read_manifest(tmp_path / manifest)["status"] == "ok").all()
