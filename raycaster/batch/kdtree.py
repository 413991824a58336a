"""``kdtree.intersect_many(origins, directions)``: the k-d tree's traversal for whole images.

One call traces many rays and returns, per ray, what the reference
``kdtree.intersect(ray, CountingRecorder())`` returns and counts: the same hit
and the same counters, ray for ray (the tests check it on every build variant).

Two paths give those answers:

- compiled (numba, the optional extra ``fast``) for scenes of 3D triangles:
  the recursion of ``RayTreeIntersect`` as a loop with a stack of far children
  (:mod:`raycaster.batch.kdtree_traverse`), each ray on its own, across all cores;
- otherwise the reference itself, one ray at a time
  (:func:`raycaster.batch.bvh.reference_many`).
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from raycaster.batch.dispatch import compiled_path, run, triangle_constants
from raycaster.batch.pack import pack_triangles
from raycaster.batch.result import BatchResult

__all__ = ["PackedKdTree", "compiled_path", "intersect_many", "pack"]

@dataclass(frozen=True, eq=False)
class PackedKdTree:
    """A k-d tree as the arrays the kernel reads.

    Attributes
    ----------
    info : (nodes, 5) int ndarray
        Per node (the tree's own ids, preorder): its axis (-1 for a leaf), its
        left and right children, and its shapes as rows ``info[k, 3]:info[k, 4]``
        of ``triangles``.
    position : (nodes,) float ndarray
        Each inner node's plane ``p[axis] = position``.
    region : (2, 3) float ndarray
        The root region, ``lo`` then ``hi``.
    triangles : (references, 17) float ndarray
        One row per shape reference, leaf after leaf (see :mod:`raycaster.batch.kernels`).
    shapes : (references,) int ndarray
        The scene index of each row's triangle.
    depth : int
        The deepest node's depth (sizes the stack).
    """

    info: NDArray[np.int64]
    position: NDArray[np.float64]
    region: NDArray[np.float64]
    triangles: NDArray[np.float64]
    shapes: NDArray[np.int64]
    depth: int

    def arrays(self) -> tuple[np.ndarray, ...]:
        """The tuple the kernel takes: ``(info, position, triangles, shapes)``."""
        return (self.info, self.position, self.triangles, self.shapes)


_CACHE: "weakref.WeakKeyDictionary[Any, PackedKdTree]" = weakref.WeakKeyDictionary()


def pack(tree: Any) -> PackedKdTree:
    """The arrays of a built :class:`~raycaster.structures.kdtree.KdTree` (cached: a tree does not change)."""
    packed = _CACHE.get(tree)
    if packed is not None:
        return packed
    nodes = tree._nodes
    counts = np.array([len(n.primitives) for n in nodes], dtype=np.int64)
    starts = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    info = np.empty((len(nodes), 5), dtype=np.int64)
    info[:, 0] = [n.axis if not n.is_leaf else -1 for n in nodes]
    info[:, 1] = [n.left for n in nodes]
    info[:, 2] = [n.right for n in nodes]
    info[:, 3], info[:, 4] = starts[:-1], starts[1:]
    shapes = np.fromiter((p for n in nodes for p in n.primitives), dtype=np.int64, count=int(counts.sum()))
    root = nodes[0].region
    packed = PackedKdTree(info, np.array([n.position for n in nodes], dtype=np.float64),
                          np.array([root.lo, root.hi], dtype=np.float64),
                          np.ascontiguousarray(pack_triangles(tree.scene)[shapes]), shapes,
                          depth=max(n.depth for n in nodes))
    _CACHE[tree] = packed
    return packed


def intersect_many(tree: Any, origins: ArrayLike, directions: ArrayLike, t_min: ArrayLike = 0.0,
                   t_max: ArrayLike = np.inf, method: str = "auto") -> BatchResult:
    """Trace many rays through a k-d tree.

    Parameters
    ----------
    tree : KdTree
        A built :class:`~raycaster.structures.kdtree.KdTree` (any build variant).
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
        On a malformed ray (naming the first bad row), an unknown ``method``, or
        ``"compiled"`` where the kernel does not apply.
    """
    return run(tree, origins, directions, t_min, t_max, method, "k-d tree traversal",
               lambda o, d, inverses, lo, hi: _compiled_many(tree, o, d, inverses, lo, hi))


def _compiled_many(tree: Any, o: np.ndarray, d: np.ndarray, inverses: np.ndarray, lo_t: np.ndarray,
                   hi_t: np.ndarray) -> BatchResult:
    from raycaster.batch.kdtree_traverse import trace_many

    packed = pack(tree)
    count = len(o)
    t_out = np.empty(count)
    p_out = np.empty(count, dtype=np.int64)
    counts = np.zeros((count, 4), dtype=np.int64)
    if count:
        trace_many(packed.arrays(), packed.region, o, d, inverses, lo_t, hi_t,
                   *triangle_constants(), packed.depth, t_out, p_out, counts)
    return BatchResult.of_counts(t_out, p_out, counts)
