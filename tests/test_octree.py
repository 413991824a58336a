"""The adaptive octree (quadtree in 2D): same closest hit as naive, an adaptive
build that refines only crowded cells, and a front-to-back walk with early exit."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, example, given, settings
from hypothesis import strategies as st

from raycaster import Circle, Polygon, Ray, Scene, Segment, Sphere, Triangle, build
from raycaster.events import Counters, EventKind
from raycaster.hit import Hit
from raycaster.primitives import primitive_from_dict
from raycaster.structures.octree import Octree, subdivide

from strategies import mixed_shapes, points

VARIANTS = Octree.variants
SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])

# Scenes and rays -----------------------------------------------------------

lattice = st.integers(-8, 8).map(lambda k: k / 4)
# Random floats, but none so tiny that a whole scene could be smaller than the
# slack near-parallel primitive tests allow a ray from afar (see the report).
floats = st.floats(-2, 2, allow_nan=False, allow_infinity=False).filter(lambda x: x == 0 or abs(x) > 1e-6)


def shapes(dim: int, coord: st.SearchStrategy[float]) -> st.SearchStrategy:
    return mixed_shapes(dim, coord, sizes=(0.25, 0.5, 1.0))


def scenes(dim: int, coord: st.SearchStrategy[float] = lattice) -> st.SearchStrategy[Scene]:
    return st.lists(shapes(dim, coord), max_size=10 if dim == 2 else 6).map(Scene)


@st.composite
def rays(draw: st.DrawFn, dim: int, coord: st.SearchStrategy[float] = lattice) -> Ray:
    origin = draw(points(dim, coord))
    kind = draw(st.integers(0, 2))
    if kind == 0:  # axis-parallel: the other components are exactly zero
        direction = [0.0] * dim
        direction[draw(st.integers(0, dim - 1))] = draw(st.sampled_from([-1.0, 1.0]))
    elif kind == 1:  # toward a lattice point: through edges, corners, vertices
        direction = [t - o for t, o in zip(draw(points(dim, lattice)), origin)]
    else:
        direction = list(draw(points(dim, st.integers(-3, 3).map(float))))
    assume(any(d != 0.0 for d in direction))
    try:
        return Ray(origin, direction, t_min=draw(st.sampled_from([0.0, 0.0, 0.5])))
    except ValueError:  # a direction too small to square: Ray refuses it, as it should
        assume(False)
        raise


# Checks --------------------------------------------------------------------


def assert_same_hit(scene: Scene, ray: Ray, got: Hit | None, want: Hit | None) -> None:
    """Same t as naive within 1e-9 * scale, and the same primitive unless a true tie."""
    tol = 1e-9 * scene.scale()
    if want is None:
        assert got is None, f"expected a miss, got {got.label} at t = {got.t}"
        return
    assert got is not None, f"expected {want.label} at t = {want.t}, got a miss"
    assert math.isclose(got.t, want.t, rel_tol=1e-9, abs_tol=tol), (got.t, want.t)
    if got.primitive != want.primitive:
        own = scene[want.primitive].intersect(ray)
        mine = scene[got.primitive].intersect(ray)
        assert own is not None and mine is not None and math.isclose(mine.t, own.t, abs_tol=tol), (
            f"{got.label} instead of {want.label}: not a tie")


def check_trace(tree: Octree, ray: Ray, hit: Hit | None) -> None:
    """Every trace: ends with done, bests never grow, counters match, lines exist,
    PRUNE only when the best hit is nearer than the cell, leaves front to back."""
    trace = tree.trace(ray)
    events = trace.events
    assert events[-1].kind is EventKind.DONE
    assert (trace.hit is None) == (hit is None)
    if hit is not None:
        assert trace.hit.primitive == hit.primitive and trace.hit.t == hit.t
        assert events[-1].data["hit"]["primitive"] == hit.primitive
    assert trace.counters == Counters.of_events(events)
    assert trace.counters.early_exits == sum(e.kind is EventKind.PRUNE for e in events)
    bests = [e.best[0] for e in events if e.best is not None]
    assert bests == sorted(bests, reverse=True)
    assert events[0].kind is EventKind.SETUP and events[0].line is None   # step 0: the setup frame
    assert all(e.line is not None and 1 <= e.line <= len(tree.pseudocode) for e in events[1:])
    for e in events:
        if e.kind is EventKind.PRUNE:
            assert e.best is not None and e.best[0] < e.data["t_enter"]
            assert e.data["reason"].startswith("min_t = ") and " < t_enter = " in e.data["reason"]
    # Leaves front to back: those the ray crosses (not those it only touches at
    # a corner, nor cells it runs along a face of, which are in two places at once).
    if np.all(ray.direction != 0.0):
        tol = 16 * tree.pad / float(np.min(np.abs(ray.direction)))
        entries = [e.t_range[0] for e in events if e.kind is EventKind.NODE_ENTER
                   and e.data["leaf"] and e.t_range[1] - e.t_range[0] > tol]
        assert all(b >= a - tol for a, b in zip(entries, entries[1:])), entries


def check_structure(tree: Octree) -> None:
    """Breadth-first ids, 2**dim equal children tiling their parent, leaves
    listing exactly the shapes overlapping them, and every full leaf stopped
    for a reason."""
    scene, nodes = tree.scene, tree.nodes()
    dim = scene.dim
    if not len(scene):
        assert nodes == [] and tree.build_steps() == []
        return
    assert nodes[0].parent is None and nodes[0].depth == 0
    assert [n.name for n in nodes] == [str(i + 1) for i in range(len(nodes))]
    assert [n.depth for n in nodes] == sorted(n.depth for n in nodes)       # breadth first
    assert tree.build_steps() == [n.id for n in nodes if n.children]
    for node in nodes:
        if node.children:
            assert len(node.children) == 2 ** dim and not node.primitives
            kids = [nodes[c] for c in node.children]
            assert all(k.parent == node.id and k.depth == node.depth + 1 for k in kids)
            mid = (node.bounds.lo + node.bounds.hi) / 2
            volume = 0.0
            for k in kids:                  # each child is one orthant of the parent
                assert np.all((k.bounds.lo == node.bounds.lo) | (k.bounds.lo == mid))
                assert np.all((k.bounds.hi == mid) | (k.bounds.hi == node.bounds.hi))
                assert np.allclose(k.bounds.extent, node.bounds.extent / 2, rtol=1e-12)
                volume += float(np.prod(k.bounds.extent))
            assert len({tuple(k.bounds.lo) for k in kids}) == 2 ** dim      # no two alike
            assert math.isclose(volume, float(np.prod(node.bounds.extent)), rel_tol=1e-12)
        else:
            listed, up = set(range(len(scene))), node.id
            while up is not None:   # a leaf lists the shapes overlapping it and all its ancestors
                box = nodes[up].bounds.padded(tree.pad)
                listed = {i for i in listed if scene[i].overlaps_box(box)}
                up = nodes[up].parent
            assert set(node.primitives) == listed
            if len(node.primitives) > tree.max_prims and node.depth < tree.max_depth:
                lists = [tuple(i for i in node.primitives if scene[i].overlaps_box(c.padded(tree.pad)))
                         for c in subdivide(node.bounds)]
                assert tree.refinement_is_useless(node.primitives, lists), node


def check_scene(scene: Scene, ray_list: list[Ray], params: dict) -> None:
    naive = build("naive", scene)
    tree = build("octree", scene, **params)
    check_structure(tree)
    for ray in ray_list:
        hit = tree.intersect(ray)
        assert_same_hit(scene, ray, hit, naive.intersect(ray))
        check_trace(tree, ray, hit)


# Differential: the same closest hit as naive --------------------------------


@SETTINGS
@given(scenes(2), st.lists(rays(2), min_size=1, max_size=5), st.sampled_from(VARIANTS))
@example(Scene([Segment((0, 0), (1, 1)), Segment((0, 1), (1, 0))]),
         [Ray((0.5, -1), (0, 1)), Ray((-1, 0.5), (1, 0))], {})
def test_matches_naive_2d_lattice(scene: Scene, ray_list: list[Ray], params: dict) -> None:
    check_scene(scene, ray_list, params)


@settings(SETTINGS, max_examples=30)
@given(scenes(3), st.lists(rays(3), min_size=1, max_size=5), st.sampled_from(VARIANTS))
def test_matches_naive_3d_lattice(scene: Scene, ray_list: list[Ray], params: dict) -> None:
    check_scene(scene, ray_list, params)


@settings(SETTINGS, max_examples=40)
@given(scenes(2, floats), st.lists(rays(2, floats), min_size=1, max_size=4), st.sampled_from(VARIANTS))
def test_matches_naive_2d_floats(scene: Scene, ray_list: list[Ray], params: dict) -> None:
    check_scene(scene, ray_list, params)


@settings(SETTINGS, max_examples=25)
@given(scenes(3, floats), st.lists(rays(3, floats), min_size=1, max_size=4), st.sampled_from(VARIANTS))
def test_matches_naive_3d_floats(scene: Scene, ray_list: list[Ray], params: dict) -> None:
    check_scene(scene, ray_list, params)


# The adaptive build ---------------------------------------------------------


def separated_circles(dim: int) -> Scene:
    """Small shapes at distinct lattice spots, crowded in one corner."""
    spots = [(-2, -2), (-1.5, -2), (-2, -1.5), (-1.5, -1.5), (2, 2), (1, -2)]
    if dim == 2:
        return Scene([Circle(p, 0.1) for p in spots])
    return Scene([Sphere((*p, 0.25 * i), 0.1) for i, p in enumerate(spots)])


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("params", VARIANTS)
def test_only_crowded_cells_are_refined(dim: int, params: dict) -> None:
    tree = build("octree", separated_circles(dim), **params)
    check_structure(tree)
    leaves = [n for n in tree.nodes() if n.is_leaf]
    if tree.max_depth >= 4:     # deep enough to separate every shape: one per leaf at most
        assert all(len(n.primitives) <= tree.max_prims for n in leaves)
    # The build refines cell by cell, and only cells that held more than max_prims shapes.
    for step in tree.build_steps():
        node = tree.nodes()[step]
        below = {i for c in node.children for i in subtree_shapes(tree, c)}
        assert len(below) > tree.max_prims and node.depth < tree.max_depth


def subtree_shapes(tree: Octree, node_id: int) -> set[int]:
    nodes, stack, found = tree.nodes(), [node_id], set()
    while stack:
        node = nodes[stack.pop()]
        found.update(node.primitives)
        stack.extend(node.children)
    return found


def test_default_depth_by_dimension_and_validation() -> None:
    assert build("octree", separated_circles(2)).params["max_depth"] == 8
    assert build("octree", separated_circles(3)).params["max_depth"] == 5
    scene = separated_circles(2)
    for name, bad in [("max_prims", 0), ("max_prims", 1.5), ("max_prims", True),
                      ("max_depth", -1), ("max_depth", 17), ("max_depth", "3")]:
        with pytest.raises(ValueError, match=name):
            build("octree", scene, **{name: bad})
    with pytest.raises(ValueError, match="unknown parameter"):
        build("octree", scene, leaf_size=2)
    with pytest.raises(ValueError):
        build("octree", scene).intersect(Ray((0, 0, 0), (1, 0, 0)))


def test_root_is_a_cube_around_a_flat_scene() -> None:
    scene = Scene([Triangle((0, 0, 0), (2, 0, 0), (0, 1, 0)), Triangle((1, 1, 0), (2, 1, 0), (2, 0.5, 0))])
    root = build("octree", scene).nodes()[0].bounds
    assert np.allclose(root.extent, root.extent[0]) and root.extent[0] > 2
    assert np.all(root.lo < scene.bounds.lo) and np.all(root.hi > scene.bounds.hi)


# The walk: front to back, with early exit ----------------------------------


@pytest.mark.parametrize("params", VARIANTS)
def test_early_exit_when_the_first_cell_holds_the_hit(params: dict) -> None:
    scene = Scene([Circle((-2 + i, 0.5 * (i % 2)), 0.2) for i in range(5)]
                  + [Circle((x, 2.0), 0.2) for x in (-2, 0, 2)])
    tree = build("octree", scene, **params)
    ray = Ray((-3, 0.0), (1, 0.0))
    trace = tree.trace(ray)
    check_trace(tree, ray, trace.hit)
    assert trace.hit is not None and trace.hit.primitive == 0
    prunes = [e for e in trace.events if e.kind is EventKind.PRUNE]
    assert prunes and len(prunes) == trace.counters.early_exits
    assert prunes[0].data["reason"].startswith("min_t = 0.8 < t_enter = ")
    # The cells pruned are never entered, and the far shapes are never tested.
    entered = {e.node for e in trace.events if e.kind is EventKind.NODE_ENTER}
    assert not entered & {e.node for e in prunes}
    assert trace.counters.primitive_tests < len(scene)


def test_narration_of_a_walk() -> None:
    scene = Scene([Circle((-1, -1), 0.25), Circle((1, 1), 0.25), Segment((-1, 1), (1, 1.5))])
    tree = build("octree", scene)
    trace = tree.trace(Ray((-2, -1), (1, 0)))
    setup, *text = trace.narration
    assert setup == "The scene and its quadtree, before any test"
    assert text[0].startswith("Test the box of cell 1: hit for t in [")
    assert text[1] == "Enter cell 1: test its 4 children's boxes"
    assert any(t.startswith("Enter leaf ") and t.endswith(": test shape A") for t in text)
    assert any(t.startswith("Bail out: min_t = 0.75 < t_enter = ") for t in text)
    assert text[-1] == "Intersection with A. Done!"
    miss = tree.trace(Ray((-2, 5), (1, 0)))
    assert miss.narration[1:] == ["Test the box of cell 1: missed", "No intersection!"]


def test_pending_children_are_settled() -> None:
    scene = Scene([Circle((x, 0.0), 0.2) for x in (-2, -1, 1, 2)])
    trace = build("octree", scene).trace(Ray((-3, 0.01), (1, 0)))
    assert trace.events[-1].pending == ()
    assert any(e.pending for e in trace.events)


# Edge cases of design.md ----------------------------------------------------


def test_empty_scene() -> None:
    tree = build("octree", Scene([]))
    assert tree.nodes() == [] and tree.build_steps() == []
    assert tree.intersect(Ray((0, 0, 0), (1, 0, 0))) is None
    trace = tree.trace(Ray((0, 0), (0, 1)))
    assert [e.kind for e in trace.events] == [EventKind.SETUP, EventKind.DONE]


@pytest.mark.parametrize("params", VARIANTS)
def test_one_and_identical_primitives(params: dict) -> None:
    one = build("octree", Scene([Circle((0.5, 0.5), 1.0)]), **params)
    assert len(one.nodes()) == 1 and one.nodes()[0].primitives == (0,)
    for dim, shape in [(2, lambda: Segment((-1, -1), (1, 1))), (2, lambda: Segment((0, 0), (2, 0.75))),
                       (3, lambda: Triangle((0, 0, 0), (1, 0, 0), (0, 1, 0))),
                       (3, lambda: Triangle((0, 0, 0), (2, 0, 0.25), (0, 2, 0.75)))]:
        scene = Scene([shape() for _ in range(5)])
        tree = build("octree", scene, **params)
        check_structure(tree)
        assert len(tree.nodes()) == 1 and tree.nodes()[0].primitives == tuple(range(5))
        origin = (0.25, -1.0) if dim == 2 else (0.25, 0.25, -1.0)
        direction = (0.0, 1.0) if dim == 2 else (0.0, 0.0, 1.0)
        hit = tree.intersect(Ray(origin, direction))
        assert hit is not None and hit.primitive == 0
        # Identical shapes next to a different one: refined, but never below their cell.
        crowd = build("octree", Scene(list(scene) + [Circle((3, 3), 0.5) if dim == 2
                                                     else Sphere((3, 3, 3), 0.5)]), **params)
        check_structure(crowd)
        assert len(crowd.nodes()) <= 1 + 2 ** dim


@pytest.mark.parametrize("params", VARIANTS)
@pytest.mark.parametrize("dim", [2, 3])
def test_rays_on_cell_boundaries_and_through_corners(params: dict, dim: int) -> None:
    if dim == 2:
        scene = Scene([Segment((-2, 0), (2, 0)), Circle((1, 1), 0.5), Circle((-1, -1), 1.0),
                       Polygon([(0, 0), (1, 0), (0, 1)]), Segment((0, -2), (0, 2))])
    else:
        scene = Scene([Triangle((-2, -2, 0), (2, -2, 0), (0, 2, 0)), Sphere((1, 1, 1), 0.5),
                       Triangle((0, -2, -2), (0, 2, -2), (0, 0, 2)), Sphere((-1, -1, -1), 0.75)])
    tree = build("octree", scene, **params)
    naive = build("naive", scene)
    nodes = tree.nodes()
    starts, directions = [], []
    for node in nodes:
        box = node.bounds
        corners = [np.where([(k >> a) & 1 for a in range(dim)], box.hi, box.lo) for k in range(2 ** dim)]
        starts += [box.center, corners[0], corners[-1], (box.lo + box.center) / 2]
        directions += [c - box.center for c in corners]     # leave through a corner
    axes = [np.eye(dim)[a] * s for a in range(dim) for s in (1.0, -1.0)]
    rng = np.random.default_rng(3)
    for k, origin in enumerate(starts[:60]):
        for direction in axes + directions[k:k + 3] + [rng.normal(size=dim)]:
            ray = Ray(origin, direction)
            hit = tree.intersect(ray)
            assert_same_hit(scene, ray, hit, naive.intersect(ray))
            if k % 7 == 0:
                check_trace(tree, ray, hit)


def scaled(scene: Scene, factor: float) -> Scene:
    """The scene with every coordinate (and radius) multiplied by ``factor``."""
    def scale(value: object) -> object:
        if isinstance(value, list):
            return [scale(v) for v in value]
        return value * factor if isinstance(value, float) else value
    return Scene(primitive_from_dict({k: (scale(v) if k != "kind" and k != "label" else v)
                                      for k, v in p.to_dict().items()}) for p in scene)


@pytest.mark.parametrize("factor", [1e30, 1e-8])
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_huge_and_tiny_scenes(factor: float, data: st.DataObject) -> None:
    dim = data.draw(st.sampled_from([2, 3]))
    scene = scaled(data.draw(scenes(dim)), factor)
    ray_list = [Ray(r.origin * factor, r.direction, t_min=r.t_min * factor)
                for r in data.draw(st.lists(rays(dim), min_size=1, max_size=4))]
    check_scene(scene, ray_list, data.draw(st.sampled_from(VARIANTS)))


#: Issue 15: `make test` failed once on a 2D scene of two circles and a segment
#: scaled by 1e30 -- a leaf listed {1} where the shapes overlapping it were {1, 2}.
#: The cause: a circle's bounding box (centre +- radius, rounded) ended an ulp
#: short of a padded cell that the exact overlap test says the circle touches,
#: and the build's "surely out" shortcut trusted the box.  The same kind of scene:
BOUNDARY_CIRCLE = Scene([Segment((-1e30, -1e30), (1e30, 1e30)), Circle((-0.5e30, 0.5e30), 0.25e30),
                         Circle((-1.0000000200000001e+29, -0.5e30), 1.0000000000000001e+29)])


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scene=scenes(2), ray_list=st.lists(rays(2), min_size=1, max_size=4), params=st.sampled_from(VARIANTS),
       factor=st.sampled_from([1e30, 1e-8, 1e15, 1e-15]))
@example(scene=BOUNDARY_CIRCLE, ray_list=[Ray((-3e30, -0.5e30), (1, 0))], params={}, factor=1.0)
def test_huge_and_tiny_2d_scenes_list_exactly_the_overlapping_shapes(scene: Scene, ray_list: list[Ray],
                                                                     params: dict, factor: float) -> None:
    scene = scaled(scene, factor)
    check_scene(scene, [Ray(r.origin * factor, r.direction, t_min=r.t_min * factor) for r in ray_list], params)


def test_a_power_of_two_grid_seen_as_a_tree() -> None:
    """``adaptive = False`` refines every cell down to ``max_depth``: the quadtree
    lesson's first query, a 4 x 4 grid as a tree of 1 + 4 + 16 nodes."""
    from lessons.loader import find_lesson
    from lessons.runner import run_lesson

    run = run_lesson(find_lesson("quadtree"))
    grid, adaptive = run.queries[0], run.queries[1]
    full = grid.structure_of(run)
    nodes = full.nodes()
    assert full.params["adaptive"] is False and len(nodes) == 21
    assert sorted(n.depth for n in nodes if n.is_leaf) == [2] * 16
    assert all(len(n.children) == 4 for n in nodes if not n.is_leaf)
    assert adaptive.structure_of(run) is run.structure and run.structure.params["adaptive"] is True
    assert len(run.structure.nodes()) < 21 or max(n.depth for n in run.structure.nodes()) > 2
    assert grid.trace.key_narration[0] == "Refine cell 1 (A, B, C, D, E, F) into 4 equal cells"


@pytest.mark.parametrize("dim", [2, 3])
@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_the_viewers_reads_equal_the_node_by_node_ones(dim: int, data: st.DataObject) -> None:
    """``stats()`` and ``node_boxes``, computed from the node lists, equal :class:`Structure`'s own
    node-by-node code; ``nodes()`` gives a new list of the same views each time."""
    from raycaster.structures.base import Structure

    tree = build("octree", data.draw(scenes(dim)), **data.draw(st.sampled_from(Octree.variants)))
    assert tree.stats() == Structure.stats(tree) and tree.summary == tree.stats()
    assert tree.node_boxes == Structure.node_boxes.func(tree) and list(tree.node_boxes) == list(range(len(tree._cells)))
    assert all(type(v) is float for lo, hi, _ in tree.node_boxes.values() for v in lo + hi)
    first, again = tree.nodes(), tree.nodes()
    assert first == again and first is not again and len(first) == len(tree._cells)
    assert [(n.id, n.depth, n.children, n.primitives, n.parent) for n in first] == \
        [(i, tree._depth[i], tree._children[i], tree._prims[i], tree._parent[i]) for i in range(len(first))]
    assert all(n.bounds is tree._cells[n.id] for n in first)
