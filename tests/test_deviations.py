"""The deviation toggles: each is a valid config change of one element, laid out with what it reuses."""

from __future__ import annotations

import yaml

from hab.core.config import deep_merge, from_dict, load_config
from hab.experiments.deviations import TOGGLES, Toggle, prepare


def test_every_toggle_is_a_valid_config_that_changes_something():
    base = load_config().to_dict()
    names = [t.name for t in TOGGLES]
    assert len(set(names)) == len(names)
    for t in TOGGLES:
        assert t.scope in ("score", "eval", "train", "winds"), t.name
        cfg = from_dict(deep_merge(base, t.overlay))
        assert cfg.to_dict() != base, f"toggle {t.name} changes nothing"


def test_prepare_links_what_the_scope_reuses(tmp_path):
    base = tmp_path / "base"
    for d in ("data", "results/winds", "results/models"):
        (base / d).mkdir(parents=True)
    extra = {"train": {"seeds": 1}, "eval": {"policies": ["dqn", "greedy"]}}
    ev = prepare(Toggle("e", {"sim": {"stay_ms": {"mean": 0.0, "sd": 0.0}}}, "eval"), base, tmp_path / "e", extra)
    assert (tmp_path / "e/results/models").is_symlink() and (tmp_path / "e/results/winds").is_symlink()
    assert yaml.safe_load(ev.read_text()) == {"train": {"seeds": 1}, "eval": {"policies": ["dqn", "greedy"]},
                                              "sim": {"stay_ms": {"mean": 0.0, "sd": 0.0}}}
    prepare(Toggle("t", {"train": {"dqn": {"gamma": 0.95}}}, "train"), base, tmp_path / "t", extra)
    assert (tmp_path / "t/results/winds").is_symlink() and not (tmp_path / "t/results/models").exists()
    prepare(Toggle("w", {"winds": {"smoothing_sigma_cells": 12}}, "winds"), base, tmp_path / "w", extra)
    assert not (tmp_path / "w/results/winds").exists() and (tmp_path / "w/data").is_symlink()
