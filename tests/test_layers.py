"""The house's floors: no import cycles anywhere, and the packages of ``viz`` import only downwards.

Every import that runs counts, the ones inside functions too: a lazy import that
goes back up is still a cycle a reader has to untangle.  Imports under
``if TYPE_CHECKING:`` do not: they name a type for annotations and are never
executed (the batch path names the structure classes whose public views it reads,
while ``Structure.intersect_many`` calls the batch driver).
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("raycaster", "lessons", "viz", "benchmarks")
#: ``viz``'s packages, lowest first: each may import only those before it (and the model).
FLOORS = ("viz.drawlist", "viz.slide", "viz.gl", "viz.vector", "viz.export", "viz.bench", "viz.viewer", "viz.cli")


def _modules() -> dict[str, Path]:
    found = {}
    for package in PACKAGES:
        for path in (ROOT / package).rglob("*.py"):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            found[".".join(parts)] = path
    return found


def _imports(modules: dict[str, Path]) -> dict[str, set[str]]:
    """Each module's imports of the project's own modules (a name imported from a package: that package)."""

    def own(name: str) -> str | None:
        while name and name not in modules:
            name = name.rpartition(".")[0]
        return name or None

    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        targets = set()
        tree = ast.parse(path.read_text())
        typing_only = {id(n) for node in ast.walk(tree)
                       if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test)
                       for stmt in node.body for n in ast.walk(stmt)}
        for node in ast.walk(tree):
            if id(node) in typing_only:
                continue
            if isinstance(node, ast.Import):
                targets.update(own(alias.name) for alias in node.names)
            elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
                targets.update(own(f"{node.module}.{alias.name}") for alias in node.names)
        graph[name] = {t for t in targets if t is not None and t != name}
    return graph


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import cycle of ``graph`` (a path back to its start), or ``None``."""
    done: set[str] = set()
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        if node in path:
            return path[path.index(node):] + [node]
        if node in done:
            return None
        path.append(node)
        for target in sorted(graph.get(node, ())):
            found = visit(target)
            if found:
                return found
        path.pop()
        done.add(node)
        return None

    for start in sorted(graph):
        found = visit(start)
        if found:
            return found
    return None


def _floor(module: str) -> int:
    """The floor of ``module`` in :data:`FLOORS` (-1 outside them: the model, the lessons, ``viz`` itself)."""
    return next((k for k, floor in enumerate(FLOORS) if module == floor or module.startswith(floor + ".")), -1)


def test_no_import_cycles() -> None:
    assert _cycle(_imports(_modules())) is None


def test_viz_imports_only_downwards() -> None:
    graph = _imports(_modules())
    upward = [(a, b) for a, targets in graph.items() for b in targets if _floor(a) >= 0 and _floor(b) > _floor(a)]
    assert upward == []


def test_the_package_never_imports_the_scripts() -> None:
    graph = _imports(_modules())
    assert [(a, b) for a, targets in graph.items() for b in targets
            if not a.startswith("benchmarks") and b.startswith("benchmarks")] == []


def test_the_cycle_finder_finds_one() -> None:
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": set()}) is None


def test_the_model_never_imports_the_view() -> None:
    graph = _imports(_modules())
    assert [(a, b) for a, targets in graph.items() for b in targets
            if a.split(".")[0] in ("raycaster", "lessons") and b.split(".")[0] == "viz"] == []
