"""``naive.intersect_many(origins, directions)``: the slide's loop for whole images.

For each ray, ``for each primitive in scene``: ``t = Intersect( ray , primitive )``,
keep the closest (ties to the smaller index, as :func:`raycaster.hit.closer`).
The same hits as the reference ``naive.intersect``, and its one counter:
``primitive_tests`` is the scene's size for every ray.  Compiled (numba) for
3D triangle scenes, the reference one ray at a time otherwise, as for the BVH
(:mod:`raycaster.batch.bvh`).  The baseline the structures are measured against.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from raycaster.batch.dispatch import run, triangle_constants
from raycaster.batch.jit import njit, prange
from raycaster.batch.kernels import dot3, test_triangle
from raycaster.batch.pack import pack_triangles
from raycaster.batch.result import BatchResult
from raycaster.batch.traverse import _closer


@njit(parallel=True)
def trace_many(tris: np.ndarray, origins: np.ndarray, directions: np.ndarray, inverses: np.ndarray,
               t_mins: np.ndarray, t_maxs: np.ndarray, tolerance: float, pad: float, inside: float,
               fused: bool, t_out: np.ndarray, p_out: np.ndarray) -> None:
    """Every ray against every triangle row of ``tris``; writes ``t_out`` (inf on a miss) and ``p_out`` (-1)."""
    for r in prange(origins.shape[0]):
        dx, dy, dz = directions[r, 0], directions[r, 1], directions[r, 2]
        ray = (origins[r, 0], origins[r, 1], origins[r, 2], dx, dy, dz,
               inverses[r, 0], inverses[r, 1], inverses[r, 2], t_mins[r], t_maxs[r], pad)
        parallel = tolerance * math.sqrt(dot3(dx, dy, dz, dx, dy, dz, fused))   # as Triangle computes it
        min_t, first_shape = np.inf, -1                        # { min_t , first_shape } = { inf , NULL }
        for k in range(tris.shape[0]):                          # for each primitive in scene
            t = test_triangle(tris, k, ray, parallel, inside, fused)   # t = Intersect( ray , primitive )
            if t == t and _closer(t, k, min_t, first_shape):    # if( t < min_t )
                min_t, first_shape = t, k
        t_out[r], p_out[r] = min_t, first_shape


def intersect_many(naive: Any, origins: ArrayLike, directions: ArrayLike, t_min: ArrayLike = 0.0,
                   t_max: ArrayLike = np.inf, method: str = "auto") -> BatchResult:
    """Trace many rays against every primitive.

    Parameters and errors are those of :func:`raycaster.batch.bvh.intersect_many`.

    Returns
    -------
    BatchResult
        ``t``, ``primitive`` and ``primitive_tests`` (the scene's size); the other counters are zero.
    """
    return run(naive, origins, directions, t_min, t_max, method, "naive loop",
               lambda o, d, inverses, lo, hi: _compiled_many(naive, o, d, inverses, lo, hi))


def _compiled_many(naive: Any, o: np.ndarray, d: np.ndarray, inverses: np.ndarray, lo_t: np.ndarray,
                   hi_t: np.ndarray) -> BatchResult:
    count = len(o)
    t_out, p_out = np.full(count, np.inf), np.full(count, -1, dtype=np.int64)
    if count and len(naive.scene):
        trace_many(pack_triangles(naive.scene), o, d, inverses, lo_t, hi_t, *triangle_constants(),
                   t_out, p_out)
    zeros = np.zeros(count, dtype=np.int64)
    tests = np.full(count, len(naive.scene), dtype=np.int64)
    return BatchResult(t_out, p_out, zeros, zeros.copy(), tests, zeros.copy(), method="compiled")
