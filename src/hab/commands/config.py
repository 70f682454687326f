"""`hab config check`: validate config files as the pipeline would, before a long run."""

from __future__ import annotations

import argparse

from hab.core.config import DEFAULT_CONFIG, load_config


def _check(args: argparse.Namespace) -> int:
    files = list(args.files)
    if args.overlay:
        files = [str(DEFAULT_CONFIG), *files]
    cfg = load_config(*files)
    print(f"config OK: {' + '.join(files) or DEFAULT_CONFIG} (source {cfg.source}, months {', '.join(cfg.months)}, "
          f"{len(cfg.stations)} stations, train {cfg.train.total_timesteps} steps on {cfg.train.device}, "
          f"hash {cfg.hash()})")
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add `hab config check`."""
    p = subparsers.add_parser("config", help="check config files",
                              description="Configuration files (config/README.md).")
    sub = p.add_subparsers(dest="config_command", metavar="ACTION", required=True)
    chk = sub.add_parser(
        "check", help="validate config files (merged in order) against the schema and the cross-field rules",
        description="Load FILE... merged in order as `--config` does, validate them against config/schema.yaml "
        "and the cross-field rules, and print a summary; an error names the file (with line and column for "
        "YAML syntax) or the key. --overlay merges the files over config/config.yaml, as Snakemake's "
        "--configfile does; Snakemake's own message for a bad --configfile gives neither line nor column.")
    chk.add_argument("files", nargs="*", metavar="FILE", help="config YAML files (default config/config.yaml)")
    chk.add_argument("--overlay", action="store_true", help="merge FILE... over config/config.yaml")
    chk.set_defaults(func=_check)
