"""The array builds of the grid and the octree make the very structures the old
per-primitive loops made: cell for cell, node for node, list order and ids
included.  The old loops are kept here, as the oracle."""

from __future__ import annotations

from typing import Any
from unittest import mock

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from raycaster import Circle, Polygon, Scene, Segment, Sphere, Triangle, meshes
from raycaster.geometry import AABB
from raycaster.primitives import primitive_from_dict
from raycaster.structures import cell_overlap
from raycaster.structures.cell_kernels import OTHER, TRIANGLE, triangle_overlaps_box
from raycaster.structures.cell_overlap import OverlapTest, candidate_cells, triangles_overlap_boxes
from raycaster.structures.base import NodeView
from raycaster.structures.grid import Grid, cell_name
from raycaster.structures.octree import Octree, root_cell, subdivide, subdivide_all
from raycaster.structures.params import ParamError

from strategies import floats, lattice, mixed_shapes, points

#: Build with the compiled loops (where numba is installed) or with the numpy fallback.
PATHS = st.sampled_from([True, False])


def compiled(on: bool) -> Any:
    """Use (or not) the compiled loops of ``cell_kernels`` inside the ``with``."""
    return mock.patch.object(cell_overlap, "HAVE_NUMBA", on and cell_overlap.HAVE_NUMBA)


SETTINGS = settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])


# The oracle: the builds as they were, one primitive (or one node) at a time -----------


class ReferenceGrid(Grid):
    """The grid filled by the old loop over primitives and their cells."""

    def _fill_cells(self) -> tuple[np.ndarray, np.ndarray]:
        cells: dict[tuple[int, ...], list[int]] = {index: [] for index in np.ndindex(*self.resolution)}
        n = len(self.scene)
        if n:
            firsts = self._cells_of(self.scene.box_lo - 2 * self.pad)
            lasts = self._cells_of(self.scene.box_hi + 2 * self.pad)
            homes = self._cells_of(self.scene.centroids)
        for i in range(n):
            home = tuple(homes[i].tolist())
            for offset in np.ndindex(*(lasts[i] - firsts[i] + 1)):
                index = tuple(int(f + o) for f, o in zip(firsts[i], offset))
                if index == home or self.scene[i].overlaps_box(self.cell_bounds(index).padded(self.pad)):
                    cells[index].append(i)
        self.lists = cells                           # the lists as the old loop made them, in a dict
        start = np.cumsum([0] + [len(prims) for prims in cells.values()], dtype=np.int64)
        return start, np.array([i for prims in cells.values() for i in prims], dtype=np.int64)


class ReferenceOctree(Octree):
    """The octree built by the old node-by-node loop."""

    def _members(self, boxes: list[AABB], candidates: tuple[int, ...]) -> list[tuple[int, ...]]:
        ids = np.asarray(candidates, dtype=np.intp)
        slack = self._slack[ids]
        lo, hi, centers = (self._lo[ids] - slack)[None], (self._hi[ids] + slack)[None], self._centroids[ids][None]
        box_lo = np.array([box.lo for box in boxes])[:, None]
        box_hi = np.array([box.hi for box in boxes])[:, None]
        near = np.all((lo <= box_hi) & (hi >= box_lo), axis=2)
        sure = np.all((lo >= box_lo) & (hi <= box_hi), axis=2) | \
            np.all((centers >= box_lo) & (centers <= box_hi), axis=2)
        return [tuple(int(i) for i, is_sure in zip(ids[near[k]], sure[k][near[k]])
                      if is_sure or self.scene[int(i)].overlaps_box(box))
                for k, box in enumerate(boxes)]

    def _build(self) -> None:
        n = len(self.scene)
        self._lo, self._hi, self._centroids = self.scene.box_lo, self.scene.box_hi, self.scene.centroids
        self._slack = 4 * np.spacing(np.maximum(np.abs(self._lo), np.abs(self._hi)))
        self._add(root_cell(self.scene, self.pad), tuple(range(n)), None, 0)
        node = 0
        while node < len(self._cells):
            if node == 0 or self._depth[node] != self._depth[node - 1]:
                self._check_next_level(node)
            prims = self._prims[node]
            adaptive = self.params["adaptive"]
            if (len(prims) > self.max_prims or not adaptive) and self._depth[node] < self.max_depth:
                cells = subdivide(self._cells[node])
                lists = self._members([cell.padded(self.pad) for cell in cells], prims)
                if not adaptive or not self.refinement_is_useless(prims, lists):
                    self._children[node] = tuple(self._add(cell, members, node, self._depth[node] + 1)
                                                 for cell, members in zip(cells, lists))
                    self._prims[node] = ()
                    self._steps.append(node)
            node += 1


# Comparing two builds ------------------------------------------------------------------


def same_grid(scene: Scene, **params: Any) -> Grid:
    fast, slow = Grid(scene, **params), ReferenceGrid(scene, **params)
    assert fast.resolution == slow.resolution
    assert list(fast.cells.items()) == list(slow.lists.items())     # keys in order, lists in order
    assert all(type(i) is int for prims in fast.cells.values() for i in prims)
    slow_nodes = [NodeView(slow.node_id(index), cell_name(index), 0, slow.cell_bounds(index), (), tuple(prims))
                  for index, prims in slow.lists.items()]                # nodes() as it was
    nodes = fast.nodes()
    assert [(n.id, n.name, n.depth, n.children, n.primitives, n.parent) for n in nodes] == \
        [(n.id, n.name, n.depth, n.children, n.primitives, n.parent) for n in slow_nodes]
    assert all(np.array_equal(a.bounds.lo, b.bounds.lo) and np.array_equal(a.bounds.hi, b.bounds.hi)
               for a, b in zip(nodes, slow_nodes))
    return fast


def built(kind: type[Octree], scene: Scene, params: dict[str, Any]) -> Octree | str:
    try:
        return kind(scene, **params)
    except ParamError as error:
        return str(error)


def same_octree(scene: Scene, **params: Any) -> Octree | str:
    fast, slow = built(Octree, scene, params), built(ReferenceOctree, scene, params)
    if isinstance(slow, str):                     # the same refusal, or none
        assert fast == slow
        return fast
    assert isinstance(fast, Octree), fast
    assert fast._children == slow._children and fast._prims == slow._prims
    assert fast._parent == slow._parent and fast._depth == slow._depth and fast.build_steps() == slow.build_steps()
    for mine, theirs in ((fast._cells, slow._cells), (fast._boxes, slow._boxes)):
        assert len(mine) == len(theirs)
        for a, b in zip(mine, theirs):
            assert np.array_equal(a.lo, b.lo) and np.array_equal(a.hi, b.hi)
    assert all(type(i) is int for prims in fast._prims for i in prims)
    return fast


def scaled(scene: Scene, factor: float) -> Scene:
    def scale(value: Any) -> Any:
        if isinstance(value, list):
            return [scale(v) for v in value]
        return value * factor if isinstance(value, float) else value
    return Scene(primitive_from_dict({k: (scale(v) if k not in ("kind", "label") else v)
                                      for k, v in p.to_dict().items()}) for p in scene)


def scenes(dim: int, coord: st.SearchStrategy[float] = lattice, max_size: int = 12) -> st.SearchStrategy[Scene]:
    return st.lists(mixed_shapes(dim, coord), max_size=max_size).map(Scene)


GRID_PARAMS = st.sampled_from([*Grid.variants, {"resolution": 7}, {"density": 20.0}])
OCTREE_PARAMS = st.sampled_from([*Octree.variants, {"adaptive": False, "max_depth": 2},
                                 {"max_prims": 1, "max_depth": 6}])
#: 1e300 overflows in the primitives' own arithmetic (infinite, NaN normals): the tests must agree there too.
FACTORS = st.sampled_from([1.0, 1e30, 1e-8, 1e15, 1e-15, 1e300, 1e-300])


# Whole structures -----------------------------------------------------------------------


@SETTINGS
@given(dim=st.sampled_from([2, 3]), coord=st.sampled_from([lattice, floats]), jit=PATHS, data=st.data())
def test_grid_equals_the_reference(dim: int, coord: st.SearchStrategy[float], jit: bool, data: st.DataObject) -> None:
    with compiled(jit):
        same_grid(data.draw(scenes(dim, coord)), **data.draw(GRID_PARAMS))


@SETTINGS
@given(dim=st.sampled_from([2, 3]), coord=st.sampled_from([lattice, floats]), jit=PATHS, data=st.data())
def test_octree_equals_the_reference(dim: int, coord: st.SearchStrategy[float], jit: bool,
                                     data: st.DataObject) -> None:
    with compiled(jit):
        same_octree(data.draw(scenes(dim, coord)), **data.draw(OCTREE_PARAMS))


@pytest.mark.filterwarnings("ignore:overflow:RuntimeWarning", "ignore:invalid value:RuntimeWarning")
@SETTINGS
@given(dim=st.sampled_from([2, 3]), factor=FACTORS, jit=PATHS, data=st.data())
def test_huge_and_tiny_scenes_equal_the_reference(dim: int, factor: float, jit: bool, data: st.DataObject) -> None:
    scene = scaled(data.draw(scenes(dim)), factor)
    with compiled(jit):
        same_grid(scene, **data.draw(GRID_PARAMS))
        same_octree(scene, **data.draw(OCTREE_PARAMS))


def test_crowded_scenes_equal_the_reference() -> None:
    """Many primitives in few cells, identical primitives, flat scenes, and
    degenerate triangles and segments."""
    flat = [Triangle((i / 7, 0, 0), (i / 7 + 0.5, 1, 0), (i / 7, 1, 0)) for i in range(20)]
    degenerate = [Triangle((0, 0, 0), (1, 1, 1), (2, 2, 2)), Triangle((1, 0, 0), (1, 0, 0), (1, 0, 0)),
                  Triangle((0, 0, 0), (1, 0, 0), (0, 1, 0)), Sphere((0.5, 0.5, 0.5), 0.25)]
    same = [Segment((0, 0), (1, 1)) for _ in range(6)] + [Circle((0.5, 0.5), 0.5)]
    mixed2d = [Segment((0, 0), (0, 0)), Segment((0, 0), (2, 0)), Polygon([(0, 0), (1, 0), (0, 1)]),
               Segment((0.5, -1), (0.5, 3)), Circle((1, 1), 0.25)]
    for scene in map(Scene, (flat, degenerate, same, mixed2d)):
        for params in ({}, {"resolution": 5}, {"density": 50.0}):
            same_grid(scene, **params)
        for params in ({}, {"max_prims": 2}, {"adaptive": False, "max_depth": 3}, {"max_depth": 7}):
            same_octree(scene, **params)


@pytest.mark.parametrize("mesh", ["icosphere", "torus", "box", "soup"])
def test_meshes_equal_the_reference(mesh: str) -> None:
    made = {"icosphere": lambda: meshes.displaced_icosphere(3), "torus": lambda: meshes.torus(sections=16),
            "box": meshes.box, "soup": lambda: meshes.soup(400, size=0.1)}[mesh]()
    scene = Scene.from_trimesh(made)
    for jit in (True, False):
        with compiled(jit):
            same_grid(scene)
            same_grid(scene, resolution=(9, 4, 13))
            same_octree(scene)
            same_octree(scene, max_prims=4, max_depth=4)


def test_builds_in_slices_equal_the_reference() -> None:
    """With few pairs allowed at once, the builds make them a slice at a time: the same structures."""
    scene = Scene.from_trimesh(meshes.soup(150, size=0.4))
    with mock.patch.object(cell_overlap, "MAX_PAIRS", 50):
        assert len(cell_overlap.slices(np.array([20, 20, 20, 60, 5, 5]))) == 4
        for jit in (True, False):
            with compiled(jit):
                same_grid(scene, resolution=6)
                same_octree(scene, max_prims=2, max_depth=3)


def test_the_node_limit_is_kept() -> None:
    """A build too big for MAX_NODES is refused the same way, at the same level."""
    scene = Scene.from_trimesh(meshes.soup(80, size=1.0))
    result = same_octree(scene, max_depth=10)
    assert isinstance(result, str) and "max_depth" in result


# Pair by pair ---------------------------------------------------------------------------


def boxes_near(dim: int, coord: st.SearchStrategy[float]) -> st.SearchStrategy[tuple[np.ndarray, np.ndarray]]:
    return st.tuples(points(dim, coord), points(dim, coord)).map(
        lambda pq: (np.minimum(pq[0], pq[1]).astype(float), np.maximum(pq[0], pq[1]).astype(float)))


@pytest.mark.filterwarnings("ignore:overflow:RuntimeWarning", "ignore:invalid value:RuntimeWarning")
@settings(max_examples=300, deadline=None)
@given(dim=st.sampled_from([2, 3]), coord=st.sampled_from([lattice, floats]), factor=FACTORS, jit=PATHS,
       data=st.data())
def test_the_array_test_answers_as_overlaps_box(dim: int, coord: st.SearchStrategy[float], factor: float,
                                                 jit: bool, data: st.DataObject) -> None:
    """Boxes with corners on the shapes' own lattice: touching faces, edges and corners exactly."""
    scene = scaled(data.draw(scenes(dim, coord, max_size=6)), factor)
    boxes = data.draw(st.lists(boxes_near(dim, coord), min_size=1, max_size=8))
    test = OverlapTest(scene)
    prims = np.repeat(np.arange(len(scene)), len(boxes))
    lo = np.array([b[0] for b in boxes] * len(scene)).reshape(-1, dim) * factor
    hi = np.array([b[1] for b in boxes] * len(scene)).reshape(-1, dim) * factor
    with compiled(jit):
        got = test(prims, lo, hi)
    want = [scene[int(i)].overlaps_box(AABB(a, b)) for i, a, b in zip(prims, lo, hi)]
    assert got.tolist() == want


def test_the_array_test_on_a_mesh_and_its_cells() -> None:
    """Every triangle of a mesh against every cell of a fine grid near it: both answers occur, all agree."""
    scene = Scene.from_trimesh(meshes.displaced_icosphere(2))
    grid = Grid(scene, resolution=6)
    prims, index = candidate_cells(np.zeros((len(scene), 3), int), np.full((len(scene), 3), 5))
    keep = np.random.default_rng(0).random(len(prims)) < 0.2
    prims, index = prims[keep], index[keep]
    lo, hi = grid.box.lo + index * grid.cell_size, grid.box.lo + (index + 1) * grid.cell_size
    want = [scene[int(i)].overlaps_box(AABB(a, b)) for i, a, b in zip(prims, lo, hi)]
    for jit in (True, False):
        with compiled(jit):
            got = OverlapTest(scene)(prims, lo, hi)
        assert got.tolist() == want and 0 < sum(want) < len(want)


def test_packed_triangles_are_the_triangles() -> None:
    triangles = Scene.from_trimesh(meshes.displaced_icosphere(2)).primitives[:50]
    packed = OverlapTest(Scene([*triangles[:20], Sphere((0, 0, 0), 1), *triangles[20:]]))
    assert packed.kind.tolist() == [TRIANGLE] * 20 + [OTHER] + [TRIANGLE] * 30
    assert packed.slot.tolist() == [*range(20), 0, *range(20, 50)] and packed.has_normal.all()
    for slot, t in enumerate(triangles):
        assert np.array_equal(packed.corners[slot], t.vertices)
        assert np.array_equal(packed.normals[slot], t.scaled_normal)


def test_a_degenerate_triangle_is_tested_without_its_normal() -> None:
    """A scene drops degenerate triangles, but the tests take them as ``overlaps_box`` does."""
    flat = Triangle((0, 0, 0), (1, 1, 1), (2, 2, 2))
    boxes = [((0.5, 0.5, 0.5), (0.75, 0.75, 0.75)), ((1, 0, 0), (2, 0.5, 0.5)), ((1.5, 1.5, 0), (3, 3, 1.5))]
    for lo, hi in boxes:
        lo, hi = np.array(lo, float), np.array(hi, float)
        want = flat.overlaps_box(AABB(lo, hi))
        args = (flat.vertices[None], flat.scaled_normal[None], np.array([False]), lo[None], hi[None])
        assert triangles_overlap_boxes(*args)[0] == want
        assert triangle_overlaps_box(flat.vertices, flat.scaled_normal, False, lo, hi) == want


def test_slices_hold_at_most_the_limit() -> None:
    runs = cell_overlap.slices(np.array([3, 4, 10, 1, 1, 2, 0, 5]), limit=6)
    assert [(r.start, r.stop) for r in runs] == [(0, 1), (1, 2), (2, 3), (3, 7), (7, 8)]
    assert cell_overlap.slices(np.array([], dtype=int)) == []


def test_candidate_cells_enumerates_each_block_in_row_major_order() -> None:
    firsts, lasts = np.array([[0, 1], [2, 0], [1, 1]]), np.array([[1, 2], [2, 0], [1, 1]])
    prims, index = candidate_cells(firsts, lasts)
    assert prims.tolist() == [0, 0, 0, 0, 1, 2]
    assert index.tolist() == [[0, 1], [0, 2], [1, 1], [1, 2], [2, 0], [1, 1]]


def test_subdivide_all_equals_subdivide() -> None:
    boxes = [AABB((0, -1, 2), (1, 3, 2.5)), AABB((1e30, 0, -1e-30), (3e30, 1e-300, 1e-30))]
    lo, hi = subdivide_all(np.array([b.lo for b in boxes]), np.array([b.hi for b in boxes]))
    for j, box in enumerate(boxes):
        for k, child in enumerate(subdivide(box)):
            assert np.array_equal(lo[j, k], child.lo) and np.array_equal(hi[j, k], child.hi)


def test_the_benchmark_times_what_the_first_frame_reads() -> None:
    """``benchmarks/build_times.py`` times the grid's and the octree's build, then what the viewer's
    first frame reads of it (kept by the structure) and the render's packed arrays."""
    import importlib.util
    import sys
    from pathlib import Path

    path = Path(__file__).resolve().parent.parent / "benchmarks" / "build_times.py"
    spec = importlib.util.spec_from_file_location("build_times", path)
    assert spec is not None and spec.loader is not None
    build_times = sys.modules["build_times"] = importlib.util.module_from_spec(spec)   # its dataclass looks it up
    spec.loader.exec_module(build_times)
    scene = Scene.from_trimesh(meshes.displaced_icosphere(1))
    for kind in ("grid", "octree"):
        structure = Grid(scene) if kind == "grid" else Octree(scene)
        build_times.first_frame(structure)
        assert {"node_list", "summary", "node_has_box", "node_depths", "root_ids", "preorder"} <= set(vars(structure))
        row = build_times._ready(kind, lambda: scene)()
        assert row["nodes"] == len(structure.nodes()) and set(row) == {"nodes", "build_s", "first_frame_s", "pack_s"}
        assert all(row[part] >= 0 for part in ("build_s", "first_frame_s", "pack_s"))
