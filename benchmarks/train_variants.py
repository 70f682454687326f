"""Train and compare learner variants against the baselines, on validation episodes:
`python -m benchmarks.train_variants`.

Each variant is a config overlay (YAML) over the base config (`--config`, default config/config.yaml).
For every variant, month and training seed it trains a model on the month's cubes in `--results`
(reused when its file exists) and flies it, and the seeds' ensemble, with greedy, the forecast
planner and the oracle beside them, on the month's
**validation** episodes: drawn by Table 5's protocol (`eval.episodes` counted episodes above
`eval.score_threshold`) from the stream `hab.core.rng.VALIDATION_STREAM`, never from the test
stream of the Table 5 episodes, which only the pipeline's final evaluation flies (a choice made on
the reported episodes would inflate the reported margin). The comparison is
`hab.evaluation.tables.policies_table`'s: mean TWR50 on the counted episodes with its 95 % interval
over seeds, the paired differences to greedy and to the forecast planner (the DQN's and the
ensemble's, `dqn_ensemble`: every seed's model as one controller) and the share of the
greedy-to-oracle gap closed, plus the training wall time. Results go to `--out` (CSV, one row per variant and month, marked
`episodes: validation`) and are printed.

    python -m benchmarks.train_variants --months 2023-01 2023-04 --seeds 3 \\
        --variant base='{}' \\
        --variant long='{train: {total_timesteps: 3000000}}'
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import pandas as pd
import yaml

from hab.agents.train import train_month
from hab.core.config import Config, load_config
from hab.core.io import atomic_path
from hab.core.layout import Layout
from hab.core.rng import VALIDATION_STREAM
from hab.evaluation.episodes import read_eval, run_evaluate
from hab.evaluation.tables import policies_table

BASELINES = ("greedy", "forecast_planner", "oracle")


def baseline_key(cfg: Config) -> str:
    """What a baseline's validation flights depend on (seed, sim, eval, winds), hashed, so variants
    that change none of it share the baselines' flights."""
    return cfg.hash("seed", "sim", "eval", "winds")


def validation_eval(cfg: Config, month: str, policy: str, lay: Layout, out: Path,
                    model: Path | Sequence[Path] | None = None) -> pd.DataFrame:
    """`policy`'s per-episode frame on `month`'s validation episodes, flown once into `out`."""
    if not out.exists():
        run_evaluate(month, policy, cfg, *lay.cubes(month), out, model_path=model, progress=False,
                     stream=VALIDATION_STREAM)
    return read_eval(out)


def run_variants(base: Config, variants: Mapping[str, dict[str, Any]], months: Sequence[str], seeds: int,
                 results: str | Path) -> pd.DataFrame:
    """Train every variant (a config overlay over `base`) for `months` x `seeds` and compare it (and
    its seeds' ensemble) with greedy, the forecast planner and the oracle on the validation
    episodes; one row per variant and month."""
    lay = Layout(results)
    runs = lay.root / "experiments" / "train_variants"
    rows = []
    for name, overlay in variants.items():
        cfg = base.with_(overlay, validate=True)
        root = runs / name
        baselines = runs / "baselines" / baseline_key(cfg)
        for month in months:
            frames, wall = [], []
            for k in range(seeds):
                model = root / "models" / month / f"seed{k}" / "dqn.zip"
                run_dir = root / "training" / month / f"seed{k}"
                t0 = time.time()
                if not model.exists():
                    train_month(cfg, month, model, run_dir / "learning_curve.csv", run_dir / "checkpoints",
                                seed_index=k, cubes=lay.cubes(month), progress=False)
                    wall.append(time.time() - t0)
                frames.append(validation_eval(cfg, month, "dqn", lay, root / "validation" / month / f"seed{k}.csv",
                                              model))
            models = [root / "models" / month / f"seed{k}" / "dqn.zip" for k in range(seeds)]
            flights = {(month, "dqn"): frames, (month, "dqn_ensemble"): [
                validation_eval(cfg, month, "dqn_ensemble", lay, root / "validation" / month / "ensemble.csv", models)]}
            for b in BASELINES:
                flights[(month, b)] = [validation_eval(cfg, month, b, lay, baselines / month / f"{b}.csv")]
            table = policies_table(flights).set_index("policy")
            r, ens = table.loc["dqn"], table.loc["dqn_ensemble"]
            rows.append({
                "variant": name, "month": month, "episodes": "validation", "seeds": seeds,
                "dqn": r["counted_twr50_mean"], "dqn_ci_lo": r["counted_twr50_ci_lo"],
                "dqn_ci_hi": r["counted_twr50_ci_hi"],
                "greedy": table.loc["greedy", "counted_twr50_mean"],
                "oracle": table.loc["oracle", "counted_twr50_mean"],
                "minus_greedy": r["counted_twr50_minus_greedy"],
                "minus_greedy_ci_lo": r["counted_twr50_minus_greedy_ci_lo"],
                "minus_greedy_ci_hi": r["counted_twr50_minus_greedy_ci_hi"], "gap_closed": r["counted_gap_closed"],
                "forecast_planner": table.loc["forecast_planner", "counted_twr50_mean"],
                **{f"{who}minus_forecast_planner{end}": row[f"counted_twr50_minus_forecast_planner{end}"]
                   for who, row in (("", r), ("ensemble_", ens)) for end in ("", "_ci_lo", "_ci_hi")},
                "ensemble": ens["counted_twr50_mean"],
                "train_s_per_seed": sum(wall) / len(wall) if wall else float("nan"),
            })
            print(pd.DataFrame(rows[-1:]).to_string(index=False, float_format=lambda x: f"{x:.3f}"), flush=True)
    return pd.DataFrame(rows)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--months", nargs="+", required=True)
    p.add_argument("--seeds", type=int, default=3)
    p.add_argument("--variant", action="append", required=True, metavar="NAME=YAML",
                   help="a named config overlay, e.g. long='{train: {total_timesteps: 3000000}}'")
    p.add_argument("--config", nargs="*", default=[],
                   help="config files under the variants (default config/config.yaml)")
    p.add_argument("--results", default="results")
    p.add_argument("--out", default="results/tables/train_variants.csv")
    args = p.parse_args(argv)
    base = load_config(*args.config)
    variants = {}
    for spec in args.variant:
        name, _, text = spec.partition("=")
        variants[name] = yaml.safe_load(text) or {}
    out = run_variants(base, variants, args.months, args.seeds, args.results)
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
