"""Rendering: the Figure 1 view of an episode as PNG and GIF, and the `hab simulate` command."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from hab.cli import main
from hab.report.plots.episode import simulate_to_file
from hab.sim import cubes

WINDS = cubes.shear(n_times=12)


@pytest.fixture(scope="module")
def small_cfg(cfg):  # noqa: ANN001, ANN201
    return cfg.with_("sim.steps", 60)


def test_png_of_an_episode(tmp_path, small_cfg) -> None:  # noqa: ANN001
    out = tmp_path / "sim.png"
    summary = simulate_to_file(WINDS, small_cfg, "random", seed=1, out=out)
    img = np.asarray(Image.open(out))
    assert img.shape[0] > 300 and img.shape[1] > 600 and img.std() > 10
    assert 0 <= summary["twr50"] <= 1 and summary["distance_km"] >= 0


def test_gif_has_frames(tmp_path, small_cfg) -> None:  # noqa: ANN001
    out = tmp_path / "sim.gif"
    simulate_to_file(WINDS, small_cfg, "greedy", seed=2, out=out, frames=3)
    with Image.open(out) as im:
        assert im.n_frames >= 3
    with pytest.raises(ValueError, match=".png or .gif"):
        simulate_to_file(WINDS, small_cfg, "stay", seed=2, out=tmp_path / "sim.jpg")


def test_simulate_command_reports_missing_cubes(tmp_path, capsys) -> None:  # noqa: ANN001
    rc = main(["simulate", "--month", "2023-07", "--results-dir", str(tmp_path), "--out", str(tmp_path / "a.png")])
    assert rc == 2
    assert "does not exist" in capsys.readouterr().err
