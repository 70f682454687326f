"""Building one month of raw data: ERA5 file and sounding folder, from the real or offline source.

`build_soundings_month` resumes: an ascent already on disk (``.csv`` or ``.missing``) is not
fetched again, every file is written atomically, and the manifest -- the month's "done"
marker that Snakemake tracks -- is written last.
"""

from __future__ import annotations

import shutil
import sys
from collections.abc import Callable
from pathlib import Path

import pandas as pd
from tqdm import tqdm

from hab.config import Config, Station
from hab.io import atomic_path, write_text_atomic
from hab.months import month_times
from hab.sources import era5, soundings
from hab.sources.soundings import NoSounding

Fetch = Callable[[Station, pd.Timestamp], pd.DataFrame]
PROVENANCE = "provenance.txt"


class SoundingFetchError(RuntimeError):
    """A sounding that could not be fetched (the message names station and time)."""


def offline_fetcher(cfg: Config) -> Fetch:
    """Ascents of the offline nature run, as UWyo CSV text parsed by the download's own parser."""
    from hab.sources import offline, uwyo

    def fetch(station: Station, time: pd.Timestamp) -> pd.DataFrame:
        text = offline.sounding_csv_text(cfg, station, time)
        if text is None:
            raise NoSounding("no ascent (offline source: simulated missing ascent)")
        return uwyo.parse_csv_text(text, station, time,
                                   source=f"offline sounding {station.id} {time:%Y-%m-%d %HZ}")

    return fetch


def fetcher_for(cfg: Config) -> Fetch:
    """The sounding fetcher of `cfg.source`: UWyo through siphon's session, or the offline source."""
    if cfg.source == "real":
        from hab.sources.uwyo import UwyoFetcher

        return UwyoFetcher(cfg.soundings)
    return offline_fetcher(cfg)


def provenance(cfg: Config) -> str:
    """What determines the content of a month's ascents: the source, and for offline its inputs."""
    if cfg.source == "real":
        return "real: University of Wyoming upper-air service\n"
    return f"offline: config hash {cfg.hash('source', 'seed', 'region', 'stations', 'offline')}\n"


def _reset_if_stale(cfg: Config, out_dir: Path) -> None:
    """Remove ascents made from another source/offline config, so that resuming never mixes them."""
    marker = out_dir / PROVENANCE
    want = provenance(cfg)
    have = marker.read_text() if marker.exists() else want
    if have != want:
        if "real" in (have.split(":")[0], want.split(":")[0]):
            raise SoundingFetchError(
                f"{out_dir} holds ascents from {have.strip()!r}, not {want.strip()!r}; move it away "
                "(downloaded data are never deleted automatically)")
        print(f"{out_dir}: ascents were made by {have.strip()!r}, now {want.strip()!r}: rebuilding",
              file=sys.stderr)
        for sub in out_dir.iterdir():
            if sub.is_dir():
                shutil.rmtree(sub)
        (out_dir / "manifest.csv").unlink(missing_ok=True)
    write_text_atomic(marker, want)


def build_soundings_month(
    cfg: Config,
    month: str,
    out_dir: str | Path,
    fetch: Fetch,
    refetch_missing: bool | None = None,
    progress: bool = True,
) -> pd.DataFrame:
    """Fetch every station x sounding hour of `month` into `out_dir`; return and write the manifest.

    Each ascent becomes ``{out_dir}/{station}/{YYYYMMDDHH}.csv`` (canonical, atomic) or, when
    `fetch` raises `NoSounding`, ``.missing`` with the reason. Ascents already on disk are
    kept (resumption); ``.missing`` ones are asked again only with `refetch_missing`
    (default `cfg.soundings.refetch_missing`). Any other error stops the month with a
    `SoundingFetchError` naming station and time (what was fetched so far stays). Finally
    ``manifest.csv`` (station, wmo, time, status, rows, top_height_m, file) is written
    atomically and a summary printed.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    _reset_if_stale(cfg, out_dir)
    refetch = cfg.soundings.refetch_missing if refetch_missing is None else refetch_missing
    times = month_times(month, cfg.soundings.hours_utc)
    jobs = [(s, t) for s in cfg.stations for t in times]
    rows = []
    for station, time in tqdm(jobs, desc=f"soundings {month}", unit="ascent", disable=not progress,
                              file=sys.stderr, mininterval=2.0):
        csv = soundings.ascent_path(out_dir, station.id, time)
        miss = soundings.missing_path(out_dir, station.id, time)
        df = None
        if not csv.exists() and not (miss.exists() and not refetch):
            try:
                df = fetch(station, time)
                soundings.write_canonical(df, csv)
            except NoSounding as exc:
                soundings.write_missing(miss, exc.reason)
            except Exception as exc:
                raise SoundingFetchError(f"sounding {station.id} ({station.wmo}) {time:%Y-%m-%d %HZ}: {exc}") from exc
            else:
                miss.unlink(missing_ok=True)
        elif csv.exists():
            df = soundings.read_canonical(csv)
        rows.append(_manifest_row(station, time, df, csv if df is not None else miss, out_dir))
    manifest = pd.DataFrame(rows, columns=soundings.MANIFEST_COLUMNS)
    soundings.write_manifest(manifest, out_dir / "manifest.csv")
    print(summary(manifest, month))
    return manifest


def _manifest_row(station: Station, time: pd.Timestamp, df: pd.DataFrame | None, path: Path, out_dir: Path) -> dict:
    ok = df is not None
    return {"station": station.id, "wmo": station.wmo, "time": time, "status": "ok" if ok else "missing",
            "rows": len(df) if ok else 0, "top_height_m": float(df["height_m"].iloc[-1]) if ok else float("nan"),
            "file": soundings.relpath(path, out_dir)}


def summary(manifest: pd.DataFrame, month: str) -> str:
    """A few lines: ascents ok/missing in total and per station, and the median top height (m)."""
    ok = manifest["status"] == "ok"
    lines = [f"soundings {month}: {int(ok.sum())} ok, {int((~ok).sum())} missing of {len(manifest)}; "
             f"median top {manifest.loc[ok, 'top_height_m'].median():.0f} m"]
    per = manifest.assign(ok=ok).groupby("station", sort=False)["ok"].agg(["sum", "size"])
    lines.append("  " + "  ".join(f"{st} {int(r['sum'])}/{int(r['size'])}" for st, r in per.iterrows()))
    return "\n".join(lines)


def build_era5_month(cfg: Config, month: str, out_path: str | Path) -> Path:
    """Write ``data/raw/era5/{month}.nc``: downloaded from the CDS (real) or the offline product.

    Either way the file is checked with `era5.open_canonical` (all configured levels present)
    before it gets its final name.
    """
    out_path = Path(out_path)
    if cfg.source == "real":
        return era5.download_month(cfg, month, out_path)
    from hab.sources import offline

    with atomic_path(out_path) as tmp:
        offline.write_era5_month(cfg, month, tmp)
        era5.open_canonical(tmp, cfg.era5.pressure_levels_hpa, name=f"offline ERA5 {out_path}").close()
    return out_path
