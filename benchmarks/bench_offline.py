"""Speed and climate of the offline source: the numbers of docs/offline-source.md.

    .venv/bin/python benchmarks/bench_offline.py [--months 2023-01,2023-04,2023-07,2023-10] [--out DIR]

Per month: wall and CPU seconds of all the month's ascents as UWyo CSV text (every configured
station, every sounding hour) and of writing the ERA5-like netCDF; the share of nature-run
columns with opposing winds between 15 and 25 km (8 direction bins, 41 levels 250 m apart,
2000 random columns and times) and of ERA5-view columns at the configured pressure levels in
that band; the mean u/v profile. Also the nature run of 2019-09 at Tucson beside the TUS
September 2019 fixture (with --fixtures).
"""

from __future__ import annotations

import argparse
import re
import tempfile
import time
from pathlib import Path

import numpy as np

from hab.core.config import Config, load_config
from hab.core.months import month_times
from hab.sources import offline
from hab.sources.nature import NatureRun, has_opposing_winds

KNOT_MS = 0.514444


def _random_points(cfg: Config, n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    r = cfg.region
    return (rng.uniform(r.lat_min, r.lat_max, (n, 1)), rng.uniform(r.lon_min, r.lon_max, (n, 1)),
            rng.uniform(0, 28 * 86400, (n, 1)))


def climate_numbers(cfg: Config, month: str, n: int = 2000) -> dict[str, object]:
    """Opposing-wind shares (nature run, ERA5 view) and mean profiles of `month`."""
    lat, lon, t = _random_points(cfg, n)
    truth, era = offline.nature_run(cfg, month), offline.era5_view(cfg, month)
    z = np.arange(15000.0, 25001.0, 250.0)[None, :]
    _, st = truth.at_heights(z, lat, lon, t)
    levels = np.array(sorted(cfg.era5.pressure_levels_hpa), dtype=float)
    zeta = era.climate.zeta_of_pressure(levels)[None, :]
    height = zeta + era.height_offset(zeta, lat, lon, t)
    band = (height.mean(axis=0) >= 14000) & (height.mean(axis=0) <= 27000)
    ue, ve = era.wind(zeta, lat, lon, t)
    prof_z = np.arange(1000.0, 30001.0, 2000.0)[None, :]
    _, sp = truth.at_heights(prof_z, lat, lon, t)
    return {
        "opposing_nature": float(has_opposing_winds(st.u, st.v).mean()),
        "opposing_era5": float(has_opposing_winds(ue[:, band], ve[:, band]).mean()),
        "profile_km": prof_z[0] / 1000.0,
        "u": sp.u.mean(axis=0),
        "v": sp.v.mean(axis=0),
        "sd": np.sqrt(0.5 * (sp.u.var(axis=0) + sp.v.var(axis=0))),
    }


def time_month(cfg: Config, month: str, out: Path) -> dict[str, float]:
    """Seconds (wall, CPU) to make every ascent's text and to write the ERA5 file of `month`."""
    offline._nature.cache_clear()
    offline._reanalysis.cache_clear()
    times = month_times(month, cfg.soundings.hours_utc)
    w, c = time.perf_counter(), time.process_time()
    n = missing = 0
    for st in cfg.stations:
        for t in times:
            text = offline.sounding_csv_text(cfg, st, t)
            n += 1
            missing += text is None
    sw, sc = time.perf_counter() - w, time.process_time() - c
    w, c = time.perf_counter(), time.process_time()
    offline.write_era5_month(cfg, month, out / f"{month}.nc")
    ew, ec = time.perf_counter() - w, time.process_time() - c
    return {"ascents": n, "missing": missing, "soundings_wall_s": sw, "soundings_cpu_s": sc,
            "era5_wall_s": ew, "era5_cpu_s": ec, "era5_mb": (out / f"{month}.nc").stat().st_size / 1e6}


def tus_fixture_profile(path: Path) -> dict[float, tuple[float, float, int]]:
    """Mean (u, v) in m/s and count per 2-km layer of the TUS TEXT:LIST month (knots converted)."""
    text = path.read_text()
    rows = []
    for line in text.splitlines():
        if len(line) >= 56 and re.match(r"^\s+\d+\.\d\s+\d+", line):
            h, d, s = line[7:14].strip(), line[42:49].strip(), line[49:56].strip()
            if h and d and s:
                rows.append((float(h), float(d), float(s) * KNOT_MS))
    a = np.array(rows)
    u, v = -a[:, 2] * np.sin(np.radians(a[:, 1])), -a[:, 2] * np.cos(np.radians(a[:, 1]))
    out = {}
    for lo in range(0, 30000, 2000):
        m = (a[:, 0] >= lo) & (a[:, 0] < lo + 2000)
        out[lo / 1000 + 1] = (float(u[m].mean()), float(v[m].mean()), int(m.sum()))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--months", default=None, help="comma-separated YYYY-MM (default: the config's)")
    ap.add_argument("--fixtures", default=None, help="folder of the shared fixtures (for the TUS comparison)")
    ap.add_argument("--no-timing", action="store_true")
    args = ap.parse_args()
    cfg = load_config()
    months = args.months.split(",") if args.months else list(cfg.months)
    if not args.no_timing:
        with tempfile.TemporaryDirectory() as tmp:
            print("| month | ascents | missing | soundings wall s (CPU s) | ERA5 wall s (CPU s) | ERA5 MB |")
            print("|---|---|---|---|---|---|")
            for m in months:
                r = time_month(cfg, m, Path(tmp))
                print(f"| {m} | {r['ascents']} | {r['missing']} | {r['soundings_wall_s']:.1f} "
                      f"({r['soundings_cpu_s']:.1f}) | {r['era5_wall_s']:.1f} ({r['era5_cpu_s']:.1f}) "
                      f"| {r['era5_mb']:.1f} |")
    print("\n| month | opposing (nature, 41 levels) | opposing (ERA5 view, levels in 15-25 km) |")
    print("|---|---|---|")
    numbers = {m: climate_numbers(cfg, m) for m in months}
    for m, r in numbers.items():
        print(f"| {m} | {r['opposing_nature']:.2f} | {r['opposing_era5']:.2f} |")
    km = next(iter(numbers.values()))["profile_km"]
    print("\nmean u / v (sd of the anomalies) in m/s over the region, by height:")
    print("| km | " + " | ".join(months) + " |")
    print("|---|" + "---|" * len(months))
    for i, k in enumerate(km):
        cells = [f"{r['u'][i]:5.1f} / {r['v'][i]:4.1f} ({r['sd'][i]:.1f})" for r in numbers.values()]
        print(f"| {k:.0f} | " + " | ".join(cells) + " |")
    if args.fixtures:
        fx = tus_fixture_profile(Path(args.fixtures) / "uwyo-text" / "TUS_72274_2019-09.txt")
        nr = NatureRun.for_month(cfg.seed, "2019-09", cfg.region, cfg.offline.anomaly_scale_ms, cfg.offline.n_modes)
        tus = cfg.station("TUS")
        ts = np.arange(0, 30 * 86400, 43200.0)[:, None]
        print("\nTUS September: fixture 2019 (mean u, v) vs nature run 2019-09 at TUS:")
        print("| km | fixture u | fixture v | nature u | nature v |")
        print("|---|---|---|---|---|")
        for k, (fu, fv, _n) in fx.items():
            _, st = nr.at_heights(np.full((1, 1), k * 1000.0), tus.lat, tus.lon, ts)
            print(f"| {k:.0f} | {fu:.1f} | {fv:.1f} | {st.u.mean():.1f} | {st.v.mean():.1f} |")


if __name__ == "__main__":
    main()
