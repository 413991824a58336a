"""The k-d tree against the naive loop, and the k-d tree's own promises."""

from __future__ import annotations

import re

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from raycaster import Circle, EventKind, Polygon, Ray, Scene, Segment, Sphere, Triangle, build
from raycaster.hit import Hit
from raycaster.structures.kdtree import KdTree

VARIANTS = KdTree.variants
SETTINGS = settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])

# Strategies ---------------------------------------------------------------

lattice = st.integers(-8, 8).map(lambda k: k / 4)          # multiples of 1/4 in [-2, 2]
radius = st.integers(1, 6).map(lambda k: k / 4)
floats = st.floats(-2, 2, allow_nan=False, allow_infinity=False)
component = st.one_of(st.just(0.0), st.integers(-4, 4).map(lambda k: k / 4))  # zeros often


def points(dim: int, coordinate: st.SearchStrategy[float]) -> st.SearchStrategy[tuple[float, ...]]:
    return st.tuples(*[coordinate] * dim)


def shapes_2d(c: st.SearchStrategy[float]) -> st.SearchStrategy:
    p = points(2, c)
    rectangle = st.tuples(p, p).map(lambda ab: Polygon([
        (min(ab[0][0], ab[1][0]), min(ab[0][1], ab[1][1])),
        (max(ab[0][0], ab[1][0]), min(ab[0][1], ab[1][1])),
        (max(ab[0][0], ab[1][0]), max(ab[0][1], ab[1][1])),
        (min(ab[0][0], ab[1][0]), max(ab[0][1], ab[1][1]))]))
    return st.one_of(st.builds(Segment, p, p), st.builds(Circle, p, radius),
                     st.builds(lambda a, b, d: Polygon([a, b, d]), p, p, p), rectangle)


def shapes_3d(c: st.SearchStrategy[float]) -> st.SearchStrategy:
    p = points(3, c)
    return st.one_of(st.builds(Triangle, p, p, p), st.builds(Triangle, p, p, p),
                     st.builds(Sphere, p, radius))


def rays(dim: int, c: st.SearchStrategy[float]) -> st.SearchStrategy[Ray]:
    origin = points(dim, st.one_of(c, st.integers(-12, 12).map(lambda k: k / 4)))
    direction = points(dim, component).filter(lambda v: any(x != 0 for x in v))
    return st.builds(Ray, origin, direction)


def scenes(shape: st.SearchStrategy) -> st.SearchStrategy[Scene]:
    return st.lists(shape, min_size=1, max_size=8).map(Scene)


# Checks -------------------------------------------------------------------

def assert_same_hit(scene: Scene, ray: Ray, got: Hit | None, want: Hit | None) -> None:
    """Both None, or the same t and the same primitive (or a true tie)."""
    if want is None:
        assert got is None, f"kdtree found {got.label} at t = {got.t}, naive found nothing"
        return
    assert got is not None, f"kdtree missed {want.label} at t = {want.t}"
    tolerance = 1e-9 * scene.scale()
    assert abs(got.t - want.t) <= tolerance, (got.t, want.t)
    if got.primitive != want.primitive:
        own = scene[got.primitive].intersect(ray)
        assert own is not None and abs(own.t - want.t) <= tolerance, "not a true tie"


def check_trace(tree: KdTree, ray: Ray, hit: Hit | None) -> None:
    """The trace answers like the silent query and keeps its promises."""
    trace = tree.trace(ray)
    events = trace.events
    assert events[-1].kind is EventKind.DONE and events[-1].pending == ()
    assert (trace.hit is None) == (hit is None)
    if hit is not None:
        assert trace.hit.key() == hit.key()
        assert events[-1].data["hit"]["primitive"] == hit.primitive
    bests = [e.best[0] for e in events if e.best is not None]
    assert bests == sorted(bests, reverse=True)
    assert events[0].kind is EventKind.SETUP and events[0].line is None   # step 0: the setup frame
    assert all(1 <= e.line <= len(tree.pseudocode) for e in events[1:])
    assert trace.counters.node_visits == sum(e.kind is EventKind.NODE_ENTER for e in events)
    assert trace.counters.primitive_tests == sum(e.kind is EventKind.PRIM_TEST for e in events)
    assert trace.counters.early_exits == sum(e.kind is EventKind.PRUNE for e in events)
    nodes = tree.nodes()
    slack = 1e-9 * tree.scene.scale()
    for e in events:  # the part of the ray under test lies in the node's region
        if e.kind is EventKind.NODE_ENTER:
            assert all(nodes[e.node].bounds.padded(slack).contains(ray.at(t)) for t in e.t_range)
    leaves = [e.t_range for e in events if e.kind is EventKind.NODE_ENTER and nodes[e.node].is_leaf]
    for (a0, a1), (b0, b1) in zip(leaves, leaves[1:]):  # near to far, never back
        assert a0 <= a1 <= b0 <= b1
    for e in events:
        if e.kind is EventKind.PRUNE:
            assert e.data["reason"].startswith("min_t = ") and " <= t_split = " in e.data["reason"]
        if e.kind is EventKind.SPLIT:
            assert e.data["side"] in ("left", "right") and "t_split" in e.data


def check_structure(tree: KdTree) -> None:
    """Nodes: ids, names, planes, half-regions and conservative shape lists."""
    nodes, scene = tree.nodes(), tree.scene
    assert [n.id for n in nodes] == list(range(len(nodes)))
    assert [n.name for n in nodes] == [str(i + 1) for i in range(len(nodes))]
    assert nodes[0].parent is None and nodes[0].depth == 0
    for node in nodes:
        if node.is_leaf:
            assert node.plane is None and node.depth <= tree.max_depth
            near = node.bounds.padded(2 * tree.pad)
            for index in range(len(scene)):  # the shapes touching the region, and only those
                if scene[index].overlaps_box(node.bounds):
                    assert index in node.primitives, (index, node.id)
                elif index in node.primitives:
                    assert scene[index].overlaps_box(near), (index, node.id)
            continue
        axis = int(np.flatnonzero(node.plane.normal)[0])
        assert np.array_equal(node.plane.normal, np.eye(scene.dim)[axis])
        position = node.plane.d
        assert node.bounds.lo[axis] < position < node.bounds.hi[axis]
        left, right = (nodes[c] for c in node.children)
        assert left.parent == right.parent == node.id and left.depth == right.depth == node.depth + 1
        assert left.id == node.id + 1  # preorder
        hi, lo = node.bounds.hi.copy(), node.bounds.lo.copy()
        hi[axis] = lo[axis] = position
        assert np.array_equal(left.bounds.lo, node.bounds.lo) and np.array_equal(left.bounds.hi, hi)
        assert np.array_equal(right.bounds.lo, lo) and np.array_equal(right.bounds.hi, node.bounds.hi)
    steps = tree.build_steps()
    assert [(s.node, s.axis, s.position) for s in steps] == [
        (n.id, int(np.flatnonzero(n.plane.normal)[0]), n.plane.d) for n in nodes if n.plane]


def check_scene(scene: Scene, ray_list: list[Ray], trace: bool = True) -> None:
    naive = build("naive", scene)
    for params in VARIANTS:
        tree = build("kdtree", scene, **params)
        check_structure(tree)
        for ray in ray_list:
            hit = tree.intersect(ray)
            assert_same_hit(scene, ray, hit, naive.intersect(ray))
            if trace:
                check_trace(tree, ray, hit)


# Differential tests ---------------------------------------------------------

@SETTINGS
@given(scenes(shapes_2d(lattice)), st.lists(rays(2, lattice), min_size=1, max_size=5))
@example(Scene([Segment((-1, -1), (-1, 1)), Segment((1, -1), (1, 1)), Segment((0, -2), (0, 2))]),
         [Ray((0, -3), (0, 1)), Ray((0, 3), (0, -1)), Ray((-2, 0), (1, 0)), Ray((0, 0), (1, 0))])
@example(Scene([Circle((-1, 0), 1), Circle((1, 0), 1)]),  # they touch on the plane x = 0
         [Ray((0, -2), (0, 1)), Ray((0, 0), (1, 1)), Ray((-3, 0), (1, 0)), Ray((2, 0), (-1, 0))])
def test_matches_naive_2d_lattice(scene: Scene, ray_list: list[Ray]) -> None:
    check_scene(scene, ray_list)


@SETTINGS
@given(scenes(shapes_3d(lattice)), st.lists(rays(3, lattice), min_size=1, max_size=5))
@example(Scene([Triangle((0, 0, 0), (1, 0, 0), (0, 1, 0)), Triangle((1, 0, 0), (1, 1, 0), (0, 1, 0)),
                Sphere((-1, -1, 1), 0.5)]),  # a shared edge, rays along and through it
         [Ray((0.5, 0.5, 1), (0, 0, -1)), Ray((1, 0, -1), (-1, 1, 1)), Ray((-1, 2, 0), (1, -1, 0)),
          Ray((0.5, 0.5, 0), (1, 0, 0))])
def test_matches_naive_3d_lattice(scene: Scene, ray_list: list[Ray]) -> None:
    check_scene(scene, ray_list)


@settings(SETTINGS, max_examples=50)
@given(scenes(shapes_2d(floats)), st.lists(rays(2, floats), min_size=1, max_size=5))
def test_matches_naive_2d_floats(scene: Scene, ray_list: list[Ray]) -> None:
    check_scene(scene, ray_list, trace=False)


@settings(SETTINGS, max_examples=50)
@given(scenes(shapes_3d(floats)), st.lists(rays(3, floats), min_size=1, max_size=5))
def test_matches_naive_3d_floats(scene: Scene, ray_list: list[Ray]) -> None:
    check_scene(scene, ray_list, trace=False)


# The k-d tree's own promises ------------------------------------------------

def grid_scene(dim: int, n: int) -> Scene:
    """n**dim small disjoint circles/spheres on a grid: every axis separates."""
    shape = Circle if dim == 2 else Sphere
    centers = np.stack(np.meshgrid(*[np.arange(n, dtype=float)] * dim, indexing="ij"), -1)
    return Scene(shape(c, 0.25) for c in centers.reshape(-1, dim))


@pytest.mark.parametrize("dim", [2, 3])
def test_median_axes_alternate_with_depth(dim: int) -> None:
    tree = build("kdtree", grid_scene(dim, 4))
    steps = tree.build_steps()
    nodes = tree.nodes()
    assert {s.axis for s in steps} == set(range(dim))
    for step in steps:
        assert step.axis == nodes[step.node].depth % dim
    assert [s.node for s in steps] == sorted(s.node for s in steps)
    assert all(len(n.primitives) == 1 for n in nodes if n.is_leaf)  # one shape per region


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("params", VARIANTS)
def test_one_shape_per_leaf_on_separated_shapes(dim: int, params: dict) -> None:
    tree = build("kdtree", grid_scene(dim, 3), **params)
    check_structure(tree)
    for leaf in (n for n in tree.nodes() if n.is_leaf):
        if len(leaf.primitives) > tree.max_prims:
            # only max_depth or (SAH) a leaf cheaper than any split stops early
            assert leaf.depth == tree.max_depth or tree.split == "sah"


def subtree_shapes(nodes: list, node_id: int) -> set[int]:
    """The shapes of a node: those of the leaves below it (a split loses none)."""
    node = nodes[node_id]
    if node.is_leaf:
        return set(node.primitives)
    return set().union(*(subtree_shapes(nodes, c) for c in node.children))


@SETTINGS
@given(scenes(shapes_2d(lattice)) | scenes(shapes_3d(lattice)), st.sampled_from(VARIANTS))
def test_full_leaves_are_stopped_for_a_reason(scene: Scene, params: dict) -> None:
    tree = build("kdtree", scene, **params)
    nodes = tree.nodes()
    assert subtree_shapes(nodes, 0) == set(range(len(scene)))
    for node in nodes:
        if node.is_leaf:
            if len(node.primitives) > tree.max_prims and node.depth < tree.max_depth:
                split = (tree._median_split(node.bounds, node.primitives, node.depth)
                         if tree.split == "median" else tree._sah_split(node.bounds, node.primitives))
                assert split is None
            continue
        count = len(subtree_shapes(nodes, node.id))  # every split makes progress on both sides
        assert count > tree.max_prims
        assert all(len(subtree_shapes(nodes, c)) < count for c in node.children)


def test_straddling_shape_is_listed_in_both_regions() -> None:
    scene = Scene([Segment((-1, -1), (-1, 1)), Segment((1, -1), (1, 1)),
                   Segment((-2, 0.5), (2, 0.5), label="C")])
    tree = build("kdtree", scene)
    c = scene.index_of("C")
    leaves = tree.regions_of(c)
    assert len(leaves) >= 2
    nodes = tree.nodes()
    assert all(nodes[i].is_leaf and c in nodes[i].primitives for i in leaves)
    root = nodes[0]
    assert root.plane is not None and root.plane.normal[0] == 1.0  # first split along x
    # C crosses the root plane: it is in a leaf left of it and in one right of it.
    sides = {bool(nodes[i].bounds.center[0] > root.plane.d) for i in leaves}
    assert sides == {False, True}
    assert tree.regions_of(scene.index_of("A")) != tree.regions_of(scene.index_of("B"))


def test_traversal_is_near_to_far_and_prunes_the_far_side() -> None:
    scene = Scene([Segment((float(x), -1), (float(x), 1)) for x in range(1, 7)])
    tree = build("kdtree", scene)
    for direction, first in (((1, 0), "A"), ((-1, 0), "F")):
        origin = (0.0, 0.0) if direction[0] > 0 else (7.0, 0.0)
        trace = tree.trace(Ray(origin, direction))
        assert trace.hit.label == first
        kinds = [e.kind for e in trace.events]
        assert kinds[0] is EventKind.SETUP and kinds[1] is EventKind.BOX_TEST and kinds[-1] is EventKind.DONE
        assert EventKind.PRUNE in kinds  # the far half is never entered
        assert trace.counters.primitive_tests < len(scene)
        split = next(e for e in trace.events if e.kind is EventKind.SPLIT)
        near = "left" if direction[0] > 0 else "right"
        assert split.data["side"] == near
        assert split.narration == f"Split at x = 3.5: test back ({near}) first, then front " \
            f"({'right' if near == 'left' else 'left'})"
        prunes = [e for e in trace.events if e.kind is EventKind.PRUNE]
        assert prunes[0].data["reason"] == "min_t = 1 <= t_split = 1.5"
        assert prunes[-1].data["reason"] == "min_t = 1 <= t_split = 3.5"
        assert prunes[-1].node == tree.nodes()[0].children[1 if near == "left" else 0]
        assert trace.events[-1].narration == f"Intersection with {first}. Done!"


@pytest.mark.parametrize("dim", [2, 3])
def test_matches_naive_on_many_rays_through_empty_regions(dim: int) -> None:
    """Rays from everywhere through a grid of small shapes with gaps between them,
    so near regions are often empty and the far side must not be skipped."""
    grid = grid_scene(dim, 4 if dim == 2 else 3).primitives
    if dim == 2:  # and long slanted shapes across the planes
        slanted = [Segment((-0.5, 0.2), (3.5, 1.3)), Segment((0.6, 3.5), (2.9, -0.4))]
    else:
        slanted = [Triangle((-0.5, 0, 0), (2.5, 0.3, 2.2), (0.2, 2.4, 0.9))]
    scene = Scene(grid + slanted)
    steps = np.arange(-1.5, 4.6, 0.75) if dim == 2 else np.arange(-1.0, 3.1, 1.0)
    origins = np.stack(np.meshgrid(*[steps] * dim, indexing="ij"), -1).reshape(-1, dim)
    directions = [d for d in np.ndindex(*[3] * dim) if any(c != 1 for c in d)]
    ray_list = [Ray(o, np.array(d, float) - 1 + 0.25 * (np.arange(dim) == k % dim))
                for o in origins for k, d in enumerate(directions)]
    ray_list += [Ray(o, np.array(d, float) - 1) for o in origins[::3] for d in directions]
    rng = np.random.default_rng(dim)
    ray_list += [Ray(o, d) for o, d in zip(rng.uniform(-1, 4, (300, dim)), rng.normal(size=(300, dim)))]
    naive = build("naive", scene)
    want = [naive.intersect(ray) for ray in ray_list]
    for params in VARIANTS:
        tree = build("kdtree", scene, **params)
        for ray, hit in zip(ray_list, want):
            assert_same_hit(scene, ray, tree.intersect(ray), hit)


# Edge cases -------------------------------------------------------------------

def test_empty_scene() -> None:
    tree = build("kdtree", Scene([]))
    assert tree.intersect(Ray((0, 0, 0), (1, 0, 0))) is None
    assert len(tree.nodes()) == 1 and tree.build_steps() == []
    trace = tree.trace(Ray((0, 0, 0), (1, 0, 0)))
    assert trace.events[-1].narration == "Missed the root region. No intersection!"


@pytest.mark.parametrize("params", VARIANTS)
def test_one_primitive_and_identical_primitives(params: dict) -> None:
    one = Scene([Circle((1, 1), 0.5)])
    tree = build("kdtree", one, **params)
    assert len(tree.nodes()) == 1
    assert tree.intersect(Ray((0, 1), (1, 0))).t == 0.5
    same = Scene([Triangle((0, 0, 0), (1, 0, 0), (0, 1, 0)) for _ in range(20)])
    tree = build("kdtree", same, **params)  # no split separates them: a single leaf
    assert len(tree.nodes()) == 1 and tree.nodes()[0].primitives == tuple(range(20))
    hit = tree.intersect(Ray((0.25, 0.25, -1), (0, 0, 1)))
    assert hit.primitive == 0 and hit.t == 1.0


@pytest.mark.parametrize("params", VARIANTS)
def test_rays_on_split_planes_and_through_corners(params: dict) -> None:
    scene = Scene([Polygon([(x, y), (x + 1, y), (x + 1, y + 1), (x, y + 1)])
                   for x in range(-2, 2) for y in range(-2, 2)]
                  + [Segment((-2, 0), (2, 0)), Circle((0, 0), 1)])
    tree = build("kdtree", scene, **params)
    naive = build("naive", scene)
    planes = [n.plane.d for n in tree.nodes() if n.plane is not None] + [-2.0, 0.0, 2.0]
    ray_list = []
    for p in planes:
        for o in (p, -3.0, 3.0, 0.5):
            for d in ((1, 0), (0, 1), (-1, 0), (0, -1), (1, 1), (-1, 1), (1, -1), (-1, -1), (2, 1)):
                ray_list += [Ray((p, o), d), Ray((o, p), d)]
    ray_list += [Ray((-3, -3), (1, 1)), Ray((3, 3), (-1, -1)), Ray((-2, -2), (1, 1)),
                 Ray((2, 2), (1, 1)), Ray((2, 2), (-1, -1), t_min=-1.0),
                 Ray((0, 0), (1, 0), t_min=-3.0),
                 Ray((-3, 0), (1, 0), t_max=0.5), Ray((0.5, -3), (0, 1), t_min=1.0, t_max=2.5)]
    for ray in ray_list:
        assert_same_hit(scene, ray, tree.intersect(ray), naive.intersect(ray))


@pytest.mark.parametrize("params", VARIANTS)
def test_near_child_contains_the_start_of_the_line(params: dict) -> None:
    """With t_min < 0 the ray may start behind a plane its origin is in front of:
    the near child is the one holding r(-inf), as on the slide, not the origin's."""
    scene = Scene([Segment((x, -1), (x, 1)) for x in (-2.0, -1.0, 1.0, 2.0)])
    tree = build("kdtree", scene, **params)
    for ray, label, t in ((Ray((0, 0), (1, 0), t_min=-3.0), "A", -2.0),
                          (Ray((0, 0), (-1, 0), t_min=-3.0), "D", -2.0),
                          (Ray((3, 0), (1, 0), t_min=-6.0), "A", -5.0)):
        hit = tree.intersect(ray)
        assert (hit.label, hit.t) == (label, t)
        check_trace(tree, ray, hit)


@pytest.mark.parametrize("scale", [1e30, 1e-8])
@pytest.mark.parametrize("params", VARIANTS)
def test_huge_and_tiny_coordinates(scale: float, params: dict) -> None:
    rng = np.random.default_rng(7)
    tris = [Triangle(*(scale * (c + rng.uniform(-0.3, 0.3, (3, 3)))))
            for c in rng.integers(-3, 4, (12, 3))]
    scene = Scene(tris + [Sphere((0, 0, 0), scale)])
    tree, naive = build("kdtree", scene, **params), build("naive", scene)
    for _ in range(40):
        o = scale * rng.integers(-6, 7, 3).astype(float)
        d = rng.integers(-2, 3, 3).astype(float)
        if not d.any():
            d[0] = 1.0
        ray = Ray(o, d)
        assert_same_hit(scene, ray, tree.intersect(ray), naive.intersect(ray))


def test_parameters_are_validated() -> None:
    scene = Scene([Circle((0, 0), 1)])
    for params, name in (({"max_prims": 0}, "max_prims"), ({"max_prims": True}, "max_prims"),
                         ({"max_depth": -1}, "max_depth"), ({"max_depth": 33}, "max_depth"),
                         ({"max_depth": 2.0}, "max_depth"), ({"split": "middle"}, "split"),
                         ({"leaf_size": 1}, "leaf_size")):
        with pytest.raises(ValueError, match=name):
            build("kdtree", scene, **params)
    with pytest.raises(ValueError, match="3D ray"):
        build("kdtree", scene).intersect(Ray((0, 0, 0), (1, 0, 0)))
    assert KdTree.defaults == {"max_prims": 1, "max_depth": 16, "split": "median", "splits": None}


def test_max_depth_bounds_the_tree() -> None:
    rng = np.random.default_rng(3)
    scene = Scene(Triangle(*(c + rng.normal(scale=0.02, size=(3, 3))))
                  for c in rng.uniform(0, 1, (400, 3)))
    for params in ({"max_depth": 0}, {"max_depth": 3}, {"max_depth": 6, "split": "sah"}):
        tree = build("kdtree", scene, **params)
        assert max(n.depth for n in tree.nodes()) <= params["max_depth"]
        assert len(tree.nodes()) < 2 ** (params["max_depth"] + 1)


def test_the_kd_lesson_build_alternates_axes() -> None:
    """On the slide's scene every split is along ``depth % dim``: x, then y, then x, then y."""
    from lessons.loader import find_lesson
    from lessons.runner import run_lesson

    run = run_lesson(find_lesson("kd-tree"))
    tree = run.structure
    splits = [n for n in tree.nodes() if not n.is_leaf]
    assert splits and all(int(np.flatnonzero(n.plane.normal)[0]) == n.depth % 2 for n in splits)
    assert {n.depth for n in splits} == {0, 1, 2, 3}
    assert "x, then y, then x, then y" in run.lesson.spec.sections[0].caption
    assert any("axis-aligned" in s.caption and s.evidence for s in run.lesson.spec.sections)


def test_a_split_event_says_the_side_it_visits() -> None:
    """``side`` is the side visited first (the far one when only far is visited), ``near`` the near side."""
    from lessons.loader import find_lesson
    from lessons.runner import run_lesson

    run = run_lesson(find_lesson("kd-tree"))
    splits = [e for q in run.queries for e in q.trace.events if e.kind is EventKind.SPLIT and "visit" in e.data]
    assert {tuple(e.data["visit"]) for e in splits} >= {("left", "right"), ("left",)}
    for e in splits:
        assert e.data["side"] == e.data["visit"][0]
        assert e.data["near"] in ("left", "right")
        if len(e.data["visit"]) == 1 and e.data["visit"][0] != e.data["near"]:
            assert "only front" in e.narration
    words = " ".join(e.narration for q in run.queries for e in q.trace.events)
    assert not re.search(r"(test|only|skip|then) (near|far)", words) and "back (" in words and "front (" in words
