"""The traversals' scripts: pseudocode labels, words by step, and recorders that
record nothing (or only count) without formatting a word."""

from __future__ import annotations

import ast
import inspect

import pytest

from raycaster import CountingRecorder, Ray, Recorder, Scene, Segment, build, kinds
from raycaster import build_trace as build_trace_module
from raycaster.build_trace import build_trace
from raycaster.events import NO_RECORDER, NullRecorder
from raycaster.narration import Script, fmt, labeled
from raycaster.structures import base, bsp, bvh, grid, kdtree, naive, octree
from raycaster.structures.base import structure_class

#: Each module with a traversal, and the scripts its steps are told with.
SCRIPTS = {
    naive: [naive.SCRIPT],
    bvh: [bvh.REJECTION_SCRIPT, bvh.ORDERING_SCRIPT],
    grid: [grid.SCRIPT],
    octree: [octree.SCRIPT],
    kdtree: [kdtree.SCRIPT],
    bsp: [bsp.RAY_SCRIPT, bsp.POINT_SCRIPT],
    build_trace_module: [build_trace_module.SCRIPT],
}
STEP_METHODS = {name for name in vars(NullRecorder) if not name.startswith("_")} - {"best", "follow", "defer"}
HELPERS = {"test_primitive", "record_best", "finish", "_box_test", "_traverse"}


def _strings(node: ast.AST) -> list[str]:
    """The string constants ``node`` may evaluate to (``"a" if c else "b"``, ``x or "c"``)."""
    if isinstance(node, ast.Constant):
        return [node.value] if isinstance(node.value, str) else []
    if isinstance(node, ast.IfExp):
        return _strings(node.body) + _strings(node.orelse)
    if isinstance(node, ast.BoolOp):
        return [s for value in node.values for s in _strings(value)]
    return []


def used_steps(module: object) -> tuple[set[str], set[str]]:
    """The line labels and word keys a module's recorder calls name, read from its source."""
    labels: set[str] = set()
    words: set[str] = set()
    for call in ast.walk(ast.parse(inspect.getsource(module))):  # type: ignore[arg-type]
        if not isinstance(call, ast.Call) or not isinstance(call.func, ast.Attribute):
            continue
        name = call.func.attr
        if name not in STEP_METHODS | HELPERS:
            continue
        for keyword in call.keywords:
            if keyword.arg == "line":
                labels.update(_strings(keyword.value))
            elif keyword.arg == "words" or keyword.arg == "reason":
                words.update(_strings(keyword.value))
        if name in STEP_METHODS and call.args:
            words.update(_strings(call.args[0]))
    return labels, words


@pytest.mark.parametrize("module", list(SCRIPTS), ids=lambda m: m.__name__)
def test_every_label_and_word_used_exists(module: object) -> None:
    labels, words = used_steps(module)
    scripts = SCRIPTS[module]
    known_lines = set().union(*(s.lines for s in scripts))
    known_words = set().union(*(s.words for s in scripts))
    assert labels <= known_lines, f"unknown pseudocode labels: {sorted(labels - known_lines)}"
    assert words <= known_words, f"unknown words: {sorted(words - known_words)}"
    if module is not build_trace_module:
        assert labels


def test_the_shared_helpers_words_exist() -> None:
    labels, words = used_steps(base)
    assert words and words <= set(base.SHARED_WORDS)


def test_no_line_numbers_or_guards_in_the_traversals() -> None:
    for module in SCRIPTS:
        source = inspect.getsource(module)  # type: ignore[arg-type]
        for call in ast.walk(ast.parse(source)):
            if isinstance(call, ast.Call):
                for keyword in call.keywords:
                    assert not (keyword.arg == "line" and isinstance(keyword.value, ast.Constant)
                                and isinstance(keyword.value.value, int)), \
                        f"{module.__name__}: line={keyword.value.value}"
        assert "if rec" not in source and "rec and" not in source, module.__name__


@pytest.mark.parametrize("name", ["LABELED_PSEUDOCODE", "LABELED_REJECTION", "LABELED_ORDERING",
                                  "LABELED_RAY_PSEUDOCODE", "LABELED_POINT_PSEUDOCODE"])
def test_labels_are_unique_and_stripped(name: str) -> None:
    for module in SCRIPTS:
        lines = getattr(module, name, None)
        if lines is None:
            continue
        labels = [line[0] for line in lines if isinstance(line, tuple)]
        assert len(labels) == len(set(labels)), f"{module.__name__}.{name}: a label twice"
        text, numbers = labeled(lines)
        assert all(isinstance(line, str) for line in text) and len(text) == len(lines)
        for label, number in numbers.items():
            assert dict(line for line in lines if isinstance(line, tuple))[label] == text[number - 1]


def test_labeled_refuses_a_label_twice() -> None:
    with pytest.raises(ValueError, match="'a' is on lines 1 and 3"):
        labeled([("a", "x"), "y", ("a", "z")])


def test_structures_show_the_labeled_pseudocode() -> None:
    assert naive.PSEUDOCODE == naive.SCRIPT.pseudocode
    assert naive.PSEUDOCODE[naive.SCRIPT.lines["intersect"] - 1] == "        t = Intersect( ray , primitive )"
    assert structure_class("kdtree").pseudocode == kdtree.SCRIPT.pseudocode
    assert build("bvh", SCENE, ordering=False).pseudocode == bvh.REJECTION_SCRIPT.pseudocode
    point_trace = build("bsp", SCENE).trace_point((1.5, 0.0))  # type: ignore[attr-defined]
    assert point_trace.pseudocode == bsp.POINT_SCRIPT.pseudocode


def test_script_formats_floats_as_narration_does() -> None:
    script = Script(words={"a": "t = {t}, n = {n}", "b": lambda t, **_: f"<{fmt(t)}>"})
    assert script.say("a", {"t": 0.5, "n": 3}) == "t = 0.5, n = 3"
    assert script.say("a", {"t": float("inf"), "n": 3}) == "t = ∞, n = 3"
    assert script.say("b", {"t": 1 / 3, "n": 3}) == "<0.3333>"
    assert script.line(None) is None


SCENE = Scene([Segment((1, -1), (1, 1)), Segment((2, -1), (2, 1)), Segment((3, -2), (3, 0.5)),
               Segment((0.5, 2), (2.5, 2.5))])
RAYS = [Ray((0, 0), (1, 0)), Ray((0, 0.2), (1, 0.3)), Ray((-1, 3), (1, -0.4)), Ray((5, 5), (1, 1))]


@pytest.fixture
def no_words(monkeypatch: pytest.MonkeyPatch) -> None:
    """Formatting any narration fails the test."""
    def refuse(self: Script, step: str, values: object) -> str:
        raise AssertionError(f"formatted {step!r}")
    monkeypatch.setattr(Script, "say", refuse)


@pytest.mark.parametrize("kind", kinds())
def test_no_recorder_and_counting_format_nothing(kind: str, no_words: None) -> None:
    for params in structure_class(kind).variants:
        structure = build(kind, SCENE, **params)
        for ray in RAYS:
            structure.intersect(ray)
            structure.intersect(ray, NO_RECORDER)
            structure.intersect(ray, CountingRecorder())
        if kind == "bsp":
            structure.locate((1.5, 0.0))  # type: ignore[attr-defined]


@pytest.mark.parametrize("kind", kinds())
def test_counting_recorder_counts_what_the_recorder_records(kind: str) -> None:
    for params in structure_class(kind).variants:
        structure = build(kind, SCENE, **params)
        for ray in RAYS:
            recorder, counter = Recorder(), CountingRecorder()
            hit, counted = structure.intersect(ray, recorder), structure.intersect(ray, counter)
            assert (hit and (hit.primitive, hit.t)) == (counted and (counted.primitive, counted.t))
            assert recorder.counters == counter.counters
            assert recorder.best == counter.best
            assert counter.events == []


def test_readme_example_still_records() -> None:
    bvh_structure = build("bvh", SCENE)
    recorder = Recorder()
    hit = bvh_structure.intersect(Ray((0, 0), (1, 0)), recorder)
    assert hit is not None and hit.label == "A"
    assert recorder.events[-1].narration == "Intersection with A. Done!"
    assert [e.line for e in recorder.events if e.kind.value == "done"] == [bvh.ORDERING_SCRIPT.lines["return"]]
    assert build_trace(bvh_structure).events[-1].kind.value == "done"
