"""The BSP tree for whole images: its packed form and its RayTreeIntersect, compiled.

The reference (:meth:`raycaster.structures.bsp.BSP.intersect`) recurses with
the part ``[t0, t1]`` of the ray inside the node's region, from
``[t_min, t_max]`` at the root::

    RayTreeIntersect( ray , node , t0 , t1 )
        if( node is a leaf ) return the closest hit inside [t0, t1] in the cell, or NULL
        t* = where the ray crosses the plane (inf if parallel)
        near_child = child of node that contains the start r(-inf) ; far_child = the other
        if( back part [t0, min(t1, t*)] is not empty )
            isect = RayTreeIntersect( ray , near_child , back )
            if( isect ) return isect
        if( front part [max(t0, t*), t1] is not empty )
            return RayTreeIntersect( ray , far_child , front )
        return NULL

A hit, once found, is returned by every call above it unchanged, so the first
leaf with a hit inside its part of the ray ends the whole query.  The loop here
walks down to the near child and *pushes* the far child with its front part;
a leaf without a hit pops the latest one, just where the reference's caller
goes on to ``return RayTreeIntersect( ray , far_child )``.  The counters:

- ``node_visits``: calls of RayTreeIntersect (nodes and cells entered);
- ``primitive_tests``: every ``Intersect( ray , shape )`` in a cell;
- ``box_tests`` and ``early_exits``: none (a BSP has neither).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Mapping

import numpy as np
from numpy.typing import NDArray

from raycaster.batch.jit import njit, prange
from raycaster.batch.kernels import compiled_closer, dot3, parallel_of, ray_of, test_triangle, triangle_constants
from raycaster.batch.packing import Answers, Packed, Rays, offsets, packer, rows_of
from raycaster.batch.result import NODE_VISITS, PRIMITIVE_TESTS

if TYPE_CHECKING:
    from raycaster.structures.bsp import BSP

__all__ = ["PackedBSP", "pack", "trace_many"]


@dataclass(frozen=True, eq=False)
class PackedBSP(Packed):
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

    def trace(self, rays: Rays, answers: Answers, params: Mapping[str, Any]) -> None:
        """:func:`trace_many` of the rays."""
        trace_many(self.arrays(), *rays, *triangle_constants(), self.depth, *answers)


@packer("bsp", "BSP traversal")
def pack(tree: BSP) -> PackedBSP:
    """The arrays of a built 3D :class:`~raycaster.structures.bsp.BSP` (automatic or given planes),
    from its ``nodes()``: a node with a plane has the children ``(left, right)``, a cell its shapes."""
    nodes = tree.nodes()
    starts = offsets([len(n.primitives) if n.plane is None else 0 for n in nodes])
    info = np.empty((len(nodes), 4), dtype=np.int64)
    info[:, 0] = [-1 if n.plane is None else n.children[0] for n in nodes]
    info[:, 1] = [-1 if n.plane is None else n.children[1] for n in nodes]
    info[:, 2], info[:, 3] = starts[:-1], starts[1:]
    planes = np.zeros((len(nodes), 4))
    for k, n in enumerate(nodes):
        if n.plane is not None:
            planes[k, :3], planes[k, 3] = n.plane.normal, n.plane.d
    shapes = np.fromiter((p for n in nodes if n.plane is None for p in n.primitives), dtype=np.int64,
                         count=int(starts[-1]))
    return PackedBSP(info, planes, rows_of(tree.scene, shapes), shapes, depth=max(n.depth for n in nodes))


@njit
def trace_bsp(pk: tuple, ray: tuple, parallel: float, inside: float, fused: bool, s_node: np.ndarray,
              s_t0: np.ndarray, s_t1: np.ndarray) -> tuple[float, int, int, int]:
    """RayTreeIntersect of one ray from the root.

    ``pk`` is ``(info, planes, triangles, shapes)`` of
    :class:`PackedBSP`; ``ray`` is ``(ox, oy, oz, dx, dy,
    dz, ix, iy, iz, t_min, t_max, pad)`` (only the origin, direction and interval
    are read); ``s_*`` is the stack of far children still to visit with their
    front parts.  Returns ``(t, primitive, node_visits, primitive_tests)``;
    ``(inf, -1, ...)`` on a miss."""
    info, planes, tris, shapes = pk[0], pk[1], pk[2], pk[3]
    ox, oy, oz, dx, dy, dz = ray[0], ray[1], ray[2], ray[3], ray[4], ray[5]
    visits, tests = 0, 0
    node, t0, t1, top = 0, ray[9], ray[10], 0
    while True:
        visits += 1                                      # RayTreeIntersect( ray , node )
        left, right = info[node, 0], info[node, 1]
        if left < 0:                                     # if ( Node is a leaf )
            best_t, best_p = np.nan, -1
            for k in range(info[node, 2], info[node, 3]):
                tests += 1
                t = test_triangle(tris, k, ray, parallel, inside, fused)
                if t == t and t0 <= t <= t1 and compiled_closer(t, shapes[k], best_t, best_p):   # a hit inside the cell
                    best_t, best_p = t, shapes[k]
            if best_p >= 0:                              # if( isect ) return isect, all the way up
                return best_t, best_p, visits, tests
            if top == 0:
                return np.inf, -1, visits, tests
            top -= 1                                     # return RayTreeIntersect( ray , far_child )
            node, t0, t1 = s_node[top], s_t0[top], s_t1[top]
            continue
        nx, ny, nz, d = planes[node, 0], planes[node, 1], planes[node, 2], planes[node, 3]
        denominator = dot3(dx, dy, dz, nx, ny, nz, fused)
        if denominator == 0.0:                           # parallel: the origin's side holds the whole line
            near_left = not (dot3(ox, oy, oz, nx, ny, nz, fused) - d > 0)
            t_star = math.inf
        else:                                            # t* = -(<p0, n> - d) / <v, n>
            t_star = -(dot3(ox, oy, oz, nx, ny, nz, fused) - d) / denominator
            near_left = denominator > 0
        near, far = (left, right) if near_left else (right, left)
        has_back, has_front = t_star > t0, t_star < t1
        if has_back and has_front:                       # the near child first, the far one later
            s_node[top], s_t0[top], s_t1[top] = far, t_star, t1      # front = ( max( t0 , t* ) , t1 )
            top += 1
        if has_back:                                     # back = ( t0 , min( t1 , t* ) )
            node, t1 = near, (t_star if t_star < t1 else t1)
        elif has_front:                                  # no back: straight to the front, ( t0 , t1 )
            node = far
        elif top > 0:                                    # neither (only for a NaN t*): return NULL
            top -= 1
            node, t0, t1 = s_node[top], s_t0[top], s_t1[top]
        else:
            return np.inf, -1, visits, tests


@njit(parallel=True)
def trace_many(pk: tuple, origins: np.ndarray, directions: np.ndarray, inverses: np.ndarray,
               t_mins: np.ndarray, t_maxs: np.ndarray, tolerance: float, pad: float, inside: float,
               fused: bool, depth: int, t_out: np.ndarray, p_out: np.ndarray, counts: np.ndarray) -> None:
    """Trace every ray (rows of ``origins``/``directions``), in chunks across threads.

    ``pk`` is :meth:`PackedBSP.arrays`; ``tolerance``, ``pad``, ``inside`` and ``fused``
    are :func:`~raycaster.batch.kernels.triangle_constants` (the slab test's ``pad``
    goes unread: a BSP tests no boxes), ``depth`` the tree's depth (sizes the stack).
    Writes ``t_out`` (inf on a miss), ``p_out`` (-1 on a miss) and ``counts``
    (``node_visits`` and ``primitive_tests`` of a row of counters a ray)."""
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
            t, p, visits, tests = trace_bsp(pk, ray, parallel, inside, fused, s_node, s_t0, s_t1)
            t_out[r], p_out[r] = t, p
            counts[r, NODE_VISITS], counts[r, PRIMITIVE_TESTS] = visits, tests
