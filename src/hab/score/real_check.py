"""The real-data check: the offline source against real soundings and real ERA5-against-radiosonde tables.

Inputs are the folders of `real:` in the config (docs/real-data.md): UWyo TEXT:LIST month pages of
any station, months and years (`real.soundings_dir`), and RadioWinds direction tables
(`real.radiowinds_dir`). Outputs (paths from `hab.core.layout.Layout`):

- ``real_pages``: every page's ascents accounted for (used, rejected by reason, skipped by reason);
- ``real_climatology``: `hab.score.climatology` statistics per station, year and month, of the real
  pages and of the offline source's soundings at the same station and times;
- ``offline_vs_real``: per station, calendar month and statistic, the real min / median / max over
  the years beside the offline value (its ascents of those years pooled);
- ``era5_vs_radiosonde``: `hab.score.era5_check` per station and month, real tables and, for every
  config station with both tables, the offline source's counterpart at that station.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import pandas as pd
from tqdm import tqdm

from hab.core.config import Config, Station
from hab.core.months import month_times
from hab.score import climatology, era5_check
from hab.sources import radiowinds
from hab.sources.offline import ascent_frames

PAGE_SUFFIXES = (".txt", ".txt.gz", ".html", ".html.gz")
PAGE_COLUMNS = ["page", "station", "month", "ascents", "used", "rejected", "rejected_reasons", "skipped",
                "skipped_reasons"]


@dataclass
class RealPages:
    """The used ascents of a folder of pages (canonical frames) and one accounting row per page."""

    frames: list[pd.DataFrame]
    pages: pd.DataFrame


def page_files(folder: str | Path) -> list[Path]:
    """The UWyo pages in `folder` (by suffix, sorted); FileNotFoundError naming the folder if it has none."""
    folder = Path(folder)
    if not folder.is_dir():
        raise FileNotFoundError(f"{folder}: no such folder of sounding pages (config real.soundings_dir)")
    files = sorted(p for p in folder.iterdir() if p.is_file() and p.name.endswith(PAGE_SUFFIXES))
    if not files:
        raise FileNotFoundError(f"{folder}: no UWyo TEXT:LIST page ({', '.join(PAGE_SUFFIXES)}) in this folder "
                                "(config real.soundings_dir)")
    return files


def read_pages(folder: str | Path, cfg: Config) -> RealPages:
    """Every ascent of every page in `folder`, through the pipeline's parser and level QC.

    Ascents at an hour outside `soundings.hours_utc` are skipped; unusable ones (`RejectedAscent`)
    rejected with their reason; both are counted per page, so that used + rejected + skipped is the
    number of ascents on the page.
    """
    from hab.sources.uwyo import parse_text_list, read_text_maybe_gzip

    frames: list[pd.DataFrame] = []
    rows = []
    hours = set(cfg.soundings.hours_utc)
    for path in tqdm(page_files(folder), desc="real pages", unit="page", leave=False):
        rejected: list = []
        parsed = parse_text_list(read_text_maybe_gzip(path), str(path), cfg.stations, rejected=rejected)
        used, skipped = [], []
        for df in parsed:
            t = pd.Timestamp(df["time"].iloc[0])
            (used if t.hour in hours and t == t.floor("h") else skipped).append(df)
        frames.extend(used)
        stations = sorted({str(df["station"].iloc[0]) for df in parsed} | {str(e.station) for e in rejected})
        months = sorted({f"{pd.Timestamp(df['time'].iloc[0]):%Y-%m}" for df in parsed}
                        | {f"{e.time:%Y-%m}" for e in rejected if e.time is not None})
        reasons = pd.Series([e.reason for e in rejected], dtype=str).value_counts()
        rows.append({
            "page": path.name, "station": " ".join(stations), "month": " ".join(months),
            "ascents": len(parsed) + len(rejected), "used": len(used), "rejected": len(rejected),
            "rejected_reasons": "; ".join(f"{k}: {v}" for k, v in reasons.items()),
            "skipped": len(skipped),
            "skipped_reasons": (f"not a sounding hour ({', '.join(f'{h:02d}Z' for h in sorted(hours))}): {len(skipped)}"
                                if skipped else ""),
        })
    return RealPages(frames, pd.DataFrame(rows, columns=PAGE_COLUMNS))


def _station_of(frames: Sequence[pd.DataFrame], station_id: str, cfg: Config) -> Station:
    """The config station `station_id`, else one from the first ascent's reported coordinates."""
    from hab.sources.stations import find_station

    found = find_station(cfg.stations, station_id)
    if found is not None:
        return found
    df = next(f for f in frames if str(f["station"].iloc[0]) == station_id)
    return Station(id=station_id, wmo=int(df["wmo"].iloc[0]) if pd.notna(df["wmo"].iloc[0]) else 0, name="",
                   lat=float(df["latitude"].iloc[0]), lon=float(df["longitude"].iloc[0]), elevation_m=float("nan"))


def climatology_tables(pages: RealPages, cfg: Config) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(``real_climatology``, ``offline_vs_real``) for the stations and months of `pages`."""
    real = climatology.month_statistics(pages.frames, cfg)
    real.insert(0, "source", "real")
    offline_all, pooled = [], []
    for station_id in sorted(real["station"].unique()):
        station = _station_of(pages.frames, station_id, cfg)
        months = sorted({f"{pd.Timestamp(df['time'].iloc[0]):%Y-%m}" for df in pages.frames
                         if str(df["station"].iloc[0]) == station_id})
        times = [t for m in months for t in month_times(m, cfg.soundings.hours_utc)]
        frames = ascent_frames(cfg, station, tqdm(times, desc=f"offline soundings {station_id}", unit="ascent",
                                                  leave=False))
        offline_all.append(climatology.month_statistics(frames, cfg))
        pooled.append(climatology.month_statistics(frames, cfg, by_year=False))
    offline = pd.concat(offline_all, ignore_index=True)
    offline.insert(0, "source", "offline")
    per_year = pd.concat([real, offline], ignore_index=True)
    compare = climatology.compare_with_real(real, pd.concat(pooled, ignore_index=True))
    return per_year, compare


def era5_table(folder: str | Path, cfg: Config) -> pd.DataFrame:
    """``era5_vs_radiosonde``: every station-year of `folder` with both tables, and the offline
    counterpart at each of those stations that the config lists."""
    tables = radiowinds.find_tables(folder)
    if not tables:
        raise FileNotFoundError(f"{folder}: no RadioWinds table STATION-YYYY-radiosonde.csv / -era5.csv "
                                "(config real.radiowinds_dir)")
    known = {s.id: s for s in cfg.stations}
    parts = []
    for (station, _year), kinds in sorted(tables.items()):
        if set(kinds) != set(radiowinds.KINDS):
            continue
        rs = radiowinds.read_direction_table(kinds["radiosonde"])
        era5 = radiowinds.read_direction_table(kinds["era5"])
        parts.append(era5_check.station_comparison(rs, era5, cfg, "real"))
        if station in known:
            months = sorted(set(rs.times.strftime("%Y-%m")))
            off = era5_check.offline_tables(cfg, known[station], months, (rs, era5))
            parts.append(era5_check.station_comparison(*off, cfg, "offline", era5_check.forecast_columns(era5, cfg)))
    if not parts:
        raise FileNotFoundError(f"{folder}: no station has both a radiosonde and an era5 table")
    return pd.concat(parts, ignore_index=True)


CLIMATOLOGY_COLUMNS = ["source", "station", "year", "month", "statistic", "value", "n", "ascents"]
COMPARE_COLUMNS = ["station", "month", "statistic", "real_min", "real_median", "real_max", "real_years", "offline",
                   "offline_n", "inside"]
ERA5_COLUMNS = ["source", "station", "month", "statistic", "band", "value", "n"]


def run_real_check(cfg: Config, pages_out: str | Path, climatology_out: str | Path, compare_out: str | Path,
                   era5_out: str | Path) -> None:
    """Every table of the real-data check from the folders of `cfg.real`, each written atomically."""
    from hab.core.io import write_table_atomic

    pages = read_pages(cfg.real.soundings_dir, cfg)
    if not pages.frames:
        raise ValueError(f"{cfg.real.soundings_dir}: no usable ascent at {cfg.soundings.hours_utc} UTC in any page")
    per_year, compare = climatology_tables(pages, cfg)
    era5 = era5_table(cfg.real.radiowinds_dir, cfg)
    write_table_atomic(pages.pages, pages_out, PAGE_COLUMNS, "real pages table", time_columns=())
    write_table_atomic(per_year, climatology_out, CLIMATOLOGY_COLUMNS, "real climatology table", time_columns=())
    write_table_atomic(compare, compare_out, COMPARE_COLUMNS, "offline-vs-real table", time_columns=())
    write_table_atomic(era5, era5_out, ERA5_COLUMNS, "ERA5-vs-radiosonde table", time_columns=())
