"""``bvh.intersect_many(origins, directions)``: the BVH's traversal for whole images.

One call traces many rays and returns, per ray, what the reference
``bvh.intersect(ray, CountingRecorder())`` returns and counts: the same hit
and the same counters, ray for ray (the tests check it on every build option,
in 2D and 3D).

Two paths give those answers:

- compiled (numba, the optional extra ``fast``) for scenes of triangles: an
  explicit stack of frames emulating the reference's recursion
  (:mod:`raycaster.batch.traverse`), each ray on its own, across all cores;
- otherwise the reference itself, one ray at a time (no numba, other shapes,
  or a BLAS whose rounding the kernels do not reproduce).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from raycaster.batch.dispatch import compiled_path, reference_many, run, triangle_constants
from raycaster.batch.pack import pack
from raycaster.batch.result import BatchResult

__all__ = ["compiled_path", "intersect_many", "reference_many"]


def intersect_many(bvh: Any, origins: ArrayLike, directions: ArrayLike, t_min: ArrayLike = 0.0,
                   t_max: ArrayLike = np.inf, method: str = "auto") -> BatchResult:
    """Trace many rays through a BVH.

    Parameters
    ----------
    bvh : BVH
        A built :class:`~raycaster.structures.bvh.BVH` (either ordering).
    origins, directions : (n, dim) array_like
        One ray a row; directions need not be unit length, and must not be zero.
    t_min, t_max : float or (n,) array_like
        Each ray's parameter interval (default ``[0, inf]``).
    method : {"auto", "compiled", "reference"}
        ``"auto"`` takes the compiled kernel where it applies
        (:func:`compiled_path`); ``"reference"`` loops over the rays in Python.

    Returns
    -------
    BatchResult
        ``t`` (inf on a miss), ``primitive`` (-1 on a miss) and the counters.

    Raises
    ------
    ValueError
        On a malformed ray (NaN, infinite, zero direction, ``t_max <= t_min``,
        wrong dimension), naming the first bad row; or an unknown ``method``.
    """
    return run(bvh, origins, directions, t_min, t_max, method, "BVH traversal",
               lambda o, d, inverses, lo, hi: _compiled_many(bvh, o, d, inverses, lo, hi))


def _compiled_many(bvh: Any, o: np.ndarray, d: np.ndarray, inverses: np.ndarray, t_min: np.ndarray,
                   t_max: np.ndarray) -> BatchResult:
    from raycaster.batch.traverse import trace_many

    packed = pack(bvh)
    count = len(o)
    t_out = np.empty(count)
    p_out = np.empty(count, dtype=np.int64)
    counts = np.zeros((count, 4), dtype=np.int64)
    if count:
        trace_many(packed.arrays(), bool(bvh.params["ordering"]), o, d, inverses, t_min, t_max,
                   *triangle_constants(), packed.depth, packed.max_children, t_out, p_out, counts)
    return BatchResult.of_counts(t_out, p_out, counts)


