"""The k-d tree for whole images: its packed form and its FindIntersection and RayTreeIntersect, compiled.

The reference (:meth:`raycaster.structures.kdtree.KdTree.intersect`) tests the
root region, then recurses::

    RayTreeIntersect( ray , node , t0 , t1 )
        if( node is a leaf )  test its shapes against min_t ; return
        if( ray.v[ axis ] == 0 )  return RayTreeIntersect( child containing ray.p0 , t0 , t1 )
        t_split = ( node.position - ray.p0[ axis ] ) / ray.v[ axis ]
        if( t_split >= t1 )  return RayTreeIntersect( near_child , t0 , t1 )
        if( t_split <= t0 )  return RayTreeIntersect( far_child , t0 , t1 )
        RayTreeIntersect( near_child , t0 , t_split )
        if( min_t <= t_split ) return
        RayTreeIntersect( far_child , t_split , t1 )

``min_t`` is one best hit for the whole ray, so the only thing a call does
after its recursion is the last two lines.  Here the loop walks down the near
children and *pushes* each far child with its interval ``[t_split, t1]``;
when a leaf is done the latest far child is popped, and ``if( min_t <= t_split )``
is asked then, exactly when the reference asks it (a far child is popped only
once everything below its near sibling is done).  A popped child that the test
skips is one ``early_exit`` of the reference's count.  The counters:

- ``node_visits``: calls of RayTreeIntersect (nodes entered);
- ``box_tests``: 1, the root region's slab test;
- ``primitive_tests``: every ``Intersect( ray , shape )`` in a leaf;
- ``early_exits``: far children skipped by ``if( min_t <= t_split ) return``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Mapping

import numpy as np
from numpy.typing import NDArray

from raycaster.batch.jit import njit, prange
from raycaster.batch.kernels import (compiled_closer, parallel_of, ray_of, slab3_span, test_triangle,
                                     triangle_constants)
from raycaster.batch.packing import Answers, Packed, Rays, offsets, packer, rows_of
from raycaster.batch.result import BOX_TESTS, EARLY_EXITS, NODE_VISITS, PRIMITIVE_TESTS

if TYPE_CHECKING:
    from raycaster.structures.kdtree import KdTree

__all__ = ["PackedKdTree", "pack", "trace_many"]


@dataclass(frozen=True, eq=False)
class PackedKdTree(Packed):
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
        """The tuple the kernel takes: ``(info, position, triangles, shapes)`` (``region`` goes beside)."""
        return (self.info, self.position, self.triangles, self.shapes)

    def trace(self, rays: Rays, answers: Answers, params: Mapping[str, Any]) -> None:
        """:func:`trace_many` of the rays."""
        trace_many(self.arrays(), *rays, *triangle_constants(), self.region, self.depth, *answers)


@packer("kdtree", "k-d tree traversal")
def pack(tree: KdTree) -> PackedKdTree:
    """The arrays of a built 3D :class:`~raycaster.structures.kdtree.KdTree` (any build variant),
    from its ``nodes()``: an inner node's plane is ``p[axis] = position`` (normal the axis' unit vector)."""
    nodes = tree.nodes()
    starts = offsets([len(n.primitives) for n in nodes])
    info = np.empty((len(nodes), 5), dtype=np.int64)
    info[:, 0] = [-1 if n.plane is None else int(np.flatnonzero(n.plane.normal)[0]) for n in nodes]
    info[:, 1] = [n.children[0] if n.children else -1 for n in nodes]
    info[:, 2] = [n.children[1] if n.children else -1 for n in nodes]
    info[:, 3], info[:, 4] = starts[:-1], starts[1:]
    shapes = np.fromiter((p for n in nodes for p in n.primitives), dtype=np.int64, count=int(starts[-1]))
    root = nodes[0].bounds
    return PackedKdTree(info, np.array([0.0 if n.plane is None else n.plane.d for n in nodes], dtype=np.float64),
                        np.array([root.lo, root.hi], dtype=np.float64), rows_of(tree.scene, shapes), shapes,
                        depth=max(n.depth for n in nodes))


@njit(inline="always")
def _root_span(region: np.ndarray, ray: tuple) -> tuple[bool, float, float]:
    """``intersect( ray , tree.root.region )``, as :meth:`raycaster.geometry.AABB.intersect`
    computes it: ``(hit, t0, t1)``.  ``region`` is ``[lo, hi]``, a (2, 3) array."""
    for axis in range(3):
        if region[0, axis] > region[1, axis]:   # an empty region (an empty scene)
            return False, 0.0, 0.0
    return slab3_span(region[0], region[1], ray)


@njit
def trace_kdtree(pk: tuple, region: np.ndarray, ray: tuple, parallel: float, inside: float, fused: bool,
                 s_node: np.ndarray, s_t0: np.ndarray, s_t1: np.ndarray) -> tuple[float, int, int, int, int, int]:
    """FindIntersection of one ray.

    ``pk`` is ``(info, position, triangles, shapes)`` of
    :class:`PackedKdTree`; ``ray`` is ``(ox, oy, oz, dx,
    dy, dz, ix, iy, iz, t_min, t_max, pad)``; ``s_*`` is the stack of far children
    still to visit (node, ``t_split``, ``t1``).  Returns ``(t, primitive,
    node_visits, box_tests, primitive_tests, early_exits)``; ``(inf, -1, ...)`` on a miss."""
    info, position, tris, shapes = pk[0], pk[1], pk[2], pk[3]
    visits, tests, exits = 0, 0, 0
    ok, t0, t1 = _root_span(region, ray)                 # Test the root region
    if not ok:                                           # if( no intersection ) return { inf , NULL }
        return np.inf, -1, visits, 1, tests, exits
    min_t, first_shape = np.nan, -1
    node, top = 0, 0
    while True:
        visits += 1                                      # RayTreeIntersect( ray , node , t0 , t1 )
        axis = info[node, 0]
        if axis < 0:                                     # if( node is a leaf )
            for k in range(info[node, 3], info[node, 4]):   # foreach shape in node
                tests += 1
                t = test_triangle(tris, k, ray, parallel, inside, fused)
                if t == t and compiled_closer(t, shapes[k], min_t, first_shape):
                    min_t, first_shape = t, shapes[k]
            node = -1
            while node < 0 and top > 0:                  # back in the caller: its far child, if any
                top -= 1
                if first_shape >= 0 and min_t <= s_t0[top]:   # if( min_t <= t_split ) return
                    exits += 1
                else:                                    # RayTreeIntersect( ray , far_child , t_split , t1 )
                    node, t0, t1 = s_node[top], s_t0[top], s_t1[top]
            if node < 0:                                 # return { min_t , first_shape }
                return (min_t if first_shape >= 0 else np.inf), first_shape, visits, 1, tests, exits
            continue
        o, v = ray[axis], ray[3 + axis]
        left, right = info[node, 1], info[node, 2]
        if v == 0.0:                                     # parallel: never crosses
            node = right if o >= position[node] else left
            continue
        t_split = (position[node] - o) / v
        near, far = (left, right) if v > 0 else (right, left)
        if t_split >= t1:                                # crosses after t1: near only
            node = near
        elif t_split <= t0:                              # crossed before t0: far only
            node = far
        else:                                            # near child first, the far one later
            s_node[top], s_t0[top], s_t1[top] = far, t_split, t1
            top += 1
            node, t1 = near, t_split


@njit(parallel=True)
def trace_many(pk: tuple, origins: np.ndarray, directions: np.ndarray, inverses: np.ndarray,
               t_mins: np.ndarray, t_maxs: np.ndarray, tolerance: float, pad: float, inside: float,
               fused: bool, region: np.ndarray, depth: int, t_out: np.ndarray, p_out: np.ndarray,
               counts: np.ndarray) -> None:
    """Trace every ray (rows of ``origins``/``directions``), in chunks across threads.

    ``pk`` is :meth:`PackedKdTree.arrays`; ``tolerance``, ``pad``, ``inside`` and ``fused``
    are :func:`~raycaster.batch.kernels.triangle_constants`, ``region`` the root's, ``depth`` the tree's depth
    (sizes the stack).  Writes ``t_out`` (inf on a miss), ``p_out`` (-1 on a miss) and
    ``counts`` (a row of counters a ray)."""
    count = origins.shape[0]
    chunk = 256
    frames = depth + 1
    for c in prange((count + chunk - 1) // chunk):
        s_node = np.empty(frames, dtype=np.int64)
        s_t0 = np.empty(frames)
        s_t1 = np.empty(frames)
        for r in range(c * chunk, min(count, (c + 1) * chunk)):
            ray = ray_of(r, origins, directions, inverses, t_mins, t_maxs, pad)
            parallel = parallel_of(ray, tolerance, fused)
            t, p, visits, box_tests, tests, exits = trace_kdtree(pk, region, ray, parallel, inside, fused,
                                                                 s_node, s_t0, s_t1)
            t_out[r], p_out[r] = t, p
            counts[r, NODE_VISITS], counts[r, BOX_TESTS] = visits, box_tests
            counts[r, PRIMITIVE_TESTS], counts[r, EARLY_EXITS] = tests, exits
