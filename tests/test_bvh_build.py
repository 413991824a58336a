"""The BVH builder's SAH: the cost it reports, and the SAH stopping rule."""

from __future__ import annotations

import numpy as np
import pytest

from raycaster import Scene, build, meshes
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
