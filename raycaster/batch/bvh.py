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

from raycaster.batch.jit import HAVE_NUMBA, dot_mode
from raycaster.batch.pack import pack, triangles_only
from raycaster.batch.result import BatchResult, check_rays
from raycaster.events import CountingRecorder
from raycaster.geometry import Ray, gamma
from raycaster.primitives.base import INSIDE_TOLERANCE, PARALLEL_TOLERANCE


def compiled_path(bvh: Any) -> bool:
    """True if :func:`intersect_many` traces ``bvh`` with the compiled kernel."""
    return HAVE_NUMBA and dot_mode() is not None and bvh.scene.dim == 3 and triangles_only(bvh.scene)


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
    if method not in ("auto", "compiled", "reference"):
        raise ValueError(f"unknown method {method!r} (expected: auto, compiled, reference)")
    o, d, lo_t, hi_t = check_rays(origins, directions, t_min, t_max, bvh.scene.dim if len(bvh.scene) else None)
    if method == "compiled" and not compiled_path(bvh):
        raise ValueError("the compiled BVH traversal needs numba and a scene of 3D triangles")
    if method == "reference" or not compiled_path(bvh) or o.shape[1] != 3:   # 2D rays into an empty scene
        return reference_many(bvh, o, d, lo_t, hi_t)
    lo_t, hi_t = lo_t.copy(), hi_t.copy()   # writable: one compiled specialisation, not two
    return _compiled_many(bvh, o, d, lo_t, hi_t)


def _compiled_many(bvh: Any, o: np.ndarray, d: np.ndarray, t_min: np.ndarray, t_max: np.ndarray) -> BatchResult:
    from raycaster.batch.traverse import trace_many

    packed = pack(bvh)
    count = len(o)
    fused = dot_mode() == "fma"
    with np.errstate(divide="ignore", over="ignore"):  # as Ray does: 1/d of a subnormal d is inf
        inverses = np.where(d != 0.0, 1.0 / np.where(d != 0.0, d, 1.0), np.inf)
    t_out = np.empty(count)
    p_out = np.empty(count, dtype=np.int64)
    counts = np.zeros((count, 4), dtype=np.int64)
    if count:
        trace_many(packed.arrays(), bool(bvh.params["ordering"]), o, d, inverses, t_min, t_max, PARALLEL_TOLERANCE,
                   2.0 * gamma(3), INSIDE_TOLERANCE, fused, packed.depth, packed.max_children,
                   t_out, p_out, counts)
    return BatchResult(t_out, p_out, counts[:, 0].copy(), counts[:, 1].copy(), counts[:, 2].copy(),
                       counts[:, 3].copy(), method="compiled")


def reference_many(structure: Any, origins: np.ndarray, directions: np.ndarray, t_min: np.ndarray,
                   t_max: np.ndarray) -> BatchResult:
    """The reference ``intersect`` with a :class:`CountingRecorder`, ray after ray
    (any structure; checked arrays as :func:`~raycaster.batch.result.check_rays` returns)."""
    count = len(origins)
    t = np.full(count, np.inf)
    primitive = np.full(count, -1, dtype=np.int64)
    counters = np.zeros((count, 5), dtype=np.int64)
    for r in range(count):
        recorder = CountingRecorder()
        hit = structure.intersect(Ray(origins[r], directions[r], float(t_min[r]), float(t_max[r])), recorder)
        if hit is not None:
            t[r], primitive[r] = hit.t, hit.primitive
        c = recorder.counters
        counters[r] = (c.node_visits, c.box_tests, c.primitive_tests, c.early_exits, c.cell_visits)
    return BatchResult(t, primitive, *(counters[:, k].copy() for k in range(4)), method="reference",
                       cell_visits=counters[:, 4].copy())
