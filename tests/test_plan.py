"""`hab raw plan`: CDS request sizes, sounding request counts per service, what is on disk; no network."""

from __future__ import annotations

import pandas as pd

from hab.cli import main
from hab.sources import plan, raw, soundings


def test_request_counts_and_sizes_of_the_default_config(cfg, tmp_path):
    cfg = cfg.with_("source", "real")
    p = plan.raw_plan(cfg, tmp_path)
    assert p.months == ["2023-01", "2023-04", "2023-07", "2023-10"] and p.stations == 20
    jan = p.era5[0]
    assert jan.fields == 7 * 3 * 2 * 31 == 1302  # levels x variables x hours x days
    assert jan.points == 61 * 101  # 15 deg x 25 deg at 0.25 deg, edges included
    assert jan.megabytes == 1302 * 61 * 101 * 4 / 1e6 and jan.state == "to download"
    assert p.era5[1].fields == 7 * 3 * 2 * 30
    ascents = 62 + 60 + 62 + 62
    by = {s.service: s for s in p.services}
    assert by["uwyo"].requests == 20 * ascents and by["iastate"].requests == ascents and by["igra2"].requests == 20
    assert by["uwyo"].hours == 20 * ascents * cfg.soundings.request_delay_s / 3600
    assert (by["uwyo"].per_month, by["iastate"].per_month, by["igra2"].per_month) == (1230, 62, 0)  # 246 / 4 = 61.5
    assert all(r.fields < plan.CDS_FIELD_LIMIT for r in p.era5)


def test_what_is_on_disk_is_counted(cfg, tmp_path):
    month = "2023-07"
    folder = tmp_path / "data/raw/soundings" / month
    tus = cfg.stations[0]
    soundings.write_missing(soundings.missing_path(folder, tus.id, pd.Timestamp("2023-07-01 00:00")), "none")
    soundings.missing_path(folder, tus.id, pd.Timestamp("2023-07-01 12:00")).write_text("none\n")
    (tmp_path / "data/raw/era5").mkdir(parents=True)
    (tmp_path / "data/raw/era5/2023-01.nc").write_bytes(b"x")
    real = cfg.with_("source", "real", "era5.files", {"2023-10": "/data/era5-2023-10.nc"})
    entry = raw.era5_store_entry(real, "2023-04", tmp_path / "data/raw/store")
    entry.parent.mkdir(parents=True)
    entry.write_bytes(b"x")
    p = plan.raw_plan(real, tmp_path)
    assert [r.state.split(" (")[0] for r in p.era5] == ["to download", "in store", "to download",
                                                        "held /data/era5-2023-10.nc"]
    assert "hab raw adopt-era5" in p.era5[0].state  # 2023-01.nc is there, but not this request's download
    assert p.soundings_on_disk == {"2023-01": 0, "2023-04": 0, "2023-07": 2, "2023-10": 0}
    text = plan.format_plan(p)
    assert "  2023-07: 2 of 1240" in text and "2 month(s) to download" in text
    # ascents another source made are not this config's
    (folder / raw.PROVENANCE).write_text("offline: config hash 0123\n")
    assert plan.raw_plan(real, tmp_path).soundings_on_disk["2023-07"] == 0
    assert plan.raw_plan(cfg, tmp_path).era5[0].state == "on disk (offline)"


def test_a_request_over_the_cds_limit_is_flagged(cfg, tmp_path):
    many = cfg.with_("era5.pressure_levels_hpa", tuple(range(1, 1001, 3)), "soundings.hours_utc", tuple(range(24)))
    p = plan.raw_plan(many, tmp_path)
    assert p.era5[0].fields == 334 * 3 * 24 * 31 > plan.CDS_FIELD_LIMIT
    assert "OVER THE LIMIT: split the request" in plan.format_plan(p)


def test_the_command_prints_and_writes_the_plan(tmp_path, capsys):
    out = tmp_path / "results/raw_plan.txt"
    assert main(["raw", "plan", "--root", str(tmp_path), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert printed == out.read_text()
    assert "uwyo          4920" in printed and "iastate        246" in printed and "igra2           20" in printed
