"""`hab bench`: the lookup and simulator speed table (balloon-steps/s beside the scalar reference),
the SB3 VecEnv on 1 and `--threads` threads beside the kernel."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import pandas as pd

from hab.commands.common import add_config_arg, add_results_arg, config_from_args, month_arg
from hab.core.config import Config, load_config
from hab.core.io import atomic_path


def run_benchmarks(month: str | None = None, results_dir: str | Path = "results", out: str | Path | None = None,
                   cfg: Config | None = None, which: tuple[str, ...] = ("lookup", "sim"), threads: int = 2) -> pd.DataFrame:
    """Run the benchmarks, print the table, and write the rows to `out` (CSV, atomically) when given."""
    from hab.sim.benchmark import bench_lookup, bench_sim, bench_winds, format_table

    cfg = cfg or load_config()
    winds, label = bench_winds(cfg, month, results_dir)
    if month is not None and not label.startswith("cubes of"):
        print(f"hab bench: warning: the cubes of {month} are not built under {results_dir}; measuring on {label} "
              "instead", file=sys.stderr, flush=True)
    frames = []
    if "lookup" in which:
        frames.append(bench_lookup(winds))
        print(f"Lookups per second on {label}:\n{format_table(frames[-1])}\n", flush=True)
    if "sim" in which:
        frames.append(bench_sim(winds, cfg, threads=threads))
        print(f"Balloon-steps per second (per_s: simulator steps x balloons, observation included) and learner decisions per second on {label}:\n{format_table(frames[-1])}", flush=True)
    df = pd.concat(frames, ignore_index=True)
    df.insert(0, "winds", label)
    if out is not None:
        with atomic_path(out) as tmp:
            df.to_csv(tmp, index=False)
    return df


def _run(args: argparse.Namespace) -> int:
    run_benchmarks(args.month, args.results, args.out, config_from_args(args), tuple(args.only), args.threads)
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add `hab bench`."""
    p = subparsers.add_parser(
        "bench", help="measure wind lookups/s and simulator balloon-steps/s",
        description="Measure the fast wind readers (lookups/s for N = 1, 1024, 16384) and the batched "
                    "simulator (balloon-steps/s with observations for N = 1, 64, 1024, 16384) beside a scalar "
                    "scipy reference, the SB3 VecEnv (N = 16384, 1 and --threads numba threads) and the Gymnasium "
                    "env, in one process, and print the table.")
    add_config_arg(p)
    p.add_argument("--month", default=None, type=month_arg, help="use this month's built cubes (default: random cubes of a month's size)")
    add_results_arg(p)
    p.add_argument("--out", default=None, metavar="CSV", help="also write the rows to this CSV")
    p.add_argument("--only", nargs="+", choices=["lookup", "sim"], default=["lookup", "sim"], help="which benchmarks")
    p.add_argument("--threads", type=int, default=2, metavar="N",
                   help="numba threads of the parallel rows (kernel and VecEnv; default 2, 1 skips them)")
    p.set_defaults(func=_run)
