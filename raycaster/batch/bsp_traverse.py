"""The BSP tree's RayTreeIntersect, compiled, for many rays at once.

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

import numpy as np

from raycaster.batch.jit import njit, prange
from raycaster.batch.kernels import dot3, test_triangle
from raycaster.batch.traverse import _closer


@njit
def trace_bsp(pk: tuple, ray: tuple, parallel: float, inside: float, fused: bool, s_node: np.ndarray,
              s_t0: np.ndarray, s_t1: np.ndarray) -> tuple[float, int, int, int]:
    """RayTreeIntersect of one ray from the root.

    ``pk`` is ``(info, planes, triangles, shapes)`` of
    :class:`~raycaster.batch.bsp.PackedBSP`; ``ray`` is ``(ox, oy, oz, dx, dy,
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
                if t == t and t0 <= t <= t1 and _closer(t, shapes[k], best_t, best_p):   # a hit inside the cell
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
def trace_many(pk: tuple, origins: np.ndarray, directions: np.ndarray, t_mins: np.ndarray, t_maxs: np.ndarray,
               tolerance: float, inside: float, fused: bool, depth: int, t_out: np.ndarray, p_out: np.ndarray,
               visits_out: np.ndarray, tests_out: np.ndarray) -> None:
    """Trace every ray (rows of ``origins``/``directions``), in chunks across threads.

    ``tolerance`` is ``PARALLEL_TOLERANCE``, ``depth`` the tree's depth (sizes
    the stack).  Writes ``t_out`` (inf on a miss), ``p_out`` (-1 on a miss) and
    the two counters."""
    count = origins.shape[0]
    chunk = 256
    frames = depth + 1
    for c in prange((count + chunk - 1) // chunk):
        s_node = np.empty(frames, dtype=np.int64)
        s_t0 = np.empty(frames)
        s_t1 = np.empty(frames)
        for r in range(c * chunk, min(count, (c + 1) * chunk)):
            dx, dy, dz = directions[r, 0], directions[r, 1], directions[r, 2]
            ray = (origins[r, 0], origins[r, 1], origins[r, 2], dx, dy, dz, 0.0, 0.0, 0.0, t_mins[r], t_maxs[r], 0.0)
            parallel = tolerance * math.sqrt(dot3(dx, dy, dz, dx, dy, dz, fused))   # as Triangle computes it
            t_out[r], p_out[r], visits_out[r], tests_out[r] = trace_bsp(pk, ray, parallel, inside, fused,
                                                                        s_node, s_t0, s_t1)
