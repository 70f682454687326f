"""Held UWyo month pages as sounding months: finding each month's page, importing it with its manifest."""

from __future__ import annotations

import gzip
import shutil
from pathlib import Path

import pandas as pd
import pytest

from hab.core.config import load_config
from hab.core.errors import ConfigError
from hab.sources.held_pages import import_month_page, month_pages

ROOT = Path(__file__).resolve().parents[1]
PAGES = ROOT / "resources" / "real" / "tucson"


def tucson_config():
    """The default config with the real-winds profile merged over it."""
    return load_config(ROOT / "config" / "config.yaml", ROOT / "config" / "tucson.yaml")


def test_every_profile_month_has_its_page():
    cfg = tucson_config()
    pages = month_pages(PAGES, cfg.months)
    assert len(pages) == 16
    assert pages["2019-07"].name == "TUS_72274_2019-07.txt.gz"


def test_a_year_without_pages_is_named(tmp_path):
    with pytest.raises(ConfigError, match=r"2020-01.*year\(s\) 2020 have no page at all.*2016, 2017, 2018, 2019"):
        month_pages(PAGES, ["2019-01", "2020-01"])


def test_a_missing_folder_and_two_pages_of_one_month_are_errors(tmp_path):
    with pytest.raises(ConfigError, match="no such folder"):
        month_pages(tmp_path / "nowhere", ["2019-01"])
    for name in ("A_2019-01.txt", "B_2019-01.txt.gz"):
        (tmp_path / name).write_text("x")
    with pytest.raises(ConfigError, match="2019-01 has 2 pages"):
        month_pages(tmp_path, ["2019-01"])


def test_a_plain_page_is_found_and_a_gzipped_one_imported_with_its_manifest(tmp_path):
    cfg = tucson_config()
    plain = tmp_path / "pages" / "TUS_72274_2019-04.txt"
    plain.parent.mkdir()
    with gzip.open(PAGES / "TUS_72274_2019-04.txt.gz", "rb") as src, open(plain, "wb") as dst:
        shutil.copyfileobj(src, dst)
    assert month_pages(plain.parent, ["2019-04"]) == {"2019-04": plain}
    manifest = import_month_page(cfg, PAGES / "TUS_72274_2019-04.txt.gz", "2019-04", tmp_path / "2019-04")
    assert (tmp_path / "2019-04" / "manifest.csv").exists()
    assert len(manifest) == 60  # every 00Z/12Z time of April at the one station
    assert set(manifest["status"]) <= {"ok", "rejected", "missing"}
    ok = manifest[manifest["status"] == "ok"]
    assert len(ok) > 50
    first = pd.read_csv(tmp_path / "2019-04" / ok["file"].iloc[0])
    assert first["station"].eq("TUS").all() and first["height_m"].is_monotonic_increasing


def test_a_page_of_another_month_is_an_error(tmp_path):
    from hab.sources.soundings import SoundingError

    with pytest.raises(SoundingError, match="no ascent of the page fits month 2019-05"):
        import_month_page(tucson_config(), PAGES / "TUS_72274_2019-04.txt.gz", "2019-05", tmp_path / "2019-05")
