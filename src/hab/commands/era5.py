"""`hab era5 ...`: the monthly CDS request, its download, and a check of a file."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from hab.commands.common import add_config_arg, config_from_args, month_arg


def _request(args: argparse.Namespace) -> int:
    from hab.sources.era5 import request_for_month

    cfg = config_from_args(args)
    print(json.dumps({"dataset": cfg.era5.dataset, "request": request_for_month(cfg, args.month)}, indent=2))
    return 0


def _download(args: argparse.Namespace) -> int:
    from hab.sources.raw import build_era5_month

    cfg = config_from_args(args)
    build_era5_month(cfg, args.month, Path(args.out or f"data/raw/era5/{args.month}.nc"))
    return 0


def _check(args: argparse.Namespace) -> int:
    from hab.sources.era5 import open_canonical

    levels = [float(x) for x in args.levels.split(",")] if args.levels else None
    for path in args.paths:
        ds = open_canonical(path, levels)
        t = ds["time"].to_numpy()
        print(f"{path}: {ds.sizes['time']} times {t[0]}..{t[-1]}, levels {ds['level'].to_numpy().tolist()} hPa, "
              f"lat {float(ds.latitude[0])}..{float(ds.latitude[-1])}, lon {float(ds.longitude[0])}..{float(ds.longitude[-1])}")
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add `hab era5 request|download|check`."""
    p = subparsers.add_parser("era5", help="ERA5 pressure levels: CDS request, download, check",
                              description="ERA5 on pressure levels from the Copernicus Climate Data Store.")
    sub = p.add_subparsers(dest="era5_command", metavar="ACTION", required=True)

    req = sub.add_parser("request", help="print the CDS request of a month as JSON",
                         description="Print the dataset and the cdsapi request that `download` sends for MONTH.")
    req.add_argument("month", metavar="MONTH", type=month_arg, help="YYYY-MM")
    add_config_arg(req)
    req.set_defaults(func=_request)

    dl = sub.add_parser("download", help="build a month's ERA5 file from the config's source",
                        description="Write MONTH's ERA5 netCDF (real: download from the CDS with cdsapi, needs "
                        "~/.cdsapirc or CDSAPI_URL/CDSAPI_KEY; offline: the nature run's product).")
    dl.add_argument("month", metavar="MONTH", type=month_arg, help="YYYY-MM")
    dl.add_argument("--out", metavar="FILE", help="default data/raw/era5/MONTH.nc")
    add_config_arg(dl)
    dl.set_defaults(func=_download)

    chk = sub.add_parser("check", help="read ERA5 files with the canonical reader and summarise them",
                         description="Open each FILE (old or new CDS layout) as the canonical dataset.")
    chk.add_argument("paths", nargs="+", metavar="FILE")
    chk.add_argument("--levels", metavar="HPA,...", help="levels that must be present, e.g. 20,30,50")
    chk.set_defaults(func=_check)
