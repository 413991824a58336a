"""The house in numbers: lines per package, files in viz/, import cycles, upward
imports, the longest functions.  Run from the repository root:
``.venv/bin/python benchmarks/house_metrics.py``."""

from __future__ import annotations

import ast
import sys
from collections import defaultdict
from pathlib import Path

PACKAGES = ("raycaster", "lessons", "viz", "benchmarks")


def modules(root: Path) -> dict[str, Path]:
    """Every module of the project's packages, by dotted name."""
    found = {}
    for package in PACKAGES:
        for path in sorted((root / package).rglob("*.py")):
            parts = list(path.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            found[".".join(parts)] = path
    return found


def imports_of(path: Path, name: str, known: set[str]) -> set[str]:
    """Project modules ``name`` imports (module-level and in functions alike)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    is_package = path.name == "__init__.py"
    out = set()
    skipped = set()
    for node in ast.walk(tree):   # imports only for type checkers are no dependency
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            skipped.update(id(n) for b in node.body for n in ast.walk(b))
    for node in ast.walk(tree):
        if id(node) in skipped:
            continue
        targets = []
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                pkg = name.split(".") if is_package else name.split(".")[:-1]
                pkg = pkg[: len(pkg) - (node.level - 1)]
                base = ".".join(pkg + ([base] if base else []))
            subs = [f"{base}.{a.name}" for a in node.names]
            # ``from pkg import sub`` imports the submodule, not the package's other names.
            targets = subs if all(t in known for t in subs) else [base] + subs
        for t in targets:
            while t and t not in known:
                t = t.rpartition(".")[0]
            if t and t != name:
                out.add(t)
    return out


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, result, counter = {}, {}, [], set(), [], [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                result.append(sorted(comp))

    sys.setrecursionlimit(10000)
    for v in graph:
        if v not in index:
            visit(v)
    return result


def main() -> None:
    """Print the figures (the repository root is the current folder)."""
    root = Path.cwd()
    mods = modules(root)
    known = set(mods)
    graph = {m: imports_of(p, m, known) for m, p in mods.items()}
    lines = defaultdict(int)
    files = defaultdict(int)
    for m, p in mods.items():
        top = m.split(".")[0]
        n = sum(1 for _ in p.open(encoding="utf-8"))
        lines[top] += n
        files[top] += 1
    print("lines per package:", ", ".join(f"{k} {lines[k]} ({files[k]} files)" for k in PACKAGES if k in lines))
    sub = defaultdict(int)
    for m, p in mods.items():
        parts = m.split(".")
        key = ".".join(parts[:2]) if (len(parts) > 1 and p.parent.name == parts[1]) else parts[0]
        sub[key] += sum(1 for _ in p.open(encoding="utf-8"))
    print("lines per sub-package:", ", ".join(f"{k} {v}" for k, v in sorted(sub.items())))
    print("files in viz/ (recursive):", files["viz"], "; at the top of viz/:",
          len(list((root / "viz").glob("*.py"))))
    layer = {"raycaster": 0, "lessons": 1, "viz": 2, "benchmarks": 3}
    upward = sorted((a, b) for a, bs in graph.items() for b in bs
                    if layer[b.split(".")[0]] > layer[a.split(".")[0]])
    print("upward imports (a lower package importing a higher one):", len(upward))
    for a, b in upward:
        print("   ", a, "->", b)
    found = cycles(graph)
    print("import cycles:", len(found))
    for c in found:
        print("   ", " <-> ".join(c))
    funcs = []
    for m, p in mods.items():
        for node in ast.walk(ast.parse(p.read_text(encoding="utf-8"))):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                funcs.append((node.end_lineno - node.lineno + 1, f"{p.relative_to(root)}:{node.lineno} {node.name}"))
    funcs.sort(reverse=True)
    print("longest functions:")
    for n, where in funcs[:10]:
        print(f"   {n:4d} {where}")
    tests = list((root / "tests").glob("*.py"))
    print("tests:", len(tests), "files,", sum(sum(1 for _ in t.open(encoding="utf-8")) for t in tests), "lines")


if __name__ == "__main__":
    main()
