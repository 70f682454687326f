"""`hab raw plan`: what the raw downloads would ask of each service, and what is on disk (no network)."""

from __future__ import annotations

import argparse
from pathlib import Path

from hab.commands.common import add_config_arg, config_from_args


def _plan(args: argparse.Namespace) -> int:
    from hab.io import write_text_atomic
    from hab.sources.plan import format_plan, raw_plan

    cfg = config_from_args(args)
    text = format_plan(raw_plan(cfg, Path(args.root)))
    print(text, end="")
    if args.out:
        write_text_atomic(args.out, text)
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add `hab raw plan`."""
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
