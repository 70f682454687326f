"""Arguments shared by the subcommands."""

from __future__ import annotations

import argparse
import math
from typing import Any

from hab.core.config import Config, ConfigError, load_config


def add_config_arg(parser: argparse.ArgumentParser) -> None:
    """Add `--config FILE` (repeatable; later files override earlier ones)."""
    parser.add_argument(
        "--config",
        action="append",
        default=None,
        metavar="FILE",
        help="config YAML (repeatable, merged in order; default config/config.yaml)",
    )


def config_from_args(args: argparse.Namespace, overrides: dict[str, Any] | None = None) -> Config:
    """The validated config named by `--config` (the repository default when absent).

    `overrides` (e.g. ``{"train": {"total_timesteps": 5}}`` from command-line options) are merged
    over the files before validation, so an option is checked by the same rules as the config key.
    """
    try:
        return load_config(*(args.config or []), overrides=overrides)
    except ConfigError as exc:
        for section, values in (overrides or {}).items():
            for key in values:
                if str(exc).startswith(f"config {section}.{key}:"):
                    raise ConfigError(f"{exc} (the value given on the command line)") from None
        raise


def option_overrides(section: str, **values: Any) -> dict[str, Any] | None:
    """``{section: {key: value}}`` of the options that were given (not None), or None if none was."""
    given = {k: v for k, v in values.items() if v is not None}
    return {section: given} if given else None


def month_arg(text: str) -> str:
    """An argparse type: a month as YYYY-MM (the error says the format)."""
    from hab.core.months import parse_month

    try:
        parse_month(text)
    except ConfigError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a month: expected YYYY-MM, e.g. 2023-07") from None
    return text


def positive_int_arg(text: str) -> int:
    """An argparse type: an integer >= 1."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"{n} must be at least 1")
    return n


def nonnegative_int_arg(text: str) -> int:
    """An argparse type: an integer >= 0 (e.g. a seed)."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if n < 0:
        raise argparse.ArgumentTypeError(f"{n} must be 0 or more")
    return n


def latitude_arg(text: str) -> float:
    """An argparse type: a latitude in [-90, 90] deg N."""
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number (deg N)") from None
    if not (math.isfinite(x) and -90.0 <= x <= 90.0):
        raise argparse.ArgumentTypeError(f"latitude {text} is outside [-90, 90] deg N")
    return x


def longitude_arg(text: str) -> float:
    """An argparse type: a longitude (deg E), any finite value, wrapped into [-180, 180) as the library does."""
    from hab.core.geo import wrap_lon

    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number (deg E)") from None
    if not math.isfinite(x):
        raise argparse.ArgumentTypeError(f"longitude {text} is not finite")
    return float(wrap_lon(x))


def add_results_arg(parser: argparse.ArgumentParser) -> None:
    """Add `--results DIR` (alias `--results-dir`): the results folder, `results` by default."""
    parser.add_argument("--results", "--results-dir", dest="results", default="results", metavar="DIR",
                        help="results folder holding winds/, models/, ... (default: results)")
