"""``bsp.intersect_many(origins, directions)``: the BSP tree's ray query for whole images.

One call traces many rays and returns, per ray, what the reference
``bsp.intersect(ray, CountingRecorder())`` (the lecture's ``RayTreeIntersect``)
returns and counts: the same hit, node visits and primitive tests, ray for ray
(the tests check it on every build variant and on planes given by hand).

Two paths give those answers:

- compiled (numba, the optional extra ``fast``) for scenes of 3D triangles:
  the recursion as a loop with a stack of far children
  (:mod:`raycaster.batch.bsp_traverse`), each ray on its own, across all cores;
- otherwise the reference itself, one ray at a time
  (:func:`raycaster.batch.bvh.reference_many`).
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from raycaster.batch.dispatch import compiled_path, run
from raycaster.batch.jit import dot_mode
from raycaster.batch.pack import pack_triangles
from raycaster.batch.result import BatchResult
from raycaster.primitives.base import INSIDE_TOLERANCE, PARALLEL_TOLERANCE

__all__ = ["PackedBSP", "compiled_path", "intersect_many", "pack"]


@dataclass(frozen=True, eq=False)
class PackedBSP:
    """A BSP tree as the arrays the kernel reads.

    Attributes
    ----------
    info : (nodes, 4) int ndarray
        Per node (the tree's own ids): its left and right children (-1 for a
        cell, a leaf) and a cell's shapes as rows ``info[k, 2]:info[k, 3]`` of ``triangles``.
    planes : (nodes, 4) float ndarray
        Each inner node's plane ``<p, n> = d`` as ``(n x, n y, n z, d)``.
    triangles : (references, 17) float ndarray
        One row per shape reference, cell after cell (see :mod:`raycaster.batch.kernels`).
    shapes : (references,) int ndarray
        The scene index of each row's triangle.
    depth : int
        The deepest node's depth (sizes the stack).
    """

    info: NDArray[np.int64]
    planes: NDArray[np.float64]
    triangles: NDArray[np.float64]
    shapes: NDArray[np.int64]
    depth: int

    def arrays(self) -> tuple[np.ndarray, ...]:
        """The tuple the kernel takes: ``(info, planes, triangles, shapes)``."""
        return (self.info, self.planes, self.triangles, self.shapes)


_CACHE: "weakref.WeakKeyDictionary[Any, PackedBSP]" = weakref.WeakKeyDictionary()


def pack(tree: Any) -> PackedBSP:
    """The arrays of a built 3D :class:`~raycaster.structures.bsp.BSP` (cached: a tree does not change)."""
    packed = _CACHE.get(tree)
    if packed is not None:
        return packed
    nodes = tree._nodes
    counts = np.array([len(n.primitives) if n.plane is None else 0 for n in nodes], dtype=np.int64)
    starts = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    info = np.empty((len(nodes), 4), dtype=np.int64)
    info[:, 0] = [-1 if n.plane is None else n.left for n in nodes]
    info[:, 1] = [-1 if n.plane is None else n.right for n in nodes]
    info[:, 2], info[:, 3] = starts[:-1], starts[1:]
    planes = np.zeros((len(nodes), 4))
    for k, n in enumerate(nodes):
        if n.plane is not None:
            planes[k, :3], planes[k, 3] = n.plane.normal, n.plane.d
    shapes = np.fromiter((p for n in nodes if n.plane is None for p in n.primitives), dtype=np.int64,
                         count=int(counts.sum()))
    packed = PackedBSP(info, planes, np.ascontiguousarray(pack_triangles(tree.scene)[shapes]), shapes,
                       depth=max(n.depth for n in nodes))
    _CACHE[tree] = packed
    return packed


def intersect_many(tree: Any, origins: ArrayLike, directions: ArrayLike, t_min: ArrayLike = 0.0,
                   t_max: ArrayLike = np.inf, method: str = "auto") -> BatchResult:
    """Trace many rays through a BSP tree (its ``RayTreeIntersect``).

    Parameters
    ----------
    tree : BSP
        A built :class:`~raycaster.structures.bsp.BSP` (automatic or given planes).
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
        ``t`` (inf on a miss), ``primitive`` (-1 on a miss) and the counters
        (``box_tests`` and ``early_exits`` are zero: a BSP has neither).

    Raises
    ------
    ValueError
        On a malformed ray (naming the first bad row), an unknown ``method``, or
        ``"compiled"`` where the kernel does not apply.
    """
    return run(tree, origins, directions, t_min, t_max, method, "BSP traversal",
               lambda o, d, inverses, lo, hi: _compiled_many(tree, o, d, inverses, lo, hi))


def _compiled_many(tree: Any, o: np.ndarray, d: np.ndarray, inverses: np.ndarray, lo_t: np.ndarray,
                   hi_t: np.ndarray) -> BatchResult:
    from raycaster.batch.bsp_traverse import trace_many

    packed = pack(tree)
    count = len(o)
    t_out = np.empty(count)
    p_out = np.empty(count, dtype=np.int64)
    visits = np.zeros(count, dtype=np.int64)
    tests = np.zeros(count, dtype=np.int64)
    if count:
        trace_many(packed.arrays(), o, d, lo_t, hi_t, PARALLEL_TOLERANCE, INSIDE_TOLERANCE, dot_mode() == "fma",
                   packed.depth, t_out, p_out, visits, tests)
    zeros = np.zeros(count, dtype=np.int64)
    return BatchResult(t_out, p_out, visits, zeros, tests, zeros.copy(), method="compiled")
