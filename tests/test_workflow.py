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
from golden import assert_golden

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
    run = _snakemake(tmp_path, *TARGETS)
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
    assert {"dqn", "dqn_ensemble", "stay", "random", "greedy", "oracle"} <= set(pol["policy"])
    # the tables equal the committed golden ones (tests/golden.py: exact on the platform that wrote them)
    assert_golden(tmp_path)
    again = _snakemake(tmp_path, "results/tables/twr50.csv", "-n")
    assert again.returncode == 0
    assert "Nothing to be done" in again.stdout + again.stderr, again.stdout + again.stderr
    # other years: the month's own models (no new training) and the baselines on 2022-07's new cubes
    other = _snakemake(tmp_path, "other_years")
    assert other.returncode == 0, other.stdout[-4000:] + other.stderr[-8000:]
    assert "rule train:" not in other.stdout + other.stderr
    assert (tmp_path / "results/winds/synthetic/2022-07.zarr").is_dir()
    oy = pd.read_csv(tmp_path / "results/tables/other_years.csv")
    assert set(oy["month"]) == {"2022-07"} and set(oy["trained_on"]) == {"2023-07"} and set(oy["year"]) == {2022}
    assert set(oy["policy"]) == set(pol["policy"]) - {"dqn_ensemble"} and (oy["counted_episodes"] == 32).all()
    dqn = oy.set_index("policy").loc["dqn"]
    assert dqn["seeds"] == 2 and pd.notna(dqn["counted_twr50_minus_greedy"])
    # other weather: the same policy's TWR50 differs from its Table 5 value
    assert dqn["counted_twr50_mean"] != pol.set_index("policy").loc["dqn", "counted_twr50_mean"]
    # region transfer: the equatorial region's own pipeline under regions/equatorial/ (its raw data, cubes
    # and models), the home models reused, every region's models flown in both regions
    region = _snakemake(tmp_path, "region_transfer")
    log = region.stdout + region.stderr
    assert region.returncode == 0, region.stdout[-4000:] + region.stderr[-8000:]
    assert "rule train:" not in log and "rule equatorial_train:" in log
    assert (tmp_path / "regions/equatorial/data/raw/era5/2023-07.nc").is_file()
    assert (tmp_path / "regions/equatorial/results/models/2023-07/seed1/dqn.zip").is_file()
    rt = pd.read_csv(tmp_path / "results/tables/region_transfer.csv", keep_default_na=False, na_values=[""])
    assert set(rt["flown_in"]) == {"southwest", "equatorial"} and (rt["counted_episodes"] == 32).all()
    away = rt[rt["policy"].str.startswith("dqn_") & (rt["trained_in"] != rt["flown_in"])]
    assert len(away) == 2 and away["counted_twr50_minus_local"].notna().all() and (away["seeds"] == 2).all()
    # the home region's own row is Table 5's DQN
    home = rt[(rt["flown_in"] == "southwest") & (rt["policy"] == "dqn_southwest")].iloc[0]
    assert home["counted_twr50_mean"] == pytest.approx(pol.set_index("policy").loc["dqn", "counted_twr50_mean"])
    scores = pd.read_csv(tmp_path / "results/tables/region_scores.csv")
    assert list(scores["region"]) == ["southwest", "equatorial"]
    # each config change reruns exactly the jobs whose stage reads it, and what depends on them
    for key, overlay, want in RERUNS:
        got = _rerun_jobs(tmp_path, overlay)
        assert got == want, f"changing {key}: {got}"


TARGETS = ("results/tables/twr50.csv", "results/tables/policies.csv", "results/tables/forecast_score_mean.csv",
           "results/tables/model_variation.csv", "results/figures/twr50_vs_forecast_score.png")
_EVAL_ALL = {"evaluate_baseline": 5, "evaluate_learned": 1, "evaluate_ensemble": 1, "policies_table": 1,
             "twr50_heatmaps": 1, "twr50_table": 1}
_TRAIN_EVAL = {"train": 2, **_EVAL_ALL}
# (key, overlay on .test/config.yaml, {rule: jobs} that `snakemake -n` lists for TARGETS)
RERUNS = [
    ("winds.smoothing_sigma_km", {"winds": {"smoothing_sigma_km": 40.0}},
     {"synthetic_cube": 1, "forecast_cube": 1, "model_variation": 1, "score": 1, "forecast_score_tables": 1,
      **_TRAIN_EVAL}),
    ("winds.time_interpolation", {"winds": {"time_interpolation": "previous"}}, _TRAIN_EVAL),
    ("score.samples", {"score": {"samples": 400}}, {"score": 1, "forecast_score_tables": 1}),
    ("score.table_filter", {"score": {"table_filter": "forecast"}}, {"forecast_score_tables": 1}),
    ("score.lookup_hours", {"score": {"lookup_hours": [0, 6, 12, 18]}},
     {"score": 1, "forecast_score_tables": 1, **_TRAIN_EVAL}),
    ("sim.stay_ms", {"sim": {"stay_ms": {"mean": 0.0, "sd": 0.5}}}, _TRAIN_EVAL),
    ("sim.threads", {"sim": {"threads": 2}}, {}),
    ("train.dqn.gamma", {"train": {"dqn": {"gamma": 0.99}}},
     {"train": 2, "evaluate_learned": 1, "evaluate_ensemble": 1, "policies_table": 1, "twr50_heatmaps": 1,
      "twr50_table": 1}),
    # only the new seed trains; its month's learned evaluation (every seed, one job) reruns, and so
    # the heatmaps of seed 0's flights
    ("train.seeds", {"train": {"seeds": 3}},
     {"train": 1, "evaluate_learned": 1, "evaluate_ensemble": 1, "policies_table": 1, "twr50_heatmaps": 1,
      "twr50_table": 1}),
    ("eval.episodes", {"eval": {"episodes": 40}}, _EVAL_ALL),
    ("eval.oracle.candidates", {"eval": {"oracle": {"candidates": 5}}}, {"evaluate_baseline": 1, "policies_table": 1}),
    ("eval.forecast_planner.candidates", {"eval": {"forecast_planner": {"candidates": 5}}},
     {"evaluate_baseline": 1, "policies_table": 1}),
    ("eval.heatmap_bins", {"eval": {"heatmap_bins": 5}}, {"twr50_heatmaps": 1}),
    ("tune.trials", {"tune": {"trials": 3}}, {}),
    # another region's settings never touch the home region's jobs
    ("regions", {"regions": {"equatorial": {"region": {"lat_max": 6.0}}}}, {}),
]


def _rerun_jobs(workdir: Path, overlay: dict) -> dict[str, int]:
    """The jobs (rule -> count) that `snakemake -n` would run for TARGETS with `overlay` merged in."""
    import re

    import yaml

    path = workdir / "overlay.yaml"
    path.write_text(yaml.safe_dump(overlay))
    cmd = [*SNAKEMAKE, "-s", str(REPO / "Snakefile"), "--directory", str(workdir), "--configfile",
           str(REPO / ".test" / "config.yaml"), str(path), "-n", "-c1", *TARGETS]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-4000:]
    text = out.stdout + out.stderr
    if "Nothing to be done" in text:
        return {}
    stats = re.search(r"Job stats:\n(.*?)\n\n", text, re.S)
    assert stats, text[-3000:]
    rows = [line.split() for line in stats.group(1).splitlines()[2:]]
    return {r[0]: int(r[1]) for r in rows if len(r) == 2 and r[0] != "total"}
