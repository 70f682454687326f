"""Building a month of raw data: resumable soundings with manifest, atomic ERA5, offline wiring."""

from __future__ import annotations

import dataclasses
import shutil
import sys
import types

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from hab.sources import raw, soundings
from hab.sources.era5 import Era5Error, open_canonical
from hab.sources.soundings import NoSounding, canonical_frame

MONTH = "2023-02"  # 28 days x 2 hours = 56 ascents per station


@pytest.fixture
def small(cfg):
    return dataclasses.replace(cfg, stations=cfg.stations[:2], months=(MONTH,))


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
    assert "soundings 2023-02: 110 ok, 2 missing of 112" in text and f"{tus.id} 55/56" in text


def test_an_interrupted_month_resumes_without_asking_again(small, tmp_path):
    out = tmp_path / MONTH
    broken = Fetch(fail_at=70)
    with pytest.raises(raw.SoundingFetchError, match=r"sounding FGZ \(72376\) 2023-02-07 12Z: network unreachable"):
        raw.build_soundings_month(small, MONTH, out, broken, progress=False)
    assert not (out / "manifest.csv").exists()  # the month is not marked done
    done = list(out.glob("*/*.csv")) + list(out.glob("*/*.missing"))
    assert len(done) == 69
    assert not [p for p in out.rglob(".*") if p.name != "provenance.txt" and p.name.startswith(".")]
    again = Fetch()
    manifest = raw.build_soundings_month(small, MONTH, out, again, progress=False)
    assert len(again.calls) == 2 * 56 - 69 and again.calls[0] == ("FGZ", pd.Timestamp("2023-02-07 12:00"))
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


def test_offline_ascents_made_with_another_seed_are_rebuilt(small, tmp_path):
    raw.build_soundings_month(small, MONTH, tmp_path, Fetch(), progress=False)
    other = dataclasses.replace(small, seed=small.seed + 1)
    fetch = Fetch()
    raw.build_soundings_month(other, MONTH, tmp_path, fetch, progress=False)
    assert len(fetch.calls) == 112
    real = dataclasses.replace(small, source="real")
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


# --------------------------------------------------------------------------- Snakemake


@pytest.mark.slow
def test_snakemake_raw_target_builds_offline_then_has_nothing_to_do(tmp_path):
    """The raw rules on one month and two stations; a rerun is a no-op, a lost ascent is refetched."""
    import subprocess

    import yaml

    from hab.config import DEFAULT_CONFIG, REPO_ROOT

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
