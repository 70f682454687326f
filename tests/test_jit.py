"""numba's cache keyed by a kernel module's sources (hab.core.jit): an edit to a module a kernel
inlines reaches the kernel, which numba's own cache (one file's stamp) misses."""

from __future__ import annotations

import importlib
import os
import shutil
import subprocess
import sys
import textwrap
import types
from pathlib import Path

import numba
import pytest

from hab.core.jit import PACKAGE_ROOT, cache_dir, defining_module, kernel_sources, source_digest

KERNEL_MODULES = ("hab.winds.lookup", "hab.sim.geometry", "hab.sim.observation", "hab.sim.reward",
                  "hab.sim.dynamics", "hab.agents.update_kernel")


def _package(root: Path) -> Path:
    pkg = root / "pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from pkg.b import X\nfrom pkg import sub\ntry:\n    import pkg.e\nexcept ImportError:\n"
                              "    pass\n\n\ndef f():\n    from pkg.c import Y\n")
    (pkg / "b.py").write_text("X = 1\n")
    (pkg / "c.py").write_text("Y = 2\n")
    (pkg / "sub.py").write_text("import pkg.d\n")
    (pkg / "d.py").write_text("Z = 3\n")
    (pkg / "e.py").write_text("W = 4\n")
    return pkg


def test_the_digest_follows_top_level_imports_transitively(tmp_path: Path) -> None:
    pkg = _package(tmp_path)
    names = [p.name for p in kernel_sources("pkg.a", tmp_path)]
    assert names == ["a.py", "b.py", "d.py", "e.py", "sub.py"]  # c.py: imported inside a function only
    before = source_digest("pkg.a", tmp_path)
    (pkg / "c.py").write_text("Y = 20\n")
    assert source_digest("pkg.a", tmp_path) == before
    (pkg / "d.py").write_text("Z = 30\n")  # two imports away
    assert source_digest("pkg.a", tmp_path) != before


def test_the_step_kernel_is_keyed_by_the_reward_it_inlines() -> None:
    files = {p.relative_to(PACKAGE_ROOT).as_posix() for p in kernel_sources("hab.sim.dynamics")}
    assert {"hab/sim/dynamics.py", "hab/sim/reward.py", "hab/sim/geometry.py", "hab/sim/observation.py",
            "hab/winds/lookup.py", "hab/core/jit.py"} <= files
    assert "hab/core/config.py" not in files  # not imported by the kernels: editing it compiles nothing


def test_a_module_run_as_main_is_keyed_by_its_own_name_and_a_stray_one_is_refused(monkeypatch) -> None:
    main = types.ModuleType("__main__")
    main.__spec__ = types.SimpleNamespace(name="hab.agents.update_kernel")  # `python -m hab.agents.update_kernel`
    monkeypatch.setitem(sys.modules, "__main__", main)

    def kernel() -> None: ...

    kernel.__module__ = "__main__"
    assert defining_module(kernel) == "hab.agents.update_kernel"
    with pytest.raises(ValueError, match="'not_hab.kernels' is not a module under"):
        cache_dir("not_hab.kernels")


@pytest.mark.parametrize("name", KERNEL_MODULES)
def test_every_cached_kernel_of_a_module_is_in_that_modules_keyed_directory(name: str) -> None:
    from numba.core import config

    assert config.CACHE_DIR == os.environ.get("NUMBA_CACHE_DIR", "")  # numba's setting left as it was
    module = importlib.import_module(name)
    kernels = [v for v in vars(module).values()
               if isinstance(v, numba.core.registry.CPUDispatcher) and v.__module__ == name and v._cache._enabled]
    assert kernels, f"{name} defines no cached kernel"
    here = cache_dir(name)
    for k in kernels:
        assert Path(k._cache._cache_path).parent == here, (name, k.__name__)


_REWARDS = textwrap.dedent("""
    import numpy as np
    import hab
    from hab.core.config import SimConfig
    from hab.sim import cubes
    from hab.sim.core import BatchSimulator

    synthetic, forecast = cubes.random(n_times=12)
    sim = BatchSimulator(synthetic, forecast, SimConfig(), 4, np.random.default_rng(0))
    sim.reset()
    print(hab.__file__)
    print(sim.step(np.array([0, 1, 2, 1]))[1].tolist())
""")


@pytest.mark.slow
def test_an_edited_reward_reaches_the_cached_step_kernel(tmp_path: Path) -> None:
    """Two runs on a copy of the package with one numba cache: the second, after the reward changed,
    gets the new reward (with numba's own cache it got the old one from the step kernel's cache)."""
    shutil.copytree(PACKAGE_ROOT / "hab", tmp_path / "hab", ignore=shutil.ignore_patterns("__pycache__"))
    env = {**os.environ, "PYTHONPATH": str(tmp_path), "NUMBA_CACHE_DIR": str(tmp_path / "cache")}

    def rewards() -> list[float]:
        run = subprocess.run([sys.executable, "-c", _REWARDS], capture_output=True, text=True, env=env,
                             cwd=tmp_path, check=True)
        where, values = run.stdout.strip().splitlines()[-2:]
        assert Path(where).is_relative_to(tmp_path), where  # the copy, not the installed package
        return [float(x) for x in values.strip("[]").split(",")]

    first = rewards()
    reward_py = tmp_path / "hab" / "sim" / "reward.py"
    text = reward_py.read_text()
    head = '    """Reward of one step at distance `d_km` (km) from the target."""\n'
    assert head in text
    reward_py.write_text(text.replace(head, head + "    return 7.0\n"))
    second = rewards()
    assert second != first
    assert all(r > 0 and r % 7.0 == 0 for r in second), second  # 7 per simulator step
