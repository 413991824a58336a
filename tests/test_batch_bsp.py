"""The batch BSP ray query (RayTreeIntersect) answers and counts exactly like the reference, ray for ray.

Every build variant and planes given by hand, small meshes and triangle soups,
rays along the axes, starting on or lying in a splitting plane (the
autopartition splits along the triangles' own planes), through vertices and
edges, with a finite ``t_max``: the compiled result equals, field for field,
what ``bsp.intersect(ray, CountingRecorder())`` returns and counts.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
import trimesh
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from raycaster import CountingRecorder, Ray, Scene, Sphere, Triangle, build, meshes
from raycaster.batch import HAVE_NUMBA
from raycaster.batch import compiled_path
from raycaster.camera import Camera, primary_rays
from raycaster.structures import structure_class

from strategies import floats, lattice, rays, scenes
from test_batch_kdtree import (FIELDS, _triangle_scene, assert_equals_reference, compiled_arrays, fallback_arrays,
                               mesh_rays)

VARIANTS = structure_class("bsp").variants
IDS = ["-".join(f"{k}={v}" for k, v in params.items()) or "default" for params in VARIANTS]
needs_numba = pytest.mark.skipif(not HAVE_NUMBA, reason="numba (extra 'fast') is not installed")


def plane_rays(tree: Any, rng: np.random.Generator, count: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """Rays starting on splitting planes (half of them lying in the plane), and
    rays along triangle edges from a vertex (in the triangle's plane, through vertices)."""
    origins, directions = [], []
    for node in [n for n in tree._nodes if n.plane is not None][:12]:
        normal, d = node.plane.normal, node.plane.d
        o = normal * d / float(normal @ normal) + rng.normal(size=(count, 3)) * 0.3
        o -= np.outer(o @ normal - d, normal) / float(normal @ normal)   # onto the plane (to rounding)
        v = rng.normal(size=(count, 3))
        v[: count // 2] = np.cross(normal, v[: count // 2])             # in the plane
        origins.append(o)
        directions.append(v)
    for triangle in tree.scene.primitives[:: max(1, len(tree.scene) // 8)]:
        v1, v2, v3 = triangle.vertices
        origins.append(np.array([v1, v1, v2, 2 * v1 - v2]))
        directions.append(np.array([v2 - v1, v3 - v1, v1 - v2, v2 - v1]))
    return np.concatenate(origins), np.concatenate(directions)


MESHES = {
    "icosphere": lambda: meshes.icosphere(1),
    "displaced": lambda: meshes.displaced_icosphere(1, noise=0.05),
    "torus": lambda: meshes.torus(1.0, 10),
    "box": lambda: meshes.box(1.0),
    "soup": lambda: meshes.soup(150, size=0.2, seed=3),
}


@pytest.fixture(scope="module", params=sorted(MESHES))
def mesh_scene(request: pytest.FixtureRequest) -> tuple[str, trimesh.Trimesh, Scene]:
    mesh = MESHES[request.param]()
    return request.param, mesh, Scene.from_trimesh(mesh)


@needs_numba
@pytest.mark.parametrize("params", VARIANTS, ids=IDS)
def test_meshes_match_reference(params: dict, mesh_scene: tuple[str, trimesh.Trimesh, Scene]) -> None:
    name, mesh, scene = mesh_scene
    tree = build("bsp", scene, **params)
    origins, directions = mesh_rays(mesh, 30, seed=len(name))
    rng = np.random.default_rng(len(name))
    on_planes = plane_rays(tree, rng)
    origins, directions = np.concatenate([origins, on_planes[0]]), np.concatenate([directions, on_planes[1]])
    t_max = np.where(np.arange(len(origins)) % 4 == 1, rng.uniform(0.5, 3.0, len(origins)), np.inf)
    result = assert_equals_reference(tree, origins, directions, t_max=t_max)
    assert (result.primitive >= 0).any() and (result.primitive < 0).any()


@needs_numba
def test_camera_rays_t_min_and_many_chunks() -> None:
    """A whole (small) image, more rays than one thread's chunk; some rays start inside the mesh."""
    scene = Scene.from_trimesh(meshes.icosphere(1))
    tree = build("bsp", scene)
    origins, directions = primary_rays(Camera.fit(scene.bounds), 24, 16)
    t_min = np.where(np.arange(len(origins)) % 3 == 0, 2.5, 0.0)
    result = assert_equals_reference(tree, origins, directions, t_min=t_min)
    assert result.primitive.max() >= 0 and (result.box_tests == 0).all() and (result.early_exits == 0).all()


@needs_numba
@pytest.mark.parametrize("coord", ["lattice", "floats"])
@pytest.mark.parametrize("params", VARIANTS, ids=IDS)
@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_triangle_soups_match_reference(params: dict, coord: str, data: st.DataObject) -> None:
    """Dyadic coordinates (rays through edges and corners, in the triangles' planes, exact ties), then floats."""
    values = lattice if coord == "lattice" else floats
    scene = _triangle_scene(data.draw, values)
    ray_list = data.draw(st.lists(rays(3, values), min_size=1, max_size=6))
    tree = build("bsp", scene, **params)
    origins = np.array([r.origin for r in ray_list])
    directions = np.array([r.direction for r in ray_list])
    t_min = np.array([r.t_min for r in ray_list])
    t_max = np.where(np.arange(len(ray_list)) % 2, data.draw(st.sampled_from([0.75, 2.0, 5.0])), np.inf)
    assert_equals_reference(tree, origins, directions, t_min, t_max, compiled=compiled_path(tree))


GIVEN_PLANES = [
    {"normal": [1.0, 0.0, 0.0], "d": 0.0},                                           # 1: x = 0
    {"normal": [0.0, 1.0, 0.0], "d": 0.0, "parent": 1, "side": "left"},              # 2: y = 0
    {"normal": [0.0, 1.0, 1.0], "d": 0.5, "parent": 1, "side": "right"},             # 3: slanted
    {"normal": [0.0, 0.0, -1.0], "d": 0.25, "parent": 2, "side": "right"},           # 4: z = -0.25, arrow -z
    {"normal": [1.0, -1.0, 0.5], "d": -0.75, "parent": 3, "side": "left"},           # 5: oblique
]


@needs_numba
def test_given_planes_flat_and_axis_aligned_scenes() -> None:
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
    for shapes in (flat, walls, flat + walls):
        for params in ({"planes": GIVEN_PLANES}, {"planes": GIVEN_PLANES[:1]}, {}):
            tree = build("bsp", Scene(shapes), **params)
            assert_equals_reference(tree, origins, directions, t_max=np.where(np.arange(len(origins)) % 5, np.inf, 1.5))


@needs_numba
def test_empty_scene_and_a_single_cell() -> None:
    origins, directions = np.array([[0, 0, -5.0], [0.2, 0.2, 1]]), np.array([[0, 0, 1.0], [0, 0, -1.0]])
    empty = build("bsp", Scene([]))
    result = assert_equals_reference(empty, origins, directions)
    flat = empty.intersect_many(origins[:, :2], directions[:, :2] + 1.0)   # an empty scene takes 2D rays too
    assert flat.method == "reference" and (flat.primitive == -1).all() and (flat.node_visits == 1).all()
    assert (result.primitive == -1).all() and (result.node_visits == 1).all()
    one = build("bsp", Scene([Triangle((0, 0, 0), (1, 0, 0), (0, 1, 0))]))
    result = assert_equals_reference(one, origins, directions)
    assert result.primitive.tolist() == [0, 0] and result.t.tolist() == [5.0, 1.0]


def test_spheres_and_2d_scenes_fall_back_to_the_reference() -> None:
    spheres = build("bsp", Scene([Sphere((0, 0, 0), 1.0), Triangle((2, 0, 0), (3, 0, 0), (2, 1, 0))]))
    origins, directions = np.array([[0, 0, -5.0], [2.2, 0.2, -1]]), np.array([[0, 0, 1.0], [0, 0, 1.0]])
    result = assert_equals_reference(spheres, origins, directions, compiled=False)
    assert result.method == "reference" and result.primitive.tolist() == [0, 1]
    with pytest.raises(ValueError, match="needs numba and a scene of 3D triangles"):
        spheres.intersect_many(origins, directions, method="compiled")


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scene=scenes(2), ray_list=st.lists(rays(2), min_size=1, max_size=4))
def test_2d_scenes_equal_the_reference(scene: Scene, ray_list: list[Ray]) -> None:
    tree = build("bsp", scene)
    origins = np.array([r.origin for r in ray_list])
    directions = np.array([r.direction for r in ray_list])
    result = tree.intersect_many(origins, directions, t_min=[r.t_min for r in ray_list])
    assert result.method == "reference"
    for r, ray in enumerate(ray_list):
        recorder = CountingRecorder()
        hit = tree.intersect(ray, recorder)
        assert result.primitive[r] == (hit.primitive if hit else -1)
        assert result.t[r] == (hit.t if hit else np.inf)
        assert result.counters(r) == recorder.counters


@needs_numba
def test_reference_method_gives_the_same_arrays() -> None:
    scene = Scene.from_trimesh(meshes.torus(1.0, 8))
    tree = build("bsp", scene, max_prims=2)
    origins, directions = primary_rays(Camera.fit(scene.bounds), 12, 9)
    compiled = tree.intersect_many(origins, directions, method="compiled")
    reference = tree.intersect_many(origins, directions, method="reference")
    assert (compiled.method, reference.method) == ("compiled", "reference")
    for name in FIELDS:
        assert np.array_equal(getattr(compiled, name), getattr(reference, name)), name


@pytest.mark.parametrize("origins,directions,message", [
    ([[0, 0, np.nan]], [[0, 0, 1]], "ray 0: origin"),
    ([[0, 0, 0], [0, 0, 0]], [[0, 0, 1], [0, 0, 0]], "ray 1: direction is the zero vector"),
    ([[0, 0, 0], [1, 1, 1]], [[0, 0, 1], [0, np.inf, 1]], "ray 1: direction"),
    ([[0, 0]], [[0, 1]], "2D rays"),
    ([[0, 0, 0]], [[0, 1]], "of one shape"),
])
def test_bad_rays_are_one_clear_error(origins: list, directions: list, message: str) -> None:
    tree = build("bsp", Scene.from_trimesh(meshes.box(1.0)))
    with pytest.raises(ValueError, match=message):
        tree.intersect_many(np.array(origins, dtype=float), np.array(directions, dtype=float))
    with pytest.raises(ValueError, match="ray 1: t_max must be greater"):
        tree.intersect_many([[0, 0, 0], [0, 0, 0]], [[0, 0, 1], [0, 0, 1]], t_min=[0.0, 1.0], t_max=1.0)
    with pytest.raises(ValueError, match="unknown method 'fast'"):
        tree.intersect_many([[0, 0, 0]], [[0, 0, 1]], method="fast")


@needs_numba
def test_without_numba_the_same_answers() -> None:
    """RAYVIZ_NO_NUMBA=1: the per-ray fallback, and the very same arrays."""
    assert np.array_equal(compiled_arrays("bsp", {"max_prims": 2}), fallback_arrays("bsp", {"max_prims": 2}))
