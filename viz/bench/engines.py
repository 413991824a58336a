"""Other ray engines, traced on the benchmark's rays for comparison.

- embreex (Intel Embree's Python binding; the extra ``bench``), float32;
- trimesh's default engine (``trimesh.ray.ray_triangle``, numpy), fed in
  batches of about 2k rays, or it eats memory;
- a numpy brute force: every triangle against one ray at a time (Moller-Trumbore).

Each returns the first hit's triangle per ray (-1 on a miss), its ``t`` where
the engine gives one, and the rays per second it took.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable

import numpy as np
from numpy.typing import NDArray


@dataclass
class EngineRun:
    """What an engine answered on (some of) the rays, and how fast."""

    name: str
    primitive: NDArray[np.int64]
    t: NDArray[np.float64] | None
    rays_per_second: float
    rays: int
    index: NDArray[np.int64] | None = None   # which of the rays it traced (None: all, in order)


def have_embreex() -> bool:
    """True if embreex can be imported."""
    try:
        import embreex.rtcore_scene  # noqa: F401
    except ImportError:
        return False
    return True


def run_embreex(triangles: NDArray[np.float64], origins: NDArray[np.float64], directions: NDArray[np.float64],
                repeats: int = 3) -> EngineRun:
    """Embree through embreex (one call, float32, its own threading): the best of ``repeats``."""
    from embreex import rtcore_scene
    from embreex.mesh_construction import TriangleMesh

    scene = rtcore_scene.EmbreeScene()
    TriangleMesh(scene, np.ascontiguousarray(triangles, dtype=np.float32))
    o = np.ascontiguousarray(origins, dtype=np.float32)
    d = np.ascontiguousarray(directions, dtype=np.float32)
    scene.run(o[:64], d[:64])                      # builds Embree's BVH (not timed as tracing)
    best = np.inf
    result: dict = {}
    for _ in range(repeats):
        start = time.perf_counter()
        result = scene.run(o, d, output=1)
        best = min(best, time.perf_counter() - start)
    primitive = np.asarray(result["primID"], dtype=np.int64)
    t = np.where(primitive >= 0, np.asarray(result["tfar"], dtype=np.float64), np.inf)
    return EngineRun("embreex", primitive, t, len(o) / best, len(o))


def paired_with_embreex(ours: Callable[[], object], triangles: NDArray[np.float64], origins: NDArray[np.float64],
                        directions: NDArray[np.float64], repeats: int = 5) -> tuple[float, float]:
    """``(our rays/s, embreex's rays/s)``: ``ours()`` (tracing every ray) and embreex on the same rays,
    timed in turn, repeat after repeat (a busy spell of the machine falls on both alike), the best of each."""
    from embreex import rtcore_scene
    from embreex.mesh_construction import TriangleMesh

    scene = rtcore_scene.EmbreeScene()
    TriangleMesh(scene, np.ascontiguousarray(triangles, dtype=np.float32))
    o = np.ascontiguousarray(origins, dtype=np.float32)
    d = np.ascontiguousarray(directions, dtype=np.float32)
    scene.run(o[:64], d[:64])                      # builds Embree's BVH (not timed as tracing)
    best_ours, best_theirs = np.inf, np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        scene.run(o, d, output=1)
        best_theirs = min(best_theirs, time.perf_counter() - start)
        start = time.perf_counter()
        ours()
        best_ours = min(best_ours, time.perf_counter() - start)
    return len(o) / best_ours, len(o) / best_theirs


def run_trimesh(vertices: NDArray[np.float64], faces: NDArray[np.int64], origins: NDArray[np.float64],
                directions: NDArray[np.float64], batch: int = 2048) -> EngineRun:
    """``trimesh.ray.ray_triangle.RayMeshIntersector.intersects_first`` in batches of ``batch`` rays."""
    import trimesh
    from trimesh.ray.ray_triangle import RayMeshIntersector

    engine = RayMeshIntersector(trimesh.Trimesh(vertices, faces, process=False))
    found = []
    start = time.perf_counter()
    for first in range(0, len(origins), batch):
        found.append(engine.intersects_first(origins[first:first + batch], directions[first:first + batch]))
    seconds = time.perf_counter() - start
    return EngineRun("trimesh", np.concatenate(found).astype(np.int64), None, len(origins) / seconds,
                     len(origins))


def run_brute_force(triangles: NDArray[np.float64], origins: NDArray[np.float64],
                    directions: NDArray[np.float64]) -> EngineRun:
    """Every triangle against each ray, vectorised over the triangles (numpy)."""
    v1 = triangles[:, 0]
    e1, e2 = triangles[:, 1] - v1, triangles[:, 2] - v1
    primitive = np.full(len(origins), -1, dtype=np.int64)
    t_out = np.full(len(origins), np.inf)
    start = time.perf_counter()
    with np.errstate(divide="ignore", invalid="ignore"):
        for r, (o, d) in enumerate(zip(origins, directions)):
            p = np.cross(d, e2)
            det = np.einsum("ij,ij->i", e1, p)
            inv = 1.0 / det
            s = o - v1
            u = np.einsum("ij,ij->i", s, p) * inv
            q = np.cross(s, e1)
            v = (q @ d) * inv
            t = np.einsum("ij,ij->i", e2, q) * inv
            t = np.where((det != 0) & (u >= 0) & (v >= 0) & (u + v <= 1) & (t >= 0), t, np.inf)
            k = int(np.argmin(t))
            if np.isfinite(t[k]):
                primitive[r], t_out[r] = k, t[k]
    seconds = time.perf_counter() - start
    return EngineRun("numpy brute force", primitive, t_out, len(origins) / seconds, len(origins))


def agreement(ours: NDArray[np.int64], ours_t: NDArray[np.float64], theirs: EngineRun,
              rtol: float = 1e-4) -> tuple[float, float]:
    """The fraction of rays whose first hit agrees: ``(same triangle or both miss,
    same or an equally near triangle)`` (a shared edge can go either way: a tie
    within ``rtol`` in ``t`` counts in the second figure)."""
    n = theirs.rays
    index = theirs.index if theirs.index is not None else np.arange(n)
    mine, mine_t = ours[index], ours_t[index]
    same = mine == theirs.primitive
    tie = same.copy()
    if theirs.t is not None:
        both = (mine >= 0) & (theirs.primitive >= 0) & ~same
        tie[both] = np.isclose(mine_t[both], theirs.t[both], rtol=rtol, atol=0)
    return float(same.mean()) if n else 1.0, float(tie.mean()) if n else 1.0
