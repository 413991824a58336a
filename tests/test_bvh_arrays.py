"""The BVH built in flat arrays (bvh_kernels) is the reference builder's tree, node for node,
and its stored form (bvh_store) reads as the node objects did."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from raycaster import Scene, build, meshes
from raycaster.structures import bvh_build
from raycaster.structures.bvh_build import SWEEP_ABOVE, build_tree
from raycaster.structures.bvh_store import BVHArrays, store_of_nodes, store_of_tree
from tests.strategies import scenes

FIELDS = ("prim_count", "first_child", "child_count", "parent", "depth", "lo", "hi")
OPTIONS = [(split, leaf, stop) for split in ("sah", "median", "midpoint")
           for leaf, stop in ((1, "size"), (3, "size"), (4, "sah"), (8, "sah"))]


def assert_same_tree(got: BVHArrays, expected: BVHArrays) -> None:
    """Same nodes in the same order: children, parent, depth, boxes, and each node's primitives."""
    assert len(got) == len(expected)
    for name in FIELDS:
        np.testing.assert_array_equal(getattr(got, name), getattr(expected, name), err_msg=name)
    for node in range(len(got)):
        assert got.primitives_of(node) == expected.primitives_of(node), f"node {node}"


def reference(scene: Scene, split: str, leaf: int, stop: str, bins: int = 16,
              sweep_above: int = SWEEP_ABOVE) -> BVHArrays:
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(bvh_build, "SWEEP_ABOVE", sweep_above)
        return store_of_nodes(build_tree(scene.box_lo, scene.box_hi, split, leaf, bins, stop),
                              scene.box_lo, scene.box_hi, scene.dim)


def fast(scene: Scene, split: str, leaf: int, stop: str, bins: int = 16, sweep_above: int = SWEEP_ABOVE) -> BVHArrays:
    return store_of_tree(scene.box_lo, scene.box_hi, split, leaf, bins, stop, sweep_above)


def assert_invariants(store: BVHArrays, n: int) -> None:
    """Every primitive in exactly one node; every box encloses its shapes and its children's boxes."""
    assert sorted(store.primitives.tolist()) == list(range(n))
    for node in range(len(store)):
        for child in store.children_of(node):
            assert store.parent_of(child) == node and store.depth[child] == store.depth[node] + 1
            assert (store.lo[node] <= store.lo[child]).all() and (store.hi[child] <= store.hi[node]).all()


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_fast_build_is_the_reference_tree(data):
    """On small scenes with many ties (lattice coordinates), in 2D and 3D, every split and leaf rule."""
    scene = data.draw(scenes(data.draw(st.sampled_from([2, 3])), max_size=12))
    if not len(scene):
        return
    split, leaf, stop = data.draw(st.sampled_from(OPTIONS))
    bins = data.draw(st.sampled_from([2, 4, 16]))
    assert_same_tree(fast(scene, split, leaf, stop, bins), reference(scene, split, leaf, stop, bins))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_full_sweep_is_the_references(data):
    """The full SAH sweep (groups over SWEEP_ABOVE primitives), forced down to groups of 7."""
    scene = data.draw(scenes(data.draw(st.sampled_from([2, 3])), max_size=12))
    if not len(scene):
        return
    leaf, stop = data.draw(st.sampled_from([(1, "size"), (4, "sah")]))
    assert_same_tree(fast(scene, "sah", leaf, stop, sweep_above=6), reference(scene, "sah", leaf, stop, sweep_above=6))


@pytest.mark.parametrize("split, leaf, stop, sweep", [("sah", 1, "size", SWEEP_ABOVE), ("sah", 8, "sah", SWEEP_ABOVE),
                                                      ("sah", 1, "size", 1024), ("median", 1, "size", SWEEP_ABOVE),
                                                      ("midpoint", 4, "size", SWEEP_ABOVE)])
def test_fast_build_on_a_mesh(split, leaf, stop, sweep):
    """5,120 triangles (``sweep`` 1024: the top of the SAH tree is swept in full, the rest binned)."""
    scene = Scene.from_trimesh(meshes.displaced_icosphere(4))
    got = fast(scene, split, leaf, stop, sweep_above=sweep)
    assert_same_tree(got, reference(scene, split, leaf, stop, sweep_above=sweep))
    assert_invariants(got, len(scene))


def sah(store: BVHArrays) -> float:
    """:meth:`BVH.sah_cost` of stored arrays (3D)."""
    e = np.maximum(store.hi - store.lo, 0.0)
    areas = 2 * (e[:, 0] * e[:, 1] + e[:, 1] * e[:, 2] + e[:, 2] * e[:, 0])
    return float(np.dot(areas, np.where(store.child_count > 0, 1, store.prim_count)) / areas[0])


def test_the_sweep_lowers_the_sah_cost():
    """A full sweep above 1,024 primitives makes a cheaper tree than the default, bins (20,480 triangles)."""
    scene = Scene.from_trimesh(meshes.displaced_icosphere(5))
    binned, swept = fast(scene, "sah", 1, "size"), fast(scene, "sah", 1, "size", sweep_above=1024)
    assert sah(swept) < sah(binned)


def test_wide_bins_lower_the_sah_cost():
    """WIDE_BINS bins for groups over WIDE_ABOVE (400) primitives: a cheaper tree than 16 bins
    everywhere (20,480 triangles), and the reference builder's, node for node (5,120 triangles)."""
    scene = Scene.from_trimesh(meshes.displaced_icosphere(5))
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(bvh_build, "WIDE_ABOVE", 2**62)
        narrow = fast(scene, "sah", 1, "size")
    assert bvh_build.WIDE_ABOVE == 400 and bvh_build.WIDE_BINS == 256
    assert sah(fast(scene, "sah", 1, "size")) < sah(narrow)
    smaller = Scene.from_trimesh(meshes.displaced_icosphere(4))
    assert_same_tree(fast(smaller, "sah", 4, "sah"), reference(smaller, "sah", 4, "sah"))


def test_views_read_as_nodes():
    """bvh._nodes, boxes, nodes() and stats() read the arrays as the node objects did."""
    scene = Scene.from_trimesh(meshes.icosphere(1))
    bvh = build("bvh", scene, leaf_size=3)
    nodes = bvh.nodes()
    assert len(nodes) == len(bvh.arrays) and nodes[-1].id == len(nodes) - 1
    assert [n.id for n in bvh.node_list] == list(range(len(nodes)))
    assert [n.id for n in nodes[:3]] == [0, 1, 2] and nodes[0].parent is None
    with pytest.raises(IndexError):
        nodes[len(nodes)]
    for node in nodes:
        assert node.children == bvh._nodes[node.id].children and node.primitives == bvh._nodes[node.id].primitives
        assert (node.bounds.lo == bvh.boxes[node.id].lo).all() and (node.bounds.hi == bvh.boxes[node.id].hi).all()
        np.testing.assert_array_less(node.bounds.lo, bvh.tight_boxes[node.id].lo + 1e-300)
    stats = bvh.stats()
    leaves = [n for n in nodes if n.is_leaf]
    assert stats["nodes"] == len(nodes) and stats["leaves"] == len(leaves)
    assert stats["depth"] == max(n.depth for n in nodes) and stats["references_per_primitive"] == 1.0


def test_groups_keep_shapes_in_inner_nodes():
    """A hierarchy by hand may store shapes in an inner node; the arrays keep them, in the order given."""
    from raycaster import Polygon
    squares = [Polygon([(x, 0), (x + 1, 0), (x + 1, 1), (x, 1)], label=label) for x, label in zip(range(4), "ABCD")]
    bvh = build("bvh", Scene(squares), groups=["C", ["B", "A"], ["D"]])
    assert [n.primitives for n in bvh.nodes()] == [(2,), (1, 0), (3,)]
    assert [n.children for n in bvh.nodes()] == [(1, 2), (), ()]
    assert list(bvh.tight_boxes[0].lo) == [0, 0] and list(bvh.tight_boxes[0].hi) == [4, 1]


def test_small_and_big_scenes_build_alike():
    """A lesson-sized scene is built by the reference builder, a bigger one by the kernels: the same tree."""
    from raycaster.structures.bvh import SMALL_SCENE
    small = Scene.from_trimesh(meshes.displaced_icosphere(2))
    assert len(small) <= SMALL_SCENE
    for params in ({"split": "sah", "leaf_size": 4}, {"split": "midpoint"}, {"stop": "sah", "leaf_size": 8}):
        built = build("bvh", small, **params)
        p = built.params
        assert_same_tree(built.arrays, fast(small, p["split"], p["leaf_size"], p["stop"], p["bins"]))
