"""`hab soundings ...`: import soundings that users already hold; fetch one month."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import pandas as pd

from hab.commands.common import add_config_arg, config_from_args, month_arg


def _import(args: argparse.Namespace) -> int:
    from hab.sources import sounding_import
    from hab.sources.raw import flight_layer
    from hab.sources.stations import resolve_station

    cfg = config_from_args(args)
    station = resolve_station(cfg.stations, station_id=args.station) if args.station else None
    time = pd.Timestamp(args.time) if args.time else None
    out = Path(args.out)
    # parse and check everything first: a bad file or a clash stops the import before anything is written
    plan = sounding_import.plan_import(args.paths, out, cfg.stations, cfg.soundings.hours_utc, station=station,
                                       time=time, month=args.month, replace=args.replace,
                                       layer_m=flight_layer(cfg))
    for line in (*plan.skipped, *plan.notes):
        print(f"hab soundings import: warning: {line}", file=sys.stderr)
    if not plan.writes and not plan.unchanged and not plan.rejected:
        print(f"hab soundings import: error: no ascent of {len(args.paths)} path(s) fits {out} "
              f"({len(plan.skipped)} skipped, see above)", file=sys.stderr)
        return 1
    for path, target, df in plan.writes:
        print(f"{path} -> {target} ({len(df)} levels, top {df['height_m'].iloc[-1]:.0f} m)")
    sounding_import.run_import(plan)
    manifest = out / "manifest.csv"
    if plan.writes and manifest.exists():
        print(f"hab soundings import: warning: {manifest} was written before this import and does not list the new "
              f"ascents; rebuild it (hab soundings fetch {out.name} --out {out}, which keeps what is on disk, or "
              "delete it and rerun Snakemake) so that the pipeline uses them", file=sys.stderr)
    for page in plan.pages:  # every ascent of every file accounted for
        print(page.line())
    print(f"imported {len(plan.writes)} ascent(s) into {out}"
          + (f", {len(plan.unchanged)} already there unchanged" if plan.unchanged else "")
          + (f", {len(plan.rejected)} rejected" if plan.rejected else "")
          + (f", {len(plan.skipped)} skipped (outside the month or sounding hours)" if plan.skipped else ""))
    return 0


def _fetch(args: argparse.Namespace) -> int:
    from hab.sources.raw import SoundingFetchError, build_soundings_month, fetcher_for

    cfg = config_from_args(args, overrides={"soundings": {"service": args.service}} if args.service else None)
    out = Path(args.out or f"data/raw/soundings/{args.month}")
    try:
        build_soundings_month(cfg, args.month, out, fetcher_for(cfg),
                              refetch_missing=args.refetch_missing or None)
    except SoundingFetchError as exc:
        print(f"hab soundings fetch: error: {exc}", file=sys.stderr)
        return 1
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add `hab soundings import` and `hab soundings fetch`."""
    p = subparsers.add_parser("soundings", help="radiosonde soundings: import files, fetch a month",
                              description="Radiosonde soundings in the canonical CSV form (docs/formats.md).")
    sub = p.add_subparsers(dest="soundings_command", metavar="ACTION", required=True)

    imp = sub.add_parser(
        "import", help="convert sounding files to canonical CSVs",
        description="Convert sounding files to canonical CSVs OUT/{station}/{YYYYMMDDHH}.csv (wind in m/s). "
        "Formats, detected from the content (gzipped or not): legacy UWyo TEXT:LIST pages (HTML or tags "
        "stripped, one or many ascents, of one or several stations; knots), current UWyo CSV responses "
        "(m/s), RadioWinds PRES,HGHT,...,SKNT tables (knots). All files are parsed and checked before any is written; two ascents of one station and "
        "time are an error unless --replace. Prints per file its ascents and stations and how many were "
        "written, unchanged, rejected and skipped, by reason.")
    imp.add_argument("paths", nargs="+", metavar="PATH", help="sounding file(s), or directories of them")
    imp.add_argument("--out", required=True, metavar="DIR", help="output folder, e.g. data/raw/soundings/2023-07")
    imp.add_argument("--month", type=month_arg, metavar="YYYY-MM",
                     help="import only ascents of this month (default: the month --out is named after, if any); "
                     "ascents outside it or the config's sounding hours are reported and skipped")
    imp.add_argument("--replace", action="store_true",
                     help="let a later file replace an ascent of the same station and time (default: an error)")
    imp.add_argument("--station", metavar="ID",
                     help="ICAO id (or WMO number) of the station; required for CSV files, which name none; "
                     "a config station supplies WMO number and coordinates; a TEXT:LIST page that names "
                     "another station is an error")
    imp.add_argument("--time", metavar="YYYY-MM-DDTHH",
                     help="nominal UTC time (single-ascent files; default: from the page, the file name, "
                     "or the launch time rounded to the nearest synoptic hour)")
    add_config_arg(imp)
    imp.set_defaults(func=_import)

    fetch = sub.add_parser(
        "fetch", help="fetch every station and sounding hour of a month (config's source)",
        description="Fetch every configured station at every sounding hour of MONTH from the configured "
        "source (real: soundings.service -- University of Wyoming, Iowa State RAOB or NOAA IGRA2 -- "
        "through siphon's session; offline: the nature run), resuming "
        "what is on disk, then write manifest.csv. Snakemake's `soundings` rule does the same.")
    fetch.add_argument("month", metavar="MONTH", type=month_arg, help="YYYY-MM")
    fetch.add_argument("--out", metavar="DIR", help="default data/raw/soundings/MONTH")
    fetch.add_argument("--refetch-missing", action="store_true", help="ask again for ascents recorded as missing")
    fetch.add_argument("--service", choices=["uwyo", "iastate", "igra2"],
                       help="upper-air service of real soundings (default: the config's soundings.service)")
    add_config_arg(fetch)
    fetch.set_defaults(func=_fetch)
