"""`hab tune MONTH`: an Optuna study of a month's DQN hyperparameters."""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

from hab.commands.common import add_config_arg, add_results_arg, config_from_args, month_arg, option_overrides


def _tune(args: argparse.Namespace) -> int:
    from hab.agents.studies import study_name
    from hab.agents.tune import tune_month

    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s: %(message)s")
    # the options are checked by the schema's rules for tune.timesteps_per_trial, trials, storage
    cfg = config_from_args(args, option_overrides("tune", timesteps_per_trial=args.steps, trials=args.trials,
                                                  storage=args.storage))
    results = Path(args.results)
    out = Path(args.out or results / "tuning" / args.month / "best.yaml")
    study = tune_month(cfg, args.month, cfg.tune.storage, args.study or study_name(cfg, args.month),
                       cfg.tune.trials, results_dir=results, out_yaml=out, heartbeat_s=args.heartbeat)
    print(f"best TWR50 {study.best_value:.4f} (trial {study.best_trial.number}); parameters in {out}")
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add `hab tune`."""
    p = subparsers.add_parser(
        "tune", help="Optuna search of a month's DQN hyperparameters",
        description="TPE + median pruning over learning rate, exploration schedule, network, batch size, train "
        "frequency, gamma and target update interval; objective: mean TWR50 on fixed validation episodes. "
        "Several workers may run against one storage (an RDB URL) at once; a rerun continues the study, "
        "unless a setting a trial depends on changed (then the default study name changes too). "
        "Writes the best parameters as a `train:` overlay YAML for --configfile.")
    p.add_argument("month", metavar="MONTH", type=month_arg, help="YYYY-MM")
    add_results_arg(p)
    p.add_argument("--storage", metavar="URL", help="Optuna storage URL (default: tune.storage)")
    p.add_argument("--study", metavar="NAME", help="study name (default hab-dqn-MONTH-HASH, HASH of the settings a trial depends on)")
    p.add_argument("--trials", type=int, metavar="N", help="finished trials the study should hold (default tune.trials)")
    p.add_argument("--steps", type=int, metavar="N", help="override tune.timesteps_per_trial (env steps)")
    p.add_argument("--out", metavar="FILE", help="default RESULTS/tuning/MONTH/best.yaml")
    p.add_argument("--heartbeat", type=int, default=60, metavar="S",
                   help="seconds between a running trial's heartbeats; a killed worker's trial is failed and "
                   "retried after two missed ones (default 60)")
    add_config_arg(p)
    p.set_defaults(func=_tune)
