"""The compiled uniform-grid traversal answers and counts exactly like the reference, ray for ray.

Every build variant, on meshes, random triangle soups and flat scenes, with
rays along the axes, from inside the scene, from grid planes and cell
corners, through vertices and edges, with finite ``t_max``, and misses: the
very same ``t``, primitive and counters (cell visits, primitive tests...) as
``grid.intersect(ray, CountingRecorder())``.

The helpers here serve :mod:`test_batch_octree` too.
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np
import pytest
import trimesh
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from raycaster import Scene, Sphere, Triangle, build, meshes
from raycaster.batch import HAVE_NUMBA, BatchResult, check_rays, reference_many
from raycaster.batch.jit import dot_mode
from raycaster.structures import structure_class

from strategies import floats, lattice, points, rays, scenes

#: What a 3D triangle scene is traced with here: the kernel, wherever numba is installed.
COMPILED = "compiled" if HAVE_NUMBA and dot_mode() is not None else "reference"
FIELDS = ("t", "primitive", "node_visits", "box_tests", "cell_visits", "primitive_tests", "early_exits")
MESHES: dict[str, Callable[[], trimesh.Trimesh]] = {
    "icosphere": lambda: meshes.icosphere(2),
    "displaced": lambda: meshes.displaced_icosphere(2),
    "torus": lambda: meshes.torus(1.0, 12),
    "box": lambda: meshes.box(1.0),
    "soup": lambda: meshes.soup(200, size=0.2, seed=3),
}
Rays = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]


def ids(variants: tuple[dict[str, Any], ...]) -> list[str]:
    """Test ids of build variants: ``"default"``, ``"max_prims=2"``..."""
    return ["-".join(f"{k}={v}" for k, v in params.items()) or "default" for params in variants]


def assert_equals_reference(structure: Any, rays_: Rays, result: BatchResult, method: str = COMPILED) -> None:
    """Every field of ``result`` equals the reference's, ray for ray (the first difference is named)."""
    origins, directions, t_min, t_max = rays_
    assert result.method == method
    expected = reference_many(structure, *check_rays(origins, directions, t_min, t_max, None))
    for name in FIELDS:
        got, want = getattr(result, name), getattr(expected, name)
        bad = np.flatnonzero(got != want)
        assert not len(bad), (f"{structure.kind} {structure.params}, ray {bad[0]} ({origins[bad[0]].tolist()} -> "
                              f"{directions[bad[0]].tolist()}): {name} {got[bad[0]]} != {want[bad[0]]}")


def trace(structure: Any, rays_: Rays) -> BatchResult:
    """``structure.intersect_many`` of the rays, compared field by field with the reference."""
    result = structure.intersect_many(*rays_)
    assert_equals_reference(structure, rays_, result)
    return result


def mesh_rays(mesh: trimesh.Trimesh, count: int, seed: int) -> Rays:
    """Rays from outside toward vertices (jittered), from the centre exactly through
    vertices (starting inside, through vertices and edges), axis-parallel rays with
    exact zero components, rays from vertices (a hit at t = 0), rays from inside
    with a ``t_min``, and some finite ``t_max``."""
    rng = np.random.default_rng(seed)
    center, radius = mesh.bounds.mean(axis=0), float(np.linalg.norm(mesh.extents))
    outside = center + radius * rng.normal(size=(count, 3))
    targets = mesh.vertices[rng.integers(0, len(mesh.vertices), count)] + 0.05 * rng.normal(size=(count, 3))
    vertices = mesh.vertices[:: max(1, len(mesh.vertices) // 20)]
    axis = np.zeros((12, 3))
    axis[np.arange(12), np.arange(12) % 3] = np.repeat([1.0, -1.0], 6)
    axis_origins = center + 0.3 * rng.normal(size=(12, 3))
    axis_origins[:6] -= 2 * radius * axis[:6]                       # from outside, toward the mesh
    inside = center + 0.2 * rng.normal(size=(count // 2, 3))
    origins = np.concatenate([outside, np.repeat(center[None], len(vertices), 0), axis_origins, vertices, inside])
    directions = np.concatenate([targets - outside, vertices - center, axis, rng.normal(size=(len(vertices), 3)),
                                 rng.normal(size=(count // 2, 3))])
    t_min = np.zeros(len(origins))
    t_min[-(count // 2)::3] = 0.1
    t_max = np.full(len(origins), np.inf)
    t_max[::4] = rng.uniform(0.2, 1.5, len(t_max[::4]))             # some end short of the mesh, some not
    t_max = np.maximum(t_max, t_min + 0.05)
    return origins, directions, t_min, t_max


def plane_rays(corners: np.ndarray, rng: np.random.Generator) -> Rays:
    """Rays from the given points (cell corners, points on splitting planes), along
    the axes, diagonally within an axis plane (one zero component), and at random."""
    count = len(corners)
    kind = rng.integers(0, 3, count)
    directions = rng.normal(size=(count, 3))
    along = kind == 0
    directions[along] = 0.0
    directions[along, rng.integers(0, 3, int(along.sum()))] = rng.choice([-1.0, 1.0], int(along.sum()))
    diagonal = kind == 1
    directions[diagonal] = rng.choice([-1.0, 1.0], (int(diagonal.sum()), 3))
    directions[diagonal, rng.integers(0, 3, int(diagonal.sum()))] = 0.0
    return corners, directions, np.zeros(count), np.full(count, np.inf)


@st.composite
def triangle_soups(draw: st.DrawFn, coord: st.SearchStrategy, flat: bool = False) -> Scene:
    """Up to 12 triangles; ``flat``: all in the plane z = 0 (the grid is one cell thick)."""
    point = st.tuples(coord, coord, st.just(0.0)) if flat else points(3, coord)
    return Scene(draw(st.lists(st.builds(Triangle, point, point, point), min_size=0, max_size=12)))


@st.composite
def ray_batches(draw: st.DrawFn, coord: st.SearchStrategy, flat: bool = False) -> Rays:
    """Up to 8 rays of :func:`strategies.rays` (``flat``: half of them in the plane z = 0), some with a finite ``t_max``."""
    drawn = draw(st.lists(rays(3, coord), min_size=1, max_size=8))
    origins = np.array([r.origin for r in drawn])
    directions = np.array([r.direction for r in drawn])
    if flat:
        origins[::2, 2], directions[::2, 2] = 0.0, 0.0
        directions[(directions == 0.0).all(axis=1), 0] = 1.0
    t_min = np.array([r.t_min for r in drawn])
    t_max = t_min + np.array(draw(st.lists(st.sampled_from([np.inf, 0.75, 3.0]), min_size=len(drawn),
                                           max_size=len(drawn))))
    return origins, directions, t_min, t_max


#: (4, 3, 2): a grid plane at z = 0 exactly when the scene is symmetric about it (a hit on a cell boundary).
VARIANTS = structure_class("grid").variants + ({"resolution": (16, 1, 7)}, {"resolution": (4, 3, 2)})
IDS = ids(VARIANTS)
SOUPS = settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@pytest.fixture(scope="module", params=sorted(MESHES))
def mesh_case(request: pytest.FixtureRequest) -> tuple[str, trimesh.Trimesh, Scene]:
    mesh = MESHES[request.param]()
    return request.param, mesh, Scene.from_trimesh(mesh)


@pytest.mark.parametrize("params", VARIANTS, ids=IDS)
def test_meshes_match_reference(params: dict, mesh_case: tuple[str, trimesh.Trimesh, Scene]) -> None:
    name, mesh, scene = mesh_case
    grid = build("grid", scene, **params)
    result = trace(grid, mesh_rays(mesh, 30, seed=len(name)))
    assert (result.primitive >= 0).any() and (result.primitive < 0).any()
    assert (result.cell_visits > 1).any() == (max(grid.resolution) > 1) and not result.node_visits.any()


@pytest.mark.parametrize("params", VARIANTS, ids=IDS)
def test_rays_from_grid_planes_and_corners(params: dict) -> None:
    """Origins exactly on grid planes (as ``Grid._plane`` computes them), on the
    grid's box too, heading along and across the planes: the boundary step."""
    mesh = meshes.icosphere(1)
    grid = build("grid", Scene.from_trimesh(mesh), **params)
    rng = np.random.default_rng(7)
    k = rng.integers(0, np.array(grid.resolution) + 1, (150, 3))
    corners = grid.box.lo + k * grid.cell_size
    inner = rng.random((150, 3)) < 0.3                       # some components anywhere in the box
    corners[inner] = rng.uniform(grid.box.lo, grid.box.hi, (150, 3))[inner]
    trace(grid, plane_rays(corners, rng))


@pytest.mark.parametrize("coord", ["lattice", "floats"])
@pytest.mark.parametrize("params", VARIANTS, ids=IDS)
@SOUPS
@given(data=st.data())
def test_triangle_soups_match_reference(params: dict, coord: str, data: st.DataObject) -> None:
    """Dyadic coordinates (rays through edges and corners, axis-parallel, exact ties), then random floats."""
    values = lattice if coord == "lattice" else floats
    grid = build("grid", data.draw(triangle_soups(values)), **params)
    trace(grid, data.draw(ray_batches(values)))


@pytest.mark.parametrize("params", VARIANTS, ids=IDS)
@SOUPS
@given(data=st.data())
def test_flat_scenes_match_reference(params: dict, data: st.DataObject) -> None:
    """Triangles all in z = 0, rays in that plane (grazing) and across it."""
    grid = build("grid", data.draw(triangle_soups(lattice, flat=True)), **params)
    trace(grid, data.draw(ray_batches(lattice, flat=True)))


def test_hits_on_a_cell_boundary() -> None:
    """Triangles in z = 0, the grid symmetric about it with a plane there: rays
    from below hit at exactly the ``t_exit`` of their first cell (``min_t <= t_exit``)."""
    tris = [Triangle((x, y, 0.0), (x + 1, y, 0.0), (x, y + 1, 0.0)) for x in range(-2, 2) for y in range(-2, 2)]
    grid = build("grid", Scene(tris), resolution=(4, 3, 2))
    assert grid._plane(2, 1) == 0.0
    rng = np.random.default_rng(4)
    origins = np.column_stack([rng.integers(-10, 10, (80, 2)) / 4, np.full(80, -1.0)])
    directions = np.column_stack([rng.integers(-2, 3, (80, 2)) / 8, np.full(80, 1.0)])
    result = trace(grid, (origins, directions, np.zeros(80), np.full(80, np.inf)))
    assert (result.t[result.primitive >= 0] == 1.0).all() and (result.primitive >= 0).sum() > 20


def test_empty_scene_and_no_rays() -> None:
    grid = build("grid", Scene([]))
    rays_ = (np.array([[0.5, 0.5, -1.0]]), np.array([[0.0, 0.0, 1.0]]), np.zeros(1), np.full(1, np.inf))
    assert trace(grid, rays_).primitive[0] == -1
    empty = (np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0), np.zeros(0))
    assert len(trace(build("grid", Scene.from_trimesh(meshes.box(1.0))), empty)) == 0


def test_2d_scenes_and_spheres_fall_back_to_the_reference() -> None:
    """Spheres: the reference (and ``method="compiled"`` refuses); ``method="reference"`` on triangles."""
    rng = np.random.default_rng(3)
    cube = build("grid", Scene.from_trimesh(meshes.box(1.0)))
    spheres = build("grid", Scene([Sphere((0, 0, 0), 1.0), Triangle((2, 0, 0), (3, 0, 0), (2, 1, 0))]))
    origins, directions = rng.normal(size=(20, 3)) * 3, rng.normal(size=(20, 3))
    rays_ = (origins, directions, np.zeros(20), np.full(20, np.inf))
    assert_equals_reference(spheres, rays_, spheres.intersect_many(*rays_), method="reference")
    assert_equals_reference(cube, rays_, cube.intersect_many(*rays_, method="reference"), method="reference")
    with pytest.raises(ValueError, match="compiled grid traversal needs"):
        spheres.intersect_many(origins, directions, method="compiled")


@SOUPS
@given(scene=scenes(2), drawn=st.lists(rays(2), min_size=1, max_size=4))
def test_2d_scene_falls_back_and_equals_reference(scene: Scene, drawn: list) -> None:
    grid = build("grid", scene, resolution=3)
    rays_ = (np.array([r.origin for r in drawn]), np.array([r.direction for r in drawn]),
             np.array([r.t_min for r in drawn]), np.full(len(drawn), np.inf))
    assert_equals_reference(grid, rays_, grid.intersect_many(*rays_), method="reference")


@pytest.mark.parametrize("origins,directions,message", [
    ([[0, 0, np.nan]], [[0, 0, 1]], "ray 0: origin"),
    ([[0, 0, 0], [0, 0, 0]], [[0, 0, 1], [0, 0, 0]], "ray 1: direction is the zero vector"),
    ([[0, 0, 0]], [[0, np.inf, 1]], "ray 0: direction"),
    ([[0, 0]], [[0, 1]], "2D rays"),
    ([[0, 0, 0]], [[0, 1]], "of one shape"),
])
def test_bad_rays_are_one_clear_error(origins: list, directions: list, message: str) -> None:
    grid = build("grid", Scene.from_trimesh(meshes.icosphere(1)))
    with pytest.raises(ValueError, match=message):
        grid.intersect_many(np.array(origins, dtype=float), np.array(directions, dtype=float))
    with pytest.raises(ValueError, match="ray 1: t_max must be greater"):
        grid.intersect_many([[0, 0, 0]] * 2, [[0, 0, 1]] * 2, t_min=[0.0, 1.0], t_max=1.0)
    with pytest.raises(ValueError, match="unknown method"):
        grid.intersect_many([[0, 0, 0]], [[0, 0, 1]], method="fast")
