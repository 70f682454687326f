"""Wall time of evaluating every policy on one month's episodes (the eval stage's budget).

    .venv/bin/python benchmarks/bench_eval.py 2023-07 [--results results] [--episodes 512]

Needs the month's cubes (and results/models/{month}/seed0/dqn.zip for the dqn row). Each policy runs
once after a warm-up batch (numba compilation and the torch import are not timed). Prints
seconds, balloon-steps per second of the policy's own episodes, and mean TWR50.
"""

from __future__ import annotations

import argparse
import time

from hab.core.config import load_config
from hab.core.layout import Layout
from hab.evaluation.episodes import MonthData, evaluate_policy
from hab.sim.loading import cube_paths


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("month")
    ap.add_argument("--results", default="results")
    ap.add_argument("--episodes", type=int, default=None, help="override eval.episodes")
    ap.add_argument("--policies", default="stay,random,greedy,dqn,oracle")
    args = ap.parse_args()
    cfg = load_config()
    if args.episodes:
        cfg = cfg.with_("eval.episodes", args.episodes)
    data = MonthData.load(args.month, *cube_paths(args.month, args.results))
    model = Layout(args.results).model(args.month, 0)
    warm = cfg.with_("eval.episodes", 4, "eval.batch_size", 4, "sim.steps", 300)
    print(f"{'policy':8s} {'seconds':>8s} {'balloon-steps/s':>16s} {'TWR50':>6s}")
    for policy in args.policies.split(","):
        if policy == "dqn" and not model.is_file():
            print(f"{policy:8s} (no model at {model})")
            continue
        mp = model if policy == "dqn" else None
        evaluate_policy(policy, data, warm, mp)
        t = time.perf_counter()
        df = evaluate_policy(policy, data, cfg, mp)
        dt = time.perf_counter() - t
        rate = len(df) * cfg.sim.steps / dt
        print(f"{policy:8s} {dt:8.1f} {rate:16,.0f} {df['twr50'].mean():6.3f}")


if __name__ == "__main__":
    main()
