"""numba's on-disk cache, keyed by all the source a kernel module is built from.

numba checks a cached kernel (`cache=True`) against the stamp of the one file that defines it. A
kernel that calls or inlines a function of another module (the simulator's step kernel inlines
`hab.sim.reward.reward_at`) would load its old machine code after that other module changed: an
edited reward would not reach training until someone deleted the cache, and the golden test
(tests/golden.py) would pass over the edit. So every cached kernel is made with `cached_njit`
(numba.njit with cache=True) instead: its cache goes to `<root>/<module>-<digest>`, the digest a
SHA-256 of the defining module's source and of every `hab` module it imports at its top level,
transitively. An edit that can change a kernel lands in a new directory (one compile, then cached
again); the old directories stay until deleted (a few hundred kB each).

The root is `$NUMBA_CACHE_DIR` when set, else `__pycache__/numba` in the `hab` package (beside the
bytecode, so each checkout keeps its own), else, where that cannot be written, `~/.cache/hab/numba`.
"""

from __future__ import annotations

import ast
import hashlib
import os
import sys
from collections.abc import Callable, Iterator
from functools import cache
from pathlib import Path
from typing import Any

PACKAGE_ROOT = Path(__file__).resolve().parents[2]  # the folder that holds the hab package


def module_file(module: str, root: Path = PACKAGE_ROOT) -> Path | None:
    """The source file of `module` (dotted) under `root`, or None when it is not a file there."""
    base = root.joinpath(*module.split("."))
    for path in (base.with_suffix(".py"), base / "__init__.py"):
        if path.is_file():
            return path
    return None


def _module_level(nodes: list[ast.stmt]) -> Iterator[ast.AST]:
    """The nodes run when the module is imported: all but function bodies (an `if` or `try` at the
    top level counts)."""
    for node in nodes:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            continue
        yield node
        yield from _module_level(list(ast.iter_child_nodes(node)))


def top_level_imports(path: Path, package: str, root: Path = PACKAGE_ROOT) -> set[str]:
    """The modules of `package` that the file at `path` imports at its top level (not inside
    functions: those run after the kernels are compiled)."""
    found = set()
    for node in _module_level(ast.parse(path.read_text(), filename=str(path)).body):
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


@cache
def cache_dir(module: str) -> Path:
    """The keyed cache directory of `module`'s kernels (computed once per process); ValueError
    when `module` is not a file of the package."""
    if module_file(module) is None:
        raise ValueError(f"cached_njit: {module!r} is not a module under {PACKAGE_ROOT}; its cache cannot be "
                         "keyed by its sources")
    return cache_root() / f"{module}-{source_digest(module)}"


def defining_module(fn: Callable[..., Any]) -> str:
    """The dotted name of the module that defines `fn`, also when it runs as `python -m module`."""
    name = fn.__module__
    if name == "__main__":
        spec = getattr(sys.modules.get("__main__"), "__spec__", None)
        if spec is not None:
            name = spec.name
    return name


def cached_njit(**options: Any) -> Callable[[Callable[..., Any]], Any]:
    """`numba.njit(cache=True, **options)` with the cache in the defining module's `cache_dir`.

    numba fixes a function's cache directory when it is decorated, from its global
    `config.CACHE_DIR`; this sets that for the one decoration and puts the old value back.
    """
    import numba
    from numba.core import config

    def decorate(fn: Callable[..., Any]) -> Any:
        old = config.CACHE_DIR
        config.CACHE_DIR = str(cache_dir(defining_module(fn)))
        try:
            return numba.njit(cache=True, **options)(fn)
        finally:
            config.CACHE_DIR = old

    return decorate
