"""Compile the numba kernels once, ahead of the first real mesh (``make setup`` runs this).

The builders and the batch traversal compile their kernels on first use and
cache them on disk (``cache=True``): a fresh clone's first big build would
otherwise pay about a minute of compiling.  This builds every structure once
over a small mesh big enough to take the compiled paths, and casts a few rays
through each, so the cache is warm before anyone waits for it::

    python -m raycaster.warmup

Without numba it does nothing (the same code then runs as plain Python).
"""

from __future__ import annotations

import sys
import time

import numpy as np

from raycaster import meshes
from raycaster.batch.jit import HAVE_NUMBA
from raycaster.scene import Scene
from raycaster.structures import build

#: Each structure with the parameters whose kernels differ.
BUILDS: tuple[tuple[str, dict[str, object]], ...] = (
    ("bvh", {}), ("bvh", {"split": "sah", "stop": "sah", "leaf_size": 8}), ("bvh", {"split": "median"}),
    ("bvh", {"ordering": False}), ("grid", {}), ("octree", {}), ("kdtree", {}), ("kdtree", {"split": "sah"}),
    ("bsp", {}), ("naive", {}),
)


def warm_up(out: object = sys.stderr) -> float:
    """Build and trace every structure once over a 1,280-triangle mesh; returns the seconds it took."""
    start = time.perf_counter()
    if not HAVE_NUMBA:
        return 0.0
    scene = Scene.from_trimesh(meshes.displaced_icosphere(3))
    rays = np.random.default_rng(0).normal(size=(64, 3))
    origins = np.tile([0.0, 0.0, 3.0], (64, 1))
    for kind, params in BUILDS:
        structure = build(kind, scene, **params)
        structure.intersect_many(origins, rays - origins)
        print(f"rayviz warm-up: {kind} {params or ''} compiled ({time.perf_counter() - start:.0f} s so far)",
              file=out, flush=True)
    return time.perf_counter() - start


if __name__ == "__main__":
    print(f"rayviz warm-up: done in {warm_up():.0f} s", file=sys.stderr)
