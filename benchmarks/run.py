"""Run every benchmark and write one CSV: `python benchmarks/run.py [--month M] [--out results/benchmarks/sim.csv]`."""

from __future__ import annotations

import argparse

from hab.commands.bench import run_benchmarks


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--month", default=None, help="use this month's built cubes (default: random cubes)")
    p.add_argument("--results-dir", default="results")
    p.add_argument("--out", default="results/benchmarks/sim.csv")
    a = p.parse_args(argv)
    run_benchmarks(month=a.month, results_dir=a.results_dir, out=a.out)


if __name__ == "__main__":
    main()
