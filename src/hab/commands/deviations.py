"""`hab deviations`: measure each departure from the paper in its own pipeline run, and write the record.

The default run and every toggle of `hab.experiments.deviations` run Snakemake in their own folder
under `BASE/results/deviations/<name>/`, over the base run's config files (`--config`, in order)
and the toggle's overlay. What happened is read from Snakemake's exit status and the toggle's
output files, never from its log: a nonzero status is a failed run (its error, quoted from the
log, goes to the folder's `outcome.json`); a run that changed its tables (their size or modified
time) adds its commit to the folder's `run.json`, one that changed none leaves it as it was. The
record (`--out`, default results/tables/deviations.csv) is then written from the folders, and with
`--doc` the generated block of docs/deviations.md. `--quick` runs no pipeline: Tables 3-4 under the
score toggles and Table 5 under the evaluation toggles, from the base run's cubes and models.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from hab.commands.common import add_config_arg, config_from_args, positive_int_arg

if TYPE_CHECKING:
    from hab.experiments.deviations import Toggle

Runner = Callable[..., subprocess.CompletedProcess]


def _stamps(work: Path, paths: Sequence[str]) -> dict[str, tuple[int, int] | None]:
    """(modified time in ns, size in bytes) of each of `paths` under `work`, None where it is absent."""
    out: dict[str, tuple[int, int] | None] = {}
    for p in paths:
        try:
            st = (work / p).stat()
            out[p] = (st.st_mtime_ns, st.st_size)
        except FileNotFoundError:
            out[p] = None
    return out


def error_line(log: Path) -> str:
    """The first Python error a failed run's log shows (quoted in the record; the failure itself is
    decided by the exit status), or a pointer to the log."""
    text = log.read_text() if log.exists() else ""
    errors = [line.strip() for line in text.splitlines()
              if re.match(r"\s*\w+Error: ", line) and "WorkflowError" not in line]
    return errors[0] if errors else f"see {log}"


def run_toggle(toggle: Toggle, base: Path, out_root: Path, extra: dict[str, Any], cores: int,
               config_files: Sequence[Path], models: Path | None = None, runner: Runner = subprocess.run) -> bool:
    """Build `toggle`'s tables with Snakemake in its folder (nothing is rerun when they are up to date);
    record the outcome. True when the run succeeded and left every target."""
    from hab.experiments.deviations import REPO, git_commit, prepare, record_outcome, record_run, targets

    work = out_root / toggle.name
    overlay = prepare(toggle, base, work, extra, models)
    outs = targets(toggle)
    before = _stamps(work, outs)
    cmd = [sys.executable, "-m", "snakemake", "-s", str(REPO / "Snakefile"), "--directory", str(work),
           "--configfile", *(str(Path(c).resolve()) for c in config_files), str(overlay), f"-c{cores}", *outs]
    log = work / "snakemake.log"
    commit = git_commit()
    with open(log, "w") as fh:
        done = runner(cmd, stdout=fh, stderr=subprocess.STDOUT, env=os.environ.copy())
    if done.returncode != 0:
        record_outcome(work, done.returncode, error_line(log))
        return False
    after = _stamps(work, outs)
    missing = [p for p, s in after.items() if s is None]
    if missing:
        record_outcome(work, 1, f"snakemake exited 0 without {missing}")
        return False
    record_outcome(work, 0)
    if after != before:
        record_run(work, commit, int(extra["train"]["seeds"]))
    return True


def _run(args: argparse.Namespace) -> int:
    import pandas as pd

    from hab.core.config import deep_merge
    from hab.core.io import atomic_path
    from hab.experiments import deviations as D
    from hab.experiments.quick_toggles import quick_eval, quick_scores

    cfg = config_from_args(args)
    base = Path(args.base).resolve()
    out = Path(args.out)
    if args.quick:
        frames: list[tuple[str, pd.DataFrame]] = [("score", quick_scores(base / "results", cfg)),
                                                  ("eval", quick_eval(base / "results", cfg, args.policies))]
        for name, frame in frames:
            with atomic_path(out.with_name(out.stem + f"_{name}.csv")) as tmp:
                frame.to_csv(tmp, index=False, float_format="%.4f")
            print(frame.to_string(index=False, float_format=lambda x: f"{x:.3f}"))
        return 0
    out_root = base / "results" / "deviations"
    failed = []
    if not args.table_only:
        unknown = set(args.only or ()) - set(D.TOGGLE_BY_NAME)
        if unknown:
            raise ValueError(f"unknown toggle(s) {sorted(unknown)}; choose from {list(D.TOGGLE_BY_NAME)}")
        files = [Path(c) for c in args.config] if args.config else [D.REPO / "config" / "config.yaml"]
        extra: dict[str, Any] = {"train": {"seeds": args.seeds}, "eval": {"policies": list(args.policies)}}
        default, models = D.default_toggle(base, out_root)
        default_extra = deep_merge(extra, {"train": {"seeds": args.default_seeds or args.seeds}})
        for t in [default, *(t for t in D.TOGGLES if args.only is None or t.name in args.only)]:
            print(f"[deviations] {t.name} ({t.scope})", flush=True)
            if not run_toggle(t, base, out_root, default_extra if t is default else extra, args.cores, files, models):
                failed.append(t.name)
                print(f"[deviations] {t.name} failed: {D.run_failure(out_root / t.name)}", flush=True)
                if t is default:
                    break  # no toggle can be read against a default that did not build
    table = D.write_record(out_root, cfg.months, out, Path(args.doc) if args.doc else None)
    print(table[["element", "status"]].to_string(index=False))
    return 1 if failed else 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add `hab deviations`."""
    p = subparsers.add_parser(
        "deviations", help="measure each departure from the paper; write the record and its doc block",
        description=__doc__.splitlines()[0].split(": ", 1)[1] + " (docs/deviations.md)")
    p.add_argument("--base", default=".", help="the default run's folder (holding data/ and results/)")
    add_config_arg(p)
    p.add_argument("--only", nargs="*", default=None, metavar="NAME", help="toggle names to run (default: all)")
    p.add_argument("--seeds", type=positive_int_arg, default=1,
                   help="training seeds of the retrained toggles (default 1)")
    p.add_argument("--policies", nargs="+", default=["dqn", "greedy", "oracle"],
                   help="policies to evaluate (default dqn greedy oracle; the DQN is always one)")
    p.add_argument("--default-seeds", type=positive_int_arg, default=None,
                   help="training seeds of the default when it is trained here (default: --seeds); its seed "
                        "spread is the noise the toggles' effects are read against")
    p.add_argument("--cores", type=positive_int_arg, default=2)
    p.add_argument("--out", default="results/tables/deviations.csv",
                   help="the record: one row per element of docs/deviations.md, with the measured effects")
    p.add_argument("--table-only", action="store_true",
                   help="run nothing: write --out (and --doc) from the toggle folders already built")
    p.add_argument("--doc", default=None, help="also write the generated block of this file (docs/deviations.md)")
    p.add_argument("--quick", action="store_true",
                   help="no pipeline runs: Tables 3-4 under the score toggles and Table 5 of --policies under the "
                        "evaluation-only toggles, from the base run's cubes and first-seed models under --config")
    p.set_defaults(func=_run)
