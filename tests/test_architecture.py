"""The library's import graph has no cycle, module-level or inside functions (checked on the source).

Each `import hab.x` / `from hab.x import y` of every module under src/hab (wherever it stands)
is an edge to the module it names (`hab.x.y` when that is a module, else `hab.x`); the test
fails naming a cycle if the graph has one.
"""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"


def _modules() -> dict[str, Path]:
    out = {}
    for path in (SRC / "hab").rglob("*.py"):
        parts = list(path.relative_to(SRC).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def import_graph() -> dict[str, set[str]]:
    """Module -> the hab modules it imports."""
    mods = _modules()
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for mod, path in mods.items():
        for node in ast.walk(ast.parse(path.read_text())):
            targets: list[str] = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                targets = [f"{node.module}.{a.name}" if f"{node.module}.{a.name}" in mods else node.module
                           for a in node.names]
            for t in targets:
                if t in mods and t != mod:
                    graph[mod].add(t)
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """A cycle of `graph` as a list of nodes (first = last), or None."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(n: str) -> list[str] | None:
        state[n] = 1
        stack.append(n)
        for m in sorted(graph[n]):
            if state.get(m) == 1:
                return stack[stack.index(m):] + [m]
            if m not in state and (c := visit(m)):
                return c
        stack.pop()
        state[n] = 2
        return None

    for n in sorted(graph):
        if n not in state and (c := visit(n)):
            return c
    return None


def test_find_cycle_finds_one():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set()}) is None


def test_no_import_cycle_in_the_library():
    graph = import_graph()
    assert "hab.evaluate" in graph and "hab.agents.train" in graph
    cycle = find_cycle(graph)
    assert cycle is None, " -> ".join(cycle or [])


MAX_LINES = 350


def test_long_modules_say_why_in_their_docstring():
    """A module over MAX_LINES lines says why it is one module ("Why one module" in its docstring)."""
    long = []
    for mod, path in _modules().items():
        text = path.read_text()
        if text.count("\n") > MAX_LINES and "Why one module" not in (ast.get_docstring(ast.parse(text)) or ""):
            long.append(f"{mod} ({text.count(chr(10))} lines)")
    assert not long, "modules over ~350 lines without a reason: " + ", ".join(long)
