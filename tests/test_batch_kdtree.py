"""The batch k-d tree traversal answers and counts exactly like the reference, ray for ray.

Every build variant, meshes and triangle soups, rays along the axes, rays
starting on or lying in a split plane, through vertices and edges, with a
finite ``t_max``: the compiled result equals, field for field, what
``kdtree.intersect(ray, CountingRecorder())`` returns and counts
(:func:`raycaster.batch.bvh.reference_many`).
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import trimesh
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from raycaster import CountingRecorder, Ray, Scene, Sphere, Triangle, build, meshes
from raycaster.batch import HAVE_NUMBA, BatchResult, reference_many
from raycaster.batch import compiled_path
from raycaster.batch.result import check_rays
from raycaster.camera import Camera, primary_rays
from raycaster.structures import structure_class

from strategies import floats, lattice, points, rays, scenes

VARIANTS = structure_class("kdtree").variants
IDS = ["-".join(f"{k}={v}" for k, v in params.items()) or "default" for params in VARIANTS]
FIELDS = ("t", "primitive", "node_visits", "box_tests", "cell_visits", "primitive_tests", "early_exits")
needs_numba = pytest.mark.skipif(not HAVE_NUMBA, reason="numba (extra 'fast') is not installed")


def assert_equals_reference(tree: Any, origins: np.ndarray, directions: np.ndarray, t_min: object = 0.0,
                            t_max: object = np.inf, compiled: bool = True) -> BatchResult:
    """``tree.intersect_many`` equals the reference in every field, ray for ray (and ran compiled)."""
    result = tree.intersect_many(origins, directions, t_min, t_max)
    if compiled and HAVE_NUMBA:
        assert result.method == "compiled"
    expected = reference_many(tree, *check_rays(origins, directions, t_min, t_max, 3))
    for name in FIELDS:
        got, want = getattr(result, name), getattr(expected, name)
        bad = np.flatnonzero(got != want)
        assert not len(bad), (f"{tree.kind} {tree.params}: ray {bad[0]} ({origins[bad[0]]} -> {directions[bad[0]]}): "
                              f"{name} {got[bad[0]]} != {want[bad[0]]}")
    return result


def mesh_rays(mesh: trimesh.Trimesh, count: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Rays from outside toward (jittered) vertices, from the centre exactly through
    vertices and edge midpoints, and along the axes (exact zero components)."""
    rng = np.random.default_rng(seed)
    center, radius = mesh.bounds.mean(axis=0), float(np.linalg.norm(mesh.extents))
    outside = center + radius * rng.normal(size=(count, 3))
    targets = mesh.vertices[rng.integers(0, len(mesh.vertices), count)] + 0.05 * rng.normal(size=(count, 3))
    edges = mesh.edges_unique[:: max(1, len(mesh.edges_unique) // 12)]
    through = np.concatenate([mesh.vertices[:: max(1, len(mesh.vertices) // 12)],
                              mesh.vertices[edges].mean(axis=1)])
    axis = np.zeros((12, 3))
    axis[np.arange(12), np.arange(12) % 3] = np.where(np.arange(12) % 2, -1.0, 1.0)
    starts = center + 0.3 * radius * rng.normal(size=(12, 3))     # inside the scene, and from outside
    starts[6:] -= 2 * radius * axis[6:]
    origins = np.concatenate([outside, np.repeat(center[None], len(through), axis=0), starts])
    return origins, np.concatenate([targets - outside, through - center, axis])


def plane_rays(tree: Any, rng: np.random.Generator, count: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """Rays starting on split planes, some lying in them (a zero component along the axis)."""
    lo, hi = tree.scene.bounds.lo, tree.scene.bounds.hi
    origins, directions = [], []
    for step in tree.build_steps()[:12]:
        o = rng.uniform(lo, hi, (count, 3))
        o[:, step.axis] = step.position
        d = rng.normal(size=(count, 3))
        d[: count // 2, step.axis] = 0.0
        d[0] = 0.0
        d[0, (step.axis + 1) % 3] = 1.0         # in the plane, along an axis
        origins.append(o)
        directions.append(d)
    if not origins:
        return np.zeros((0, 3)), np.zeros((0, 3))
    return np.concatenate(origins), np.concatenate(directions)


MESHES = {
    "icosphere": lambda: meshes.icosphere(2),
    "displaced": lambda: meshes.displaced_icosphere(2),
    "torus": lambda: meshes.torus(1.0, 16),
    "box": lambda: meshes.box(1.0),
    "soup": lambda: meshes.soup(300, size=0.2, seed=3),
}


@pytest.fixture(scope="module", params=sorted(MESHES))
def mesh_scene(request: pytest.FixtureRequest) -> tuple[str, trimesh.Trimesh, Scene]:
    mesh = MESHES[request.param]()
    return request.param, mesh, Scene.from_trimesh(mesh)


@needs_numba
@pytest.mark.parametrize("params", VARIANTS, ids=IDS)
def test_meshes_match_reference(params: dict, mesh_scene: tuple[str, trimesh.Trimesh, Scene]) -> None:
    name, mesh, scene = mesh_scene
    tree = build("kdtree", scene, **params)
    origins, directions = mesh_rays(mesh, 40, seed=len(name))
    rng = np.random.default_rng(len(name))
    on_planes = plane_rays(tree, rng)
    origins, directions = np.concatenate([origins, on_planes[0]]), np.concatenate([directions, on_planes[1]])
    t_max = np.where(np.arange(len(origins)) % 4 == 1, rng.uniform(0.5, 3.0, len(origins)), np.inf)
    result = assert_equals_reference(tree, origins, directions, t_max=t_max)
    assert (result.primitive >= 0).any() and (result.primitive < 0).any()


@needs_numba
def test_camera_rays_t_min_and_many_chunks() -> None:
    """A whole (small) image, more rays than one thread's chunk; some rays start inside the mesh."""
    scene = Scene.from_trimesh(meshes.displaced_icosphere(3))
    tree = build("kdtree", scene, split="sah")
    origins, directions = primary_rays(Camera.fit(scene.bounds), 32, 24)
    t_min = np.where(np.arange(len(origins)) % 3 == 0, 2.5, 0.0)
    result = assert_equals_reference(tree, origins, directions, t_min=t_min)
    assert result.early_exits.sum() > 0 and result.primitive.max() >= 0


def _triangle_scene(draw: st.DrawFn, coord: st.SearchStrategy) -> Scene:
    tri = st.builds(lambda a, b, c, m: Triangle(a, b, c, method=m), points(3, coord), points(3, coord),
                    points(3, coord), st.sampled_from(["area", "area", "moller"]))
    return Scene(draw(st.lists(tri, min_size=0, max_size=12)))


@needs_numba
@pytest.mark.parametrize("coord", ["lattice", "floats"])
@pytest.mark.parametrize("params", VARIANTS, ids=IDS)
@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_triangle_soups_match_reference(params: dict, coord: str, data: st.DataObject) -> None:
    """Dyadic coordinates (rays through edges and corners, on split planes, exact ties), then random floats."""
    values = lattice if coord == "lattice" else floats
    scene = _triangle_scene(data.draw, values)
    ray_list = data.draw(st.lists(rays(3, values), min_size=1, max_size=6))
    tree = build("kdtree", scene, **params)
    origins = np.array([r.origin for r in ray_list])
    directions = np.array([r.direction for r in ray_list])
    t_min = np.array([r.t_min for r in ray_list])
    t_max = np.where(np.arange(len(ray_list)) % 2, data.draw(st.sampled_from([0.75, 2.0, 5.0])), np.inf)
    assert_equals_reference(tree, origins, directions, t_min, t_max, compiled=compiled_path(tree))


@needs_numba
@pytest.mark.parametrize("params", VARIANTS, ids=IDS)
def test_flat_and_axis_aligned_scenes(params: dict) -> None:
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
        tree = build("kdtree", Scene(shapes), **params)
        assert_equals_reference(tree, origins, directions)


@needs_numba
def test_empty_scene_and_one_triangle() -> None:
    origins, directions = np.array([[0, 0, -5.0], [0.2, 0.2, 1]]), np.array([[0, 0, 1.0], [0, 0, -1.0]])
    empty = build("kdtree", Scene([]))
    result = assert_equals_reference(empty, origins, directions)
    flat = empty.intersect_many(origins[:, :2], directions[:, :2] + 1.0)   # an empty scene takes 2D rays too
    assert flat.method == "reference" and (flat.primitive == -1).all() and (flat.node_visits == 0).all()
    assert (result.primitive == -1).all() and (result.box_tests == 1).all() and (result.node_visits == 0).all()
    one = build("kdtree", Scene([Triangle((0, 0, 0), (1, 0, 0), (0, 1, 0))]))
    result = assert_equals_reference(one, origins, directions)
    assert result.primitive.tolist() == [0, 0] and result.t.tolist() == [5.0, 1.0]


def test_spheres_and_2d_scenes_fall_back_to_the_reference() -> None:
    spheres = build("kdtree", Scene([Sphere((0, 0, 0), 1.0), Triangle((2, 0, 0), (3, 0, 0), (2, 1, 0))]))
    origins, directions = np.array([[0, 0, -5.0], [2.2, 0.2, -1]]), np.array([[0, 0, 1.0], [0, 0, 1.0]])
    result = assert_equals_reference(spheres, origins, directions, compiled=False)
    assert result.method == "reference" and result.primitive.tolist() == [0, 1]
    with pytest.raises(ValueError, match="needs numba and a scene of 3D triangles"):
        spheres.intersect_many(origins, directions, method="compiled")


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scene=scenes(2), ray_list=st.lists(rays(2), min_size=1, max_size=4))
def test_2d_scenes_equal_the_reference(scene: Scene, ray_list: list[Ray]) -> None:
    tree = build("kdtree", scene)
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
    scene = Scene.from_trimesh(meshes.torus(1.0, 12))
    tree = build("kdtree", scene, max_prims=2)
    origins, directions = primary_rays(Camera.fit(scene.bounds), 12, 9)
    compiled = tree.intersect_many(origins, directions, method="compiled")
    reference = tree.intersect_many(origins, directions, method="reference")
    assert (compiled.method, reference.method) == ("compiled", "reference")
    for name in FIELDS:
        assert np.array_equal(getattr(compiled, name), getattr(reference, name)), name


@pytest.mark.parametrize("origins,directions,message", [
    ([[0, 0, np.nan]], [[0, 0, 1]], "ray 0: origin"),
    ([[0, 0, 0], [0, 0, 0]], [[0, 0, 1], [0, 0, 0]], "ray 1: direction is the zero vector"),
    ([[0, 0, 0]], [[0, np.inf, 1]], "ray 0: direction"),
    ([[0, 0]], [[0, 1]], "2D rays"),
    ([[0, 0, 0]], [[0, 1]], "of one shape"),
])
def test_bad_rays_are_one_clear_error(origins: list, directions: list, message: str) -> None:
    tree = build("kdtree", Scene.from_trimesh(meshes.icosphere(1)))
    with pytest.raises(ValueError, match=message):
        tree.intersect_many(np.array(origins, dtype=float), np.array(directions, dtype=float))
    with pytest.raises(ValueError, match="ray 0: t_max must be greater"):
        tree.intersect_many([[0, 0, 0]], [[0, 0, 1]], t_min=1.0, t_max=1.0)
    with pytest.raises(ValueError, match="unknown method 'fast'"):
        tree.intersect_many([[0, 0, 0]], [[0, 0, 1]], method="fast")


def fallback_arrays(kind: str, params: dict) -> np.ndarray:
    """What ``intersect_many`` gives with ``RAYVIZ_NO_NUMBA=1`` (the reference, ray after ray),
    on a torus and its camera rays: one column a field of :data:`FIELDS`."""
    code = (
        "import numpy as np, sys\n"
        "from raycaster import Scene, build, meshes\n"
        "from raycaster.camera import Camera, primary_rays\n"
        "scene = Scene.from_trimesh(meshes.torus(1.0, 10))\n"
        f"tree = build({kind!r}, scene, **{params!r})\n"
        "r = tree.intersect_many(*primary_rays(Camera.fit(scene.bounds), 8, 6))\n"
        "assert r.method == 'reference', r.method\n"
        f"np.save(sys.argv[1], np.column_stack([getattr(r, f) for f in {FIELDS!r}]))\n"
    )
    out = Path(os.environ.get("TMPDIR", "/tmp")) / f"rayviz-no-numba-{kind}-{os.getpid()}.npy"
    subprocess.run([sys.executable, "-c", code, str(out)], check=True, env={**os.environ, "RAYVIZ_NO_NUMBA": "1"},
                   cwd=Path(__file__).resolve().parent.parent)
    arrays = np.load(out)
    out.unlink()
    return arrays


def compiled_arrays(kind: str, params: dict) -> np.ndarray:
    """The same rays as :func:`fallback_arrays`, through the compiled kernel."""
    scene = Scene.from_trimesh(meshes.torus(1.0, 10))
    result = build(kind, scene, **params).intersect_many(*primary_rays(Camera.fit(scene.bounds), 8, 6))
    assert result.method == "compiled"
    return np.column_stack([getattr(result, f) for f in FIELDS])


@needs_numba
def test_without_numba_the_same_answers() -> None:
    """RAYVIZ_NO_NUMBA=1: the per-ray fallback, and the very same arrays."""
    assert np.array_equal(compiled_arrays("kdtree", {"split": "sah"}), fallback_arrays("kdtree", {"split": "sah"}))
