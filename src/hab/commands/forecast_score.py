"""`hab forecast-score`: the Forecast Score of one column and window of any forecast file."""

from __future__ import annotations

import argparse

import numpy as np
import pandas as pd

from hab.commands.common import add_config_arg, config_from_args, latitude_arg, longitude_arg, option_overrides
from hab.score.algorithm import nearest_index, vertical_dim, window_indices, window_scores
from hab.score.tables import open_for_scoring

DESCRIPTION = """\
Print the Forecast Score (the paper's section 4.1) of the grid column nearest to LAT, LON over
the window [START, START + HOURS] (both ends included): the mean over the window's snapshots of
the fraction of the column's levels whose opposite 45-degree direction bin also holds a level.

FILE is a canonical ERA5 netCDF as the CDS delivers it (old or new layout; the configured
pressure levels it holds are used, or --levels) or a wind cube (.zarr) of the pipeline, whose
START is on the cube's warped time axis. The score is a fraction in [0, 1].
"""


def utc_time(text: str) -> np.datetime64:
    """An ISO 8601 time as tz-naive UTC datetime64[ns] (an offset, e.g. Z or +02:00, is applied)."""
    try:
        ts = pd.Timestamp(text)
    except ValueError:
        raise ValueError(f"--start {text!r} is not an ISO 8601 time (e.g. 2023-07-01T12:00)") from None
    if ts.tzinfo is not None:
        ts = ts.tz_convert("UTC").tz_localize(None)
    return np.datetime64(ts.as_unit("ns").to_datetime64())


def hours_arg(text: str) -> float:
    """An argparse type: a window length in hours, finite and >= 0."""
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of hours") from None
    if not (np.isfinite(x) and x >= 0):
        raise argparse.ArgumentTypeError(f"window of {text} hours: must be a finite number >= 0")
    return x


def _iso(t: np.datetime64) -> str:
    return pd.Timestamp(t).isoformat()


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "forecast-score",
        help="Forecast Score of one column and window of an ERA5 file or a wind cube",
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("file", metavar="FILE", help="ERA5 netCDF (either CDS layout) or wind cube (.zarr)")
    p.add_argument("--lat", type=latitude_arg, required=True, help="latitude of the column (deg N, -90..90)")
    p.add_argument("--lon", type=longitude_arg, required=True,
                   help="longitude of the column (deg E; any value, wrapped into [-180, 180), e.g. 352 = -8)")
    p.add_argument(
        "--start", type=utc_time, default=None, help="window start, ISO 8601 UTC (default: the file's first time)"
    )
    p.add_argument(
        "--hours", type=hours_arg, default=None,
        help="window length in hours, >= 0 (0: one snapshot; default: config score.window_hours)"
    )
    p.add_argument(
        "--min-speed",
        type=float,
        default=None,
        metavar="MS",
        help="levels slower than this (m/s) count for nothing (default: config score.min_speed_ms)",
    )
    p.add_argument(
        "--levels",
        type=float,
        nargs="+",
        default=None,
        metavar="HPA",
        help="pressure levels to score (hPa; default: the configured era5.pressure_levels_hpa in the file)",
    )
    add_config_arg(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Score one column and window of `args.file` and print it with what was scored."""
    # --min-speed is checked by the config's rule for score.min_speed_ms; --hours may be 0 (one snapshot)
    cfg = config_from_args(args, option_overrides("score", min_speed_ms=args.min_speed))
    score_cfg = cfg.score
    hours = cfg.score.window_hours if args.hours is None else args.hours
    ds = open_for_scoring(args.file, cfg, args.levels)
    times = ds["time"].to_numpy().astype("datetime64[ns]")
    start = times[0] if args.start is None else args.start
    try:
        score = float(window_scores(ds, args.lat, args.lon, start, hours, score_cfg)[0])
        first, count = window_indices(times, start, hours)
        ilat = int(nearest_index(ds["latitude"].to_numpy(), args.lat, "latitude")[0])
        ilon = int(nearest_index(ds["longitude"].to_numpy(), args.lon, "longitude")[0])
    except ValueError as exc:
        raise ValueError(f"{args.file}: {exc}") from None
    vert = vertical_dim(ds)
    unit = "hPa" if vert == "level" else "m"
    values = ", ".join(f"{x:g}" for x in ds[vert].to_numpy())
    window = times[first[0] : first[0] + count[0]]
    print(f"score: {score:.6f}")
    print(f"file: {args.file}")
    print(f"column: {float(ds.latitude[ilat]):.4f} N, {float(ds.longitude[ilon]):.4f} E (nearest to {args.lat}, {args.lon})")
    print(f"window: {_iso(start)} + {hours:g} h: {count[0]} snapshot(s) {_iso(window[0])} .. {_iso(window[-1])}")
    print(f"levels: {ds.sizes[vert]} ({values} {unit}); bins: {score_cfg.n_bins}; min speed: {score_cfg.min_speed_ms:g} m/s")
    return 0
