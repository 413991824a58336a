"""What every ``intersect_many`` does around its kernel: check the rays, choose
the compiled kernel or the reference, and hand the kernel the arrays it wants.

Each structure's module (:mod:`raycaster.batch.bvh`, ``grid``, ``octree``,
``kdtree``, ``bsp``, ``naive``) supplies only its kernel call; :func:`run`
does the rest, the same way for all of them, so their answers and their
errors agree.
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np
from numpy.typing import ArrayLike

from raycaster.batch.jit import HAVE_NUMBA, dot_mode
from raycaster.batch.pack import triangles_only
from raycaster.batch.result import BatchResult, check_rays
from raycaster.events import CountingRecorder
from raycaster.geometry import Ray, gamma
from raycaster.primitives.base import INSIDE_TOLERANCE, PARALLEL_TOLERANCE

#: The values of ``method``.
METHODS = ("auto", "compiled", "reference")

#: A kernel call: ``(origins, directions, inverses, t_min, t_max)`` in, the result out.
Kernel = Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray], BatchResult]


def compiled_path(structure: Any) -> bool:
    """True if ``structure.intersect_many`` traces with its compiled kernel:
    numba is there, its rounding is reproduced, and the scene is 3D triangles."""
    return HAVE_NUMBA and dot_mode() is not None and structure.scene.dim == 3 and triangles_only(structure.scene)


def inverses_of(d: np.ndarray) -> np.ndarray:
    """``1 / d`` per component as :class:`~raycaster.geometry.Ray` computes it (inf where ``d`` is 0)."""
    with np.errstate(divide="ignore", over="ignore"):  # 1/d of a subnormal d is inf
        return np.where(d != 0.0, 1.0 / np.where(d != 0.0, d, 1.0), np.inf)


def writable(*arrays: np.ndarray) -> tuple[np.ndarray, ...]:
    """The arrays as writable C arrays (a read-only one, as ``broadcast_to`` gives
    for a single ray, would be one more compiled specialisation of a kernel)."""
    return tuple(np.require(a, requirements="CW") for a in arrays)


def run(structure: Any, origins: ArrayLike, directions: ArrayLike, t_min: ArrayLike, t_max: ArrayLike,
        method: str, traversal: str, kernel: Kernel) -> BatchResult:
    """Trace many rays through ``structure`` with ``kernel``, or with the reference.

    Parameters
    ----------
    structure : Structure
        A built structure.
    origins, directions : (n, dim) array_like
        One ray a row; directions need not be unit length, and must not be zero.
    t_min, t_max : float or (n,) array_like
        Each ray's parameter interval.
    method : {"auto", "compiled", "reference"}
        ``"auto"`` takes the kernel where :func:`compiled_path` allows it;
        ``"reference"`` loops over the rays in Python.
    traversal : str
        What the kernel is called in errors ("k-d tree traversal").
    kernel : callable
        ``kernel(origins, directions, inverses, t_min, t_max)``: checked, writable arrays.

    Raises
    ------
    ValueError
        On a malformed ray (naming the first bad row), an unknown ``method``,
        or ``"compiled"`` where the kernel does not apply.
    """
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r} (expected: {', '.join(METHODS)})")
    scene = structure.scene
    o, d, lo, hi = check_rays(origins, directions, t_min, t_max, scene.dim if len(scene) else None)
    if method == "compiled" and not compiled_path(structure):
        raise ValueError(f"the compiled {traversal} needs numba and a scene of 3D triangles")
    if method == "reference" or not compiled_path(structure) or o.shape[1] != 3:   # 2D rays into an empty scene
        return reference_many(structure, o, d, lo, hi)
    o, d, lo, hi = writable(o, d, lo, hi)
    return kernel(o, d, inverses_of(d), lo, hi)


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
    result = BatchResult.of_counts(t, primitive, counters, method="reference")
    result.cell_visits = counters[:, 4].copy()
    return result


def triangle_constants() -> tuple[float, float, float, bool]:
    """What the kernels' triangle and slab tests take from the reference: the parallel
    tolerance, the slab's rounding bound ``2 gamma(3)``, the inside tolerance, and whether
    dot products are fused (:func:`raycaster.batch.jit.dot_mode`)."""
    return PARALLEL_TOLERANCE, 2.0 * gamma(3), INSIDE_TOLERANCE, dot_mode() == "fma"
