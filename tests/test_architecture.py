"""The library's layers, checked on the source: every import points down (or within) a layer, and
the import graph has no cycle, module-level or inside functions.

Each `import hab.x` / `from hab.x import y` of every module under src/hab (wherever it stands)
is an edge to the module it names (`hab.x.y` when that is a module, else `hab.x`). `LAYERS` is
the layer table of docs/architecture.md as data (a test holds the two equal), and
`python tests/test_architecture.py` draws it to docs/layers.png.
"""

from __future__ import annotations

import ast
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SRC = REPO / "src"

# Top to bottom: a module may import its own layer's packages and those of the layers below.
LAYERS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("front ends", ("hab.cli", "hab.commands")),
    ("experiments", ("hab.experiments",)),
    ("report", ("hab.report",)),
    ("evaluation", ("hab.evaluation",)),
    ("agents", ("hab.agents",)),
    ("simulator", ("hab.sim",)),
    ("forecast score", ("hab.score",)),
    ("winds", ("hab.winds",)),
    ("sources", ("hab.sources",)),
    ("core", ("hab.core", "hab")),
)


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
    assert "hab.evaluation.episodes" in graph and "hab.agents.train" in graph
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


def layer_of(module: str) -> int:
    """Index in LAYERS (0 = top) of the package that holds `module` (the longest match)."""
    best, depth = None, -1
    for k, (_, packages) in enumerate(LAYERS):
        for pkg in packages:
            if (module == pkg or module.startswith(pkg + ".")) and pkg.count(".") > depth:
                best, depth = k, pkg.count(".")
    if best is None:
        raise AssertionError(f"{module} is in no layer of LAYERS: add its package to the table")
    return best


def upward_imports(graph: dict[str, set[str]]) -> list[str]:
    """Every edge of `graph` from a module to one of a higher layer, as 'a (layer) -> b (layer)'."""
    out = []
    for mod in sorted(graph):
        for target in sorted(graph[mod]):
            if layer_of(target) < layer_of(mod):
                out.append(f"{mod} ({LAYERS[layer_of(mod)][0]}) -> {target} ({LAYERS[layer_of(target)][0]})")
    return out


def test_layer_of_takes_the_longest_package():
    assert LAYERS[layer_of("hab.core.config")][0] == "core"
    assert LAYERS[layer_of("hab")][0] == "core"
    assert LAYERS[layer_of("hab.commands.train")][0] == "front ends"
    assert upward_imports({"hab.core.io": {"hab.sim.core"}, "hab.sim.core": {"hab.core.io"}}) == [
        "hab.core.io (core) -> hab.sim.core (simulator)"]


def test_every_import_points_down_the_layers():
    graph = import_graph()
    assert "hab.evaluation.episodes" in graph and "hab.agents.train" in graph
    up = upward_imports(graph)
    assert not up, "imports that point up a layer (see docs/architecture.md):\n" + "\n".join(up)


def test_every_package_has_a_docstring_saying_what_it_may_import():
    for path in sorted((SRC / "hab").glob("*/__init__.py")):
        if path.parent.name == "data":
            continue
        doc = ast.get_docstring(ast.parse(path.read_text())) or ""
        assert "May import" in doc, f"{path.relative_to(REPO)}: its docstring does not say what it may import"


def _doc_layers() -> list[tuple[str, tuple[str, ...]]]:
    """The layer table of docs/architecture.md: (layer, its packages in backticks), top to bottom."""
    rows, table = [], False
    for line in (REPO / "docs" / "architecture.md").read_text().splitlines():
        if line.startswith("| layer |"):
            table = True
            continue
        if table and not line.startswith("|"):
            break
        if table and not line.startswith("|---"):
            cells = [c.strip() for c in line.strip("|").split("|")]
            pkgs = tuple(c.strip("`") for c in cells[1].split(", "))
            rows.append((cells[0], pkgs))
    return rows


def test_the_docs_layer_table_is_this_one():
    assert _doc_layers() == [(name, pkgs) for name, pkgs in LAYERS]


def draw_layers(out: Path) -> None:
    """docs/layers.png: the layers as stacked boxes, top to bottom, each with its packages."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.0, 0.55 * len(LAYERS) + 0.6))
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_xlim(0, 10)
    ax.set_ylim(-0.4, len(LAYERS) + 0.2)
    ax.axis("off")
    for k, (name, packages) in enumerate(LAYERS):
        y = len(LAYERS) - 1 - k
        ax.add_patch(matplotlib.patches.FancyBboxPatch((0.2, y + 0.08), 9.6, 0.78, boxstyle="round,pad=0.02",
                                                        facecolor=matplotlib.cm.Blues(0.15 + 0.6 * k / len(LAYERS)),
                                                        edgecolor="0.3"))
        ax.text(0.45, y + 0.47, name, va="center", ha="left", fontsize=10, weight="bold")
        ax.text(3.2, y + 0.47, ", ".join(packages), va="center", ha="left", fontsize=9, family="monospace")
    ax.text(5.0, -0.2, "each layer may import its own packages and those below it", ha="center", fontsize=8,
            style="italic")
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    draw_layers(REPO / "docs" / "layers.png")
