"""Arguments shared by the subcommands."""

from __future__ import annotations

import argparse

from hab.config import Config, load_config


def add_config_arg(parser: argparse.ArgumentParser) -> None:
    """Add `--config FILE` (repeatable; later files override earlier ones)."""
    parser.add_argument(
        "--config",
        action="append",
        default=None,
        metavar="FILE",
        help="config YAML (repeatable, merged in order; default config/config.yaml)",
    )


def config_from_args(args: argparse.Namespace) -> Config:
    """The validated config named by `--config` (the repository default when absent)."""
    return load_config(*(args.config or []))


def add_results_arg(parser: argparse.ArgumentParser) -> None:
    """Add `--results DIR` (alias `--results-dir`): the results folder, `results` by default."""
    parser.add_argument("--results", "--results-dir", dest="results", default="results", metavar="DIR",
                        help="results folder holding winds/, models/, ... (default: results)")
