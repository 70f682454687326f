"""Train and evaluate learner variants against the baselines: `python -m benchmarks.train_variants`.

Each variant is a config overlay (YAML) over config/config.yaml. For every variant, month and
training seed it trains a model on the month's cubes in `--results` (reused when its file
exists), evaluates it on the month's evaluation set (the same episodes as the pipeline's), and
sets it beside the pipeline's greedy and oracle evaluations (`results/eval/{month}/greedy.csv`,
`oracle.csv`, which must exist: run `snakemake -c2 evaluation` first) with
`hab.evaluation.tables.policies_table`: mean TWR50 on the counted episodes with its 95 % interval over
seeds, the paired difference to greedy and the share of the greedy-to-oracle gap closed, plus
the training wall time. Results go to `--out` (CSV) and are printed.

    python -m benchmarks.train_variants --months 2023-01 2023-04 --seeds 3 \\
        --variant base='{}' \\
        --variant long='{train: {total_timesteps: 3000000}}'
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import pandas as pd
import yaml

from hab.agents.train import train_month
from hab.core.config import deep_merge, from_dict, load_config
from hab.core.io import atomic_path
from hab.core.layout import Layout
from hab.evaluation.episodes import read_eval, run_evaluate
from hab.evaluation.tables import policies_table


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--months", nargs="+", required=True)
    p.add_argument("--seeds", type=int, default=3)
    p.add_argument("--variant", action="append", required=True, metavar="NAME=YAML",
                   help="a named config overlay, e.g. long='{train: {total_timesteps: 3000000}}'")
    p.add_argument("--results", default="results")
    p.add_argument("--out", default="results/tables/train_variants.csv")
    args = p.parse_args(argv)
    base = load_config()
    lay = Layout(args.results)
    rows = []
    for spec in args.variant:
        name, _, text = spec.partition("=")
        overlay = yaml.safe_load(text) or {}
        cfg = from_dict(deep_merge(base.to_dict(), overlay))
        root = lay.root / "experiments" / "train_variants" / name
        for month in args.months:
            frames, wall = [], []
            for k in range(args.seeds):
                model = root / "models" / month / f"seed{k}" / "dqn.zip"
                run_dir = root / "training" / month / f"seed{k}"
                t0 = time.time()
                if not model.exists():
                    train_month(cfg, month, model, run_dir / "learning_curve.csv", run_dir / "checkpoints",
                                seed_index=k, cubes=lay.cubes(month), progress=False)
                    wall.append(time.time() - t0)
                ev = root / "eval" / month / f"seed{k}.csv"
                if not ev.exists():
                    run_evaluate(month, "dqn", cfg, *lay.cubes(month), ev, model_path=model, progress=False)
                frames.append(read_eval(ev))
            table = policies_table({
                (month, "dqn"): frames,
                (month, "greedy"): [read_eval(lay.evaluation(month, "greedy"))],
                (month, "oracle"): [read_eval(lay.evaluation(month, "oracle"))],
            }).set_index("policy")
            r = table.loc["dqn"]
            rows.append({
                "variant": name, "month": month, "seeds": args.seeds,
                "dqn": r["counted_twr50_mean"], "dqn_ci_lo": r["counted_twr50_ci_lo"],
                "dqn_ci_hi": r["counted_twr50_ci_hi"],
                "greedy": table.loc["greedy", "counted_twr50_mean"], "oracle": table.loc["oracle", "counted_twr50_mean"],
                "minus_greedy": r["counted_twr50_minus_greedy"], "minus_greedy_ci_lo": r["counted_twr50_minus_greedy_ci_lo"],
                "minus_greedy_ci_hi": r["counted_twr50_minus_greedy_ci_hi"], "gap_closed": r["counted_gap_closed"],
                "train_s_per_seed": sum(wall) / len(wall) if wall else float("nan"),
            })
            print(pd.DataFrame(rows[-1:]).to_string(index=False, float_format=lambda x: f"{x:.3f}"), flush=True)
    out = pd.DataFrame(rows)
    old = Path(args.out)
    if old.exists():  # keep the rows of other variants and months
        prev = pd.read_csv(old)
        keys = set(zip(out["variant"], out["month"], strict=True))
        prev = prev[[(v, m) not in keys for v, m in zip(prev["variant"], prev["month"], strict=True)]]
        out = pd.concat([prev, out], ignore_index=True)
    with atomic_path(old) as tmp:
        out.to_csv(tmp, index=False, float_format="%.4f")
    print(out.to_string(index=False, float_format=lambda x: f"{x:.3f}"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
