"""The `hab` command: a thin layer over the library.

Every module in `hab.commands` that defines `register(subparsers)` adds its subcommands, so a
stage's command lives beside nothing else and `hab --help` lists them all.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
from collections.abc import Sequence

import hab
import hab.commands


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="hab",
        description="Station-keeping high-altitude balloons with deep RL: data, winds, simulator, training.",
    )
    parser.add_argument("--version", action="version", version=f"hab {hab.__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for info in sorted(pkgutil.iter_modules(hab.commands.__path__), key=lambda m: m.name):
        module = importlib.import_module(f"hab.commands.{info.name}")
        register = getattr(module, "register", None)
        if register is not None:
            register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the `hab` console script."""
    from hab.core.errors import ConfigError, HabError

    try:
        parser = build_parser()
    except ConfigError as exc:  # the packaged defaults (config/config.yaml), read when a command imports them
        print(f"hab: error: {exc}", file=sys.stderr)
        return 2
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (ConfigError, HabError, FileNotFoundError, ValueError) as exc:
        print(f"hab {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
