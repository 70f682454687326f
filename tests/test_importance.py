"""The importance experiment's tables: parameter importances as ranked rows."""

from __future__ import annotations

from hab.experiments.importance import importance_frame


def test_importance_frame_ranks_parameters():
    f = importance_frame("2023-01", {"gamma": 0.1, "learning_rate": 0.6, "batch_size": 0.3}, 8, 0.71)
    assert f["param"].tolist() == ["learning_rate", "batch_size", "gamma"]
    assert f["rank"].tolist() == [1, 2, 3] and (f["trials_complete"] == 8).all()
    assert f["importance"].tolist() == [0.6, 0.3, 0.1] and (f["best_twr50"] == 0.71).all()
