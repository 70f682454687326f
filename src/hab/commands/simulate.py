"""`hab simulate`: fly one episode with a simple policy and draw the paper's Figure 1 view."""

from __future__ import annotations

import argparse

from hab.commands.common import (
    add_config_arg,
    add_results_arg,
    config_from_args,
    month_arg,
    nonnegative_int_arg,
    positive_int_arg,
)


def _run(args: argparse.Namespace) -> int:
    from hab.report.plots.episode import simulate_to_file
    from hab.sim.loading import load_winds, resolve_month

    cfg = config_from_args(args)
    month = resolve_month(args.month, cfg)
    winds = load_winds(month, cfg, args.results)
    summary = simulate_to_file(winds, cfg, args.policy, args.seed, args.out, frames=args.frames,
                               title=f"{month}: {args.policy} policy, seed {args.seed}")
    print(f"{args.out}: " + ", ".join(f"{k} {v:.3f}" for k, v in summary.items()))
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add `hab simulate`."""
    p = subparsers.add_parser(
        "simulate", help="fly one episode and draw it (PNG or animated GIF)",
        description="Fly one station-keeping episode on a month's built cubes with a simple policy and draw "
                    "the paper's Figure 1 view: the 3D trajectory over the arena with the station circle, the "
                    "altitude profile, and the forecast and synthetic wind columns at the balloon.")
    add_config_arg(p)
    p.add_argument("--month", default=None, type=month_arg, help="YYYY-MM (default: the config's first month)")
    p.add_argument("--policy", choices=["random", "stay", "greedy"], default="random", help="default: random")
    p.add_argument("--seed", type=nonnegative_int_arg, default=0, help="seed of the episode and the policy (default 0)")
    p.add_argument("--out", required=True, metavar="FILE", help="output .png (final view) or .gif (animation)")
    p.add_argument("--frames", type=positive_int_arg, default=40, help="frames of a GIF (default 40)")
    add_results_arg(p)
    p.set_defaults(func=_run)
