"""How much each structure saves: mean primitive tests (and node visits, box
tests, cell visits) per ray on 10k small random triangles, against naive.
A count, not a time; build times are reported alongside.

    .venv/bin/python benchmarks/traversal_counts.py [--triangles 10000] [--rays 200]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from raycaster import CountingRecorder, Ray, Scene, build, meshes


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--triangles", type=int, default=10_000)
    parser.add_argument("--rays", type=int, default=200)
    args = parser.parse_args()
    scene = Scene.from_trimesh(meshes.soup(args.triangles, size=0.01, seed=1))
    rng = np.random.default_rng(2)
    origins = 0.5 + 1.5 * rng.normal(size=(args.rays, 3))
    rays = [Ray(o, t - o) for o, t in zip(origins, rng.uniform(0, 1, (args.rays, 3)))]
    print(f"{len(scene)} triangles, {len(rays)} rays; naive tests {len(scene)} primitives per ray")
    print(f"{'structure':<10}{'build s':>9}{'prim tests':>12}{'% of naive':>12}{'max':>7}"
          f"{'nodes':>8}{'boxes':>8}{'cells':>8}{'hits':>6}")
    for kind in ("bvh", "kdtree", "grid", "octree", "bsp"):
        start = time.perf_counter()
        structure = build(kind, scene)
        built = time.perf_counter() - start
        counts, hits = [], 0
        for ray in rays:
            recorder = CountingRecorder()
            hits += structure.intersect(ray, recorder) is not None
            counts.append(recorder.counters)
        tests = np.array([c.primitive_tests for c in counts])
        mean = lambda name: float(np.mean([getattr(c, name) for c in counts]))  # noqa: E731
        print(f"{kind:<10}{built:>9.2f}{tests.mean():>12.1f}{100 * tests.mean() / len(scene):>11.2f}%"
              f"{tests.max():>7}{mean('node_visits'):>8.1f}{mean('box_tests'):>8.1f}{mean('cell_visits'):>8.1f}"
              f"{hits:>6}")


if __name__ == "__main__":
    main()
