"""hab as an installable package: one set of defaults, package data, and a wheel that works anywhere."""

from __future__ import annotations

import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest
import yaml

import hab
from hab.core import config as C

REPO = Path(__file__).resolve().parents[1]


def test_from_dict_with_only_required_keys_gives_the_pipelines_defaults() -> None:
    data = yaml.safe_load(C.DEFAULT_CONFIG.read_text())
    required = yaml.safe_load(C.SCHEMA.read_text())["required"]
    cfg = C.from_dict({k: data[k] for k in required})
    assert cfg.train.dqn == data["train"]["dqn"]  # the pipeline's DQN settings, not SB3's defaults
    # every default but the other regions, which a config must list itself (its own regions' configs have none)
    assert cfg == C.load_config().with_("regions", {}) and not cfg.regions
    with pytest.raises(C.ConfigError, match="stations"):
        C.from_dict({k: data[k] for k in required if k != "stations"})


def test_config_and_schema_are_package_data_linking_to_config() -> None:
    for name in ("config.yaml", "schema.yaml"):
        shipped = Path(hab.__file__).parent / "data" / name
        assert shipped.is_symlink() and shipped.resolve() == (REPO / "config" / name).resolve()
    assert C.DEFAULT_CONFIG.resolve() == (REPO / "config" / "config.yaml").resolve()
    assert C.SCHEMA.resolve() == (REPO / "config" / "schema.yaml").resolve()
    pyproject = (REPO / "pyproject.toml").read_text()
    assert 'requires-python = ">=3.11"' in pyproject and '"torch>=' in pyproject
    assert "torch==" in (REPO / "constraints.txt").read_text()


SMOKE = """
import gymnasium, hab, hab.core.config
from hab.sim import cubes
print(hab.__file__)
print(hab.core.config.DEFAULT_CONFIG)
env = gymnasium.make("hab/StationKeeping-v0", month="2023-07", winds=cubes.shear(n_times=12))
obs, info = env.reset(seed=0)
obs, reward, terminated, truncated, info = env.step(1)
print(env.observation_space.contains(obs), env.spec.max_episode_steps, sorted(info)[0])
"""


@pytest.mark.slow
def test_wheel_installs_and_runs_outside_the_checkout(tmp_path) -> None:  # noqa: ANN001
    """Build the wheel from a copy of the sources, install it into a fresh venv without downloading
    (its dependencies come from this venv through a .pth file), and run it from an unrelated cwd."""
    src = tmp_path / "src"
    src.mkdir()
    ignore = shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc", "*.egg-info")
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy2(REPO / name, src / name)
    for folder in ("src", "config"):
        shutil.copytree(REPO / folder, src / folder, symlinks=True, ignore=ignore)  # the data links as in git
    pip = [sys.executable, "-m", "pip", "--disable-pip-version-check"]
    subprocess.run([*pip, "wheel", "--no-index", "--no-deps", "--no-build-isolation", "-q", "-w", str(tmp_path / "dist"),
                    str(src)], check=True, capture_output=True, text=True, timeout=300)
    (wheel,) = (tmp_path / "dist").glob("hab-*.whl")
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True, timeout=120)
    py = venv / "bin" / "python"
    subprocess.run([*pip, "--python", str(py), "install", "--no-index", "--no-deps", "-q", str(wheel)], check=True,
                   capture_output=True, text=True, timeout=300)
    site = Path(subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                               check=True, capture_output=True, text=True).stdout.strip())
    (site / "zz_project_deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    cwd = tmp_path / "elsewhere"
    cwd.mkdir()
    help_out = subprocess.run([str(venv / "bin" / "hab"), "--help"], cwd=cwd, check=True, capture_output=True,
                              text=True, timeout=120).stdout
    assert "bench" in help_out and "simulate" in help_out
    run = subprocess.run([str(py), "-c", SMOKE], cwd=cwd, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-3000:]
    hab_file, default_config, checks = run.stdout.strip().splitlines()[-3:]
    assert Path(hab_file).is_relative_to(venv) and Path(default_config).is_relative_to(venv)
    assert not Path(default_config).is_symlink()  # the wheel holds a copy of config/config.yaml
    assert Path(default_config).read_text() == (REPO / "config" / "config.yaml").read_text()
    assert checks == f"True {C.load_config().sim.steps} distance_km"


def test_make_stops_clearly_without_python_311(tmp_path) -> None:  # noqa: ANN001
    """Only an old python3 on PATH: `make install` must refuse, not build a venv with it."""
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    for tool in ("sh", "grep"):
        (bin_dir / tool).symlink_to(shutil.which(tool))
    old = bin_dir / "python3"
    old.write_text("#!/usr/bin/sh\necho False\n")  # answers the version probe like Python 3.10 would
    old.chmod(0o755)
    venv = tmp_path / "venv"
    run = subprocess.run([shutil.which("make"), "-C", str(REPO), "install", f"VENV={venv}"], capture_output=True,
                         text=True, env={"PATH": str(bin_dir)}, timeout=60)
    assert run.returncode != 0
    assert "no Python >= 3.11 found" in run.stderr and not venv.exists()
