"""Measure each difference from the authors' choices alone: `python -m hab.experiments.deviations`.

Every row of `TOGGLES` is one element of docs/deviations.md: a config overlay that switches hab's
default to the authors' choice (config/authors.yaml holds them all together). Each runs the
pipeline in its own folder under `results/deviations/<name>/` with the same seeds, reusing from
the default run (the current `results/`) whatever the change does not touch:

- `score`: only the forecast-score samples and Tables 3-4 are rebuilt (cubes reused);
- `eval`: the cubes and the trained models are reused, every policy is re-evaluated (the change
  acts on the environment or the evaluation, not on what the learner saw: its effect on training
  is not in the number);
- `train`: the cubes are reused, the models retrained and re-evaluated;
- `winds`: everything from the soundings on is rebuilt.

The result is one row per toggle and month with Table 5's mean TWR50 (counted episodes) of the
DQN, greedy and the oracle, and the zero share and mean of Tables 3-4, beside the default's;
written to `--out` (CSV) and printed as markdown. `--only NAME ...` runs some toggles. A toggle's
folder keeps its Snakemake state: a rerun rebuilds only what changed since (a toggle whose tables
are up to date is not rerun; a changed default, e.g. a new gamma, retrains it).
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd
import yaml

from hab.core.io import atomic_path


@dataclass(frozen=True)
class Toggle:
    """One deviation: its name, the overlay that switches it to the authors' choice, and what it touches."""

    name: str
    overlay: dict[str, Any]
    scope: str  # score | eval | train | winds
    note: str = ""
    reuse: tuple[str, ...] = field(default=())


TOGGLES: tuple[Toggle, ...] = (
    Toggle("fs_lookups", {"score": {"lookup_hours": [0, 6, 12, 18]}}, "eval",
           "forecast score from 4 lookups at 0/6/12/18 h; changes which episodes count"),
    Toggle("table4_filter", {"score": {"table_filter": "forecast"}}, "score", "Table 4 filtered on the ERA5 score"),
    Toggle("sigma_cells", {"winds": {"smoothing_sigma_cells": 12}}, "winds", "sigma 12 cells of 0.25 deg"),
    Toggle("time_previous", {"winds": {"time_interpolation": "previous"}}, "eval",
           "piecewise-constant time lookups of both cubes"),
    Toggle("stay_noise_0", {"sim": {"stay_ms": {"mean": 0.0, "sd": 0.0}}}, "eval", "stay exactly 0 m/s"),
    Toggle("arena_300", {"sim": {"arena_km": 300.0}}, "eval", "a 300 km arena (+/- 150 km)"),
    Toggle("ceiling_25500", {"sim": {"altitude_max_m": 25500.0}}, "eval", "altitude ceiling 25.5 km"),
    Toggle("eval_epsilon", {"eval": {"dqn_epsilon": 0.1}}, "eval", "epsilon-greedy evaluation at 0.1"),
    Toggle("cliff_authors", {"sim": {"c_cliff": 0.8, "cliff_base": math.e}}, "train",
           "cliff 0.8 exp(-(d - 50) / 100 km)"),
    Toggle("time_limit_terminate", {"sim": {"time_limit": "terminate"}}, "train", "no bootstrap at the 20 h limit"),
    Toggle("exploration_authors", {"train": {"dqn": {"exploration_initial_eps": 0.75, "exploration_fraction": 0.25}}},
           "train", "epsilon 0.75 -> 0.1 over 25 %"),
    Toggle("target_125k", {"train": {"dqn": {"target_update_interval": 125000}}}, "train",
           "target network every 125 000 env steps"),
    Toggle("no_select_best", {"train": {"select_best": False}}, "train", "keep the last model"),
)

REPO = Path(__file__).resolve().parents[3]


def _link(src: Path, dst: Path) -> None:
    if dst.is_symlink() or dst.exists():
        return
    dst.parent.mkdir(parents=True, exist_ok=True)
    dst.symlink_to(src.resolve(), target_is_directory=src.is_dir())


def prepare(toggle: Toggle, base: Path, work: Path, extra: dict[str, Any]) -> Path:
    """Lay out the toggle's folder: its overlay and links to what it reuses of the default run."""
    work.mkdir(parents=True, exist_ok=True)
    _link(base / "data", work / "data")
    if toggle.scope in ("score", "eval", "train"):
        _link(base / "results" / "winds", work / "results" / "winds")
    if toggle.scope == "eval":
        _link(base / "results" / "models", work / "results" / "models")
    overlay = _merge(extra, toggle.overlay)
    path = work / "overlay.yaml"
    with atomic_path(path) as tmp:
        tmp.write_text(yaml.safe_dump(overlay, sort_keys=False))
    return path


def _merge(a: dict[str, Any], b: dict[str, Any]) -> dict[str, Any]:
    out = dict(a)
    for k, v in b.items():
        out[k] = _merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def targets(toggle: Toggle) -> list[str]:
    """The tables the toggle rebuilds."""
    if toggle.scope == "score":
        return ["results/tables/forecast_score_zero.csv", "results/tables/forecast_score_mean.csv"]
    return ["results/tables/policies.csv", "results/tables/forecast_score_zero.csv",
            "results/tables/forecast_score_mean.csv"]


def run(toggle: Toggle, base: Path, out_root: Path, extra: dict[str, Any], cores: int) -> Path:
    """Build the toggle's tables with Snakemake (nothing is rerun when they exist)."""
    work = out_root / toggle.name
    overlay = prepare(toggle, base, work, extra)
    cmd = [sys.executable, "-m", "snakemake", "-s", str(REPO / "Snakefile"), "--directory", str(work),
           "--configfile", str(REPO / "config" / "config.yaml"), str(overlay), f"-c{cores}", *targets(toggle)]
    log = work / "snakemake.log"
    with open(log, "w") as fh:
        done = subprocess.run(cmd, stdout=fh, stderr=subprocess.STDOUT, env=os.environ.copy())
    if done.returncode != 0:
        raise RuntimeError(f"toggle {toggle.name}: snakemake failed (rc {done.returncode}); see {log}")
    return work


def summarise(name: str, work: Path) -> pd.DataFrame:
    """One row per month: Table 5 TWR50 (counted) of dqn, greedy, oracle; Tables 3-4 forecast columns."""
    rows = []
    zero = pd.read_csv(work / "results/tables/forecast_score_zero.csv").set_index("month")
    mean = pd.read_csv(work / "results/tables/forecast_score_mean.csv").set_index("month")
    pol_path = work / "results/tables/policies.csv"
    pol = pd.read_csv(pol_path).set_index(["month", "policy"]) if pol_path.exists() else None
    for month in zero.index:
        row: dict[str, Any] = {"toggle": name, "month": month,
                               "forecast_zero_pct": zero.loc[month, "forecast_zero_pct"],
                               "forecast_mean": mean.loc[month, "forecast_mean"],
                               "synthetic_mean": mean.loc[month, "synthetic_mean"]}
        for policy in ("dqn", "greedy", "oracle"):
            key = (month, policy)
            ok = pol is not None and key in pol.index
            row[f"{policy}_twr50"] = pol.loc[key, "counted_twr50_mean"] if ok else float("nan")
        rows.append(row)
    return pd.DataFrame(rows)


def quick_scores(base_results: Path) -> pd.DataFrame:
    """Tables 3 and 4 of the default run's cubes under the score toggles (no pipeline run): per
    toggle and month, the zero shares and filtered means of both cubes, on the same windows."""
    import dataclasses

    from hab.core.config import load_config
    from hab.core.layout import Layout
    from hab.score.tables import generator_for, mean_table, read_scores, score_month, zero_table
    from hab.winds.cube import open_cube

    cfg = load_config()
    lay = Layout(base_results)
    default = {m: read_scores(lay.root / "score" / f"{m}.csv") for m in cfg.months}
    lk_cfg = dataclasses.replace(cfg, score=dataclasses.replace(cfg.score, lookup_hours=(0.0, 6.0, 12.0, 18.0)))
    lookups = {}
    for m in cfg.months:
        syn, fc = lay.cubes(m)
        lookups[m] = score_month(open_cube(fc, kind="forecast").load(), open_cube(syn, kind="synthetic").load(),
                                 lk_cfg, generator_for(lk_cfg, m))
    rows = []
    for name, scores, filt in (("default", default, "each"), ("fs_lookups", lookups, "each"),
                               ("table4_filter", default, "forecast")):
        zero, mean = zero_table(scores).set_index("month"), mean_table(scores, filt).set_index("month")
        for m in cfg.months:
            rows.append({"toggle": name, "month": m, **zero.loc[m, ["forecast_zero_pct", "synthetic_zero_pct"]],
                         **mean.loc[m, ["forecast_mean", "synthetic_mean", "difference_mean"]]})
    return pd.DataFrame(rows)


def quick_eval(base_results: Path, policies: list[str]) -> pd.DataFrame:
    """Table 5 (counted and all episodes) of `policies` under each evaluation-only toggle, with the
    default run's cubes and first-seed models (no pipeline run, nothing retrained)."""
    from hab.core.config import deep_merge, from_dict, load_config
    from hab.core.layout import Layout
    from hab.evaluation.episodes import evaluate_policy
    from hab.winds.month import MonthData

    base = load_config()
    lay = Layout(base_results)
    toggles = [Toggle("default", {}, "eval"), *(t for t in TOGGLES if t.scope == "eval")]
    rows = []
    for m in base.months:
        for t in toggles:
            cfg = from_dict(deep_merge(base.to_dict(), t.overlay))
            data = MonthData.load(m, *lay.cubes(m), time_interpolation=cfg.winds.time_interpolation)
            for pol in policies:
                if t.name == "eval_epsilon" and pol != "dqn":
                    continue  # only the DQN explores
                df = evaluate_policy(pol, data, cfg, lay.model(m, 0) if pol == "dqn" else None)
                c = df[df["counted"]]
                rows.append({"toggle": t.name, "month": m, "policy": pol, "counted": len(c), "all": len(df),
                             "counted_twr50": c["twr50"].mean(), "all_twr50": df["twr50"].mean()})
                print(rows[-1], flush=True)
    return pd.DataFrame(rows)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m hab.experiments.deviations", description=__doc__.splitlines()[0])
    p.add_argument("--base", default=".", help="the default run's folder (holding data/ and results/)")
    p.add_argument("--only", nargs="*", default=None, help="toggle names to run (default: all)")
    p.add_argument("--seeds", type=int, default=1, help="training seeds of the retrained toggles (default 1)")
    p.add_argument("--policies", nargs="+", default=["dqn", "greedy", "oracle"],
                   help="policies to evaluate (default dqn greedy oracle; the DQN is always one)")
    p.add_argument("--cores", type=int, default=2)
    p.add_argument("--out", default="results/tables/deviations.csv")
    p.add_argument("--quick", action="store_true",
                   help="no pipeline runs: Tables 3-4 under the score toggles and Table 5 of --policies under the "
                        "evaluation-only toggles, from the default run's cubes and first-seed models")
    args = p.parse_args(argv)
    base = Path(args.base).resolve()
    if args.quick:
        for name, frame in (("score", quick_scores(base / "results")), ("eval", quick_eval(base / "results", args.policies))):
            path = Path(args.out).with_name(Path(args.out).stem + f"_{name}.csv")
            with atomic_path(path) as tmp:
                frame.to_csv(tmp, index=False, float_format="%.4f")
            print(frame.to_string(index=False, float_format=lambda x: f"{x:.3f}"))
        return 0
    out_root = base / "results" / "deviations"
    extra: dict[str, Any] = {"train": {"seeds": args.seeds}, "eval": {"policies": list(args.policies)}}
    chosen = [t for t in TOGGLES if args.only is None or t.name in args.only]
    unknown = set(args.only or ()) - {t.name for t in TOGGLES}
    if unknown:
        p.error(f"unknown toggle(s) {sorted(unknown)}; choose from {[t.name for t in TOGGLES]}")
    default = Toggle("default", {}, "eval")
    frames = []
    for t in [default, *chosen]:
        print(f"[deviations] {t.name} ({t.scope})", flush=True)
        frames.append(summarise(t.name, run(t, base, out_root, extra, args.cores)))
    table = pd.concat(frames, ignore_index=True)
    with atomic_path(args.out) as tmp:
        table.to_csv(tmp, index=False, float_format="%.4f")
    print(table.to_markdown(index=False, floatfmt=".3f") if hasattr(table, "to_markdown") else table.to_string())
    return 0


if __name__ == "__main__":
    sys.exit(main())
