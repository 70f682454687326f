"""How long the pipeline's jobs took, from the rules' Snakemake `benchmark:` files.

Every timed rule writes `results/benchmarks/rules/<stage>/...tsv` (Snakemake's columns: `s` wall
seconds, `cpu_time`, memory); `stage_times` groups them by stage, `make demo` prints that table at
the end beside its own wall time (`results/benchmarks/demo.json`), and the README's results block
quotes both (`hab.report.readme`).

    python -m hab.report.timings [--results results] [--wall-s SECONDS]
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from hab.core.io import write_text_atomic

# the main pipeline's stages, in the order they run, by their folder under results/benchmarks/rules
STAGES = {"synthetic_cube": "synthetic cubes", "forecast_cube": "forecast cubes", "model_variation": "model variation",
          "score": "forecast scores", "train": "training", "eval": "evaluation"}


def benchmark_summary(files: Mapping[str, Sequence[str | Path]]) -> pd.DataFrame:
    """Wall seconds per part from Snakemake benchmark TSVs (`files[part]`): jobs, the sum of their
    seconds, the longest job, and the sum of their CPU seconds."""
    rows = []
    for part, paths in files.items():
        frames = [pd.read_csv(p, sep="\t") for p in paths]
        secs = [float(f["s"].iloc[-1]) for f in frames]
        cpu = [float(f["cpu_time"].iloc[-1]) for f in frames if "cpu_time" in f]
        rows.append({"part": part, "jobs": len(secs), "job_s_sum": float(np.sum(secs)) if secs else 0.0,
                     "job_s_max": float(np.max(secs)) if secs else 0.0,
                     "cpu_s_sum": float(np.sum(cpu)) if cpu else float("nan")})
    return pd.DataFrame(rows)


def stage_files(results_dir: str | Path = "results") -> dict[str, list[Path]]:
    """The main pipeline's benchmark TSVs under `results_dir`, by stage (`STAGES`; missing stages empty)."""
    root = Path(results_dir) / "benchmarks" / "rules"
    out: dict[str, list[Path]] = {}
    for key, name in STAGES.items():
        single = root / f"{key}.tsv"
        files = [single] if single.is_file() else sorted((root / key).rglob("*.tsv")) if (root / key).is_dir() else []
        if key == "train":  # the tuned models are the tuned target's, not the demo's
            files = [f for f in files if "tuned" not in f.parts]
        out[name] = files
    return out


def stage_times(results_dir: str | Path = "results") -> pd.DataFrame:
    """`benchmark_summary` of the main pipeline's stages (the stages with no job left out)."""
    files = {k: v for k, v in stage_files(results_dir).items() if v}
    return benchmark_summary(files)


def format_minutes(seconds: float) -> str:
    """'13 min 53 s' (or '42 s')."""
    s = int(round(seconds))
    return f"{s // 60} min {s % 60} s" if s >= 60 else f"{s} s"


def stage_markdown(table: pd.DataFrame) -> str:
    """The stage table as markdown: jobs, job time (min), longest job (s), CPU (s)."""
    lines = ["| stage | jobs | job time | longest job | CPU |", "|---|---|---|---|---|"]
    for r in table.itertuples():
        cpu = "" if not np.isfinite(r.cpu_s_sum) else f"{r.cpu_s_sum:,.0f} s"
        lines.append(f"| {r.part} | {r.jobs} | {r.job_s_sum / 60:.1f} min | {r.job_s_max:.0f} s | {cpu} |")
    return "\n".join(lines)


def demo_record_path(results_dir: str | Path = "results") -> Path:
    """Where `make demo` records its wall time: results/benchmarks/demo.json."""
    return Path(results_dir) / "benchmarks" / "demo.json"


def write_demo_record(results_dir: str | Path, wall_s: float, commit: str, stages: pd.DataFrame | None = None) -> Path:
    """Record a demo run's wall time (s, install excluded), the commit it ran and its stage table
    (`stage_times` at its end: targets run later add their own jobs to the benchmark folders),
    atomically."""
    path = demo_record_path(results_dir)
    path.parent.mkdir(parents=True, exist_ok=True)
    record: dict[str, object] = {"wall_s": round(float(wall_s), 1), "commit": commit}
    if stages is not None:
        record["stages"] = stages.to_dict("records")
    write_text_atomic(path, json.dumps(record) + "\n")
    return path


def recorded_stage_times(record: Mapping[str, object], results_dir: str | Path = "results") -> pd.DataFrame:
    """The stage table a demo record holds (`write_demo_record`), else today's `stage_times`."""
    stages = record.get("stages")
    return pd.DataFrame(stages) if isinstance(stages, list) and stages else stage_times(results_dir)


def main(argv: list[str] | None = None) -> None:
    """Entry point: print the stage table (and record the demo's wall time when given)."""
    ap = argparse.ArgumentParser(description="the pipeline's per-stage job times from the rules' benchmark files")
    ap.add_argument("--results", default="results")
    ap.add_argument("--wall-s", type=float, default=None, help="the whole run's wall time, to record and print")
    ap.add_argument("--commit", default="", help="the commit the run was made at (recorded with --wall-s)")
    args = ap.parse_args(argv)
    table = stage_times(args.results)
    if args.wall_s is not None:
        write_demo_record(args.results, args.wall_s, args.commit, table)
        print(f"make demo: {format_minutes(args.wall_s)} wall time (install excluded)")
    if len(table):
        print(stage_markdown(table))


if __name__ == "__main__":
    main()
