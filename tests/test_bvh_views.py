"""A BVH's viewer reads (boxes, depths, roots, preorder, shapes below a node), made from its
arrays (:mod:`raycaster.structures.bvh_views`), equal :class:`Structure`'s node-by-node ones."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from raycaster import Polygon, Scene, build, meshes
from raycaster.structures.base import Structure
from raycaster.structures.preorder import Preorder
from tests.strategies import scenes


def assert_views_as_structures(bvh) -> None:
    views = list(bvh.nodes())
    def plain(n):
        return n.id, n.name, n.depth, n.children, n.primitives, n.parent, n.bounds.lo.tolist(), n.bounds.hi.tolist()

    assert [plain(bvh.node_list[i]) for i in range(len(views))] == [plain(n) for n in views]
    assert len(bvh.node_list) == len(views)
    assert bvh.node_boxes == Structure.node_boxes.func(bvh)
    assert np.array_equal(bvh.node_has_box, Structure.node_has_box.func(bvh))
    assert np.array_equal(bvh.node_depths, np.array([n.depth for n in views], dtype=np.int64))
    assert bvh.node_names == [n.name for n in views]
    assert bvh.node_leaves.tolist() == [n.is_leaf for n in views]
    assert bvh.root_ids == [n.id for n in views if n.parent is None]
    mine, theirs = bvh.preorder, Preorder.of(views)
    for name in ("position", "size", "prim_start", "prims"):
        assert np.array_equal(getattr(mine, name), getattr(theirs, name)), name
    for node in views:
        below = sorted(int(p) for p in theirs.subtree_prims(node.id))
        got = bvh.shapes_below(node.id, most=3)
        assert got == (len(below) if len(below) > 3 else below)
        assert int(bvh.subtree_sizes[node.id]) == len(below)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_the_arrays_read_as_the_node_views(data):
    scene = data.draw(scenes(data.draw(st.sampled_from([2, 3])), max_size=12))
    leaf = data.draw(st.sampled_from([1, 2, 3]))
    assert_views_as_structures(build("bvh", scene, leaf_size=leaf))


def test_a_mesh_and_a_hand_made_hierarchy():
    assert_views_as_structures(build("bvh", Scene.from_trimesh(meshes.displaced_icosphere(3))))   # the compiled build
    squares = [Polygon([(x, 0), (x + 1, 0), (x + 1, 1), (x, 1)], label=label) for x, label in zip(range(4), "ABCD")]
    bvh = build("bvh", Scene(squares), groups=["C", ["B", "A"], ["D"]])   # shapes kept in an inner node
    assert_views_as_structures(bvh)
    assert bvh._shapes_below(0) == "shapes A, B, C, D" and bvh._shapes_below(2) == "shape D"


def test_node_views_are_made_only_when_read():
    bvh = build("bvh", Scene.from_trimesh(meshes.displaced_icosphere(3)))
    bvh.node_boxes, bvh.preorder, bvh.node_depths, bvh.node_names, bvh.node_leaves   # what a first frame reads
    assert sum(made is not None for made in bvh.node_list._made) == 0
    assert bvh.node_list[5] is bvh.node_list[5]
