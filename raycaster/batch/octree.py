"""``octree.intersect_many(origins, directions)``: the octree's traversal for whole images.

One call traces many rays and returns, per ray, what the reference
``octree.intersect(ray, CountingRecorder())`` returns and counts: the same hit
and the same node visits, box tests, primitive tests and early exits, ray for ray.

Two paths give those answers, as for the BVH (:mod:`raycaster.batch.bvh`):

- compiled (numba, the optional extra ``fast``) for scenes of 3D triangles:
  an explicit stack emulating the reference's recursion
  (:mod:`raycaster.batch.octree_traverse`), each ray on its own, across all cores;
- otherwise the reference itself, one ray at a time.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from raycaster.batch.dispatch import run, triangle_constants
from raycaster.batch.pack import pack_triangles
from raycaster.batch.result import BatchResult


@dataclass(frozen=True, eq=False)
class PackedOctree:
    """The arrays the octree kernel reads, taken from the built tree as it stands
    (its padded boxes, children and leaves), nodes in the tree's own breadth-first order.

    Attributes
    ----------
    info : (nodes, 5) int ndarray
        Per node: its children are ``children[info[k, 0]:info[k, 1]]`` (none for
        a leaf), its primitives rows ``info[k, 2]:info[k, 3]`` of ``triangles``;
        ``info[k, 4]`` is 1 if its box is empty (never, for an octree).
    lo, hi : (nodes, 3) float ndarray
        Each node's padded box, what the reference tests rays against.
    children : int ndarray
        The children of every node, node after node, in the reference's order.
    triangles : (references, 17) float ndarray
        One row per primitive reference, leaf after leaf (see :mod:`raycaster.batch.kernels`).
    shapes : (references,) int ndarray
        The scene index of each row's primitive.
    stack : int
        The most entries the traversal's stack can hold.
    max_children : int
        The most children of one node (8).
    """

    info: NDArray[np.int64]
    lo: NDArray[np.float64]
    hi: NDArray[np.float64]
    children: NDArray[np.int64]
    triangles: NDArray[np.float64]
    shapes: NDArray[np.int64]
    stack: int
    max_children: int

    def arrays(self) -> tuple[np.ndarray, ...]:
        """The tuple the kernel takes: ``(info, lo, hi, children, triangles, shapes)``."""
        return (self.info, self.lo, self.hi, self.children, self.triangles, self.shapes)


_CACHE: "weakref.WeakKeyDictionary[Any, PackedOctree]" = weakref.WeakKeyDictionary()


def pack_octree(tree: Any) -> PackedOctree:
    """The arrays of a 3D octree ``tree`` (cached per structure: a tree does not change once built)."""
    packed = _CACHE.get(tree)
    if packed is not None:
        return packed
    kids, prims, boxes = tree._children, tree._prims, tree._boxes
    child_counts = np.array([len(c) for c in kids], dtype=np.int64)
    prim_counts = np.array([len(p) for p in prims], dtype=np.int64)
    child_start = np.concatenate([[0], np.cumsum(child_counts)]).astype(np.int64)
    prim_start = np.concatenate([[0], np.cumsum(prim_counts)]).astype(np.int64)
    info = np.empty((len(kids), 5), dtype=np.int64)
    info[:, 0], info[:, 1] = child_start[:-1], child_start[1:]
    info[:, 2], info[:, 3] = prim_start[:-1], prim_start[1:]
    info[:, 4] = [box.is_empty for box in boxes]
    children = np.fromiter((c for cs in kids for c in cs), dtype=np.int64, count=int(child_start[-1]))
    shapes = np.fromiter((p for ps in prims for p in ps), dtype=np.int64, count=int(prim_start[-1]))
    widest = max(int(child_counts.max(initial=0)), 1)
    # Each interior node popped pushes at most `widest` entries, one level down.
    depth = max(tree._depth, default=0)
    packed = PackedOctree(info, np.array([box.lo for box in boxes], dtype=np.float64).reshape(len(kids), 3),
                          np.array([box.hi for box in boxes], dtype=np.float64).reshape(len(kids), 3), children,
                          np.ascontiguousarray(pack_triangles(tree.scene)[shapes]), shapes,
                          stack=1 + depth * widest, max_children=widest)
    _CACHE[tree] = packed
    return packed


def intersect_many(tree: Any, origins: ArrayLike, directions: ArrayLike, t_min: ArrayLike = 0.0,
                   t_max: ArrayLike = np.inf, method: str = "auto") -> BatchResult:
    """Trace many rays through an octree.

    Parameters
    ----------
    tree : Octree
        A built :class:`~raycaster.structures.octree.Octree`.
    origins, directions : (n, dim) array_like
        One ray a row; directions need not be unit length, and must not be zero.
    t_min, t_max : float or (n,) array_like
        Each ray's parameter interval (default ``[0, inf]``).
    method : {"auto", "compiled", "reference"}
        ``"auto"`` takes the compiled kernel where it applies
        (:func:`~raycaster.batch.dispatch.compiled_path`); ``"reference"`` loops over the rays in Python.

    Returns
    -------
    BatchResult
        ``t`` (inf on a miss), ``primitive`` (-1 on a miss) and the counters
        (``cell_visits`` is zero, as the reference's is).

    Raises
    ------
    ValueError
        On a malformed ray (naming the first bad row) or an unknown ``method``.
    """
    return run(tree, origins, directions, t_min, t_max, method, "octree traversal",
               lambda o, d, inverses, lo, hi: _compiled_many(tree, o, d, inverses, lo, hi))


def _compiled_many(tree: Any, o: np.ndarray, d: np.ndarray, inverses: np.ndarray, t_min: np.ndarray,
                   t_max: np.ndarray) -> BatchResult:
    from raycaster.batch.octree_traverse import trace_many

    count = len(o)
    t_out = np.full(count, np.inf)
    p_out = np.full(count, -1, dtype=np.int64)
    counts = np.zeros((count, 4), dtype=np.int64)
    if count and len(tree.scene):        # an empty scene has no root: every ray misses, counting nothing
        packed = pack_octree(tree)
        trace_many(packed.arrays(), o, d, inverses, t_min, t_max, *triangle_constants(),
                   packed.stack, packed.max_children, t_out, p_out, counts)
    return BatchResult.of_counts(t_out, p_out, counts)
