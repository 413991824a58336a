"""Treelet restructuring (bvh_treelets, the reference; bvh_treelet_kernels, compiled): the same
leaves regrouped, never a higher SAH cost, the compiled pass the reference's node for node, and
the ``optimize`` parameter on only where no lesson's tree changes."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from raycaster import Scene, build, meshes
from raycaster.structures import bvh_treelets
from raycaster.structures.bvh import SMALL_SCENE
from raycaster.structures.bvh_build import SWEEP_ABOVE, BuildNode, build_tree
from raycaster.structures.bvh_store import BVHArrays, store_of_nodes, store_of_tree
from raycaster.structures.bvh_treelets import area, best_topology, optimize_tree
from raycaster.structures.params import ParamError
from tests.strategies import scenes
from tests.test_bvh_arrays import assert_invariants, assert_same_tree

OPTIONS = [(split, leaf, stop) for split in ("sah", "median", "midpoint")
           for leaf, stop in ((1, "size"), (3, "size"), (4, "sah"))]


def sah_cost(store: BVHArrays) -> float:
    """:meth:`BVH.sah_cost` of stored arrays, in 2D or 3D."""
    e = np.maximum(store.hi - store.lo, 0.0)
    if e.shape[1] == 2:
        areas = 2 * (e[:, 0] + e[:, 1])
    else:
        areas = 2 * (e[:, 0] * e[:, 1] + e[:, 1] * e[:, 2] + e[:, 2] * e[:, 0])
    return float(np.dot(areas, np.where(store.child_count > 0, 1, store.prim_count)) / areas[0]) if areas[0] else 0.0


def leaf_sets(store: BVHArrays) -> list[tuple[int, ...]]:
    """Every leaf's primitives, sorted by them (what the tree contains, however it groups it)."""
    return sorted(store.primitives_of(i) for i in range(len(store)) if store.child_count[i] == 0)


def reference(scene: Scene, split: str, leaf: int, stop: str, passes: int = bvh_treelets.PASSES,
              bins: int = 16) -> tuple[BVHArrays, BVHArrays]:
    """The reference build, before and after the treelet passes."""
    tree = build_tree(scene.box_lo, scene.box_hi, split, leaf, bins, stop)
    before = store_of_nodes(tree, scene.box_lo, scene.box_hi, scene.dim)
    return before, store_of_nodes(optimize_tree(tree, scene.box_lo, scene.box_hi, passes), scene.box_lo,
                                  scene.box_hi, scene.dim)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_compiled_pass_is_the_reference(data):
    """On Hypothesis scenes (lattice coordinates, many ties), 2D and 3D, every split and leaf rule."""
    scene = data.draw(scenes(data.draw(st.sampled_from([2, 3])), max_size=16))
    if not len(scene):
        return
    split, leaf, stop = data.draw(st.sampled_from(OPTIONS))
    passes = data.draw(st.sampled_from([1, 2, 3]))
    before, after = reference(scene, split, leaf, stop, passes)
    got = store_of_tree(scene.box_lo, scene.box_hi, split, leaf, 16, stop, SWEEP_ABOVE, passes)
    assert_same_tree(got, after)
    assert_invariants(got, len(scene))
    assert leaf_sets(after) == leaf_sets(before)
    assert sah_cost(after) <= sah_cost(before) * (1 + 1e-12)


@pytest.mark.parametrize("leaf, stop", [(1, "size"), (8, "sah")])
def test_compiled_pass_on_a_mesh(leaf, stop):
    """1,280 triangles: the same tree as the reference's, the same leaves, a lower SAH cost."""
    scene = Scene.from_trimesh(meshes.displaced_icosphere(3))
    before, after = reference(scene, "sah", leaf, stop)
    got = store_of_tree(scene.box_lo, scene.box_hi, "sah", leaf, 16, stop, SWEEP_ABOVE, bvh_treelets.PASSES)
    assert_same_tree(got, after)
    assert_invariants(got, len(scene))
    assert leaf_sets(got) == leaf_sets(before)
    assert sah_cost(got) < sah_cost(before) - 0.05


def brute_force(boxes: list[tuple[list[float], list[float]]], leaves: frozenset[int]) -> float:
    """The least total area of the inner nodes of any binary tree over ``leaves``, by trying them all."""
    if len(leaves) == 1:
        return 0.0
    members = sorted(leaves)
    box = bvh_treelets.union(boxes[members[0]], boxes[members[0]])
    for m in members:
        box = bvh_treelets.union(box, boxes[m])
    best = np.inf
    rest = members[1:]
    for r in range(len(rest)):                           # the part with the first leaf: it and r others
        for others in itertools.combinations(rest, r):
            part = frozenset((members[0], *others))
            best = min(best, brute_force(boxes, part) + brute_force(boxes, leaves - part))
    return area(*box) + best


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.integers(-8, 8), st.integers(-8, 8), st.integers(1, 4), st.integers(1, 4)),
                min_size=2, max_size=6))
def test_best_topology_is_the_cheapest_tree(rects):
    """The dynamic program finds the cheapest of all binary trees over up to six boxes."""
    boxes = [([float(x), float(y)], [float(x + w), float(y + h)]) for x, y, w, h in rects]
    cost, _, _ = best_topology(boxes)
    assert cost[-1] == pytest.approx(brute_force(boxes, frozenset(range(len(boxes)))), rel=1e-12)


def test_a_bad_tree_is_regrouped():
    """Four unit squares in a row, paired far with far: the pass pairs neighbours instead."""
    lo = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0]])
    hi = lo + 1.0
    nodes = [BuildNode(children=[1, 2]), BuildNode(children=[3, 4], parent=0, depth=1),
             BuildNode(children=[5, 6], parent=0, depth=1)]
    nodes += [BuildNode(primitives=[p], parent=1 + k // 2, depth=2) for k, p in enumerate((0, 3, 1, 2))]
    got = optimize_tree(nodes, lo, hi)
    store = store_of_nodes(got, lo, hi, 2)
    assert sah_cost(store) < sah_cost(store_of_nodes(nodes, lo, hi, 2))
    pairs = sorted(tuple(sorted(store.primitives_of(c)[0] for c in store.children_of(node)))
                   for node in (1, 2))
    assert pairs == [(0, 1), (2, 3)]


def test_optimize_is_a_parameter():
    """on / off / auto (on above SMALL_SCENE shapes, up to OPTIMIZE_UP_TO); anything else is refused in one line."""
    small = Scene.from_trimesh(meshes.displaced_icosphere(2))
    big = Scene.from_trimesh(meshes.displaced_icosphere(3))
    assert len(small) <= SMALL_SCENE < len(big)
    plain, auto, on = (build("bvh", small, optimize=o) for o in ("off", "auto", "on"))
    assert_same_tree(auto.arrays, plain.arrays)                    # a lesson's size: no change
    assert on.sah_cost() < plain.sah_cost()
    assert leaf_sets(on.arrays) == leaf_sets(plain.arrays)
    assert_same_tree(on.arrays, reference(small, "sah", 1, "size")[1])
    big_auto, big_off = build("bvh", big), build("bvh", big, optimize="off")
    assert big_auto.sah_cost() < big_off.sah_cost()
    assert_same_tree(big_auto.arrays, build("bvh", big, optimize="on").arrays)
    with pytest.raises(ParamError, match="bvh: optimize must be one of auto, on, off, got 'yes'"):
        build("bvh", small, optimize="yes")


def test_auto_leaves_a_huge_scene_as_built(monkeypatch):
    """Above OPTIMIZE_UP_TO shapes ``auto`` is off (here with the limit lowered to the scene's size minus one)."""
    from raycaster.structures import bvh

    big = Scene.from_trimesh(meshes.displaced_icosphere(3))
    monkeypatch.setattr(bvh, "OPTIMIZE_UP_TO", len(big) - 1)
    assert_same_tree(build("bvh", big).arrays, build("bvh", big, optimize="off").arrays)
    monkeypatch.setattr(bvh, "OPTIMIZE_UP_TO", len(big))
    assert_same_tree(build("bvh", big).arrays, build("bvh", big, optimize="on").arrays)
