"""The fast k-d tree and BSP builds make the reference's tree, node for node.

The reference is each structure's shape-by-shape build, kept for this:
``KdTree.fast_build = False`` (the recursive ``_build``) and
``BSP.fast_build = False`` (``_split_items`` one shape at a time).  Here the
fast builds run on scenes of any size (``fast_build_from = 0``; by default the
lessons' small scenes take the reference's path).
"""

from __future__ import annotations

from typing import Any, Iterator

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from raycaster import Plane, Scene, Segment, Sphere, Triangle, meshes
from raycaster.structures import kd_build, kd_planes
from raycaster.structures.bsp import BSP
from raycaster.structures.bsp_build import shape_points, split_shape
from raycaster.structures.bsp_split import Packed
from raycaster.structures.kdtree import KdTree

from strategies import floats, lattice, scenes

SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
KD_VARIANTS = KdTree.variants + ({"split": "sah", "max_depth": 3}, {"max_prims": 3, "max_depth": 5})
BSP_VARIANTS = BSP.variants


@pytest.fixture(autouse=True, scope="module")
def _fast_builds_on_every_scene() -> Iterator[None]:
    saved = KdTree.fast_build_from, BSP.fast_build_from
    KdTree.fast_build_from = BSP.fast_build_from = 0
    yield
    KdTree.fast_build_from, BSP.fast_build_from = saved


def _reference(cls: type, scene: Scene, params: dict[str, Any]) -> Any:
    cls.fast_build = False
    try:
        return cls(scene, **params)
    finally:
        cls.fast_build = True


def _kd_rows(tree: KdTree) -> Iterator[tuple]:
    for node in tree._nodes:
        yield (node.depth, node.parent, node.primitives, node.axis, node.position, node.left, node.right,
               node.region.lo.tolist(), node.region.hi.tolist())


def assert_same_kdtree(scene: Scene, params: dict[str, Any]) -> KdTree:
    fast, reference = KdTree(scene, **params), _reference(KdTree, scene, params)
    assert list(_kd_rows(fast)) == list(_kd_rows(reference))
    assert fast.build_steps() == reference.build_steps()
    return fast


def _bsp_rows(tree: BSP) -> Iterator[tuple]:
    for node in tree._nodes:
        plane = None if node.plane is None else (node.plane.normal.tolist(), node.plane.d)
        yield (plane, node.number, node.left, node.right, node.primitives, node.parent, node.side, node.depth,
               [(p.normal.tolist(), p.d, sign) for p, sign in node.region])


def assert_same_bsp(scene: Scene, params: dict[str, Any]) -> BSP:
    fast, reference = BSP(scene, **params), _reference(BSP, scene, params)
    assert list(_bsp_rows(fast)) == list(_bsp_rows(reference))
    return fast


def _mesh_scene(kind: str) -> Scene:
    if kind == "icosphere":
        return Scene.from_trimesh(meshes.displaced_icosphere(2))
    return Scene.from_trimesh(meshes.soup(300, size=0.05, seed=3))


# The k-d tree --------------------------------------------------------------

def test_the_compiled_build_is_used_for_3d_triangles_and_spheres_only() -> None:
    triangle, sphere = Triangle((0, 0, 0), (1, 0, 0), (0, 1, 0)), Sphere((0, 0, 0), 1.0)
    assert kd_build.supported(Scene([triangle, sphere]))
    assert not kd_build.supported(Scene([]))
    assert not kd_build.supported(Scene([Segment((0, 0), (1, 1))]))
    assert KdTree(Scene([triangle, sphere]), split="sah").nodes()


@SETTINGS
@given(scenes(3, lattice) | scenes(3, floats), st.sampled_from(KD_VARIANTS))
def test_kdtree_fast_build_is_the_reference_tree(scene: Scene, params: dict) -> None:
    assert_same_kdtree(scene, params)


@pytest.mark.parametrize("scale", [1e-9, 1e9, 1e150])
@pytest.mark.parametrize("params", [{}, {"split": "sah"}, {"split": "sah", "max_prims": 2}])
def test_kdtree_same_tree_on_huge_and_tiny_coordinates(scale: float, params: dict) -> None:
    rng = np.random.default_rng(7)
    scene = Scene([Triangle(*(rng.normal(size=(3, 3)) * scale + 3 * scale)) for _ in range(40)]
                  + [Sphere(rng.normal(size=3) * scale, scale / 3) for _ in range(5)])
    assert_same_kdtree(scene, params)


@pytest.mark.parametrize("mesh", ["icosphere", "soup"])
@pytest.mark.parametrize("params", [{}, {"split": "sah"}, {"split": "sah", "max_prims": 4}])
def test_kdtree_same_tree_on_meshes(mesh: str, params: dict) -> None:
    tree = assert_same_kdtree(_mesh_scene(mesh), params)
    assert len(tree.nodes()) > 50


def test_kdtree_limits_hold_in_the_fast_build() -> None:
    scene = _mesh_scene("icosphere")
    for params in ({"max_depth": 4}, {"split": "sah", "max_depth": 4}, {"split": "sah", "max_prims": 50}):
        tree = KdTree(scene, **params)
        assert max(node.depth for node in tree.nodes()) <= params.get("max_depth", 16)
        for node in tree.nodes():
            if node.children:
                assert len(node.children) == 2 and node.plane is not None


def test_sah_subsample_is_numpy_linspace() -> None:
    # The compiled pick of SAH_BINS candidates, k * step truncated, is np.linspace(0, n - 1, ...).astype(int).
    for n in range(kd_planes.SAH_BINS + 1, 5000, 7):
        step = (n - 1) / (kd_planes.SAH_BINS - 1)
        pick = [int(k * step) for k in range(kd_planes.SAH_BINS - 1)] + [n - 1]
        assert pick == np.linspace(0, n - 1, kd_planes.SAH_BINS).astype(int).tolist()


def test_merged_unique_is_np_unique() -> None:
    rng = np.random.default_rng(3)
    for _ in range(50):
        a, b = np.sort(rng.integers(-5, 5, size=rng.integers(0, 20))), np.sort(rng.integers(-5, 5, size=15))
        a, b = a.astype(float), b.astype(float)
        assert kd_planes._merged_unique(a, b).tolist() == np.unique(np.concatenate([a, b])).tolist()


def test_middle_is_the_sorted_median_pair() -> None:
    # The median plane's (v[half - 1] + v[half]) / 2 of the sorted values, by selection
    # (many ties: centroids clipped to a region pile up on its faces).
    rng = np.random.default_rng(5)
    for n in list(range(1, 40)) + [257, 1000]:
        for values in (rng.normal(size=n), rng.integers(0, 4, size=n).astype(float), np.full(n, 2.5),
                       np.sort(rng.normal(size=n)), np.sort(rng.normal(size=n))[::-1].copy()):
            ordered, half = np.sort(values), n // 2
            assert kd_planes._middle(values.copy()) == (ordered[half - 1] + ordered[half]) / 2
            shuffled = values.copy()
            assert kd_planes._select(shuffled, half) == ordered[half]
            assert np.all(shuffled[:half] <= ordered[half]) and sorted(shuffled.tolist()) == ordered.tolist()


def test_count_below_is_searchsorted() -> None:
    rng = np.random.default_rng(6)
    for n in range(0, 30):
        a = np.sort(rng.integers(0, 6, size=n).astype(float))
        for value in np.arange(-1.0, 7.0, 0.5):
            assert kd_planes._count_at_most(a, value) == np.searchsorted(a, value, side="right")
            assert kd_planes._count_below(a, value) == np.searchsorted(a, value, side="left")


# The BSP -------------------------------------------------------------------

@SETTINGS
@given(st.sampled_from([2, 3]).flatmap(lambda dim: scenes(dim, lattice) | scenes(dim, floats)),
       st.sampled_from(BSP_VARIANTS))
def test_bsp_fast_autopartition_is_the_reference_tree(scene: Scene, params: dict) -> None:
    assert_same_bsp(scene, params)


@SETTINGS
@given(scenes(2, lattice, max_size=10).filter(len), st.lists(st.tuples(lattice, lattice, lattice, lattice), min_size=1,
                                                 max_size=4))
def test_bsp_fast_given_planes_is_the_reference_tree(scene: Scene, lines: list[tuple]) -> None:
    planes = []
    for k, (x0, y0, x1, y1) in enumerate(lines):
        if (x0, y0) == (x1, y1):
            continue
        spec: dict[str, Any] = {"through": [[x0, y0], [x1, y1]]}
        if planes:
            spec.update(parent=len(planes), side="left" if k % 2 else "right")
        planes.append(spec)
    if planes:
        assert_same_bsp(scene, {"planes": planes})


@pytest.mark.parametrize("scale", [1e-9, 1e9, 1e150])
def test_bsp_same_tree_on_huge_and_tiny_coordinates(scale: float) -> None:
    rng = np.random.default_rng(11)
    scene = Scene([Triangle(*(rng.normal(size=(3, 3)) * scale + 2 * scale)) for _ in range(60)]
                  + [Sphere(rng.normal(size=3) * scale, scale / 4) for _ in range(4)])
    assert_same_bsp(scene, {})


@pytest.mark.parametrize("mesh", ["icosphere", "soup"])
@pytest.mark.parametrize("params", [{}, {"max_prims": 2}])
def test_bsp_same_tree_on_meshes(mesh: str, params: dict) -> None:
    tree = assert_same_bsp(_mesh_scene(mesh), params)
    assert len(tree.nodes()) > 50


def test_bsp_limits_hold_in_the_fast_build() -> None:
    tree = BSP(_mesh_scene("soup"), max_depth=3)
    assert max(node.depth for node in tree.nodes()) <= 3


@SETTINGS
@given(st.sampled_from([2, 3]).flatmap(lambda dim: scenes(dim, lattice, max_size=16)), st.data())
def test_packed_split_is_split_shape_one_by_one(scene: Scene, data: st.DataObject) -> None:
    if not len(scene):
        return
    # Planes through the shapes (the autopartition's) and random ones.
    shape = scene[data.draw(st.integers(0, len(scene) - 1))]
    normal = data.draw(st.tuples(*[st.integers(-2, 2)] * scene.dim).filter(any))
    point = shape_points(shape)[0]
    plane = Plane.through(point, np.array(normal, dtype=float))
    pad = 1e-9 * scene.scale()
    items = [(i, shape_points(scene[i])) for i in range(len(scene))]
    want_left, want_right = [], []
    for index, points in items:
        left, right = split_shape(scene[index], points, plane, pad)
        if left is not None:
            want_left.append((index, left))
        if right is not None:
            want_right.append((index, right))
    packed = Packed(scene, items)
    got_left, got_right = packed.split(plane, pad)
    for got, want in ((got_left, want_left), (got_right, want_right)):
        assert [i for i, _ in got] == [i for i, _ in want]
        assert all(np.array_equal(a, b) for (_, a), (_, b) in zip(got, want))
    assert packed.counts(plane, pad) == (len(want_left), len(want_right))
    assert packed.counts_many([plane, plane], pad) == [(len(want_left), len(want_right))] * 2
