"""Building one month of raw data: ERA5 file and sounding folder, from the real or offline source.

`build_soundings_month` resumes: an ascent already on disk (``.csv``, ``.missing`` or
``.rejected``) is not fetched again, every file is written atomically, and the manifest -- the
month's "done" marker that Snakemake tracks -- is written last. A bad level costs a level and
a bad ascent an ascent (`hab.sources.qc`); only a systematic failure stops the month. `build_era5_month` keeps every CDS download
in the download store (`hab.sources.store`), whose entries a Snakemake rerun never deletes,
and derives the month's file from it; a month the user already holds (`era5.files`) is
checked for coverage and taken from that file.

Why one module of ~390 lines: both raw products of a month share the same resumable, atomic
month-building contract and the Snakemake params that decide when it reruns; the soundings'
QC table is built from the manifests this module writes.
"""

from __future__ import annotations

import dataclasses
import shutil
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

import pandas as pd

from hab.core.config import Config, Station
from hab.core.io import atomic_path, write_table_atomic, write_text_atomic
from hab.core.months import month_times
from hab.core.progress import progress as progress_bar
from hab.sources import era5, qc, soundings, store
from hab.sources.soundings import NoSounding, RejectedAscent, ServiceFormatError, SoundingError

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


SERVICES = {  # soundings.service -> the name recorded in a month's provenance.txt
    "uwyo": "University of Wyoming upper-air service",
    "iastate": "Iowa State RAOB archive",
    "igra2": "NOAA IGRA2 period-of-record archive",
}


def fetcher_for(cfg: Config, store_root: str | Path = store.STORE_DIR) -> Fetch:
    """The sounding fetcher of `cfg.source` and `cfg.soundings.service`, or the offline source.

    uwyo: one request per station and ascent; iastate: one request per ascent time for all
    stations (the station's own request when only one is configured); igra2: one
    period-of-record download per station, kept in the download store under `store_root`.
    """
    if cfg.source != "real":
        return offline_fetcher(cfg)
    service = cfg.soundings.service
    if service == "iastate":
        from hab.sources.iastate import IastateFetcher

        return IastateFetcher(cfg.soundings, bulk=len(cfg.stations) > 1)
    if service == "igra2":
        from hab.sources.igra2 import Igra2Fetcher

        return Igra2Fetcher(cfg.soundings, store_root=store_root)
    from hab.sources.uwyo import UwyoFetcher

    return UwyoFetcher(cfg.soundings)


def provenance(cfg: Config) -> str:
    """What determines the content of a month's ascents: the service (real), or the offline inputs.

    Written to the month's ``provenance.txt``: the file-level record of which service the
    ascents and manifest came from.
    """
    if cfg.source == "real":
        return f"real: {SERVICES[cfg.soundings.service]}\n"
    return f"offline: config hash {cfg.hash('source', 'seed', 'region', 'stations', 'offline')}\n"


def soundings_params(cfg: Config) -> str:
    """The soundings rule's Snakemake params: what changes the ascents asked for, nothing else.

    Real: the service, the stations and the sounding hours (not request spacing, retries or
    the seed, so changing those does not rerun the month); offline: the generator's inputs.
    Both: the flight layer, which decides the ascents' outcome (`flight_layer`). Either way a
    rerun deletes only the manifest: the ascents on disk are kept and reused.
    """
    layer = " layer {:g}-{:g} m".format(*flight_layer(cfg))
    if cfg.source == "real":
        return "real " + store.request_key({"service": cfg.soundings.service, "hours": list(cfg.soundings.hours_utc),
                                            "stations": [dataclasses.asdict(s) for s in cfg.stations],
                                            "igra2_ids": dict(cfg.soundings.igra2_ids)}) + layer
    return "offline " + cfg.hash("source", "seed", "region", "soundings", "stations", "offline") + layer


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


def flight_layer(cfg: Config) -> tuple[float, float]:
    """The altitudes (m) an ascent must serve to be used: the wind cubes' layer."""
    return (cfg.winds.altitude_min_m, cfg.winds.altitude_max_m)


def build_soundings_month(
    cfg: Config,
    month: str,
    out_dir: str | Path,
    fetch: Fetch,
    refetch_missing: bool | None = None,
    progress: bool = True,
    times: Sequence[pd.Timestamp] | None = None,
) -> pd.DataFrame:
    """Fetch every station x sounding hour of `month` into `out_dir`; return and write the manifest.

    `times` (UTC, inside `month`) replaces the month's sounding hours, e.g. to fetch a few days.

    Each ascent becomes ``{out_dir}/{station}/{YYYYMMDDHH}.csv`` (canonical, atomic, after the
    level QC of `hab.sources.qc`, whose counts go beside it as ``.qc.json``); when `fetch` raises
    `NoSounding`, ``.missing`` with the reason; when the ascent is unusable (`RejectedAscent`:
    no level or no wind left, a whole profile in a wrong unit, with its reason key; or a
    `SoundingError`, its sibling: an ascent that is not one, ``invalid``), ``.rejected`` with
    the reason. An ascent written but unable to serve the flight layer (`qc.assess`) is
    rejected in the manifest, its file kept. Only a systematic failure stops the month: the
    service unreachable after its retries, a refused authentication, a body that is not the
    service's format (`ServiceFormatError`); the `SoundingFetchError` names station, time and
    request (what was fetched so far stays). Ascents already on disk are kept (resumption);
    ``.missing`` and ``.rejected`` ones are asked again only with `refetch_missing` (default
    `cfg.soundings.refetch_missing`). Finally ``manifest.csv`` (`soundings.MANIFEST_COLUMNS`)
    is written atomically and a summary printed.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    _reset_if_stale(cfg, out_dir)
    refetch = cfg.soundings.refetch_missing if refetch_missing is None else refetch_missing
    times = month_times(month, cfg.soundings.hours_utc) if times is None else pd.DatetimeIndex(times)
    outside = [t for t in times if f"{t:%Y-%m}" != month]
    if outside:
        raise SoundingFetchError(f"soundings {month}: time {outside[0]} is not in the month")
    layer = flight_layer(cfg)
    # time by time, all stations of one time together (Iowa State answers them in one request)
    jobs = [(s, t) for t in times for s in cfg.stations]
    rows = []
    for station, time in (progress_bar(jobs, desc=f"soundings {month}", unit="ascent") if progress else jobs):
        rows.append(_ascent_row(station, time, out_dir, fetch, refetch, layer))
    order = {s.id: k for k, s in enumerate(cfg.stations)}
    rows.sort(key=lambda r: (order[r["station"]], r["time"]))  # station by station, as listed
    manifest = pd.DataFrame(rows, columns=soundings.MANIFEST_COLUMNS)
    soundings.write_manifest(manifest, out_dir / "manifest.csv")
    print(summary(manifest, month))
    return manifest


def _ascent_row(station: Station, time: pd.Timestamp, out_dir: Path, fetch: Fetch, refetch: bool,
                layer: tuple[float, float]) -> dict:
    """Fetch (or find on disk) one ascent, write its file or marker, and return its manifest row."""
    csv = soundings.ascent_path(out_dir, station.id, time)
    miss = soundings.missing_path(out_dir, station.id, time)
    rej = soundings.rejected_path(out_dir, station.id, time)
    if csv.exists():
        df = soundings.read_canonical(csv)
        return _manifest_row(station, time, df, csv, out_dir, soundings.read_qc(soundings.qc_path(csv)), layer)
    if rej.exists() and not refetch:
        reason, _, counts = soundings.read_rejected(rej)
        return _marker_row(station, time, "rejected", rej, out_dir, counts, reason)
    if miss.exists() and not refetch:
        return _marker_row(station, time, "missing", miss, out_dir, None, "")
    try:
        df = fetch(station, time)
    except NoSounding as exc:
        soundings.write_missing(miss, exc.reason)
        rej.unlink(missing_ok=True)
        return _marker_row(station, time, "missing", miss, out_dir, None, "")
    except RejectedAscent as exc:
        return _reject(station, time, rej, miss, out_dir, exc.reason, str(exc), exc.qc)
    except ServiceFormatError as exc:
        raise SoundingFetchError(f"sounding {station.id} ({station.wmo}) {time:%Y-%m-%d %HZ}: {exc}") from exc
    except SoundingError as exc:
        return _reject(station, time, rej, miss, out_dir, "invalid", str(exc), None)
    except Exception as exc:
        raise SoundingFetchError(f"sounding {station.id} ({station.wmo}) {time:%Y-%m-%d %HZ}: {exc}") from exc
    report = df.attrs.get("qc") or qc.LevelQc(levels_in=len(df))
    try:  # a fetcher that hands back a frame that is not canonical is a bug: stop
        soundings.write_canonical(df, csv)
    except SoundingError as exc:
        raise SoundingFetchError(f"sounding {station.id} ({station.wmo}) {time:%Y-%m-%d %HZ}: {exc}") from exc
    soundings.write_qc(soundings.qc_path(csv), report)
    miss.unlink(missing_ok=True)
    rej.unlink(missing_ok=True)
    return _manifest_row(station, time, df, csv, out_dir, report.as_row(), layer)


def _reject(station: Station, time: pd.Timestamp, rej: Path, miss: Path, out_dir: Path, reason: str,
            message: str, report: qc.LevelQc | None) -> dict:
    soundings.write_rejected(rej, reason, message, report)
    miss.unlink(missing_ok=True)
    return _marker_row(station, time, "rejected", rej, out_dir, report.as_row() if report else None, reason)


def _marker_row(station: Station, time: pd.Timestamp, status: str, path: Path, out_dir: Path,
                counts: dict | None, reason: str) -> dict:
    row = {"station": station.id, "wmo": station.wmo, "time": time, "status": status, "rows": 0,
           "top_height_m": float("nan"), "file": soundings.relpath(path, out_dir), "reason": reason}
    row.update(_counts(counts, 0))
    row["levels_kept"] = 0
    return row


def _counts(counts: dict | None, rows: int) -> dict:
    """The QC columns from a `LevelQc.as_row` (none recorded: every level kept, nothing dropped)."""
    base = qc.LevelQc(levels_in=rows).as_row()
    base.update(counts or {})
    return base


def _manifest_row(station: Station, time: pd.Timestamp, df: pd.DataFrame, path: Path, out_dir: Path,
                  counts: dict | None, layer: tuple[float, float]) -> dict:
    reason, _ = qc.assess(df, layer)
    row = {"station": station.id, "wmo": station.wmo, "time": time, "status": "rejected" if reason else "ok",
           "rows": len(df), "top_height_m": float(df["height_m"].iloc[-1]),
           "file": soundings.relpath(path, out_dir), "reason": reason}
    row.update(_counts(counts, len(df)))
    return row


def summary(manifest: pd.DataFrame, month: str) -> str:
    """A few lines: ascents ok (with levels dropped), rejected (by reason) and missing, in total and
    per station (usable/all), and the median top height (m) of the usable ones."""
    m = soundings.with_qc_columns(manifest)
    ok = m["status"] == "ok"
    rejected = m["status"] == "rejected"
    dropped = ok & (m["levels_kept"] < m["levels_in"])
    reasons = m.loc[rejected, "reason"].value_counts()
    why = ", ".join(f"{int(n)} {qc.REJECT_REASONS.get(r, r)}" for r, n in reasons.items())
    lines = [f"soundings {month}: {int(ok.sum())} ok ({int(dropped.sum())} with levels dropped), "
             f"{int(rejected.sum())} rejected{f' ({why})' if why else ''}, "
             f"{int((m['status'] == 'missing').sum())} missing of {len(m)}; "
             + (f"median top {m.loc[ok, 'top_height_m'].median():.0f} m" if ok.any() else "no usable ascent")]
    per = m.assign(ok=ok).groupby("station", sort=False)["ok"].agg(["sum", "size"])
    lines.append("  " + "  ".join(f"{st} {int(r['sum'])}/{int(r['size'])}" for st, r in per.iterrows()))
    return "\n".join(lines)


def write_qc_table(manifests: Sequence[str | Path], months: Sequence[str],
                   path: str | Path) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The soundings' QC table (`qc.station_table`, one row per month and station) of the months'
    manifests (in the order of `months`), written to `path` atomically; returned with the top
    heights (m) of the ok ascents (month, station, top_height_m) for the figure."""
    if len(manifests) != len(months):
        raise ValueError(f"{len(manifests)} manifests for {len(months)} months")
    read = [(month, soundings.read_manifest(m)) for m, month in zip(manifests, months, strict=True)]
    table = pd.concat([qc.station_table(df, month) for month, df in read], ignore_index=True)
    tops = pd.concat([df.loc[df["status"] == "ok", ["station", "top_height_m"]].assign(month=month)
                      for month, df in read], ignore_index=True)
    write_table_atomic(table, path, qc.TABLE_COLUMNS, "soundings QC table", time_columns=())
    return table, tops


def era5_params(cfg: Config, month: str) -> str:
    """The era5 rule's Snakemake params for `month`: the request, and nothing that does not change it.

    A held file (`era5.files`): its path, size and modification time; real: the key of the CDS request (dataset and request
    fields, `era5_request`); offline: the generator's inputs (seed, region, offline section)
    and the request. Seed, soundings spacing or the offline section thus do not rerun a real
    month, and a rerun for any reason only re-derives the output from the download store.
    """
    if month in cfg.era5.files:
        held = Path(cfg.era5.files[month])
        stat = held.stat() if held.is_file() else None  # a replaced file reruns the month
        return f"held {held} {stat.st_size if stat else '-'} {stat.st_mtime_ns if stat else '-'}"
    if cfg.source == "real":
        return "real " + store.request_key(era5_request(cfg, month))
    return "offline " + store.request_key({"request": era5_request(cfg, month), "seed": cfg.seed,
                                           "region": dataclasses.asdict(cfg.region),
                                           "offline": dataclasses.asdict(cfg.offline)})


def era5_request(cfg: Config, month: str) -> dict:
    """What is asked of the CDS for `month`: ``{"dataset": ..., "request": {...}}`` (`era5.request_for_month`)."""
    return {"dataset": cfg.era5.dataset, "request": era5.request_for_month(cfg, month)}


def era5_store_entry(cfg: Config, month: str, store_root: str | Path = store.STORE_DIR) -> Path:
    """Where the CDS download of `month`'s request lives in the download store."""
    return store.entry_path("era5", store.request_key(era5_request(cfg, month)), ".nc", store_root)


def _write_covered_part(cfg: Config, month: str, held: Path, name: str, target: Path) -> None:
    """Write `month`'s part of the ERA5 file `held` to `target`, or raise naming `name` and every gap."""
    from hab.sources import coverage

    times = month_times(month, cfg.soundings.hours_utc)
    with era5.open_canonical(held, name=name) as ds:
        found = coverage.gaps(ds, cfg.region, cfg.era5.pressure_levels_hpa, times, cfg.era5.grid_deg)
        if any(found.values()):
            lines = [f"{aspect}: {'; '.join(items)}" for aspect, items in found.items() if items]
            raise era5.Era5Error(f"{name} does not cover {month} for this config; missing " + " | ".join(lines))
        part = coverage.select(ds, cfg.region, cfg.era5.pressure_levels_hpa, times)
        part.to_netcdf(target, engine="netcdf4")
    era5.open_canonical(target, cfg.era5.pressure_levels_hpa, name=f"{target} (from {held})").close()


def use_held_era5(cfg: Config, month: str, held: str | Path, out_path: str | Path) -> Path:
    """Write `month`'s part of an ERA5 file the user holds to `out_path`, or say what it lacks.

    The file (old or new CDS layout) is read with `era5.open_canonical`; it must hold the
    configured levels, every day of the month at the sounding hours, and the region on the
    configured grid (`hab.sources.coverage.gaps`). Otherwise an `Era5Error` names the file and
    lists every missing level, day and part of the region, and nothing is written. The held
    file itself is never modified.
    """
    held, out_path = Path(held), Path(out_path)
    with atomic_path(out_path) as tmp:
        _write_covered_part(cfg, month, held, f"era5.files[{month}] {held}", tmp)
    print(f"ERA5 {month}: {out_path} from the held file {held}", file=sys.stderr)
    return out_path


def adopt_era5(cfg: Config, month: str, path: str | Path, store_root: str | Path = store.STORE_DIR) -> Path:
    """Put an ERA5 file downloaded earlier (e.g. a ``data/raw/era5/{month}.nc`` from before the
    store existed) into the download store as `month`'s request, after the coverage check of
    `use_held_era5`; returns the entry. An entry already there is kept as it is.

    The next `build_era5_month` (the era5 rule) then derives the month from the store instead of
    asking the CDS.
    """
    path = Path(path)
    entry = era5_store_entry(cfg, month, store_root)
    store.fetch_once(entry, lambda tmp: _write_covered_part(cfg, month, path, str(path), tmp),
                     request=era5_request(cfg, month))
    return entry


def build_era5_month(
    cfg: Config,
    month: str,
    out_path: str | Path,
    client: era5.CdsClient | None = None,
    store_root: str | Path = store.STORE_DIR,
) -> Path:
    """Write ``data/raw/era5/{month}.nc``: from a held file, the CDS (real) or the offline product.

    A month in `cfg.era5.files` is taken from that file (`use_held_era5`), never downloaded.
    Real: the download lands in the download store under the key of its request
    (`era5_store_entry`, written once, atomically, never deleted) and `out_path` is derived from
    it (hard link or copy), so a rerun -- a changed seed, a touched script -- re-derives the
    output without asking the CDS again. `client` (a `cdsapi.Client` by default) is injectable.
    Every file is checked with `era5.open_canonical` (all configured levels) before it gets its
    final name.
    """
    out_path = Path(out_path)
    if month in cfg.era5.files:
        return use_held_era5(cfg, month, cfg.era5.files[month], out_path)
    if cfg.source == "real":
        entry = era5_store_entry(cfg, month, store_root)
        _, fetched = store.fetch_once(entry, lambda tmp: era5.download_month(cfg, month, tmp, client=client),
                                      request=era5_request(cfg, month))
        if not fetched:
            print(f"ERA5 {month}: already downloaded as {entry} (same request); not asking the CDS", file=sys.stderr)
        return store.derive(entry, out_path)
    from hab.sources import offline

    with atomic_path(out_path) as tmp:
        offline.write_era5_month(cfg, month, tmp)
        era5.open_canonical(tmp, cfg.era5.pressure_levels_hpa, name=f"offline ERA5 {out_path}").close()
    return out_path
