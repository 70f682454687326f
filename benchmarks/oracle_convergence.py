"""How far the oracle is from converged: its TWR50 as the planner's search grows.

    .venv/bin/python -m benchmarks.oracle_convergence [--months 2023-01 ...] [--episodes 128]
        [--variant NAME=YAML ...] [--policy oracle|forecast_planner] [--out results/tables/oracle_convergence.csv]

`--policy forecast_planner` runs the same study on the forecast planner (`hab.agents.planner`),
its variants overlays of `eval.forecast_planner`.

The oracle (`hab.agents.oracle`) flies each month's first `--episodes` counted **validation**
episodes (Table 5's protocol, drawn from `hab.core.rng.VALIDATION_STREAM`, so the study chooses
nothing on the test episodes) under the config's planner (`--config` overlays change it) and under
each variant, an overlay of its `eval.oracle` keys: by default each knob doubled alone (candidates,
horizon, replanning twice as often, plan segments, the beam, a finer look-ahead step). Per variant and
month: the mean TWR50 with its 95 % t interval over episodes, the paired change from the default
(same episodes, same noise) with its interval, and the CPU seconds of the flights. The search has
converged where doubling it changes TWR50 by less than 0.01.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import pandas as pd
import yaml

from hab.core.config import load_config
from hab.core.io import atomic_path
from hab.core.layout import Layout
from hab.core.rng import VALIDATION_STREAM
from hab.evaluation.episodes import evaluate_policy
from hab.evaluation.stats import t_interval
from hab.winds.month import MonthData

DOUBLINGS = {
    "candidates x2": {"candidates": 18},
    "horizon x2": {"horizon_steps": 240},
    "replan x2": {"replan_steps": 15},
    "two segments": {"segments": 2},
    "four segments": {"segments": 4},
    "four segments, beam x2": {"segments": 4, "beam": 8},
    "look-ahead step / 2": {"plan_dt_s": 150.0},
}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--months", nargs="+", default=None)
    p.add_argument("--episodes", type=int, default=128)
    p.add_argument("--variant", action="append", default=[], metavar="NAME=YAML",
                   help="an eval.oracle overlay, e.g. big='{candidates: 36}' (default: the doublings)")
    p.add_argument("--policy", default="oracle", choices=("oracle", "forecast_planner"),
                   help="the planner studied (its eval section is what the variants overlay)")
    p.add_argument("--config", nargs="*", default=[])
    p.add_argument("--results", default="results")
    p.add_argument("--out", default="results/tables/oracle_convergence.csv")
    args = p.parse_args(argv)
    base = load_config(*args.config)
    base = base.with_("eval.episodes", args.episodes, "eval.all_episodes", False)
    variants = {"default": {}}
    variants.update({n: yaml.safe_load(t) or {} for n, _, t in (v.partition("=") for v in args.variant)}
                    if args.variant else DOUBLINGS)
    lay = Layout(args.results)
    rows = []
    for month in args.months or list(base.months):
        data = MonthData.load(month, *lay.cubes(month), time_interpolation=base.winds.time_interpolation)
        ref = None
        for name, overlay in variants.items():
            cfg = base.with_({"eval": {args.policy: overlay}}, validate=True)
            t0 = time.process_time()
            twr = evaluate_policy(args.policy, data, cfg, stream=VALIDATION_STREAM)["twr50"].to_numpy()
            cpu = time.process_time() - t0
            ref = twr if ref is None else ref
            mean, lo, hi = t_interval(twr)
            d, dlo, dhi = t_interval(twr - ref)
            rows.append({"month": month, "variant": name, "policy": args.policy,
                         "settings": dataclasses.asdict(getattr(cfg.eval, args.policy)),
                         "episodes": twr.size, "twr50": mean, "twr50_ci_lo": lo, "twr50_ci_hi": hi,
                         "change": d, "change_ci_lo": dlo, "change_ci_hi": dhi, "cpu_s": cpu})
            print(f"{month} {name:>20}: TWR50 {mean:.3f} [{lo:.3f}, {hi:.3f}], change {d:+.3f} "
                  f"[{dlo:+.3f}, {dhi:+.3f}], {cpu:.0f} s CPU", flush=True)
    out = pd.DataFrame(rows)
    with atomic_path(Path(args.out)) as tmp:
        out.to_csv(tmp, index=False, float_format="%.4f")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
