"""The paper profile's score thresholds on every month's pools: the curriculum's start (0.8, the
authors') and the validation episodes, at the .test scale. Offline, most months' small pools hold no
window above 0.8; the curriculum then starts on the pool's best windows (`curriculum_ceiling`)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from hab.agents.pool import EpisodePool, curriculum_ceiling, threshold_at
from hab.core.config import load_config
from hab.sim.episodes import Episodes

REPO = Path(__file__).resolve().parents[1]
MONTHS = ["2023-01", "2023-04", "2023-07", "2023-10"]
PAPER_KEYS = ("score_threshold", "curriculum_final_threshold", "curriculum_fraction", "select_best")


def _pool(scores) -> EpisodePool:  # noqa: ANN001
    n = len(scores)
    return EpisodePool(Episodes(np.full(n, 36.0), np.full(n, -109.0), np.arange(n) * 3600.0, np.full(n, 20000.0)),
                       np.asarray(scores, dtype=np.float64), name="toy")


def test_the_curriculum_starts_on_the_best_windows_only_when_none_clears_its_start():
    train = load_config().train.with_({"score_threshold": 0.8, "curriculum_final_threshold": 0.01,
                                       "curriculum_fraction": 1.0, "n_envs": 2})
    low = _pool([0.3, 0.55, np.nan, 0.5, 0.1])
    ceiling = curriculum_ceiling(train, low)
    assert 0.5 - 1e-12 < ceiling < 0.5  # just below the 2nd best: the two best windows
    assert low.mask(threshold_at(train, 0.0, ceiling)).sum() == 2
    # the threshold still falls as before once it passes below the ceiling
    assert threshold_at(train, 0.9, ceiling) == pytest.approx(threshold_at(train, 0.9))
    # a pool with one window above the start, or no curriculum: nothing changes
    assert curriculum_ceiling(train, _pool([0.3, 0.81])) == np.inf
    assert curriculum_ceiling(train.with_("curriculum_final_threshold", None), low) == np.inf
    # never below the final threshold (the pool then has nothing to train on, and says so)
    assert curriculum_ceiling(train, _pool([0.0, 0.0, 0.005])) == 0.01


@pytest.fixture(scope="module")
def paper_months(tmp_path_factory):
    """Every month's cubes at the .test scale, and the config of .test with the paper profile's thresholds."""
    work = tmp_path_factory.mktemp("paper_pools")
    paper = yaml.safe_load((REPO / "config" / "paper.yaml").read_text())["train"]
    overlay = work / "paper_thresholds.yaml"
    overlay.write_text(yaml.safe_dump({"months": MONTHS, "train": {k: paper[k] for k in PAPER_KEYS}}))
    targets = [f"results/winds/{kind}/{m}.zarr" for m in MONTHS for kind in ("synthetic", "forecast")]
    run = subprocess.run([sys.executable, "-m", "snakemake", "-s", str(REPO / "Snakefile"), "--directory", str(work),
                          "--configfile", str(REPO / ".test" / "config.yaml"), str(overlay), "-c1", *targets],
                         capture_output=True, text=True, timeout=900)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    cfg = load_config(REPO / "config" / "config.yaml", REPO / ".test" / "config.yaml", overlay)
    assert cfg.train.score_threshold == 0.8 and cfg.train.curriculum_final_threshold == 0.01
    return cfg, work / "results"


@pytest.mark.slow
@pytest.mark.parametrize("month", MONTHS)
def test_every_month_starts_training_and_validates_under_the_paper_thresholds(paper_months, month):
    from hab.agents.pool import build_pool
    from hab.agents.train import load_month
    from hab.agents.validation import validation_objective

    cfg, results = paper_months
    data = load_month(month, results, cfg)
    pool = build_pool(cfg, month, (data.synthetic, data.forecast), data.forecast_ds)
    start = threshold_at(cfg.train, 0.0, curriculum_ceiling(cfg.train, pool))
    first = pool.above(start)  # the step that stopped the paper profile in a month without a window above 0.8
    assert len(first) >= 1
    assert start <= 0.8 and (start == 0.8) == bool(pool.mask(0.8).any())
    if start < 0.8:  # no window clears 0.8: the curriculum starts on the pool's n_envs best windows
        assert len(first) >= min(cfg.train.n_envs, int(np.isfinite(pool.scores).sum()))
    # best-model selection: the validation episodes, above the curriculum's final threshold
    assert callable(validation_objective(cfg, month, data, cfg.train.validation_episodes, stream="validation"))
