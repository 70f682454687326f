"""The real-data check (hab.score.real_check) on the vendored real pages and tables."""

from __future__ import annotations

import gzip
import re
import shutil
from pathlib import Path

import pandas as pd
import pytest

from hab.core.config import load_config
from hab.score import real_check
from hab.sources.soundings import SoundingError

ROOT = Path(__file__).resolve().parents[1]
TUCSON = ROOT / "resources" / "real" / "tucson"
RADIOWINDS = ROOT / "resources" / "real" / "radiowinds"
SEPTEMBER = ROOT / "tests" / "fixtures" / "uwyo-text" / "TUS_72274_2019-09.txt"
_TITLE = re.compile(r"^\s*72274 TUS Tucson Observations at (\d\d)Z", re.M)


@pytest.fixture(scope="module")
def cfg():
    return load_config()


def test_every_ascent_of_the_sixteen_pages_is_accounted_for(cfg) -> None:
    pages = real_check.read_pages(TUCSON, cfg).pages.set_index("page")
    assert len(pages) == 16
    for path in sorted(TUCSON.glob("*.txt.gz")):
        hours = _TITLE.findall(gzip.decompress(path.read_bytes()).decode())
        row = pages.loc[path.name]
        assert row.ascents == len(hours), path.name
        assert row.used + row.rejected + row.skipped == row.ascents
        assert row.skipped == sum(h not in ("00", "12") for h in hours)
        assert row.station == "TUS" and row.month == path.name[10:17]
    assert pages["used"].sum() == 953


def test_folders_without_pages_or_tables_are_clear_errors(tmp_path: Path, cfg) -> None:
    with pytest.raises(FileNotFoundError, match=r"no such folder of sounding pages \(config real.soundings_dir\)"):
        real_check.page_files(tmp_path / "nowhere")
    (tmp_path / "notes.md").write_text("not a page")
    with pytest.raises(FileNotFoundError, match="no UWyo TEXT:LIST page"):
        real_check.page_files(tmp_path)
    with pytest.raises(FileNotFoundError, match="no RadioWinds table"):
        real_check.era5_table(tmp_path, cfg)


def test_a_cut_gzip_page_is_an_error_naming_it(tmp_path: Path, cfg) -> None:
    raw = (TUCSON / "TUS_72274_2016-01.txt.gz").read_bytes()
    cut = tmp_path / "TUS_72274_2016-01.txt.gz"
    cut.write_bytes(raw[: len(raw) // 2])
    with pytest.raises(SoundingError, match=r"TUS_72274_2016-01.txt.gz: a gzip file that cannot be read to its end"):
        real_check.read_pages(tmp_path, cfg)


@pytest.mark.slow
def test_the_check_reads_whatever_pages_and_tables_the_folders_hold(tmp_path: Path, cfg) -> None:
    pages, tables = tmp_path / "pages", tmp_path / "tables"
    pages.mkdir()
    tables.mkdir()
    for name in ("TUS_72274_2016-07.txt.gz", "TUS_72274_2017-07.txt.gz"):
        shutil.copy(TUCSON / name, pages)
    for name in ("SLC-2023-radiosonde.csv", "SLC-2023-era5.csv"):
        text = (RADIOWINDS / name).read_text().splitlines()
        (tables / name).write_text("\n".join([text[0], *(line for line in text[1:] if line.startswith("2023-07"))]))
    cfg = cfg.with_("real.soundings_dir", str(pages), "real.radiowinds_dir", str(tables))
    out = {k: tmp_path / f"{k}.csv" for k in ("pages", "clim", "compare", "era5")}
    real_check.run_real_check(cfg, out["pages"], out["clim"], out["compare"], out["era5"])
    compare = pd.read_csv(out["compare"])
    assert set(compare["month"]) == {7} and set(compare["real_years"]) == {2}
    era5 = pd.read_csv(out["era5"])
    assert set(era5["month"]) == {"2023-07"} and set(era5["source"]) == {"real", "offline"}
    # a new page dropped in (another month) is read with no code change
    shutil.copy(SEPTEMBER, pages)
    real_check.run_real_check(cfg, out["pages"], out["clim"], out["compare"], out["era5"])
    assert set(pd.read_csv(out["compare"])["month"]) == {7, 9}
    assert len(pd.read_csv(out["pages"])) == 3
