"""Golden results: the tables of the tiny `.test` config, committed in tests/golden/, so that a change
meant to alter speed only cannot move a number unseen.

`tests/test_workflow.py` builds the `.test` config end to end and calls `assert_golden` on its
results folder. The comparison is exact (every value, every column) when the machine computes as
the one that wrote the expected values: the same torch, numpy, numba and scipy versions, torch's CPU
kernel level and LLVM's host CPU (`platform_fingerprint`; training is deterministic on one such
machine, but floating-point kernels differ between CPU generations). Elsewhere it holds the stated
tolerances of `TOLERANCES` and says why it is not exact.

A change that alters results on purpose regenerates them in the same commit and says why there:

    make golden        # = python tests/golden.py --update (runs the .test config in a temporary folder)

`meta.json` lists every platform on which the values were found exact (`platforms`, the writer's
first). Another machine joins the list by rerunning the config and matching every value exactly:

    python tests/golden.py --verify    # exit 1, listing the differences, when a value differs
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

REPO = Path(__file__).resolve().parents[1]
GOLDEN = REPO / "tests" / "golden"
# the .test tables compared (paths under the run's results/tables/)
TABLES = ("twr50.csv", "policies.csv", "forecast_score_mean.csv", "forecast_score_zero.csv", "model_variation.csv")
TARGETS = tuple(f"results/tables/{t}" for t in TABLES)
# absolute tolerances when the platform differs: per table, and for the learned policy's values
TOLERANCES = {"forecast_score_mean.csv": 1e-6, "forecast_score_zero.csv": 1e-6, "model_variation.csv": 1e-6,
              "baselines": 0.02, "learned": 0.15}


def platform_fingerprint() -> dict[str, str]:
    """What decides the last bits of a result: library versions, torch's CPU kernels, LLVM's target."""
    import llvmlite.binding as llvm
    import numba
    import scipy
    import torch

    # scipy's OpenBLAS does the matrix products of the learner's update kernel (hab.agents.update_kernel)
    return {"torch": torch.__version__, "torch_cpu_capability": torch.backends.cpu.get_cpu_capability(),
            "numpy": np.__version__, "numba": numba.__version__, "scipy": scipy.__version__,
            "llvm_host_cpu": llvm.get_host_cpu_name()}


def _tolerance(table: str, frame: pd.DataFrame, exact: bool) -> np.ndarray:
    """Per-row absolute tolerance of `table` (0 when exact)."""
    if exact:
        return np.zeros(len(frame))
    if table in TOLERANCES:
        return np.full(len(frame), TOLERANCES[table])
    if "policy" not in frame:  # twr50.csv: one row per month, the DQN's values
        return np.full(len(frame), TOLERANCES["learned"])
    learned = frame["policy"].astype(str).str.startswith("dqn").to_numpy()
    return np.where(learned, TOLERANCES["learned"], TOLERANCES["baselines"])


def compare_table(table: str, got: pd.DataFrame, want: pd.DataFrame, exact: bool) -> list[str]:
    """The differences of `got` from `want` (empty: equal within the tolerance), one line each."""
    if list(got.columns) != list(want.columns):
        return [f"{table}: columns {list(got.columns)} != expected {list(want.columns)}"]
    if len(got) != len(want):
        return [f"{table}: {len(got)} rows != expected {len(want)}"]
    tol = _tolerance(table, want, exact)
    out = []
    for col in want.columns:
        g, w = got[col], want[col]
        if pd.api.types.is_numeric_dtype(w) and pd.api.types.is_numeric_dtype(g):
            gv, wv = g.to_numpy(dtype=float), w.to_numpy(dtype=float)
            same = (np.isnan(gv) & np.isnan(wv)) | (np.abs(gv - wv) <= tol)
        else:
            same = (g.astype(str) == w.astype(str)).to_numpy()
        for i in np.flatnonzero(~same):
            out.append(f"{table} row {i} {col}: {g.iloc[i]!r} != expected {w.iloc[i]!r}"
                       + ("" if exact else f" (tolerance {tol[i]:g})"))
    return out


def read_meta(golden: Path = GOLDEN) -> dict:
    """`golden`/meta.json: the commit the values were written at and the platforms they are exact on."""
    return json.loads((golden / "meta.json").read_text())


def _write_meta(meta: dict, golden: Path) -> None:
    tmp = golden / "meta.json.tmp"
    tmp.write_text(json.dumps(meta, indent=2) + "\n")
    tmp.replace(golden / "meta.json")


def differences(run_dir: Path, exact: bool, golden: Path = GOLDEN) -> list[str]:
    """Every difference of the tables under `run_dir`/results/tables from the expected ones."""
    problems = []
    for table in TABLES:
        got = pd.read_csv(run_dir / "results" / "tables" / table)
        want = pd.read_csv(golden / table)
        problems += compare_table(table, got, want, exact)
    return problems


def assert_golden(run_dir: Path, golden: Path = GOLDEN) -> None:
    """Fail, listing every difference, when the tables under `run_dir`/results/tables differ from the
    expected ones (exact on a platform of meta.json's `platforms`, within TOLERANCES elsewhere)."""
    platforms = read_meta(golden)["platforms"]
    here = platform_fingerprint()
    exact = here in platforms
    problems = differences(run_dir, exact, golden)
    if problems:
        how = "exactly" if exact else f"within tolerances (platform {here} is none of {platforms})"
        raise AssertionError(
            f"the .test tables differ from tests/golden/ (compared {how}); if the change is meant to alter "
            "results, run `make golden` and say why in the commit:\n" + "\n".join(problems[:40]))


def _run_test_config(tmp: str) -> None:
    cmd = [sys.executable, "-m", "snakemake", "-s", str(REPO / "Snakefile"), "--directory", tmp,
           "--configfile", str(REPO / ".test" / "config.yaml"), "-c2", *TARGETS]
    subprocess.run(cmd, check=True)


def update(golden: Path = GOLDEN) -> None:
    """Run the .test config in a temporary folder and write its tables and the platform to `golden`."""
    with tempfile.TemporaryDirectory() as tmp:
        _run_test_config(tmp)
        golden.mkdir(parents=True, exist_ok=True)
        for table in TABLES:
            (golden / table).write_bytes((Path(tmp) / "results" / "tables" / table).read_bytes())
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                            cwd=REPO).stdout.strip()
    meta = {"written_at_commit": commit, "config": ".test/config.yaml", "platforms": [platform_fingerprint()]}
    _write_meta(meta, golden)
    print(f"golden: wrote {len(TABLES)} tables to {golden.relative_to(REPO)} (platform {meta['platforms'][0]})")


def add_platform(run_dir: Path, golden: Path = GOLDEN) -> list[str]:
    """Add this platform to meta.json's `platforms` when every table under `run_dir` equals the
    expected one exactly; the differences otherwise (and meta.json untouched)."""
    problems = differences(run_dir, True, golden)
    meta = read_meta(golden)
    here = platform_fingerprint()
    if not problems and here not in meta["platforms"]:
        meta["platforms"].append(here)
        _write_meta(meta, golden)
    return problems


def verify(golden: Path = GOLDEN) -> int:
    """Rerun the .test config; on an exact match add this platform to `golden`/meta.json (exit 0)."""
    with tempfile.TemporaryDirectory() as tmp:
        _run_test_config(tmp)
        problems = add_platform(Path(tmp), golden)
    if problems:
        print("golden: not exact on this platform:\n" + "\n".join(problems[:40]), file=sys.stderr)
        return 1
    print(f"golden: exact on {platform_fingerprint()}; {len(read_meta(golden)['platforms'])} platform(s) listed")
    return 0


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    how = ap.add_mutually_exclusive_group(required=True)
    how.add_argument("--update", action="store_true", help="rerun the .test config and rewrite tests/golden/")
    how.add_argument("--verify", action="store_true",
                     help="rerun the .test config; when exact here, list this platform in tests/golden/meta.json")
    args = ap.parse_args()
    if args.update:
        update()
    else:
        raise SystemExit(verify())
