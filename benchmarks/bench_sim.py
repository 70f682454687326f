"""Balloon-steps per second of the simulator (issue 5): `python benchmarks/bench_sim.py [--month M] [--out CSV]`."""

from __future__ import annotations

import argparse

from hab.config import load_config
from hab.sim.benchmark import bench_sim, bench_winds, format_table


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--month", default=None, help="use this month's built cubes (default: random cubes)")
    p.add_argument("--results-dir", default="results")
    p.add_argument("--out", default=None, help="also write the rows to this CSV")
    a = p.parse_args(argv)
    cfg = load_config()
    winds, label = bench_winds(cfg, a.month, a.results_dir)
    df = bench_sim(winds, cfg)
    print(f"balloon-steps/s on {label}\n{format_table(df)}")
    if a.out:
        df.to_csv(a.out, index=False)


if __name__ == "__main__":
    main()
