"""Wind diversity of each region's offline weather: the share of columns with opposing winds.

    .venv/bin/python -m benchmarks.region_diversity [--columns 2000] [--config config/config.yaml]

Per region of the config (the home one and each of `regions`) and month: random columns of 41
levels 250 m apart between 15 and 25 km (uniform over the region and the month's first 28 days)
of the nature run and of its ERA5 view, the share whose winds fall in two opposite 45-degree bins
(the forecast score's rule, `hab.score.algorithm.column_scores` > 0), the median over levels of
the wind's standard deviation per component, and the mean zonal wind at 16, 20 and 24 km (m/s).
Seeded, so a rerun prints the same numbers.
"""

from __future__ import annotations

import argparse

import numpy as np
import pandas as pd

from hab.core.config import Config, load_config
from hab.score.algorithm import column_scores
from hab.sources import offline

LEVELS_M = np.arange(15000.0, 25001.0, 250.0)


def region_rows(cfg: Config, columns: int) -> list[dict]:
    """One row per month of `cfg`'s region."""
    r, rows = cfg.region, []
    for month in cfg.months:
        rng = np.random.default_rng(0)
        lat = rng.uniform(r.lat_min, r.lat_max, columns)[:, None]
        lon = rng.uniform(r.lon_min, r.lon_max, columns)[:, None]
        t = rng.uniform(0, 28 * 86400, columns)[:, None]
        _, truth = offline.nature_run(cfg, month).at_heights(LEVELS_M[None, :], lat, lon, t)
        _, view = offline.era5_view(cfg, month).at_heights(LEVELS_M[None, :], lat, lon, t)
        sd = np.sqrt(0.5 * (truth.u.var(axis=0) + truth.v.var(axis=0)))
        u = truth.u.mean(axis=0)
        rows.append({"region": r.name, "month": month,
                     "nature_opposing": float((column_scores(truth.u, truth.v) > 0).mean()),
                     "era5_view_opposing": float((column_scores(view.u, view.v) > 0).mean()),
                     "median_sd_ms": float(np.median(sd)),
                     **{f"u_{k}km_ms": float(u[np.searchsorted(LEVELS_M, 1000.0 * k)]) for k in (16, 20, 24)}})
    return rows


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--columns", type=int, default=2000)
    p.add_argument("--config", nargs="*", default=[])
    args = p.parse_args(argv)
    cfg = load_config(*args.config)
    rows = region_rows(cfg, args.columns)
    for name in cfg.regions:
        rows += region_rows(cfg.for_region(name), args.columns)
    print(pd.DataFrame(rows).to_markdown(index=False, floatfmt=".2f"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
