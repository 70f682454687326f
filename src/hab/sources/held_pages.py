"""A folder of held UWyo month pages as the pipeline's sounding months, with no download.

A user who holds TEXT:LIST month pages (plain or gzipped, named ``..._YYYY-MM.txt[.gz]``, as the
vendored ``resources/real/tucson/TUS_72274_YYYY-MM.txt.gz``) drops them in one folder and names
the months in the config: `month_pages` finds each month's page (a clear error for a month, or a
whole year, without one), `import_month_page` imports it (`hab.sources.sounding_import`, the
importer of `hab soundings import`) and writes the month's manifest as the raw stage does
(`hab.sources.raw.build_soundings_month`, every time the page lacks recorded as missing).
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path

import pandas as pd

from hab.core.config import Config
from hab.core.errors import ConfigError

PAGE_SUFFIXES = (".txt", ".txt.gz")


def _page_month(name: str) -> str | None:
    """The YYYY-MM a page's file name ends with (before .txt / .txt.gz), else None."""
    m = re.search(r"(\d{4}-(0[1-9]|1[0-2]))\.txt(\.gz)?$", name)
    return m.group(1) if m else None


def month_pages(folder: str | Path, months: Sequence[str]) -> dict[str, Path]:
    """Each of `months` (YYYY-MM) -> its page in `folder` (a file ``*YYYY-MM.txt`` or ``.txt.gz``).

    ConfigError naming the folder when it does not exist, when a month has no page (listing the
    years asked for that have none at all, and the years the folder holds), or two pages."""
    root = Path(folder)
    if not root.is_dir():
        raise ConfigError(f"real.soundings_dir {root}: no such folder of UWyo month pages")
    found: dict[str, list[Path]] = {}
    for p in sorted(root.iterdir()):
        m = _page_month(p.name)
        if m is not None and p.is_file():
            found.setdefault(m, []).append(p)
    missing = [m for m in months if m not in found]
    if missing:
        held = sorted({m[:4] for m in found})
        no_year = sorted({m[:4] for m in missing} - set(held))
        years = f"; year(s) {', '.join(no_year)} have no page at all" if no_year else ""
        raise ConfigError(f"real.soundings_dir {root}: no UWyo page for month(s) {', '.join(missing)} (a file named "
                          f"*YYYY-MM.txt or *YYYY-MM.txt.gz){years}; the folder holds years "
                          f"{', '.join(held) or 'none'}")
    twice = {m: found[m] for m in months if len(found[m]) > 1}
    if twice:
        m, ps = next(iter(twice.items()))
        raise ConfigError(f"real.soundings_dir {root}: month {m} has {len(ps)} pages ({', '.join(p.name for p in ps)}); "
                          "keep one")
    return {m: found[m][0] for m in months}


def import_month_page(cfg: Config, page: str | Path, month: str, out_dir: str | Path,
                      progress: bool = False) -> pd.DataFrame:
    """Import every ascent of `month` on `page` into `out_dir` and write its manifest; return it.

    The ascents are parsed, QC'd and written by `hab.sources.sounding_import` (a rejected ascent
    costs that ascent); a nominal time (`soundings.hours_utc`) the page lacks is recorded as
    missing. SoundingError (naming the page) when no ascent of the page fits the month."""
    from hab.sources import sounding_import
    from hab.sources.raw import build_soundings_month
    from hab.sources.soundings import NoSounding, SoundingError

    page, out = Path(page), Path(out_dir)
    plan = sounding_import.plan_import([page], out, cfg.stations, cfg.soundings.hours_utc, month=month, replace=True)
    if not plan.writes and not plan.unchanged and not plan.rejected:
        raise SoundingError(f"{page}: no ascent of the page fits month {month} and the config's stations "
                            f"({', '.join(s.id for s in cfg.stations)}); skipped: {plan.skipped[:3]}")
    sounding_import.run_import(plan)

    def not_on_page(station: object, time: pd.Timestamp) -> pd.DataFrame:
        raise NoSounding(f"not on the held page {page.name}")

    (out / "manifest.csv").unlink(missing_ok=True)
    return build_soundings_month(cfg, month, out, not_on_page, refetch_missing=False, progress=progress)
