"""`hab evaluate ...`: run a policy on a month's fixed evaluation episodes, and build the tables."""

from __future__ import annotations

import argparse
from pathlib import Path

from hab.commands.common import add_config_arg, add_results_arg, config_from_args, month_arg

POLICIES = ("dqn", "stay", "random", "greedy", "oracle")


def _run(args: argparse.Namespace) -> int:
    from hab.evaluate import run_evaluate

    cfg = config_from_args(args)
    root = Path(args.results)
    model = args.model or (root / "models" / args.month / "dqn.zip" if args.policy == "dqn" else None)
    out = Path(args.out or root / "eval" / args.month / f"{args.policy}.csv")
    df = run_evaluate(
        args.month, args.policy, cfg,
        root / "winds" / "synthetic" / f"{args.month}.zarr",
        root / "winds" / "forecast" / f"{args.month}.zarr",
        out, model_path=model,
    )
    cols = ["twr25", "twr50", "twr75", "total_reward", "final_distance_km"]
    print(f"{args.policy} on {args.month}: {len(df)} episodes -> {out}")
    print(df[cols].agg(["mean", "std"]).to_string(float_format=lambda x: f"{x:.3f}"))
    return 0


def _tables(args: argparse.Namespace) -> int:
    from hab.evaluate import run_policies_table, run_twr50_table

    root = Path(args.results)
    paths = sorted((root / "eval").glob("*/*.csv"))
    if not paths:
        raise FileNotFoundError(f"no evaluation files under {root / 'eval'} (run `hab evaluate run` first)")
    dqn = [p for p in paths if p.stem == "dqn"]
    if dqn:
        print(run_twr50_table(dqn, root / "tables" / "twr50.csv").to_string(index=False))
    print(run_policies_table(paths, root / "tables" / "policies.csv").to_string(index=False))
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add `hab evaluate run|tables`."""
    p = subparsers.add_parser(
        "evaluate", help="evaluate policies on fixed episodes; results tables",
        description="Evaluate the DQN and the baselines (stay, random, greedy, oracle) on each month's "
                    "fixed, seeded evaluation episodes (docs/evaluation.md).",
    )
    sub = p.add_subparsers(dest="evaluate_command", metavar="ACTION", required=True)

    run = sub.add_parser(
        "run", help="run one policy on one month and write its per-episode CSV",
        description="Fly POLICY on MONTH's evaluation episodes (cfg.eval.episodes, seeded) and write "
                    "RESULTS/eval/MONTH/POLICY.csv; prints the mean and SD of the metrics.",
    )
    run.add_argument("month", metavar="MONTH", type=month_arg, help="YYYY-MM")
    run.add_argument("policy", choices=POLICIES, help="policy to evaluate")
    add_results_arg(run)
    run.add_argument("--model", default=None, metavar="ZIP", help="DQN model (default RESULTS/models/MONTH/dqn.zip)")
    run.add_argument("--out", default=None, metavar="CSV", help="output (default RESULTS/eval/MONTH/POLICY.csv)")
    add_config_arg(run)
    run.set_defaults(func=_run)

    tab = sub.add_parser(
        "tables", help="build twr50.csv and policies.csv from the evaluation files",
        description="Read every RESULTS/eval/*/*.csv and write RESULTS/tables/twr50.csv (DQN, paper Table 6) "
                    "and RESULTS/tables/policies.csv.",
    )
    add_results_arg(tab)
    tab.set_defaults(func=_tables)
