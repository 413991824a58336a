"""The node and shape states of every step (viz.drawlist.states) against a walk of the tree.

``viz.drawlist.states`` computes them with numpy over a preorder numbering of the
tree.  The oracle below is the direct reading of the rules, one node at a
time: the inside of a missed, pruned or not-needed box is skipped, then the
nodes walked are visited, the missed ones missed, the pruned ones pruned, the
waiting ones pending (skipped at DONE), the current node's ancestors path,
the current node current and the node under test testing; in a BVH the
shapes under a missed box are skipped and under a pruned box pruned, then the
tested shapes are hit or missed, the closest hit so far closest, the shape
under test testing, and at DONE the shapes never tested skipped.  Every step of every
lesson, of build traces, and of rays through meshes in every structure must
agree, and so must the draw list's volumes (order, state, pending, depth
filter).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lessons.loader import builtin_lessons
from lessons.runner import run_lesson
from raycaster import Ray, build, meshes
from raycaster.build_trace import build_trace
from raycaster.events import EventKind
from raycaster.scene import Scene
from viz.drawlist.items import draw_list
from viz.drawlist.states import (STATE_CODES, State, ancestors, entered, focus, node_views, not_needed, shape_codes,
                                 tree_order, volume_codes)


def _below(nodes: list, node_id: int) -> set[int]:
    found, stack = set(), [node_id]
    while stack:
        node = nodes[stack.pop()]
        found.update(node.primitives)
        stack += node.children
    return found


def _subtree(nodes: list, node_id: int) -> list[int]:
    found, stack = [], list(nodes[node_id].children)
    while stack:
        child = stack.pop()
        found.append(child)
        stack += nodes[child].children
    return found


def oracle_volume_states(structure, event) -> dict[int, State]:
    """The node states read off the rules one node at a time (``focus`` and the sides not taken
    come from the module: they are what the traversal decided; the composition is checked here)."""
    nodes = node_views(structure)
    states = {n.id: State.UNTESTED for n in nodes}
    if event.kind == "setup":
        return states
    done = event.kind is EventKind.DONE
    current, testing = focus(structure, event)
    path = ancestors(structure, current if current is not None else testing)
    walked = entered(structure, event)
    not_taken = not_needed(structure, event, walked, current, testing, path)
    for node_id in list(event.rejected) + list(event.pruned) + not_taken:
        for child in _subtree(nodes, node_id):
            states[child] = State.SKIPPED
    for node_id in not_taken:
        states[node_id] = State.SKIPPED
    for node_id in walked:
        states[node_id] = State.VISITED
    for node_id in list(event.box_hits) + list(event.pending):
        if node_id not in walked:
            states[node_id] = State.SKIPPED if done else State.PENDING
    for node_id in event.rejected:
        states[node_id] = State.MISSED
    for node_id in event.pruned:
        states[node_id] = State.PRUNED
    for node_id in path:
        states[node_id] = State.PATH
    if current is not None:
        states[current] = State.CURRENT
    if testing is not None:
        states[testing] = State.TESTING
    return states


def oracle_shape_states(structure, event) -> dict[int, State]:
    nodes = node_views(structure)
    states = {i: State.UNTESTED for i in range(len(structure.scene))}
    if event.kind == "setup":
        return states
    if structure.kind == "bvh":
        for node_id in event.rejected:
            for i in _below(nodes, node_id):
                states[i] = State.SKIPPED
        for node_id in event.pruned:
            for i in _below(nodes, node_id):
                states[i] = State.PRUNED
    hits = set(event.hit_primitives)
    for i in event.tested:
        states[i] = State.HIT if i in hits else State.MISSED
    if event.best is not None:
        states[event.best[1]] = State.CLOSEST
    if event.kind is EventKind.PRIM_TEST and event.primitive is not None:
        states[event.primitive] = State.TESTING
    if event.kind is EventKind.DONE:
        states = {i: State.SKIPPED if s is State.UNTESTED else s for i, s in states.items()}
    return states


def _as_states(codes: np.ndarray) -> list[State]:
    return [STATE_CODES[int(c)] for c in codes]


def check_trace(scene: Scene, structure, trace, max_depth: int | None = None) -> int:
    """Every step of ``trace``: states and draw-list volumes as the oracle has them; the steps checked."""
    nodes = node_views(structure)
    is_build = trace.ray is None and trace.point is None
    for step, event in enumerate(trace.events):
        volumes = oracle_volume_states(structure, event)
        shapes = oracle_shape_states(structure, event)
        assert _as_states(volume_codes(structure, event)) == [volumes[n.id] for n in nodes], step
        assert _as_states(shape_codes(structure, event)) == [shapes[i] for i in range(len(scene))], step
        built = None
        if is_build:
            built = {e.node for e in trace.events[: step + 1] if e.node is not None}
            volumes = {n.id: State.UNTESTED for n in nodes}
            if event.node is not None:
                volumes[event.node] = State.TESTING
        pending = set() if event.kind is EventKind.DONE else set(event.pending)
        expected = [(n.id, volumes[n.id], n.id in pending) for n in nodes
                    if n.bounds is not None and not n.bounds.is_empty and (built is None or n.id in built)
                    and (max_depth is None or n.depth <= max_depth)]
        dl = draw_list(scene, structure, trace, step, max_depth=max_depth)
        assert [(v.node, v.state, v.pending) for v in dl.volumes] == expected, step
        if scene.dim == 3:
            if is_build:
                shapes = {i: State.UNTESTED for i in shapes}
            if is_build and event.node is not None:
                for i in _below(nodes, event.node):
                    shapes[i] = State.TESTING
            triangles = [i for i, p in enumerate(scene.primitives) if p.kind == "triangle"]
            assert _as_states(dl.triangle_states) == [shapes[i] for i in triangles], step
    return len(trace.events)


LESSONS = builtin_lessons()


@pytest.mark.parametrize("lesson", LESSONS, ids=[lesson.id for lesson in LESSONS])
def test_every_step_of_every_lesson(lesson):
    run = run_lesson(lesson)
    checked = 0
    for query in run.queries:
        structure = query.structure_of(run)   # a query may have its own build (its params)
        checked += check_trace(run.scene, structure, query.trace)
        checked += check_trace(run.scene, structure, query.trace, max_depth=1)
    for kind, traces in run.comparisons.items():
        other = build(kind, run.scene)
        for trace in traces:
            checked += check_trace(run.scene, other, trace)
    assert checked > 0


@pytest.mark.parametrize("kind", ["bvh", "kdtree", "octree", "bsp"])
def test_build_traces(kind):
    scene = Scene.from_trimesh(meshes.torus(1.0, 8))
    structure = build(kind, scene, max_depth=3) if kind == "octree" else build(kind, scene)   # 585 cells, not 4,681
    assert check_trace(scene, structure, build_trace(structure)) > 3


@pytest.mark.parametrize("kind", ["bvh", "kdtree", "octree", "grid", "bsp", "naive"])
@settings(max_examples=8, deadline=None)
@given(seed=st.integers(0, 10_000), leaf=st.sampled_from([1, 2, 4]))
def test_rays_through_a_mesh_in_every_structure(kind, seed, leaf):
    rng = np.random.default_rng(seed)
    scene = Scene.from_trimesh(meshes.soup(60, 0.25, seed=seed))
    if kind == "bvh":
        structure = build(kind, scene, leaf_size=leaf)
    else:
        structure = build(kind, scene, max_depth=4) if kind == "octree" else build(kind, scene)
    origin = rng.uniform(-0.5, 1.5, 3)
    direction = rng.uniform(0.0, 1.0, 3) - origin
    trace = structure.trace(Ray(origin, direction))
    check_trace(scene, structure, trace)
    check_trace(scene, structure, trace, max_depth=int(rng.integers(0, 4)))


def test_a_subtree_is_one_run_of_the_preorder():
    scene = Scene.from_trimesh(meshes.torus(1.0, 12))
    structure = build("bvh", scene)
    nodes = node_views(structure)
    order = tree_order(structure)
    for node in nodes[:: max(1, len(nodes) // 50)]:
        assert set(order.subtree_prims(node.id).tolist()) == _below(nodes, node.id)
        inside = np.flatnonzero((order.position >= order.position[node.id])
                                & (order.position < order.position[node.id] + order.size[node.id]))
        stack, found = [node.id], set()
        while stack:
            n = stack.pop()
            found.add(n)
            stack += nodes[n].children
        assert set(inside.tolist()) == found


def test_a_node_in_the_same_state_is_the_same_item_from_step_to_step():
    scene = Scene.from_trimesh(meshes.torus(1.0, 12))
    structure = build("bvh", scene)
    trace = structure.trace(Ray((3.0, 0.2, 0.1), (-1.0, 0.0, 0.0)))
    first, later = (draw_list(scene, structure, trace, k) for k in (1, 3))   # the root entered, then a child
    same = [a is b for a, b in zip(first.volumes, later.volumes) if a.state == b.state and a.pending == b.pending]
    assert len(same) > 100 and all(same)
    with pytest.raises(Exception):
        first.volumes[0].state = State.HIT   # frozen: a shared item cannot be changed by one frame
