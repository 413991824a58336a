"""The cases :mod:`test_batch` runs every batch traversal on: meshes, rays, soups, and the comparison.

Each structure keeps the cases its own tests had (its meshes and their sizes,
its ray generators); :mod:`test_batch` runs the same checks over all of them.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path
from typing import Any, Callable

import numpy as np
import trimesh
from hypothesis import strategies as st

from raycaster import Scene, Triangle, meshes
from raycaster.batch import BatchResult, check_rays, compiled_path, reference_many
from raycaster.structures import Structure

from strategies import points, rays

FIELDS = ("t", "primitive", "node_visits", "box_tests", "cell_visits", "primitive_tests", "early_exits")
Rays = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]


def ids(variants: tuple[dict[str, Any], ...] | list[dict[str, Any]]) -> list[str]:
    """Test ids of build variants: ``"default"``, ``"max_prims=2"``..."""
    return ["-".join(f"{k}={v}" for k, v in params.items()) or "default" for params in variants]


def assert_equals_reference(structure: Structure, rays_: Rays, result: BatchResult, method: str | None = None) -> None:
    """``result`` ran ``method`` (default: compiled where :func:`compiled_path` says so) and every
    field equals the reference's, ray for ray (the first difference is named)."""
    origins, directions, t_min, t_max = rays_
    assert result.method == (method or ("compiled" if compiled_path(structure) else "reference"))
    expected = reference_many(structure, *check_rays(origins, directions, t_min, t_max, None))
    for name in FIELDS:
        got, want = getattr(result, name), getattr(expected, name)
        bad = np.flatnonzero(got != want)
        assert not len(bad), (f"{structure.kind} {structure.params}, ray {bad[0]} ({origins[bad[0]].tolist()} -> "
                              f"{directions[bad[0]].tolist()}): {name} {got[bad[0]]} != {want[bad[0]]}")


def trace(structure: Structure, rays_: Rays, method: str | None = None) -> BatchResult:
    """``structure.intersect_many`` of the rays, compared field by field with the reference."""
    result = structure.intersect_many(*rays_)
    assert_equals_reference(structure, rays_, result, method)
    return result


def as_rays(origins: np.ndarray, directions: np.ndarray, t_min: Any = 0.0, t_max: Any = np.inf) -> Rays:
    """Four arrays of one length."""
    n = len(origins)
    return (np.asarray(origins, dtype=float), np.asarray(directions, dtype=float),
            np.broadcast_to(np.asarray(t_min, dtype=float), (n,)).copy(),
            np.broadcast_to(np.asarray(t_max, dtype=float), (n,)).copy())


# Rays at a mesh ---------------------------------------------------------------

def bvh_mesh_rays(mesh: trimesh.Trimesh, count: int, seed: int) -> Rays:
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
    return as_rays(np.concatenate(origins), np.concatenate(directions))


def tree_mesh_rays(mesh: trimesh.Trimesh, count: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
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


def kdtree_plane_rays(tree: Any, rng: np.random.Generator, count: int = 4) -> tuple[np.ndarray, np.ndarray]:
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


def bsp_plane_rays(tree: Any, rng: np.random.Generator, count: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """Rays starting on splitting planes (half of them lying in the plane), and
    rays along triangle edges from a vertex (in the triangle's plane, through vertices)."""
    origins, directions = [], []
    for node in [n for n in tree.nodes() if n.plane is not None][:12]:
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


def tree_rays(plane_rays: Callable[..., tuple[np.ndarray, np.ndarray]], count: int) -> Callable[..., Rays]:
    """:func:`tree_mesh_rays`, then rays on the tree's planes, a quarter with a finite ``t_max``."""

    def make(mesh: trimesh.Trimesh, seed: int, tree: Any) -> Rays:
        origins, directions = tree_mesh_rays(mesh, count, seed)
        rng = np.random.default_rng(seed)
        on_planes = plane_rays(tree, rng)
        origins, directions = np.concatenate([origins, on_planes[0]]), np.concatenate([directions, on_planes[1]])
        t_max = np.where(np.arange(len(origins)) % 4 == 1, rng.uniform(0.5, 3.0, len(origins)), np.inf)
        return as_rays(origins, directions, 0.0, t_max)

    return make


def cell_mesh_rays(mesh: trimesh.Trimesh, count: int, seed: int) -> Rays:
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


def corner_rays(corners: np.ndarray, rng: np.random.Generator) -> Rays:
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


#: Per structure: its meshes, and the rays it is traced with, ``rays(mesh, seed, structure)``.
MESH_CASES: dict[str, tuple[dict[str, Callable[[], trimesh.Trimesh]], Callable[..., Rays]]] = {
    "bvh": ({"icosphere": lambda: meshes.icosphere(2), "torus": lambda: meshes.torus(1.0, 16),
             "box": lambda: meshes.box(1.0), "soup": lambda: meshes.soup(300, size=0.2, seed=3)},
            lambda mesh, seed, _: bvh_mesh_rays(mesh, 40, seed)),
    "kdtree": ({"icosphere": lambda: meshes.icosphere(2), "displaced": lambda: meshes.displaced_icosphere(2),
                "torus": lambda: meshes.torus(1.0, 16), "box": lambda: meshes.box(1.0),
                "soup": lambda: meshes.soup(300, size=0.2, seed=3)},
               tree_rays(kdtree_plane_rays, 40)),
    "bsp": ({"icosphere": lambda: meshes.icosphere(1), "displaced": lambda: meshes.displaced_icosphere(1, noise=0.05),
             "torus": lambda: meshes.torus(1.0, 10), "box": lambda: meshes.box(1.0),
             "soup": lambda: meshes.soup(150, size=0.2, seed=3)},
            tree_rays(bsp_plane_rays, 30)),
}
CELL_MESHES = {"icosphere": lambda: meshes.icosphere(2), "displaced": lambda: meshes.displaced_icosphere(2),
               "torus": lambda: meshes.torus(1.0, 12), "box": lambda: meshes.box(1.0),
               "soup": lambda: meshes.soup(200, size=0.2, seed=3)}
MESH_CASES["grid"] = MESH_CASES["octree"] = (CELL_MESHES, lambda mesh, seed, _: cell_mesh_rays(mesh, 30, seed))


# Triangle soups and their rays ---------------------------------------------------

@st.composite
def triangle_soups(draw: st.DrawFn, coord: st.SearchStrategy, methods: tuple[str, ...] = ("area",),
                   flat: bool = False) -> Scene:
    """Up to 12 triangles (each with a method of ``methods``); ``flat``: all in the plane z = 0."""
    point = st.tuples(coord, coord, st.just(0.0)) if flat else points(3, coord)
    tri = st.builds(lambda a, b, c, m: Triangle(a, b, c, method=m), point, point, point, st.sampled_from(methods))
    return Scene(draw(st.lists(tri, min_size=0, max_size=12)))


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


@st.composite
def tree_ray_batches(draw: st.DrawFn, coord: st.SearchStrategy, finite: bool = True) -> Rays:
    """Up to 6 rays with their ``t_min``; ``finite``: every other one ends at a drawn ``t_max``."""
    drawn = draw(st.lists(rays(3, coord), min_size=1, max_size=6))
    t_max = np.full(len(drawn), np.inf)
    if finite:
        t_max = np.where(np.arange(len(drawn)) % 2, draw(st.sampled_from([0.75, 2.0, 5.0])), np.inf)
    return as_rays(np.array([r.origin for r in drawn]), np.array([r.direction for r in drawn]),
                   np.array([r.t_min for r in drawn]), t_max)


#: Per structure: ``(examples, triangle methods, rays(coord))`` of its soups.
SOUP_CASES: dict[str, tuple[int, tuple[str, ...], Callable[[st.SearchStrategy], st.SearchStrategy]]] = {
    "bvh": (15, ("area",), lambda coord: tree_ray_batches(coord, finite=False)),
    "kdtree": (12, ("area", "area", "moller"), tree_ray_batches),
    "bsp": (12, ("area", "area", "moller"), tree_ray_batches),
    "grid": (12, ("area",), ray_batches),
    "octree": (12, ("area",), ray_batches),
}


def fallback_arrays(kind: str, params: dict, segments: int) -> np.ndarray:
    """What ``intersect_many`` gives with ``RAYVIZ_NO_NUMBA=1`` (the reference, ray after ray),
    on a torus and its camera rays: one column a field of :data:`FIELDS`."""
    code = (
        "import numpy as np, sys\n"
        "from raycaster import Scene, build, meshes\n"
        "from raycaster.batch import compiled_path\n"
        "from raycaster.camera import Camera, primary_rays\n"
        f"scene = Scene.from_trimesh(meshes.torus(1.0, {segments}))\n"
        f"tree = build({kind!r}, scene, **{params!r})\n"
        "r = tree.intersect_many(*primary_rays(Camera.fit(scene.bounds), 8, 6))\n"
        "assert not compiled_path(tree) and r.method == 'reference', r.method\n"
        f"np.save(sys.argv[1], np.column_stack([getattr(r, f) for f in {FIELDS!r}]))\n"
    )
    out = Path(os.environ.get("TMPDIR", "/tmp")) / f"rayviz-no-numba-{kind}-{os.getpid()}.npy"
    subprocess.run([sys.executable, "-c", code, str(out)], check=True, env={**os.environ, "RAYVIZ_NO_NUMBA": "1"},
                   cwd=Path(__file__).resolve().parent.parent)
    arrays = np.load(out)
    out.unlink()
    return arrays
