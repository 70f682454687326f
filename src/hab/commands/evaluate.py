"""`hab evaluate ...`: run a policy on a month's fixed evaluation episodes, and build the tables."""

from __future__ import annotations

import argparse
from pathlib import Path

from hab.commands.common import add_config_arg, add_results_arg, config_from_args, month_arg
from hab.evaluation import registry


def _run(args: argparse.Namespace) -> int:
    from hab.core.layout import Layout
    from hab.evaluation.episodes import run_evaluate

    cfg = config_from_args(args)
    lay = Layout(args.results)
    spec = registry.get(args.policy)
    seeds = [args.seed] if spec.per_seed else list(range(cfg.train.seeds))  # an ensemble: every seed's model
    models = spec.models(lay, args.month, seeds)
    model = args.model or (models[0] if spec.per_seed else models or None)
    out = Path(args.out or spec.files(lay, args.month, seeds)[0])
    df = run_evaluate(args.month, args.policy, cfg, *lay.cubes(args.month), out, model_path=model)
    cols = ["twr25", "twr50", "twr75", "total_reward", "final_distance_km"]
    counted = df["counted"].to_numpy(bool)
    print(f"{args.policy} on {args.month}: {len(df)} episodes, {counted.sum()} with a forecast score above "
          f"{cfg.eval.score_threshold} -> {out}")
    for name, rows in (("counted episodes (Table 5)", df[counted]), ("all episodes", df)):
        print(name)
        print(rows[cols].agg(["mean", "std"]).to_string(float_format=lambda x: f"{x:.3f}"))
    return 0


def _tables(args: argparse.Namespace) -> int:
    from hab.core.layout import Layout
    from hab.evaluation.tables import run_policies_table, run_twr50_table

    lay = Layout(args.results)
    months = sorted(p.name for p in (lay.root / "eval").glob("*") if p.is_dir())
    paths: dict[tuple[str, str], list[Path]] = {}
    for m in months:
        for pol in registry.names():
            found = registry.get(pol).found_files(lay, m)
            if found:
                paths[(m, pol)] = found
    if not paths:
        raise FileNotFoundError(f"no evaluation files under {lay.root / 'eval'} (run `hab evaluate run` first)")
    dqn = {m: ps for (m, pol), ps in paths.items() if pol == "dqn"}
    if dqn:
        print(run_twr50_table(dqn, lay.table("twr50")).to_string(index=False))
    print(run_policies_table(paths, lay.table("policies")).to_string(index=False))
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add `hab evaluate run|tables`."""
    p = subparsers.add_parser(
        "evaluate", help="evaluate policies on fixed episodes; results tables",
        description="Evaluate the DQN and the baselines (stay, random, greedy, forecast_planner, oracle) on each month's "
                    "fixed, seeded evaluation episodes (docs/evaluation.md).",
    )
    sub = p.add_subparsers(dest="evaluate_command", metavar="ACTION", required=True)

    run = sub.add_parser(
        "run", help="run one policy on one month and write its per-episode CSV",
        description="Fly POLICY on MONTH's evaluation episodes (cfg.eval.episodes, seeded) and write "
                    "RESULTS/eval/MONTH/POLICY.csv; prints the mean and SD of the metrics.",
    )
    run.add_argument("month", metavar="MONTH", type=month_arg, help="YYYY-MM")
    run.add_argument("policy", choices=registry.names(), help="policy to evaluate")
    run.add_argument("--seed", type=int, default=0, metavar="K", help="training seed of a learned policy (default 0)")
    add_results_arg(run)
    run.add_argument("--model", default=None, metavar="ZIP",
                     help="DQN model (default RESULTS/models/MONTH/seedK/dqn.zip)")
    run.add_argument("--out", default=None, metavar="CSV",
                     help="output (default RESULTS/eval/MONTH/POLICY.csv, or RESULTS/eval/MONTH/dqn/seedK.csv)")
    add_config_arg(run)
    run.set_defaults(func=_run)

    tab = sub.add_parser(
        "tables", help="build twr50.csv and policies.csv from the evaluation files",
        description="Read every evaluation file under RESULTS/eval and write RESULTS/tables/twr50.csv (DQN, the "
                    "paper's Table 5) "
                    "and RESULTS/tables/policies.csv.",
    )
    add_results_arg(tab)
    tab.set_defaults(func=_tables)
