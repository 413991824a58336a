"""Vectorised traversals for whole images: the same answers and counters as the
reference ``intersect``, ray for ray, many rays a call.

>>> from raycaster.batch import intersect_many, BatchResult   # doctest: +SKIP
>>> result = bvh.intersect_many(origins, directions)           # doctest: +SKIP

numba (the optional extra ``fast``) compiles the BVH's traversal; without it
the same results come from the reference, one ray at a time.
"""

from raycaster.batch.bvh import compiled_path, intersect_many, reference_many
from raycaster.batch.jit import HAVE_NUMBA
from raycaster.batch.result import BatchResult, check_rays

__all__ = ["BatchResult", "HAVE_NUMBA", "check_rays", "compiled_path", "intersect_many", "reference_many"]
