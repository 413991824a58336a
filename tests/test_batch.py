"""Every batch traversal answers and counts exactly like the reference, ray for ray.

Over every structure and its build variants (:mod:`batch_cases` keeps each
structure's own meshes and rays): meshes, triangle soups, flat scenes, rays
along the axes, on split planes and cell boundaries, through vertices and
edges, with finite ``t_max``; 2D scenes and spheres fall back to the
reference; the very same ``t``, primitive and counters as
``structure.intersect(ray, CountingRecorder())``; the same errors for bad rays.
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from raycaster import Scene, Segment, Sphere, Triangle, build, meshes
from raycaster.batch import HAVE_NUMBA, intersect_many, packed_bytes
from raycaster.batch.jit import _fused, _sequential, dot_mode
from raycaster.camera import Camera, primary_rays
from raycaster.structures import structure_class

from batch_cases import (FIELDS, MESH_CASES, SOUP_CASES, as_rays, assert_equals_reference, corner_rays,
                         fallback_arrays, ids, ray_batches, trace, triangle_soups)
from strategies import floats, lattice, rays, scenes

KINDS = ("bvh", "grid", "octree", "kdtree", "bsp")
TRAVERSAL = {"naive": "naive loop", "bvh": "BVH traversal", "grid": "grid traversal",
             "octree": "octree traversal", "kdtree": "k-d tree traversal", "bsp": "BSP traversal"}
#: Each structure's variants, and a few more its batch tests add.
EXTRA = {"grid": ({"resolution": (16, 1, 7)}, {"resolution": (4, 3, 2)}), "octree": ({"max_depth": 0},)}
VARIANTS = [(kind, params) for kind in KINDS for params in structure_class(kind).variants + EXTRA.get(kind, ())]
VARIANT_IDS = [f"{kind}-{name}" for (kind, _), name in zip(VARIANTS, ids([p for _, p in VARIANTS]))]
#: Structures whose batch tests on meshes ran only with numba (the reference alone is slow there).
NEEDS_NUMBA = {"kdtree", "bsp"}
needs_numba = pytest.mark.skipif(not HAVE_NUMBA, reason="numba (extra 'fast') is not installed")
SLOW = dict(deadline=None, suppress_health_check=[HealthCheck.too_slow])


def skip_without_numba(kind: str) -> None:
    if kind in NEEDS_NUMBA and not HAVE_NUMBA:
        pytest.skip("numba (extra 'fast') is not installed")


MESH_PARAMS = [(kind, params, name) for kind, params in VARIANTS for name in sorted(MESH_CASES[kind][0])]


@pytest.fixture(scope="module")
def mesh_cache() -> dict[tuple[str, str], Any]:
    return {}


@pytest.mark.parametrize("kind,params,name", MESH_PARAMS,
                         ids=[f"{i}-{name}" for (kind, params), i in zip(VARIANTS, VARIANT_IDS)
                              for name in sorted(MESH_CASES[kind][0])])
def test_meshes_match_reference(kind: str, params: dict, name: str, mesh_cache: dict) -> None:
    skip_without_numba(kind)
    table, make_rays = MESH_CASES[kind]
    if (kind, name) not in mesh_cache:
        mesh = table[name]()
        mesh_cache[kind, name] = mesh, Scene.from_trimesh(mesh)
    mesh, scene = mesh_cache[kind, name]
    structure = build(kind, scene, **params)
    result = trace(structure, make_rays(mesh, len(name), structure))
    if kind != "bvh":
        assert (result.primitive >= 0).any() and (result.primitive < 0).any()
    if kind == "grid":
        assert (result.cell_visits > 1).any() == (max(structure.resolution) > 1) and not result.node_visits.any()
    if kind == "octree":
        assert result.early_exits.any() == (structure.max_depth > 0) and not result.cell_visits.any()


@pytest.mark.parametrize("kind,params,mesh,size,check", [
    ("bvh", {"ordering": True, "leaf_size": 2}, lambda: meshes.displaced_icosphere(2), (12, 10), "hits and misses"),
    ("bvh", {"ordering": False, "leaf_size": 2}, lambda: meshes.displaced_icosphere(2), (12, 10), "hits and misses"),
    ("kdtree", {"split": "sah"}, lambda: meshes.displaced_icosphere(3), (32, 24), "early exits"),
    ("bsp", {}, lambda: meshes.icosphere(1), (24, 16), "no boxes"),
], ids=["bvh-ordering", "bvh-rejection", "kdtree", "bsp"])
def test_camera_rays_t_min_and_many_chunks(kind: str, params: dict, mesh: Any, size: tuple, check: str) -> None:
    """A whole (small) image, more rays than one thread's chunk; some rays start inside the mesh."""
    skip_without_numba(kind)
    scene = Scene.from_trimesh(mesh())
    structure = build(kind, scene, **params)
    origins, directions = primary_rays(Camera.fit(scene.bounds), *size)
    t_min = np.where(np.arange(len(origins)) % 3 == 0, 2.5, 0.0)
    result = trace(structure, as_rays(origins, directions, t_min))
    if check == "hits and misses":
        assert (result.primitive >= 0).any() and (result.primitive < 0).any()
    elif check == "early exits":
        assert result.early_exits.sum() > 0 and result.primitive.max() >= 0
    else:
        assert result.primitive.max() >= 0 and (result.box_tests == 0).all() and (result.early_exits == 0).all()


@pytest.mark.parametrize("coord", ["lattice", "floats"])
@pytest.mark.parametrize("kind,params", VARIANTS, ids=VARIANT_IDS)
def test_triangle_soups_match_reference(kind: str, params: dict, coord: str) -> None:
    """Dyadic coordinates (rays through edges and corners, on split planes, exact ties), then random floats."""
    skip_without_numba(kind)
    examples, methods, ray_strategy = SOUP_CASES[kind]
    values = lattice if coord == "lattice" else floats

    @settings(max_examples=examples, **SLOW)
    @given(scene=triangle_soups(values, methods), rays_=ray_strategy(values))
    def check(scene: Scene, rays_: tuple) -> None:
        trace(build(kind, scene, **params), rays_)

    check()


@pytest.mark.parametrize("kind,params", [v for v in VARIANTS if v[0] in ("grid", "octree")],
                         ids=[i for v, i in zip(VARIANTS, VARIANT_IDS) if v[0] in ("grid", "octree")])
@settings(max_examples=12, **SLOW)
@given(data=st.data())
def test_flat_scenes_match_reference(kind: str, params: dict, data: st.DataObject) -> None:
    """Triangles all in z = 0 (a grid one cell thick, the root cube's midplane), rays in that plane and across it."""
    structure = build(kind, data.draw(triangle_soups(lattice, flat=True)), **params)
    trace(structure, data.draw(ray_batches(lattice, flat=True)))


@pytest.mark.parametrize("kind,params", [v for v in VARIANTS if v[0] in ("grid", "octree")],
                         ids=[i for v, i in zip(VARIANTS, VARIANT_IDS) if v[0] in ("grid", "octree")])
def test_rays_from_cell_corners_and_planes(kind: str, params: dict) -> None:
    """Origins exactly on grid planes (as ``Grid._plane`` computes them) and the grid's box,
    or on an octree cell's corners, face centres and centre (where its children meet),
    heading along and across the planes: the boundary steps."""
    structure = build(kind, Scene.from_trimesh(meshes.icosphere(1)), **params)
    if kind == "grid":
        rng = np.random.default_rng(7)
        k = rng.integers(0, np.array(structure.resolution) + 1, (150, 3))
        corners = structure.box.lo + k * structure.cell_size
        inner = rng.random((150, 3)) < 0.3                       # some components anywhere in the box
        corners[inner] = rng.uniform(structure.box.lo, structure.box.hi, (150, 3))[inner]
    else:
        rng = np.random.default_rng(11)
        nodes = structure.nodes()
        cells = [nodes[k].bounds for k in rng.integers(0, len(nodes), 150)]
        pick = rng.integers(0, 3, (150, 3))                     # per axis: the cell's low side, middle or high side
        corners = np.array([np.choose(p, [c.lo, (c.lo + c.hi) / 2, c.hi]) for p, c in zip(pick, cells)])
    trace(structure, corner_rays(corners, rng))


#: Per structure, what its 2D tests built (and how many examples they drew).
TWO_D = [("bvh", params, 10) for params in structure_class("bvh").variants] + [
    ("kdtree", {}, 10), ("bsp", {}, 10), ("grid", {"resolution": 3}, 12), ("octree", {"max_depth": 3}, 12)]


@pytest.mark.parametrize("kind,params,examples", TWO_D, ids=[f"{k}-{i}" for (k, _, _), i in
                                                           zip(TWO_D, ids([p for _, p, _ in TWO_D]))])
def test_2d_scenes_fall_back_and_equal_the_reference(kind: str, params: dict, examples: int) -> None:
    @settings(max_examples=examples, **SLOW)
    @given(scene=scenes(2), drawn=st.lists(rays(2), min_size=1, max_size=4))
    def check(scene: Scene, drawn: list) -> None:
        rays_ = as_rays(np.array([r.origin for r in drawn]), np.array([r.direction for r in drawn]),
                        np.array([r.t_min for r in drawn]))
        trace(build(kind, scene, **params), rays_, method="reference")

    check()


SPHERES = Scene([Sphere((0, 0, 0), 1.0), Triangle((2, 0, 0), (3, 0, 0), (2, 1, 0))])


@pytest.mark.parametrize("kind", ("naive",) + KINDS)
def test_spheres_fall_back_to_the_reference(kind: str) -> None:
    """Spheres: the reference (and ``method="compiled"`` refuses); ``method="reference"`` on triangles."""
    spheres = build(kind, SPHERES)
    two = as_rays(np.array([[0, 0, -5.0], [2.2, 0.2, -1]]), np.array([[0, 0, 1.0], [0, 0, 1.0]]))
    assert trace(spheres, two, method="reference").primitive.tolist() == [0, 1]
    rng = np.random.default_rng(3)
    origins, directions = rng.normal(size=(20, 3)) * 3, rng.normal(size=(20, 3))
    rays_ = as_rays(origins, directions)
    trace(spheres, rays_, method="reference")
    cube = build(kind, Scene.from_trimesh(meshes.box(1.0)))
    assert_equals_reference(cube, rays_, cube.intersect_many(*rays_, method="reference"), method="reference")
    with pytest.raises(ValueError, match=f"the compiled {TRAVERSAL[kind]} needs numba and a scene of 3D triangles"):
        spheres.intersect_many(origins, directions, method="compiled")


#: What each structure counts for a ray into an empty scene.
EMPTY_COUNTS = {"bvh": {}, "grid": {}, "octree": {"box_tests": 0}, "kdtree": {"node_visits": 0, "box_tests": 1},
                "bsp": {"node_visits": 1}}


@pytest.mark.parametrize("kind", KINDS)
def test_empty_scene_one_triangle_and_no_rays(kind: str) -> None:
    rays_ = as_rays(np.array([[0, 0, -5.0], [0.2, 0.2, 1], [0.5, 0.5, -1.0]]),
                    np.array([[0, 0, 1.0], [0, 0, -1.0], [0.0, 0.0, 1.0]]))
    for params in ({"ordering": True}, {"ordering": False}) if kind == "bvh" else ({},):
        empty = build(kind, Scene([]), **params)
        result = trace(empty, rays_)
        flat = empty.intersect_many(rays_[0][:, :2], rays_[1][:, :2] + 1.0)   # an empty scene takes 2D rays too
        assert flat.method == "reference" and (flat.primitive == -1).all() and (result.primitive == -1).all()
        for name, value in EMPTY_COUNTS[kind].items():
            assert (getattr(result, name) == value).all() and (getattr(flat, name) == value).all(), name
    one = build(kind, Scene([Triangle((0, 0, 0), (1, 0, 0), (0, 1, 0))]))
    result = trace(one, tuple(a[:2] for a in rays_))
    assert result.primitive.tolist() == [0, 0] and result.t.tolist() == [5.0, 1.0]
    none = (np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0), np.zeros(0))
    assert len(trace(build(kind, Scene.from_trimesh(meshes.box(1.0))), none)) == 0


@needs_numba
@pytest.mark.parametrize("kind,segments", [("kdtree", 12), ("bsp", 8)])
def test_reference_method_gives_the_same_arrays(kind: str, segments: int) -> None:
    scene = Scene.from_trimesh(meshes.torus(1.0, segments))
    tree = build(kind, scene, max_prims=2)
    origins, directions = primary_rays(Camera.fit(scene.bounds), 12, 9)
    compiled = tree.intersect_many(origins, directions, method="compiled")
    reference = tree.intersect_many(origins, directions, method="reference")
    assert (compiled.method, reference.method) == ("compiled", "reference")
    for name in FIELDS:
        assert np.array_equal(getattr(compiled, name), getattr(reference, name)), name


BAD_SCENES = {"bsp": lambda: meshes.box(1.0)}


@pytest.mark.parametrize("origins,directions,message", [
    ([[0, 0, np.nan]], [[0, 0, 1]], "ray 0: origin"),
    ([[0, 0, 0], [0, 0, 0]], [[0, 0, 1], [0, 0, 0]], "ray 1: direction is the zero vector"),
    ([[0, 0, 0]], [[0, np.inf, 1]], "ray 0: direction"),
    ([[0, 0, 0], [1, 1, 1]], [[0, 0, 1], [0, np.inf, 1]], "ray 1: direction"),
    ([[0, 0]], [[0, 1]], "2D rays"),
    ([[0, 0, 0]], [[0, 1]], "of one shape"),
])
@pytest.mark.parametrize("kind", ("naive",) + KINDS)
def test_bad_rays_are_one_clear_error(kind: str, origins: list, directions: list, message: str) -> None:
    structure = build(kind, Scene.from_trimesh(BAD_SCENES.get(kind, lambda: meshes.icosphere(1))()))
    with pytest.raises(ValueError, match=message):
        structure.intersect_many(np.array(origins, dtype=float), np.array(directions, dtype=float))


@pytest.mark.parametrize("kind", ("naive",) + KINDS)
def test_bad_interval_and_method_are_one_clear_error(kind: str) -> None:
    structure = build(kind, Scene.from_trimesh(BAD_SCENES.get(kind, lambda: meshes.icosphere(1))()))
    with pytest.raises(ValueError, match="ray 0: t_max must be greater"):
        structure.intersect_many([[0, 0, 0]], [[0, 0, 1]], t_min=1.0, t_max=1.0)
    with pytest.raises(ValueError, match="ray 0: t_max must be greater"):
        intersect_many(structure, [[0, 0, 0]], [[0, 0, 1]], t_min=1.0, t_max=1.0)
    with pytest.raises(ValueError, match="ray 1: t_max must be greater"):
        structure.intersect_many([[0, 0, 0]] * 2, [[0, 0, 1]] * 2, t_min=[0.0, 1.0], t_max=1.0)
    with pytest.raises(ValueError, match="unknown method 'fast'"):
        structure.intersect_many([[0, 0, 0]], [[0, 0, 1]], method="fast")


@needs_numba
@pytest.mark.parametrize("kind,params,segments", [("bvh", {}, 12), ("kdtree", {"split": "sah"}, 10),
                                                  ("bsp", {"max_prims": 2}, 10)], ids=["bvh", "kdtree", "bsp"])
def test_without_numba_the_same_answers(kind: str, params: dict, segments: int) -> None:
    """RAYVIZ_NO_NUMBA=1: the per-ray fallback, and the very same arrays."""
    scene = Scene.from_trimesh(meshes.torus(1.0, segments))
    result = build(kind, scene, **params).intersect_many(*primary_rays(Camera.fit(scene.bounds), 8, 6))
    assert result.method == "compiled"
    compiled = np.column_stack([getattr(result, f) for f in FIELDS])
    assert np.array_equal(compiled, fallback_arrays(kind, params, segments))


def test_dot_mode_is_what_numpy_does() -> None:
    rng = np.random.default_rng(1)
    a, b = rng.normal(size=(50, 3)), rng.normal(size=(50, 3))
    rounding = {"fma": _fused, "seq": _sequential}[dot_mode() or "seq"]
    assert all(float(np.dot(x, y)) == rounding(x, y) for x, y in zip(a, b))


def test_memory_of_every_structure() -> None:
    """The packed arrays hold at least the triangles' rows, and trees hold more than the naive list."""
    torus = Scene.from_trimesh(meshes.torus(1.0, 12))
    naive = packed_bytes(build("naive", torus))
    assert naive == len(torus) * 17 * 8
    for kind in KINDS:
        structure = build(kind, torus)
        size = packed_bytes(structure)
        assert size is not None and size > naive, kind
        assert structure.packed is structure.packed            # packed once, then kept
    assert packed_bytes(build("bvh", Scene([Segment((1, -1), (1, 1))]))) is None


# What only one structure has ------------------------------------------------------

@pytest.mark.parametrize("t_max", [np.inf, 2.5])
def test_naive_equals_the_reference(t_max: float) -> None:
    torus = Scene.from_trimesh(meshes.torus(1.0, 12))
    o, d = primary_rays(Camera.fit(torus.bounds), 24, 18)
    axis = np.array([[1.0, 0, 0], [0, 1.0, 0], [0, 0, -1.0]])   # and from the middle, along the axes
    result = trace(build("naive", torus), as_rays(np.vstack([o, np.zeros((3, 3))]), np.vstack([d, axis]), 0.0, t_max))
    assert result.method == ("compiled" if HAVE_NUMBA else "reference")
    assert (result.primitive >= 0).any() and (result.primitive < 0).any()
    assert (result.primitive_tests == len(torus)).all()


def test_naive_2d_falls_back() -> None:
    scene = Scene([Segment((1, -1), (1, 1)), Segment((2, -1), (2, 1))])
    result = build("naive", scene).intersect_many([[0.0, 0.0], [0.0, 5.0]], [[1.0, 0.0], [1.0, 0.0]])
    assert result.method == "reference"
    assert result.primitive.tolist() == [0, -1] and result.t[0] == 1.0


@pytest.mark.parametrize("ordering", [True, False])
def test_bvh_hand_made_groups_and_moller(ordering: bool) -> None:
    """A hierarchy given by hand: shapes in inner nodes, three children a node."""
    rng = np.random.default_rng(5)
    tris = [Triangle(*rng.uniform(-1, 1, (3, 3)), label=chr(65 + k), method="moller" if k % 2 else "area")
            for k in range(9)]
    groups = ["A", ["B", "C"], [["D"], ["E", "F"], "G"], ["H", ["I"]]]
    bvh = build("bvh", Scene(tris), groups=groups, ordering=ordering)
    origins = rng.normal(size=(120, 3)) * 3
    trace(bvh, as_rays(origins, rng.uniform(-1, 1, (120, 3)) - origins / 3))


@needs_numba
@pytest.mark.parametrize("params", structure_class("kdtree").variants, ids=ids(structure_class("kdtree").variants))
def test_kdtree_flat_and_axis_aligned_scenes(params: dict) -> None:
    """All triangles in the plane z = 0 (a flat root region) or in axis-aligned planes,
    with rays lying in that plane, crossing it, and running along the axes."""
    flat = [Triangle((x, y, 0), (x + 1, y, 0), (x, y + 1, 0)) for x in range(-2, 2) for y in range(-2, 2)]
    walls = [Triangle((k, -1, -1), (k, 1, -1), (k, -1, 1)) for k in (-1.5, -0.5, 0.5, 1.5)]
    walls += [Triangle((-1, k, -1), (1, k, 1), (1, k, -1), method="moller") for k in (-1.0, 0.0, 1.0)]
    grid = np.array([(x, y, z) for x in (-2.0, -0.5, 0.0, 0.5) for y in (-1.0, 0.0, 0.25) for z in (-0.5, 0.0)])
    origins = np.repeat(grid, 6, axis=0)
    directions = np.tile(np.concatenate([np.eye(3), -np.eye(3)]), (len(grid), 1))
    diagonal = np.tile([[1.0, 1.0, 0.0], [1.0, -0.5, 0.0], [0.5, 0.25, -1.0]], (len(grid), 1))
    origins, directions = np.concatenate([origins, np.repeat(grid, 3, axis=0)]), np.concatenate([directions, diagonal])
    for shapes in (flat, walls, flat + walls):
        trace(build("kdtree", Scene(shapes), **params), as_rays(origins, directions))


GIVEN_PLANES = [
    {"normal": [1.0, 0.0, 0.0], "d": 0.0},                                           # 1: x = 0
    {"normal": [0.0, 1.0, 0.0], "d": 0.0, "parent": 1, "side": "left"},              # 2: y = 0
    {"normal": [0.0, 1.0, 1.0], "d": 0.5, "parent": 1, "side": "right"},             # 3: slanted
    {"normal": [0.0, 0.0, -1.0], "d": 0.25, "parent": 2, "side": "right"},           # 4: z = -0.25, arrow -z
    {"normal": [1.0, -1.0, 0.5], "d": -0.75, "parent": 3, "side": "left"},           # 5: oblique
]


@needs_numba
def test_bsp_given_planes_flat_and_axis_aligned_scenes() -> None:
    """Planes given by hand, triangles lying in them (flat, axis-aligned), rays
    along the axes, lying in the planes and through the planes' crossings."""
    flat = [Triangle((x, y, 0), (x + 1, y, 0), (x, y + 1, 0)) for x in range(-2, 2) for y in range(-2, 2)]
    walls = [Triangle((0, -1, -1), (0, 1, -1), (0, -1, 1)), Triangle((-1, 0, -1), (-0.5, 0, 1), (-1, 0, 1))]
    walls += [Triangle((0.5, -1, 1.5), (1.5, 1, -0.5), (1.5, -1, -0.5), method="moller")]
    grid = np.array([(x, y, z) for x in (-2.0, -0.5, 0.0, 0.5) for y in (-1.0, 0.0, 0.25) for z in (-0.25, 0.0, 0.5)])
    origins = np.repeat(grid, 6, axis=0)
    directions = np.tile(np.concatenate([np.eye(3), -np.eye(3)]), (len(grid), 1))
    diagonal = np.tile([[1.0, 1.0, 0.0], [0.0, 1.0, -1.0], [0.5, 0.25, -1.0]], (len(grid), 1))
    origins, directions = np.concatenate([origins, np.repeat(grid, 3, axis=0)]), np.concatenate([directions, diagonal])
    rays_ = as_rays(origins, directions, 0.0, np.where(np.arange(len(origins)) % 5, np.inf, 1.5))
    for shapes in (flat, walls, flat + walls):
        for params in ({"planes": GIVEN_PLANES}, {"planes": GIVEN_PLANES[:1]}, {}):
            trace(build("bsp", Scene(shapes), **params), rays_)


def test_grid_hits_on_a_cell_boundary() -> None:
    """Triangles in z = 0, the grid symmetric about it with a plane there: rays
    from below hit at exactly the ``t_exit`` of their first cell (``min_t <= t_exit``)."""
    tris = [Triangle((x, y, 0.0), (x + 1, y, 0.0), (x, y + 1, 0.0)) for x in range(-2, 2) for y in range(-2, 2)]
    grid = build("grid", Scene(tris), resolution=(4, 3, 2))
    assert grid._plane(2, 1) == 0.0
    rng = np.random.default_rng(4)
    origins = np.column_stack([rng.integers(-10, 10, (80, 2)) / 4, np.full(80, -1.0)])
    directions = np.column_stack([rng.integers(-2, 3, (80, 2)) / 8, np.full(80, 1.0)])
    result = trace(grid, as_rays(origins, directions))
    assert (result.t[result.primitive >= 0] == 1.0).all() and (result.primitive >= 0).sum() > 20


def test_octree_identical_triangles_and_empty_scene() -> None:
    """Stacked copies of one triangle (refinement stops: a leaf of many), and no triangles at all."""
    tri = ((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0))
    tree = build("octree", Scene([Triangle(*tri) for _ in range(5)] + [Triangle((2, 2, 2), (3, 2, 2), (2, 3, 2))]))
    rng = np.random.default_rng(2)
    rays_ = as_rays(np.column_stack([rng.uniform(-0.5, 3, (40, 2)), np.full(40, -1.0)]), np.tile([0.0, 0.0, 1.0], (40, 1)))
    assert set(trace(tree, rays_).primitive.tolist()) >= {0, -1}
    assert trace(build("octree", Scene([])), rays_).box_tests.sum() == 0


def test_a_copy_with_another_ordering_is_not_stale() -> None:
    """``rayviz bench`` traces one BVH both ways: a copy, its ``ordering`` changed after the pack."""
    scene = Scene.from_trimesh(meshes.torus(1.0, 12))
    bvh = build("bvh", scene, ordering=True)
    rays_ = as_rays(*primary_rays(Camera.fit(scene.bounds), 12, 9))
    trace(bvh, rays_)
    other = copy.copy(bvh)
    other.params = {**bvh.params, "ordering": False}
    assert other.packed is bvh.packed
    assert not trace(other, rays_).early_exits.any()


# The batch BVH's own paths: kernels, threads, chunks ---------------------------------------------

def _bvh_and_rays(count: int, seed: int = 3) -> tuple[Any, tuple]:
    scene = Scene.from_trimesh(meshes.displaced_icosphere(2))
    rng = np.random.default_rng(seed)
    origins = rng.normal(size=(count, 3)) * 4
    return build("bvh", scene), as_rays(origins, rng.normal(size=(count, 3)) - origins)   # some miss


@needs_numba
def test_bvh_binary_trees_take_the_nearer_first_kernel_others_the_sorted_one() -> None:
    """A built BVH has two children a node (the kernel without a sort); hand-made groups have three."""
    from raycaster.batch.bvh_traversal import CHILDREN, MAX_CHILDREN

    bvh, _ = _bvh_and_rays(1)
    packed = bvh.packed
    assert packed.max_children == 2
    assert packed.nodes.ctypes.data % 64 == 0 and packed.nodes.strides == (64, 8)   # a row, a cache line
    assert np.shares_memory(packed.nodes, packed.links)
    count, first = (packed.links[:, CHILDREN] >> 1) & MAX_CHILDREN, packed.links[:, CHILDREN] >> 16
    inner = count > 0
    assert set(count[inner].tolist()) == {2} and (first[~inner] == 0).all()
    rows = first[inner]                                  # children side by side, after their parent
    assert (rows > np.flatnonzero(inner)).all() and len(set(rows.tolist())) == len(rows)
    tris = [Triangle((k, 0, 0), (k + 1, 0, 0), (k, 1, 0), label=name) for k, name in enumerate("ABCD")]
    grouped = build("bvh", Scene(tris), groups=["D", ["A"], ["B"], ["C"]])
    assert grouped.packed.max_children == 3


@needs_numba
@pytest.mark.parametrize("count", [0, 1, 127, 128, 129, 3 * 128 + 7])
def test_bvh_chunks_and_threads_give_the_same_answers(count: int) -> None:
    """Batches below, at and above a chunk (:data:`raycaster.batch.bvh.CHUNK` rays), on one
    thread and on every thread: the very same arrays, equal to the reference."""
    import numba

    from raycaster.batch.bvh import CHUNK

    assert CHUNK == 128
    bvh, rays_ = _bvh_and_rays(count)
    threads = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = trace(bvh, rays_)
        numba.set_num_threads(threads)
        every = trace(bvh, rays_)
    finally:
        numba.set_num_threads(threads)
    for name in FIELDS:
        assert np.array_equal(getattr(one, name), getattr(every, name)), name
    if count > 100:
        assert (one.primitive >= 0).any() and (one.primitive < 0).any() and one.early_exits.any()


@needs_numba
@pytest.mark.parametrize("ordering", [True, False])
def test_bvh_rays_that_miss_everything(ordering: bool) -> None:
    """Rays past the mesh and rays pointing away from it: no hit, and the reference's counts
    (with ordering, a ray missing the root's box is one box test and no visit)."""
    bvh, _ = _bvh_and_rays(1)
    bvh.params = {**bvh.params, "ordering": ordering}
    rng = np.random.default_rng(8)
    origins = rng.normal(size=(300, 3))
    origins = 5 * origins / np.linalg.norm(origins, axis=1, keepdims=True)
    away = origins + rng.uniform(-0.3, 0.3, (300, 3))                      # outward from a sphere of radius 5
    result = trace(bvh, as_rays(origins, away))
    assert (result.primitive == -1).all() and np.isinf(result.t).all()
    assert (result.box_tests == 1).all() and (result.node_visits == (0 if ordering else 1)).all()
    past = np.cross(origins, rng.normal(size=(300, 3)))                    # tangent-ish: some boxes, no triangle
    result = trace(bvh, as_rays(origins, past, t_max=0.5))
    assert (result.primitive == -1).all()


@needs_numba
@pytest.mark.parametrize("bad", ["origin", "direction", "t_max"])
def test_bvh_nan_rays_are_refused_before_tracing(bad: str) -> None:
    """A NaN anywhere in a big batch: one clear error naming the ray, and nothing traced."""
    bvh, (origins, directions, t_min, t_max) = _bvh_and_rays(3 * 128 + 7)
    row = 2 * 128 + 5
    if bad == "t_max":
        t_max[row] = np.nan
    else:
        (origins if bad == "origin" else directions)[row, 1] = np.nan
    with pytest.raises(ValueError, match=f"ray {row}: {'t_max is NaN' if bad == 't_max' else bad}"):
        bvh.intersect_many(origins, directions, t_min, t_max)


@needs_numba
def test_dynamic_schedule_restores_the_chunk_size() -> None:
    import numba

    from raycaster.batch.jit import dynamic_schedule

    before = numba.get_parallel_chunksize()
    with dynamic_schedule(3):
        assert numba.get_parallel_chunksize() == 3
    assert numba.get_parallel_chunksize() == before


@needs_numba
@pytest.mark.parametrize("count", [1, 127, 129, 3 * 128 + 7, 40_000])
def test_run_chunks_covers_every_ray_once_on_any_thread_count(count: int) -> None:
    """The chunks :func:`raycaster.batch.jit.run_chunks` hands to the threads cover the rays
    exactly once, in runs of whole chunks (the last excepted), on one thread and on two."""
    import threading

    import numba

    from raycaster.batch.jit import run_chunks

    before = numba.get_num_threads()
    for threads in sorted({1, min(2, numba.config.NUMBA_NUM_THREADS)}):
        seen = np.zeros(count, dtype=np.int64)
        runs: list[tuple[int, int]] = []
        lock = threading.Lock()

        def record(mark: int, first: int, last: int) -> None:
            with lock:
                seen[first:last] += mark
                runs.append((first, last))

        try:
            numba.set_num_threads(threads)
            run_chunks(record, count, 128, 1)
        finally:
            numba.set_num_threads(before)
        assert (seen == 1).all(), threads
        assert all(first % 128 == 0 and (last % 128 == 0 or last == count) for first, last in runs)


@needs_numba
def test_run_chunks_raises_a_workers_error() -> None:
    import numba

    from raycaster.batch.jit import run_chunks

    def fail(first: int, last: int) -> None:
        raise RuntimeError(f"chunk {first}")

    before = numba.get_num_threads()
    try:
        numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
        with pytest.raises(RuntimeError, match="chunk"):
            run_chunks(fail, 1000, 128)
    finally:
        numba.set_num_threads(before)
