"""The tree diagram (viz.drawlist.tree, viz.drawlist.tree_layout) on every step of every lesson.

The model: a node per tree node, or counts that add up to the tree's size; the
event's node in it, on the path from the root; states as the draw list has
them; leaves with their shapes' labels; names as on the picture.  The glyphs,
in the boxes the slide gives the tree at 1920 x 1080 (about 900 x 480, and a
smaller 600 x 400): no two labels overlap, node names at least 28 px and all
text at least 24 px, every ``node-<id>`` group with a ``data-state`` from the
vocabulary, everything inside the box, and the drawn nodes plus the counts
still adding up to the tree.
"""

from __future__ import annotations

import re
from functools import lru_cache

import numpy as np
import pytest

from lessons.loader import builtin_lessons, find_lesson
from lessons.runner import make_structure, run_lesson
from raycaster import Ray, build, meshes
from raycaster.build_trace import build_trace
from raycaster.scene import Scene
from viz.drawlist.glyphs import Label, label_box, overlaps
from viz.drawlist.items import draw_list
from viz.drawlist.states import State
from viz.drawlist.tree import MAX_NODES, TreeModel, tree_glyphs, tree_model
from viz.drawlist.tree_collapse import collapse, elide, focus_keys
from viz.viewer.panels import node_outline

LESSONS = [lesson.id for lesson in builtin_lessons()]
#: The tree panel's boxes at 1920 x 1080: the slide's, and a smaller one.
BOXES = [(1000.0, 120.0, 1900.0, 600.0), (40.0, 60.0, 640.0, 460.0)]
VOCABULARY = {state.value for state in State}


@lru_cache(maxsize=None)
def _run(lesson_id: str):
    return run_lesson(find_lesson(lesson_id))


class _Shown:
    """A scene and a structure, as a lesson run has them."""

    def __init__(self, scene, structure) -> None:
        self.scene, self.structure = scene, structure


def _frames(lesson_id: str):
    """Every step of every query of the lesson, of its comparisons (every structure) and after its moves:
    ``(run, trace, step, draw list)``."""
    run = _run(lesson_id)
    shown = [(_Shown(run.scene, q.structure_of(run)), [q.trace]) for q in run.queries]
    for kind, traces in run.comparisons.items():
        shown.append((_Shown(run.scene, make_structure(run.lesson, run.scene, kind)), traces))
    if run.after_moves is not None:
        shown.append((run.after_moves, [q.trace for q in run.after_moves.queries]))
    for where, traces in shown:
        for trace in traces:
            for step in range(len(trace.events)):
                yield where, trace, step, draw_list(where.scene, where.structure, trace, step)


def _built(trace, step: int) -> set[int] | None:
    if trace.ray is not None or trace.point is not None:
        return None
    return {e.node for e in trace.events[: step + 1] if e.node is not None}


def _check_model(structure, trace, step: int, dl, where: str) -> None:
    """The model of one step against the structure, the trace and the draw list."""
    event = trace.events[step]
    nodes = structure.node_list
    model = dl.tree
    if not nodes:
        assert model is None, where   # the naive loop: no tree
        return
    assert isinstance(model, TreeModel), where
    assert model.size == len(nodes) and model.structure == structure.kind, where
    keys = [n.key for n in model.nodes]
    assert len(keys) == len(set(keys)), where
    drawn_states = {v.node: v.state for v in dl.volumes}
    for entry in model.nodes:
        if entry.is_count:
            assert entry.count > 0 and entry.state is None and entry.key.startswith("more-"), where
            continue
        node = nodes[entry.node]
        assert entry.key == f"node-{node.id}" and entry.name == node.name and entry.count == 1, where
        if entry.node in drawn_states:   # the state the picture draws the node in
            assert entry.state is drawn_states[entry.node], where
        labels = tuple(structure.scene[i].name() for i in node.primitives)
        assert entry.shapes == (labels if node.is_leaf else None), where
    built = _built(trace, step)
    if model.kind == "row":
        assert structure.kind == "grid", where
        if event.node is not None:
            assert model.entry(event.node) is not None and model.nodes[-1].node == event.node, where
        return
    assert model.shown == (len(nodes) if built is None else len(built)), where   # the counts add up
    assert len([n for n in model.nodes if not n.is_count]) <= MAX_NODES, where
    by_key = {n.key: n for n in model.nodes}
    for entry in model.nodes:   # parents first, each parent the structure's
        if entry.parent is not None:
            assert keys.index(entry.parent) < keys.index(entry.key), where
            if not entry.is_count and not by_key[entry.parent].is_count:
                assert by_key[entry.parent].node == nodes[entry.node].parent, where
    for parent, kids in model.children().items():   # siblings in the structure's order
        ids = [k.node for k in kids if not k.is_count]
        if parent is not None and not by_key[parent].is_count:
            order = nodes[by_key[parent].node].children
            assert ids == sorted(ids, key=order.index), where
    if event.node is not None:
        current = model.entry(event.node)
        assert current is not None and current.path, where
        key, path = current.key, []
        while key is not None:
            path.append(key)
            key = by_key[key].parent
        assert {n.key for n in model.nodes if n.path} == set(path), where
        assert len(path) == nodes[event.node].depth + 1 or built is not None, where


@pytest.mark.parametrize("lesson_id", LESSONS)
def test_model_of_every_step(lesson_id: str) -> None:
    for run, trace, step, dl in _frames(lesson_id):
        _check_model(run.structure, trace, step, dl, f"{lesson_id} step {step}")


def _check_glyphs(model: TreeModel, box: tuple[float, float, float, float], where: str,
                  unit: float = 1.0) -> list[str]:
    """The glyphs' checks (sizes in 1080p pixels times ``unit``); returns the ids of the nodes drawn."""
    glyphs = tree_glyphs(model, box, unit)
    labels = glyphs.labels()
    assert labels, where
    boxes = [label_box(label) for label in labels]
    for k, (a, label) in enumerate(zip(boxes, labels)):
        assert label.size >= 24 * unit - 1e-9, (where, label.text)
        assert box[0] - 1 <= a[0] and a[2] <= box[2] + 1 and box[1] - 1 <= a[1] and a[3] <= box[3] + 1, \
            (where, label.text, a)
        for b, other in zip(boxes[k + 1:], labels[k + 1:]):
            assert not overlaps(a, b), (where, label.text, other.text)
    names = {n.key: n.name for n in model.nodes if not n.is_count}
    drawn = []
    for gid, attrs in glyphs.groups.items():
        if re.fullmatch(r"node-\d+", gid):
            assert attrs.get("data-state") in VOCABULARY, (where, gid, attrs)
            drawn.append(gid)
            name = [g for g in labels if g.group == gid and g.text == names[gid]]
            assert name and all(g.size >= 28 * unit - 1e-9 for g in name), (where, gid)
    counted = sum(int(m.group(1)) for g in labels if (m := re.fullmatch(r"\+ (\d+) (?:node|cell)s?", g.text)))
    if model.kind == "tree":   # what is drawn, and the counts, still add up to the tree (or what is built)
        assert len(drawn) + counted == model.shown, where
    return drawn


@pytest.mark.parametrize("lesson_id", LESSONS)
def test_glyphs_of_every_step(lesson_id: str) -> None:
    for run, trace, step, dl in _frames(lesson_id):
        if dl.tree is None:
            assert not tree_glyphs(None, BOXES[0], 1.0).items
            continue
        for box in BOXES:
            drawn = _check_glyphs(dl.tree, box, f"{lesson_id} step {step} in {box}")
            event = trace.events[step]
            if event.node is not None:
                assert f"node-{event.node}" in drawn, (lesson_id, step, box)
        small = tuple(v * 2 / 3 for v in BOXES[0])   # the same box in a 1280 x 720 frame
        _check_glyphs(dl.tree, small, f"{lesson_id} step {step} at 720p", unit=2 / 3)


def test_big_bvh_collapses_around_the_path() -> None:
    run = _run("bvh-3d")
    nodes = run.structure.node_list
    assert len(nodes) > 4 * MAX_NODES
    trace = run.queries[0].trace
    for step, event in enumerate(trace.events):
        model = draw_list(run.scene, run.structure, trace, step).tree
        real = [n for n in model.nodes if not n.is_count]
        assert len(real) <= MAX_NODES and model.shown == len(nodes)
        if event.node is None and not event.visited:   # the setup frame: the root and counts
            assert [n.node for n in real] == list(run.structure.root_ids) and not any(n.path for n in real)
            continue
        focus = event.node if event.node is not None else event.visited[-1]
        chain, node = [], focus
        while node is not None:
            chain.append(node)
            node = nodes[node].parent
        assert {n.node for n in real if n.path} == set(chain)   # the whole path, root to the current node
        for node_id in chain[1:]:   # each path node's siblings
            assert all(model.entry(c) is not None for c in nodes[node_id].children)
        assert any(n.is_count and n.count > 50 for n in model.nodes)
        for box in BOXES:
            glyphs = tree_glyphs(model, box, 1.0)
            drawn = _check_glyphs(model, box, f"bvh-3d step {step} in {box}")
            assert len(drawn) <= MAX_NODES and f"node-{focus}" in drawn and f"node-{chain[-1]}" in drawn
            sides = [glyphs.groups[f"edge-{gid[5:]}"].get("data-side") for gid in drawn
                     if f"edge-{gid[5:]}" in glyphs.groups]   # an edge from a count has no side
            assert set(sides) <= {"0", "1", None} and {"0", "1"} & set(sides)


@pytest.mark.parametrize("kind", ["bvh", "kdtree", "octree", "grid", "bsp"])
def test_big_trees_of_every_structure(kind: str) -> None:
    scene = Scene.from_trimesh(meshes.soup(60, 0.25, seed=3))
    structure = build(kind, scene, max_depth=4) if kind == "octree" else build(kind, scene)
    rng = np.random.default_rng(7)
    traces = [build_trace(structure)] + [structure.trace(Ray(o, rng.uniform(0.0, 1.0, 3) - o))
                                         for o in rng.uniform(-0.5, 1.5, (2, 3))]
    for k, trace in enumerate(traces):
        for step in range(0, len(trace.events), max(1, len(trace.events) // 40)):
            dl = draw_list(scene, structure, trace, step)
            where = f"{kind} trace {k} step {step}"
            _check_model(structure, trace, step, dl, where)
            event = trace.events[step]
            drawn = _check_glyphs(dl.tree, BOXES[1], where)
            if event.node is not None:
                assert f"node-{event.node}" in drawn, where


def test_collapsing_keeps_one_count_per_node() -> None:
    """Collapsed again and again (as the layout does when a tree does not fit), every entry's key stays
    unique and the counts still add up."""
    run = _run("bvh-3d")
    trace = run.queries[0].trace
    for step in range(0, len(trace.events), 3):
        model = draw_list(run.scene, run.structure, trace, step).tree
        for levels in (None, 2, 1, 0):
            for current_children in (True, False):
                smaller = collapse(model, focus_keys(model, len(model.nodes), levels, current_children))
                for j in range(4):
                    shown = elide(smaller, j)
                    keys = [n.key for n in shown.nodes]
                    assert len(keys) == len(set(keys)) and shown.shown == model.shown == len(run.structure.node_list)
                    assert sum(1 for n in shown.nodes if n.is_count and n.parent == "node-0") <= 1


def test_build_shows_only_the_nodes_built() -> None:
    run = _run("bsp-build")
    trace = run.queries[0].trace
    for step in range(len(trace.events)):
        model = draw_list(run.scene, run.structure, trace, step).tree
        assert {n.node for n in model.nodes} == _built(trace, step)
    empty = tree_model(run.structure, trace.events[0], [0] * len(run.structure.node_list), built=())
    assert empty is not None and not empty.nodes


def test_structure_panel_names_the_shapes_of_leaves() -> None:
    run = _run("bsp-example-3")
    lines = [node_outline(run.scene, n) for n in run.structure.node_list]
    assert "right of 2: C" in lines and "2" in lines and not any("shape" in line for line in lines)
    grid = _run("uniform-grid")
    assert "(0, 0): empty" in [node_outline(grid.scene, n) for n in grid.structure.node_list]


def test_svg_groups_of_the_diagram() -> None:
    """Painted by the SVG painter: one ``<g>`` per node with its ``data-state``, text as ``<text>``."""
    from io import StringIO

    from matplotlib import rc_context
    from matplotlib.figure import Figure

    from viz.drawlist.layout import layout
    from viz.vector import RC
    from viz.vector.canvas import Canvas
    from viz.vector.glyphs import add_group_attributes, paint_glyphs

    run = _run("bsp-example-3")
    trace = run.queries[0].trace
    dl = draw_list(run.scene, run.structure, trace, 5)
    fig = Figure(figsize=(19.2, 10.8), dpi=100)
    ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
    ax.set_xlim(0, 1920)
    ax.set_ylim(1080, 0)
    canvas = Canvas(ax, layout(dl, 1920, 1080), dl)
    paint_glyphs(canvas, tree_glyphs(dl.tree, BOXES[0], 1.0))
    out = StringIO()
    with rc_context(RC):
        fig.savefig(out, format="svg")
    svg = add_group_attributes(out.getvalue(), canvas.attributes)
    for entry in dl.tree.nodes:
        assert f'<g id="{entry.key}" data-state="{entry.state.value}"' in svg
    assert re.search(r'<g id="edge-4" data-state="\w+" data-side="right"', svg)
    assert re.search(r"<text[^>]*>right of 2</text>", svg) and re.search(r"<text[^>]*>C</text>", svg)
