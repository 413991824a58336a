"""The batch BVH's packing from the node arrays equals the packing read node by node."""

from __future__ import annotations

import numpy as np
import pytest

from raycaster import meshes
from raycaster.batch.bvh import pack, pack_from_nodes
from raycaster.scene import Scene
from raycaster.structures import build

CASES = [(2, {}), (3, {"split": "sah", "stop": "sah", "leaf_size": 8}), (3, {"ordering": False}),
         (3, {"thicken": False}), (4, {"split": "median", "leaf_size": 3}), (4, {"split": "midpoint", "bins": 4})]


def _same(a, b) -> None:
    for x, y in zip(a.arrays(), b.arrays()):
        assert np.array_equal(x, y)
    assert (a.depth, a.max_children) == (b.depth, b.max_children)


@pytest.mark.parametrize("subdivisions, params", CASES)
def test_packing_from_arrays_equals_packing_node_by_node(subdivisions, params):
    bvh = build("bvh", Scene.from_trimesh(meshes.displaced_icosphere(subdivisions)), **params)
    _same(pack(bvh), pack_from_nodes(bvh))


def test_packing_a_hand_grouped_hierarchy():
    tri = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float)
    scene = Scene.from_triangles(np.array([tri + [3 * k, 0, 0] for k in range(5)]))
    bvh = build("bvh", scene, groups=[["T0", ["T1", "T2"]], ["T3", "T4"]])
    packed = pack(bvh)
    _same(packed, pack_from_nodes(bvh))
    assert packed.max_children >= 2


def test_packing_a_single_triangle():
    scene = Scene.from_triangles(np.array([[[0, 0, 0], [1, 0, 0], [0, 1, 0]]], float))
    bvh = build("bvh", scene)
    _same(pack(bvh), pack_from_nodes(bvh))
