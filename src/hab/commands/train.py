"""`hab train MONTH` and `hab learning-curve`: train (or resume) a month's DQN, draw its curve."""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

from hab.commands.common import add_config_arg, add_results_arg, config_from_args, month_arg, option_overrides


def _train(args: argparse.Namespace) -> int:
    from hab.agents.train import train_month

    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s: %(message)s")
    # the options are checked by the config's own rules (schema and cross-field checks)
    cfg = config_from_args(args, option_overrides("train", total_timesteps=args.steps, device=args.device))
    from hab.core.layout import Layout

    lay = Layout(args.results)
    month, seed = args.month, args.seed
    run_dir = lay.training_dir(month, seed)
    out = train_month(
        cfg,
        month,
        Path(args.out or lay.model(month, seed)),
        lay.curve(month, seed),
        run_dir / "checkpoints",
        tb_dir=None if args.no_tensorboard else run_dir / "tb",
        seed_index=seed,
        cubes=lay.cubes(month),
    )
    print(out)
    return 0


def _curve(args: argparse.Namespace) -> int:
    from hab.report.plots.training import plot_learning_curve_file

    plot_learning_curve_file(args.curve, args.out, args.month)
    print(args.out)
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add `hab train` and `hab learning-curve`."""
    p = subparsers.add_parser(
        "train", help="train (or resume) the DQN of a month on its wind cubes",
        description="Train a stable-baselines3 DQN on MONTH's cubes (RESULTS/winds/{synthetic,forecast}/MONTH.zarr) "
        "with the config's train section. Checkpoints go to RESULTS/training/MONTH/seedK/checkpoints; rerunning a "
        "killed run resumes from the last one. Writes RESULTS/models/MONTH/seedK/dqn.zip and "
        "RESULTS/training/MONTH/seedK/learning_curve.csv.")
    p.add_argument("month", metavar="MONTH", type=month_arg, help="YYYY-MM")
    add_results_arg(p)
    p.add_argument("--seed", type=int, default=0, metavar="K", help="training seed index (default 0)")
    p.add_argument("--out", metavar="FILE", help="model path (default RESULTS/models/MONTH/seedK/dqn.zip)")
    p.add_argument("--steps", type=int, metavar="N", help="override train.total_timesteps (env steps, >= 1)")
    p.add_argument("--device", metavar="DEV", help="override train.device (cpu, cuda, auto, cuda:N)")
    p.add_argument("--no-tensorboard", action="store_true", help="do not write TensorBoard logs")
    add_config_arg(p)
    p.set_defaults(func=_train)

    c = subparsers.add_parser(
        "learning-curve", help="draw a learning curve CSV as the paper's Fig. 2",
        description="Plot mean episode reward and TWR25/50/75 against training steps from a learning_curve.csv.")
    c.add_argument("curve", metavar="CSV", help="results/training/MONTH/seedK/learning_curve.csv")
    c.add_argument("out", metavar="PNG", help="output figure")
    c.add_argument("--month", default="", help="month for the title")
    c.set_defaults(func=_curve)
