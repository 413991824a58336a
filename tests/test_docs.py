"""The documentation is run: the packages' doctests and the README's Python example.

The modules with doctests are found by reading the sources for ``>>>`` (no
module is imported to look), so only those are imported: the viewer and GL
modules, which have none, stay unimported.  The README's ```python blocks run
as scripts, and the results their comments claim are checked.
"""

from __future__ import annotations

import doctest
import importlib
import re
import runpy
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("raycaster", "lessons", "viz", "benchmarks")


def modules_with_doctests() -> list[str]:
    """The dotted names of the packages' modules whose source holds a ``>>>`` prompt."""
    names = []
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            if re.search(r"^\s*>>> ", path.read_text(encoding="utf-8"), re.MULTILINE):
                parts = path.relative_to(ROOT).with_suffix("").parts
                names.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return names


DOCTEST_MODULES = modules_with_doctests()


def test_the_doctests_are_found():
    assert {"raycaster", "raycaster.batch"} <= set(DOCTEST_MODULES)


@pytest.mark.parametrize("name", DOCTEST_MODULES)
def test_doctests(name):
    module = importlib.import_module(name)
    finder = doctest.DocTestFinder(exclude_empty=True)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    examples = 0
    for test in finder.find(module, name):
        runner.run(test, out=lambda text: pytest.fail(f"doctest of {name}:\n{text}", pytrace=False))
        examples += len(test.examples)
    assert examples, f"{name}: a '>>>' in its source but no doctest found"
    results = runner.summarize(verbose=False)
    assert results.failed == 0 and results.attempted > 0


def readme_blocks(language: str) -> list[str]:
    """The fenced ```language blocks of README.md, in order."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    return re.findall(rf"^```{language}\n(.*?)^```", text, re.MULTILINE | re.DOTALL)


def test_the_readme_python_api_example_runs_and_does_what_its_comments_say(tmp_path, capsys):
    from raycaster import EventKind, Trace, kinds

    blocks = readme_blocks("python")
    assert len(blocks) == 1, "one ```python block in the README: the Python API in ten lines"
    script = tmp_path / "readme_example.py"
    script.write_text(blocks[0], encoding="utf-8")
    names = runpy.run_path(str(script), run_name="__readme__")
    printed = capsys.readouterr().out.splitlines()

    scene, hit, recorder, trace = names["scene"], names["hit"], names["recorder"], names["trace"]
    assert [p.label for p in scene.primitives] == ["A", "B"]                      # labelled A, B
    assert {"naive", "grid", "octree", "kdtree", "bsp"} <= set(kinds())          # or naive, grid, ...
    assert (hit.t, hit.primitive, hit.label) == (1.0, 0, "A")                    # Hit(t=1.0, primitive=0, label='A', ...)
    assert repr(hit).startswith("Hit(t=1.0, primitive=0,") and "label='A'" in repr(hit)
    kinds_printed = [line.split()[0] for line in printed[:-1]]                   # node enter, box test, ..., done
    assert kinds_printed == [e.kind.value for e in recorder.events]
    assert {"box_test", "node_enter", "hit", "done"} <= set(kinds_printed) and kinds_printed[-1] == "done"
    assert recorder.events[-1].kind is EventKind.DONE
    again = Trace.from_json(trace.to_json())                                     # events + hit + counters, JSON round-trip
    assert trace.hit is not None and again.hit.to_dict() == trace.hit.to_dict()
    assert again.counters == trace.counters and len(again.events) == len(trace.events) > 0
    assert printed[-1] == f"{trace.counters} {trace.to_json()[:60]}"
