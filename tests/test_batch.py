"""The batch BVH traversal answers and counts exactly like the reference, ray for ray.

Every BVH build option, 2D and 3D: the same ``t`` and primitive as
``bvh.intersect(ray, CountingRecorder())`` and the very same counters (node
visits, box tests, primitive tests, early exits).
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import trimesh
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from raycaster import CountingRecorder, Ray, Scene, Sphere, Triangle, build, meshes
from raycaster.batch import HAVE_NUMBA, BatchResult, compiled_path, intersect_many
from raycaster.batch.jit import _fused, _sequential, dot_mode
from raycaster.camera import Camera, primary_rays
from raycaster.structures import structure_class

from strategies import floats, lattice, points, rays, scenes

VARIANTS = structure_class("bvh").variants
IDS = ["-".join(f"{k}={v}" for k, v in params.items()) for params in VARIANTS]
COUNTERS = ("node_visits", "box_tests", "primitive_tests", "early_exits")
needs_numba = pytest.mark.skipif(not HAVE_NUMBA, reason="numba (extra 'fast') is not installed")


def assert_matches_reference(bvh, origins: np.ndarray, directions: np.ndarray,  # type: ignore[no-untyped-def]
                             result: BatchResult, t_min: np.ndarray | None = None) -> None:
    for r in range(len(origins)):
        ray = Ray(origins[r], directions[r], float(t_min[r]) if t_min is not None else 0.0)
        recorder = CountingRecorder()
        hit = bvh.intersect(ray, recorder)
        where = f"ray {r} ({ray.origin.tolist()} -> {ray.direction.tolist()}), {bvh.params}"
        if hit is None:
            assert result.primitive[r] == -1 and math.isinf(result.t[r]), f"{where}: expected a miss"
        else:
            assert result.primitive[r] == hit.primitive, f"{where}: primitive {result.primitive[r]} != {hit.primitive}"
            assert math.isclose(result.t[r], hit.t, rel_tol=1e-9, abs_tol=1e-300), f"{where}: t"
        expected = recorder.counters
        got = result.counters(r)
        for name in COUNTERS:
            assert getattr(got, name) == getattr(expected, name), (
                f"{where}: {name} {getattr(got, name)} != {getattr(expected, name)}")


def _mesh_rays(mesh: trimesh.Trimesh, count: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Rays from outside toward vertices (jittered), from the centre through
    vertices exactly, and axis-parallel rays with exact zero components."""
    rng = np.random.default_rng(seed)
    center, radius = mesh.bounds.mean(axis=0), float(np.linalg.norm(mesh.extents))
    origins = [center + radius * rng.normal(size=(count, 3))]
    targets = mesh.vertices[rng.integers(0, len(mesh.vertices), count)] + 0.05 * rng.normal(size=(count, 3))
    directions = [targets - origins[0]]
    vertices = mesh.vertices[:: max(1, len(mesh.vertices) // 12)]
    origins.append(np.repeat(center[None], len(vertices), axis=0))
    directions.append(vertices - center)
    axis_origins = center + 0.3 * rng.normal(size=(6, 3))
    axis_directions = np.zeros((6, 3))
    axis_directions[np.arange(6), np.arange(6) % 3] = [1, -1, 1, -1, 1, -1]
    axis_origins[np.arange(6), np.arange(6) % 3] = center[np.arange(6) % 3] - 2 * radius * axis_directions[
        np.arange(6), np.arange(6) % 3]
    origins.append(axis_origins)
    directions.append(axis_directions)
    return np.concatenate(origins), np.concatenate(directions)


MESHES = {
    "icosphere": lambda: meshes.icosphere(2),
    "torus": lambda: meshes.torus(1.0, 16),
    "box": lambda: meshes.box(1.0),
    "soup": lambda: meshes.soup(300, size=0.2, seed=3),
}


@pytest.fixture(scope="module", params=sorted(MESHES))
def mesh_scene(request: pytest.FixtureRequest) -> tuple[str, trimesh.Trimesh, Scene]:
    mesh = MESHES[request.param]()
    return request.param, mesh, Scene.from_trimesh(mesh)


@pytest.mark.parametrize("params", VARIANTS, ids=IDS)
def test_meshes_match_reference(params: dict, mesh_scene: tuple[str, trimesh.Trimesh, Scene]) -> None:
    name, mesh, scene = mesh_scene
    bvh = build("bvh", scene, **params)
    origins, directions = _mesh_rays(mesh, 40, seed=len(name))
    result = bvh.intersect_many(origins, directions)
    assert result.method == ("compiled" if compiled_path(bvh) else "reference")
    assert_matches_reference(bvh, origins, directions, result)


@pytest.mark.parametrize("ordering", [True, False])
def test_camera_rays_and_t_min(ordering: bool) -> None:
    scene = Scene.from_trimesh(meshes.displaced_icosphere(2))
    bvh = build("bvh", scene, ordering=ordering, leaf_size=2)
    origins, directions = primary_rays(Camera.fit(scene.bounds), 12, 10)
    t_min = np.where(np.arange(len(origins)) % 3 == 0, 2.5, 0.0)   # some rays start inside the sphere
    result = intersect_many(bvh, origins, directions, t_min=t_min)
    assert_matches_reference(bvh, origins, directions, result, t_min)
    assert (result.primitive >= 0).any() and (result.primitive < 0).any()


def _triangle_scene(draw: st.DrawFn, coord: st.SearchStrategy) -> Scene:
    tri = st.builds(lambda a, b, c: Triangle(a, b, c), points(3, coord), points(3, coord), points(3, coord))
    return Scene(draw(st.lists(tri, min_size=0, max_size=12)))


@pytest.mark.parametrize("coord", ["lattice", "floats"])
@pytest.mark.parametrize("params", VARIANTS, ids=IDS)
@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_triangles_match_reference(params: dict, coord: str, data: st.DataObject) -> None:
    """Dyadic coordinates (rays through edges, corners, flat boxes, exact ties), then random floats."""
    values = lattice if coord == "lattice" else floats
    scene = _triangle_scene(data.draw, values)
    ray_list = data.draw(st.lists(rays(3, values), min_size=1, max_size=6))
    bvh = build("bvh", scene, **params)
    origins = np.array([r.origin for r in ray_list])
    directions = np.array([r.direction for r in ray_list])
    t_min = np.array([r.t_min for r in ray_list])
    assert_matches_reference(bvh, origins, directions, intersect_many(bvh, origins, directions, t_min=t_min),
                             t_min)


@pytest.mark.parametrize("params", VARIANTS, ids=IDS)
@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_2d_scenes_match_reference(params: dict, data: st.DataObject) -> None:
    scene = data.draw(scenes(2))
    ray_list = data.draw(st.lists(rays(2), min_size=1, max_size=4))
    bvh = build("bvh", scene, **params)
    origins = np.array([r.origin for r in ray_list])
    directions = np.array([r.direction for r in ray_list])
    t_min = np.array([r.t_min for r in ray_list])
    assert_matches_reference(bvh, origins, directions, intersect_many(bvh, origins, directions, t_min=t_min),
                             t_min)


@pytest.mark.parametrize("ordering", [True, False])
def test_hand_made_groups_and_moller(ordering: bool) -> None:
    """A hierarchy given by hand: shapes in inner nodes, three children a node."""
    rng = np.random.default_rng(5)
    tris = [Triangle(*rng.uniform(-1, 1, (3, 3)), label=chr(65 + k), method="moller" if k % 2 else "area")
            for k in range(9)]
    scene = Scene(tris)
    groups = ["A", ["B", "C"], [["D"], ["E", "F"], "G"], ["H", ["I"]]]
    bvh = build("bvh", scene, groups=groups, ordering=ordering)
    origins = rng.normal(size=(120, 3)) * 3
    directions = rng.uniform(-1, 1, (120, 3)) - origins / 3
    assert_matches_reference(bvh, origins, directions, bvh.intersect_many(origins, directions))


def test_spheres_and_empty_scene() -> None:
    spheres = Scene([Sphere((0, 0, 0), 1.0), Triangle((2, 0, 0), (3, 0, 0), (2, 1, 0))])
    bvh = build("bvh", spheres)
    origins, directions = np.array([[0, 0, -5.0], [2.2, 0.2, -1]]), np.array([[0, 0, 1.0], [0, 0, 1.0]])
    result = bvh.intersect_many(origins, directions)
    assert result.method == "reference"
    assert_matches_reference(bvh, origins, directions, result)
    for ordering in (True, False):
        empty = build("bvh", Scene([]), ordering=ordering)
        result = empty.intersect_many(origins, directions)
        assert_matches_reference(empty, origins, directions, result)


@pytest.mark.parametrize("origins,directions,message", [
    ([[0, 0, np.nan]], [[0, 0, 1]], "ray 0: origin"),
    ([[0, 0, 0], [0, 0, 0]], [[0, 0, 1], [0, 0, 0]], "ray 1: direction is the zero vector"),
    ([[0, 0, 0]], [[0, np.inf, 1]], "ray 0: direction"),
    ([[0, 0]], [[0, 1]], "2D rays"),
    ([[0, 0, 0]], [[0, 1]], "of one shape"),
])
def test_bad_rays_are_one_clear_error(origins: list, directions: list, message: str) -> None:
    bvh = build("bvh", Scene.from_trimesh(meshes.icosphere(1)))
    with pytest.raises(ValueError, match=message):
        bvh.intersect_many(np.array(origins, dtype=float), np.array(directions, dtype=float))
    with pytest.raises(ValueError, match="t_max must be greater"):
        intersect_many(bvh, [[0, 0, 0]], [[0, 0, 1]], t_min=1.0, t_max=1.0)


def test_dot_mode_is_what_numpy_does() -> None:
    rng = np.random.default_rng(1)
    a, b = rng.normal(size=(50, 3)), rng.normal(size=(50, 3))
    rounding = {"fma": _fused, "seq": _sequential}[dot_mode() or "seq"]
    assert all(float(np.dot(x, y)) == rounding(x, y) for x, y in zip(a, b))


@needs_numba
def test_without_numba_the_same_answers() -> None:
    """RAYVIZ_NO_NUMBA=1: the per-ray fallback, and the very same arrays."""
    code = (
        "import numpy as np, sys\n"
        "from raycaster import Scene, build, meshes\n"
        "from raycaster.batch import compiled_path\n"
        "from raycaster.camera import Camera, primary_rays\n"
        "scene = Scene.from_trimesh(meshes.torus(1.0, 12))\n"
        "bvh = build('bvh', scene)\n"
        "o, d = primary_rays(Camera.fit(scene.bounds), 8, 6)\n"
        "r = bvh.intersect_many(o, d)\n"
        "assert not compiled_path(bvh) and r.method == 'reference'\n"
        "np.save(sys.argv[1], np.column_stack([r.t, r.primitive, r.node_visits, r.box_tests,"
        " r.primitive_tests, r.early_exits]))\n"
    )
    out = Path(os.environ.get("TMPDIR", "/tmp")) / f"rayviz-no-numba-{os.getpid()}.npy"
    env = {**os.environ, "RAYVIZ_NO_NUMBA": "1"}
    subprocess.run([sys.executable, "-c", code, str(out)], check=True, env=env,
                   cwd=Path(__file__).resolve().parent.parent)
    fallback = np.load(out)
    out.unlink()
    scene = Scene.from_trimesh(meshes.torus(1.0, 12))
    bvh = build("bvh", scene)
    r = bvh.intersect_many(*primary_rays(Camera.fit(scene.bounds), 8, 6))
    assert r.method == "compiled"
    compiled = np.column_stack([r.t, r.primitive, r.node_visits, r.box_tests, r.primitive_tests, r.early_exits])
    assert np.array_equal(compiled, fallback)
