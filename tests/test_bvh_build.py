"""The BVH builder's SAH: the cost it reports, and the SAH stopping rule."""

from __future__ import annotations

import numpy as np
import pytest

from raycaster import Ray, Scene, Segment, build, meshes
from raycaster.structures.bvh_build import _split_sah_small, split_cost, split_sah


@pytest.fixture(scope="module")
def sphere() -> Scene:
    return Scene.from_trimesh(meshes.displaced_icosphere(3))


def _leaf_sizes(bvh) -> list[int]:
    return [len(n.primitives) for n in bvh.nodes() if not n.children]


def test_sah_cost_by_hand():
    """Two unit squares side by side (2D: perimeters): root 2x1, leaves 1x1 each."""
    from raycaster import Polygon
    scene = Scene([Polygon([(0, 0), (1, 0), (1, 1), (0, 1)]), Polygon([(1, 0), (2, 0), (2, 1), (1, 1)])])
    bvh = build("bvh", scene)
    assert bvh.sah_cost() == pytest.approx((6.0 + 4.0 + 4.0) / 6.0)
    one_leaf = build("bvh", scene, leaf_size=2)
    assert one_leaf.sah_cost() == pytest.approx(2.0)


def test_sah_stop_lowers_the_cost_and_respects_leaf_size(sphere):
    singles = build("bvh", sphere)
    stopped = build("bvh", sphere, stop="sah", leaf_size=8)
    assert max(_leaf_sizes(stopped)) <= 8
    assert max(_leaf_sizes(stopped)) > 1          # it did make bigger leaves
    assert stopped.sah_cost() < singles.sah_cost()
    assert sorted(i for n in stopped.nodes() for i in n.primitives) == list(range(len(sphere)))


def test_every_sah_leaf_is_cheaper_than_its_split(sphere):
    """Re-split each leaf of more than one shape as the builder would: the leaf must not cost more."""
    bvh = build("bvh", sphere, stop="sah", leaf_size=8)
    lo = np.array([sphere.primitive_bounds(i).lo for i in range(len(sphere))])
    hi = np.array([sphere.primitive_bounds(i).hi for i in range(len(sphere))])
    centroids = (lo + hi) / 2
    leaves = [np.array(n.primitives) for n in bvh.nodes() if not n.children and len(n.primitives) > 1]
    assert leaves
    for items in leaves:
        e = hi[items].max(0) - lo[items].min(0)
        area = 2.0 * (e[0] * e[1] + e[1] * e[2] + e[2] * e[0])
        left, right = split_sah(items, centroids, lo, hi, bvh.params["bins"])
        assert len(items) * area <= area + split_cost(left, right, lo, hi) + 1e-12


def test_small_split_is_exact():
    """For a handful of boxes the small-group SAH finds the cheapest of all sorted cuts."""
    rng = np.random.default_rng(3)
    lo = rng.uniform(0, 10, (6, 3))
    hi = lo + rng.uniform(0.1, 2, (6, 3))
    centroids = (lo + hi) / 2
    items = np.arange(6)
    left, right = _split_sah_small(items, centroids, lo, hi)
    best = min(split_cost(order[:k], order[k:], lo, hi)
               for axis in range(3) for order in [items[np.argsort(centroids[:, axis], kind="stable")]]
               for k in range(1, 6))
    assert split_cost(left, right, lo, hi) == pytest.approx(best)


def test_bad_stop_is_one_line():
    with pytest.raises(ValueError, match="stop"):
        build("bvh", Scene.from_trimesh(meshes.icosphere(1)), stop="never")


def test_tree_sah_cost_of_other_structures(sphere):
    """The k-d tree's and octree's analogue over their cells; None where there is no tree of boxes."""
    for kind in ("kdtree", "octree"):
        tree = build(kind, sphere)
        cost = tree.sah_cost()
        leaves = [n for n in tree.nodes() if n.is_leaf]
        root = tree.nodes()[0].bounds.surface_area()
        interior = sum(n.bounds.surface_area() for n in tree.nodes() if not n.is_leaf)
        assert cost == pytest.approx((interior + sum(n.bounds.surface_area() * len(n.primitives) for n in leaves))
                                     / root)
        assert cost > 1.0
    assert build("naive", sphere).sah_cost() is None
    assert build("grid", sphere).sah_cost() is None


def test_references_count_what_the_traversal_tests(sphere):
    """An octree's interior nodes keep their build lists; only the leaves' count as references."""
    octree = build("octree", sphere)
    leaves = sum(len(n.primitives) for n in octree.nodes() if n.is_leaf)
    assert octree.stats()["references_per_primitive"] == pytest.approx(leaves / len(sphere))


# The slide's WARNING: singular boxes, thickened or not ---------------------------

def _singular_box_run():
    from lessons.loader import find_lesson
    from lessons.runner import run_lesson

    return run_lesson(find_lesson("bvh-singular-box"))


def test_an_unthickened_flat_box_is_missed_by_the_textbook_slab_test():
    """Off, the flat box of B is missed (0 x inf = NaN) and B never tested: a wrong answer;
    on, the box has width and B is found."""
    from raycaster.events import EventKind

    run = _singular_box_run()
    off, on = run.queries[0], run.queries[1]
    assert off.structure_of(run).params["thicken"] is False and on.structure_of(run).params["thicken"] is True
    assert off.trace.hit.label == "D"            # behind B: wrong
    assert on.trace.hit.label == "B"             # right
    naive = build("naive", run.scene).intersect(off.trace.ray)
    assert naive.label == "B"
    tested = {run.scene[e.primitive].label for e in off.trace.events if e.kind is EventKind.PRIM_TEST}
    assert "B" not in tested
    slabs = [e for e in off.trace.events if e.kind is EventKind.SLAB]
    assert [e.data["axis"] for e in slabs] == [0, 1] and slabs[1].data["nan"] is True
    assert "0 × ∞ = NaN" in slabs[1].narration and "the comparison fails" in slabs[1].narration
    assert slabs[0].narration.endswith("x: t from 3 to 5")
    on_slabs = [e for e in on.trace.events if e.kind is EventKind.SLAB]
    assert on_slabs[1].data["nan"] is False and "t from −∞ to ∞" in on_slabs[1].narration
    assert off.trace.counters == type(off.trace.counters).of_events(off.trace.events)   # slabs count nothing


def test_thicken_reaches_the_batch_path():
    """``intersect_many`` answers as the reference does, thickened or not (without
    thickening the compiled kernel is not used: its box test is the robust one)."""
    from raycaster.batch import compiled_path
    from raycaster import Triangle

    run = _singular_box_run()
    for query in run.queries:
        structure = query.structure_of(run)
        ray = query.trace.ray
        batch = structure.intersect_many([ray.origin], [ray.direction])
        want = query.trace.hit
        assert int(batch.primitive[0]) == (want.primitive if want else -1)
    flat = Scene([Triangle((0, 0, 0), (1, 0, 0), (0, 1, 0), label="T"),
                  Triangle((0, 0, 1), (1, 0, 1), (0, 1, 1), label="U")])
    assert not compiled_path(build("bvh", flat, thicken=False))
    # A ray along the flat (z) side of T's box: missed without thickening, found with it.
    origin, direction = [-1.0, 0.25, 0.0], [1.0, 0.0, 0.0]
    for thicken in (False, True):
        bvh = build("bvh", flat, thicken=thicken, split="median")
        result = bvh.intersect_many([origin], [direction])
        reference = bvh.intersect(Ray(origin, direction))
        assert int(result.primitive[0]) == (reference.primitive if reference else -1)


def test_the_robust_slab_test_stays_the_default():
    scene = Scene([Segment((3.0, 1.5), (5.0, 1.5), label="B")])
    ray = Ray((0.0, 1.5), (1.0, 0.0))
    assert build("bvh", scene).parameter("thicken").default is True
    assert build("bvh", scene).intersect(ray).label == "B"
    assert build("bvh", scene, thicken=False).intersect(ray) is None


def test_ordering_records_the_sort_with_bv_t():
    """The sort is a key step on its pseudocode line, with the children in sorted order and their entry t."""
    import json

    from lessons.loader import find_lesson
    from lessons.runner import run_lesson
    from raycaster.events import EventKind

    run = run_lesson(find_lesson("bvh-ordering"))
    trace = run.queries[0].trace
    sort = next(e for e in trace.events if e.kind is EventKind.SORT)
    assert sort.key and trace.pseudocode[sort.line - 1].strip() == "sort intersected children by bv_t"
    assert sort.data["bv_t"] == [[1, pytest.approx(2.0)], [2, pytest.approx(4.5)]]
    ts = [t for _, t in sort.data["bv_t"]]
    assert ts == sorted(ts)
    assert json.loads(trace.to_json())["events"][sort.step]["data"]["bv_t"][0][0] == 1
    assert "volume 2 (bv_t = 2), volume 3 (bv_t = 4.5)" in sort.narration
