"""End to end through Snakemake on the tiny integration config (.test/config.yaml).

A broken rule chain cannot land: this builds the main target from the offline source in a
temporary directory, checks that a second run has nothing to do, and that the workflow lints clean.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

REPO = Path(__file__).resolve().parents[1]
SNAKEMAKE = [sys.executable, "-m", "snakemake"]


def _snakemake(workdir: Path, *args: str, timeout: int = 900) -> subprocess.CompletedProcess:
    cmd = [*SNAKEMAKE, "-s", str(REPO / "Snakefile"), "--directory", str(workdir),
           "--configfile", str(REPO / ".test" / "config.yaml"), "-c2", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)


def test_lint_is_clean():
    out = subprocess.run([*SNAKEMAKE, "-s", str(REPO / "Snakefile"), "--lint"], capture_output=True,
                         text=True, cwd=REPO, timeout=300)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "Congratulations" in out.stdout + out.stderr, out.stdout + out.stderr


@pytest.mark.slow
def test_integration_config_runs_end_to_end(tmp_path):
    run = _snakemake(tmp_path, "results/tables/twr50.csv", "results/tables/policies.csv",
                     "results/tables/forecast_score_mean.csv", "results/tables/model_variation.csv")
    assert run.returncode == 0, run.stdout[-4000:] + run.stderr[-8000:]
    twr = pd.read_csv(tmp_path / "results/tables/twr50.csv")
    assert list(twr["month"]) == ["2023-07"]
    assert twr.notna().all().all()
    # two training seeds: two models, one table with an interval over the seeds
    assert twr["seeds"].tolist() == [2] and twr["ci_method"].tolist() == ["t over seed means"]
    assert (tmp_path / "results/models/2023-07/seed1/dqn.zip").is_file()
    assert twr["counted_episodes"].tolist() == [32] and (twr["all_episodes"] >= 32).all()
    assert (twr["counted_twr50_ci_lo"] <= twr["counted_twr50_mean"]).all()
    pol = pd.read_csv(tmp_path / "results/tables/policies.csv")
    assert {"dqn", "stay", "random", "greedy", "oracle"} <= set(pol["policy"])
    again = _snakemake(tmp_path, "results/tables/twr50.csv", "-n")
    assert again.returncode == 0
    assert "Nothing to be done" in again.stdout + again.stderr, again.stdout + again.stderr
