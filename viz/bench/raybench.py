"""``rayviz bench``: how the structures scale, and how the batch BVH compares with real engines.

Procedural meshes from 1k to 300k triangles (displaced icospheres, among them
the 81,920-triangle target, and two triangle soups) plus any mesh given; one
256x256 pinhole image of primary rays each.  Per structure and build option:
build time, size, SAH cost, mean/max counters per ray, rays per second on one
thread and on ``--threads`` (every thread numba has unless given; the two timed
in turn, repeat after repeat) and the scaling between them.  On the same rays,
when installed (extra ``bench``): embreex and trimesh's default engine, their
speed, our ratio to them, and how often the first hits agree.

    rayviz bench                     # the table; the log-log plot in out/bench/
    rayviz bench --json > bench.json
    rayviz bench bunny.obj --max-triangles 0   # only the given mesh
    rayviz bench --max-triangles 81920 --threads 2   # up to the anchor mesh: issue 16's figures
"""

from __future__ import annotations

import copy
import math
import os
import time
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np
import trimesh

from viz.bench.engines import (EngineRun, agreement, have_embreex, paired_with_embreex, run_brute_force, run_embreex,
                               run_trimesh)
from raycaster import CountingRecorder, Ray, Scene, build, meshes
from raycaster.batch import compiled_path
from raycaster.batch.memory import packed_bytes
from raycaster.camera import Camera, primary_rays

#: The mesh the issue's targets are measured on.
TARGET = "displaced-icosphere-81920"


@dataclass
class MeshCase:
    """A mesh to benchmark, and whether it is one of the growth series."""

    name: str
    make: Callable[[], trimesh.Trimesh]
    triangles: int
    series: bool = True


def procedural_meshes(max_triangles: int) -> list[MeshCase]:
    """Displaced icospheres of 1,280 to 327,680 triangles and soups of 1k and 10k, up to ``max_triangles``."""
    cases = [MeshCase(f"displaced-icosphere-{20 * 4 ** s}", lambda s=s: meshes.displaced_icosphere(s), 20 * 4 ** s)
             for s in range(3, 8)]
    cases += [MeshCase(f"soup-{n}", lambda n=n: meshes.soup(n, size=0.6 / math.sqrt(n) * 3, seed=1), n, False)
              for n in (1000, 10000)]
    return sorted((c for c in cases if c.triangles <= max_triangles), key=lambda c: c.triangles)


def file_mesh(path: str) -> MeshCase:
    """A mesh file as a benchmark case (``ValueError`` if unreadable)."""
    from viz.export.render import _load_mesh
    from pathlib import Path

    scene = _load_mesh(Path(path))  # validates; the mesh itself is read again below
    mesh = trimesh.load(path, force="mesh")
    return MeshCase(Path(path).name, lambda: mesh, len(scene), False)


def bench_camera(mesh: trimesh.Trimesh, fov: float = 40.0) -> Camera:
    """A camera whose image circle just holds the mesh's bounding sphere."""
    center = (mesh.bounds[0] + mesh.bounds[1]) / 2
    radius = float(np.max(np.linalg.norm(mesh.vertices - center, axis=1)))
    view = np.array([0.5, 0.4, 1.0]) / np.linalg.norm([0.5, 0.4, 1.0])
    return Camera(center + radius / math.sin(math.radians(fov) / 2) * view, center, fov=fov)


def _counters(summary: dict[str, Any], arrays: dict[str, np.ndarray]) -> None:
    for name, values in arrays.items():
        summary[f"{name}_mean"] = float(values.mean()) if len(values) else 0.0
        summary[f"{name}_max"] = int(values.max()) if len(values) else 0


def _best_time(run: Callable[[], Any], repeats: int) -> tuple[float, Any]:
    best, value = np.inf, None
    for _ in range(repeats):
        start = time.perf_counter()
        value = run()
        best = min(best, time.perf_counter() - start)
    return best, value


def bench_batch(kind: str, scene: Scene, params: dict[str, Any], origins: np.ndarray, directions: np.ndarray,
                repeats: int, tree: Any = None, threads: int = 0) -> tuple[dict[str, Any], Any]:
    """One structure and build option: build (unless ``tree`` is the same tree), trace
    every ray with ``intersect_many`` on one thread and on ``threads`` (0: every one
    numba has), count, time, check against the reference."""
    row: dict[str, Any] = {"structure": kind, "params": dict(params)}
    if tree is None:
        start = time.perf_counter()
        structure = build(kind, scene, **params)
        row["build_s"] = time.perf_counter() - start
    else:  # the same tree, the other traversal: ordering does not change the build
        structure = copy.copy(tree)
        structure.params = {**tree.params, "ordering": params["ordering"]}
        row["build_s"] = None
    row["sah_cost"] = structure.sah_cost()
    row.update(structure.stats())
    row["memory_bytes"] = packed_bytes(structure)
    row["path"] = "compiled" if compiled_path(structure) else "reference"
    structure.intersect_many(origins[:64], directions[:64])          # compile (or load the cache) first
    compiled = row["path"] == "compiled"            # the reference runs on one thread, slowly: once
    counts = thread_counts(threads) if compiled else (1,)
    best, result = timed_by_threads(lambda: structure.intersect_many(origins, directions), counts,
                                    repeats if compiled else 1)
    row["threads"] = counts[-1]
    row["rays_per_s_1_thread"] = len(origins) / best[0]
    row["rays_per_s"] = len(origins) / best[-1]
    row["thread_scaling"] = best[0] / best[-1]
    _counters(row, {k: getattr(result, k) for k in ("node_visits", "box_tests", "cell_visits", "primitive_tests",
                                                    "early_exits")})
    row["reference_checked_rays"], row["reference_agrees"] = check_against_reference(structure, origins, directions,
                                                                                     result)
    return row, (structure, result)


def check_against_reference(structure: Any, origins: np.ndarray, directions: np.ndarray, result: Any,
                            count: int = 64) -> tuple[int, bool]:
    """Do the batch hits and counters equal the reference's on ``count`` evenly spaced rays?"""
    rows = np.unique(np.linspace(0, len(origins) - 1, count).astype(int))
    for r in rows:
        recorder = CountingRecorder()
        hit = structure.intersect(Ray(origins[r], directions[r]), recorder)
        if (hit.primitive if hit else -1) != result.primitive[r] or result.counters(int(r)) != recorder.counters:
            return len(rows), False
    return len(rows), True


def thread_counts(threads: int = 0) -> tuple[int, ...]:
    """The thread counts to time: ``(1, threads)`` (0: every thread numba has), or ``(1,)``
    without numba or with a single thread."""
    try:
        import numba
    except ImportError:
        return (1,)
    most = numba.config.NUMBA_NUM_THREADS
    if threads < 0 or threads > most:
        raise ValueError(f"--threads: {threads} is not between 0 and {most} (numba's threads here)")
    threads = threads or most
    return (1,) if threads == 1 else (1, threads)


def timed_by_threads(run: Callable[[], Any], threads: tuple[int, ...], repeats: int) -> tuple[list[float], Any]:
    """The best time of ``run`` on each thread count, the counts interleaved repeat by repeat
    (1, n, 1, n...: a busy spell of the machine falls on both alike); numba's thread count
    is restored after.  Returns the best seconds per count and the last result."""
    best, value = [math.inf] * len(threads), None
    if threads == (1,):
        seconds, value = _best_time(run, repeats)
        return [seconds], value
    import numba

    before = numba.get_num_threads()
    try:
        for _ in range(repeats):
            for k, count in enumerate(threads):
                numba.set_num_threads(count)
                seconds, value = _best_time(run, 1)
                best[k] = min(best[k], seconds)
    finally:
        numba.set_num_threads(before)
    return best, value


def bvh_options(case: MeshCase, given: bool) -> list[dict[str, Any]]:
    """Every build option on the target and on given meshes; the default two elsewhere."""
    if case.name == TARGET or given:
        return [{"split": s, "leaf_size": n, "ordering": o, "stop": "size"} for s in ("sah", "median", "midpoint")
                for n in (1, 4) for o in (True, False)] + [
                {"split": "sah", "leaf_size": 8, "ordering": o, "stop": "sah"} for o in (True, False)]
    return [{"split": "sah", "leaf_size": n, "ordering": True, "stop": "size"} for n in (1, 4)] + [
            {"split": "sah", "leaf_size": 8, "ordering": True, "stop": "sah"}]


def bench_mesh(case: MeshCase, given: bool, size: int, repeats: int, others_max: int, bsp_max: int,
               trimesh_rays: int, brute_rays: int, log: Callable[[str], None], threads: int = 0) -> dict[str, Any]:
    """Everything measured on one mesh."""
    mesh = case.make()
    start = time.perf_counter()
    scene = Scene.from_trimesh(mesh)
    out: dict[str, Any] = {"mesh": case.name, "triangles": len(scene), "series": case.series,
                           "scene_s": time.perf_counter() - start}
    origins, directions = primary_rays(bench_camera(mesh), size, size)
    out["rays"] = len(origins)
    rows, reference = [], None
    trees: dict[tuple[str, int], Any] = {}
    for params in bvh_options(case, given):
        key = (params["split"], params["leaf_size"], params["stop"])
        log(f"{case.name}: bvh {params}")
        row, (bvh, result) = bench_batch("bvh", scene, params, origins, directions, repeats, trees.get(key), threads)
        trees.setdefault(key, bvh)
        rows.append(row)
        if params == {"split": "sah", "leaf_size": 1, "ordering": True, "stop": "size"}:
            reference = result
    out["hit_fraction"] = float((reference.primitive >= 0).mean()) if reference is not None else None
    for kind, params, limit in (("grid", {}, others_max), ("octree", {}, others_max), ("kdtree", {}, others_max),
                                ("kdtree", {"split": "sah"}, others_max), ("bsp", {}, bsp_max)):
        if len(scene) <= limit:
            log(f"{case.name}: {kind} {params or ''}")
            rows.append(bench_batch(kind, scene, params, origins, directions, repeats, threads=threads)[0])
    rows.append({"structure": "naive", "params": {}, "build_s": 0.0, "path": "model: every primitive, every ray",
                 "primitive_tests_mean": float(len(scene)), "primitive_tests_max": len(scene),
                 "node_visits_mean": 0.0, "box_tests_mean": 0.0})
    out["structures"] = rows
    out["engines"] = _engines(case, mesh, scene, origins, directions, reference, trimesh_rays, brute_rays, log)
    if have_embreex() and (case.name == TARGET or given):
        out["paired_embreex"] = _paired(scene, trees, origins, directions, repeats, log)
    return out


#: The trees timed against embreex in turn: the default, and the SAH-stopped one (Embree stops by the SAH too).
PAIRED = {"default (leaf_size=1)": ("sah", 1, "size"), "stop=sah (leaf_size=8)": ("sah", 8, "sah")}


def _paired(scene: Scene, trees: dict[tuple[str, int, str], Any], origins: np.ndarray, directions: np.ndarray,
            repeats: int, log: Callable[[str], None]) -> list[dict[str, Any]]:
    """Each tree of :data:`PAIRED` (ordering, one thread) and embreex timed in turn on the same rays."""
    import numba

    rows = []
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        for label, key in PAIRED.items():
            tree = trees.get(key)
            if tree is None or not compiled_path(tree):
                continue
            log(f"{label} BVH and embreex in turn, one thread")
            structure = copy.copy(tree)
            structure.params = {**tree.params, "ordering": True}
            ours, theirs = paired_with_embreex(lambda: structure.intersect_many(origins, directions),
                                               np.asarray(scene.triangles), origins, directions, max(repeats, 5))
            rows.append({"tree": label, "params": dict(structure.params), "rays_per_s_1_thread": ours,
                         "embreex_rays_per_s": theirs, "ratio": ours / theirs})
    finally:
        numba.set_num_threads(before)
    return rows


def _engines(case: MeshCase, mesh: trimesh.Trimesh, scene: Scene, origins: np.ndarray, directions: np.ndarray,
             reference: Any, trimesh_rays: int, brute_rays: int, log: Callable[[str], None]) -> list[dict[str, Any]]:
    triangles = np.asarray(scene.triangles)   # (m, 3, 3): a mesh scene holds them as one array
    runs: list[EngineRun] = []
    if have_embreex():
        log(f"{case.name}: embreex")
        runs.append(run_embreex(triangles, origins, directions))
    wanted = case.name == TARGET or not case.series
    for name, count in (("trimesh", trimesh_rays), ("numpy brute force", brute_rays)):
        if not (count and wanted):
            continue
        # Rays spread over the whole image (its first rows would be mostly misses).
        index = np.unique(np.linspace(0, len(origins) - 1, min(count, len(origins))).astype(np.int64))
        log(f"{case.name}: {name} ({len(index)} rays spread over the image)")
        try:
            if name == "trimesh":
                faces = np.arange(3 * len(triangles)).reshape(-1, 3)
                run = run_trimesh(triangles.reshape(-1, 3), faces, origins[index], directions[index])
            else:
                run = run_brute_force(triangles, origins[index], directions[index])
        except ImportError as error:  # trimesh's default engine needs rtree (extra `bench`)
            log(f"{case.name}: {name} skipped ({error})")
            continue
        run.index = index
        runs.append(run)
    engines = []
    for run in runs:
        same, tie = agreement(reference.primitive, reference.t, run)
        engines.append({"engine": run.name, "rays": run.rays, "rays_per_s": run.rays_per_second,
                        "agree_same_triangle": same, "agree_or_tie": tie})
    return engines


def cpu_info() -> dict[str, Any]:
    """What machine the figures come from."""
    info: dict[str, Any] = {"cpus": os.cpu_count()}
    try:
        import numba

        info["numba"] = numba.__version__
        info["numba_threads"] = numba.get_num_threads()
        info["numba_threading_layer"] = numba.config.THREADING_LAYER
    except ImportError:
        info["numba"] = None
    try:
        import embreex

        info["embreex"] = getattr(embreex, "__version__", "installed")
    except ImportError:
        info["embreex"] = None
    return info
