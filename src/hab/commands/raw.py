"""`hab raw plan`: what the raw downloads would ask of each service and what is on disk (no network);
`hab raw adopt-era5`: an ERA5 file downloaded before, into the download store."""

from __future__ import annotations

import argparse
from pathlib import Path

from hab.commands.common import add_config_arg, config_from_args


def _plan(args: argparse.Namespace) -> int:
    from hab.core.io import write_text_atomic
    from hab.sources.plan import format_plan, raw_plan

    cfg = config_from_args(args)
    text = format_plan(raw_plan(cfg, Path(args.root)))
    print(text, end="")
    if args.out:
        write_text_atomic(args.out, text)
    return 0


def _adopt(args: argparse.Namespace) -> int:
    from hab.sources.raw import adopt_era5

    cfg = config_from_args(args)
    entry = adopt_era5(cfg, args.month, Path(args.file), Path(args.root) / "data/raw/store")
    print(f"{args.file} -> {entry} (ERA5 {args.month}; the era5 rule derives the month from it)")
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add `hab raw plan` and `hab raw adopt-era5`."""
    p = subparsers.add_parser("raw", help="raw data: plan the downloads",
                              description="The raw data (ERA5 months, soundings) of the configured months.")
    sub = p.add_subparsers(dest="raw_command", metavar="ACTION", required=True)
    plan = sub.add_parser(
        "plan", help="requests, sizes and time of the downloads, and what is on disk (no network)",
        description="For the configured months, region, stations and sounding service: each month's CDS "
        "request (fields against the per-request limit, estimated size), the number of sounding requests "
        "of every service (uwyo: stations x ascents; iastate: ascent times; igra2: stations) and their time "
        "at soundings.request_delay_s, and what is already under --root. Asks no service.")
    plan.add_argument("--root", default=".", metavar="DIR", help="the working directory holding data/raw (default .)")
    plan.add_argument("--out", metavar="FILE", help="also write the plan to FILE (e.g. results/raw_plan.txt)")
    add_config_arg(plan)
    plan.set_defaults(func=_plan)

    adopt = sub.add_parser(
        "adopt-era5", help="put an ERA5 file you downloaded before into the download store",
        description="Check that FILE (either CDS layout) covers MONTH for the config (levels, every day and "
        "sounding hour, the region) and store its part under the key of MONTH's CDS request in "
        "ROOT/data/raw/store/era5/, so that the era5 rule derives the month from it instead of downloading. "
        "Do this for data/raw/era5/MONTH.nc files from before the store: a rule rerun would delete them.")
    adopt.add_argument("month", metavar="MONTH", help="YYYY-MM")
    adopt.add_argument("file", metavar="FILE", help="the ERA5 netCDF file")
    adopt.add_argument("--root", default=".", metavar="DIR", help="the working directory holding data/raw (default .)")
    add_config_arg(adopt)
    adopt.set_defaults(func=_adopt)
