"""numba's on-disk cache, keyed by all the source a kernel module is built from.

numba checks a cached kernel (`cache=True`) against the stamp of the one file that defines it. A
kernel that calls or inlines a function of another module (the simulator's step kernel inlines
`hab.sim.reward.reward_at`) would load its old machine code after that other module changed: an
edited reward would not reach training until someone deleted the cache, and the golden test
(tests/golden.py) would pass over the edit. So every kernel module calls `keyed_cache(__name__)`
after its imports and before its first `numba.njit(cache=True)`: numba's cache directory becomes
`<root>/<module>-<digest>`, the digest a SHA-256 of the module's source and of every `hab` module
it imports at its top level, transitively. An edit that can change a kernel lands in a new
directory (one compile, then cached again); the old directories stay until deleted (a few hundred
kB each).

The root is `$NUMBA_CACHE_DIR` when set, else `__pycache__/numba` in the `hab` package (beside the
bytecode, so each checkout keeps its own), else, where that cannot be written, `~/.cache/hab/numba`.
"""

from __future__ import annotations

import ast
import hashlib
import os
from functools import cache
from pathlib import Path

PACKAGE_ROOT = Path(__file__).resolve().parents[2]  # the folder that holds the hab package


def module_file(module: str, root: Path = PACKAGE_ROOT) -> Path | None:
    """The source file of `module` (dotted) under `root`, or None when it is not a file there."""
    base = root.joinpath(*module.split("."))
    for path in (base.with_suffix(".py"), base / "__init__.py"):
        if path.is_file():
            return path
    return None


def top_level_imports(path: Path, package: str, root: Path = PACKAGE_ROOT) -> set[str]:
    """The modules of `package` that the file at `path` imports at its top level (not inside
    functions: those run after the kernels are compiled)."""
    found = set()
    for node in ast.parse(path.read_text(), filename=str(path)).body:
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            if node.module.split(".")[0] != package:
                continue
            for alias in node.names:  # `from hab.sim import cubes` imports the module hab.sim.cubes
                sub = f"{node.module}.{alias.name}"
                found.add(sub if module_file(sub, root) else node.module)
        elif isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.split(".")[0] == package}
    return {m for m in found if module_file(m, root)}


def kernel_sources(module: str, root: Path = PACKAGE_ROOT) -> list[Path]:
    """`module`'s file and those of the modules it imports at top level, transitively, sorted."""
    package = module.split(".")[0]
    seen: dict[str, Path] = {}
    todo = [module]
    while todo:
        name = todo.pop()
        path = module_file(name, root)
        if name in seen or path is None:
            continue
        seen[name] = path
        todo.extend(top_level_imports(path, package, root))
    return sorted(seen.values())


def source_digest(module: str, root: Path = PACKAGE_ROOT) -> str:
    """SHA-256 (hex, 16 characters) of the sources `kernel_sources` lists, with their paths."""
    h = hashlib.sha256()
    for path in kernel_sources(module, root):
        h.update(str(path.relative_to(root)).encode())
        h.update(b"\0")
        h.update(path.read_bytes())
        h.update(b"\0")
    return h.hexdigest()[:16]


def _writable(path: Path) -> bool:
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError:
        return False
    return os.access(path, os.W_OK)


@cache
def cache_root() -> Path:
    """Where the keyed cache directories go (see the module docstring)."""
    user = os.environ.get("NUMBA_CACHE_DIR")
    if user:
        return Path(user)
    in_tree = Path(__file__).resolve().parents[1] / "__pycache__" / "numba"
    return in_tree if _writable(in_tree) else Path.home() / ".cache" / "hab" / "numba"


def keyed_cache(module: str) -> Path:
    """Point numba's cache at `module`'s keyed directory; returns it. Call it in a kernel module
    after its imports, before its first `numba.njit(cache=True)` (numba picks the directory when a
    function is decorated)."""
    from numba.core import config

    path = cache_root() / f"{module}-{source_digest(module)}"
    config.CACHE_DIR = str(path)
    return path
