"""The BVH's ordering traversal over a chunk of rays, written for speed: the
same FindIntersection as :func:`~raycaster.batch.bvh_traversal.trace_nearer_first`
(the same frames, the same ``t``, hits and counters, ray for ray), with the work
per node visit cut down.

What makes it faster, and why each step gives the same numbers:

- **The near and far planes are chosen once a ray.** The slab test takes
  ``min`` and ``max`` of ``(lo - o) / d`` and ``(hi - o) / d`` on every axis of
  every box.  For a box with ``lo <= hi`` and ``1 / d > 0``, the first is never
  the larger (subtracting ``o`` and multiplying by a positive number, each
  rounded, keep the order), so the near plane is always ``lo``; for
  ``1 / d < 0`` it is always ``hi``.  Rays with a zero direction component (or
  one whose inverse is infinite) take the general kernel instead.
- **No array is handed to a helper inside the loop.** numba counts references
  on every array bound to an inlined function's argument, an atomic increment
  and decrement each time; the loop here reads the node and triangle rows
  from flat arrays itself, and hands only numbers to the triangle tests
  (:func:`~raycaster.batch.kernels.area_hit`, :func:`~raycaster.batch.kernels.moller_hit`).
- **The rays are looped over here**, not in a call a ray, and the hit/empty
  flags are combined with ``&`` (no short-circuit branch).
- **The far bound is padded once, not once an axis.** The slab test widens each
  axis' far ``t`` to ``t + |t| pad`` (rounded) before taking the least.  That
  widening never reverses two numbers' order: between two floats ``t1 < t2``,
  ``|t| pad`` changes by far less than ``t2 - t1`` (``pad`` is a few units in the
  last place), and rounding keeps order.  So the least of the widened values is
  the widened least, and one widening does.  That holds for finite ``t`` only
  (``-inf`` widens to NaN, which the reference's ``min`` passes over), so a ray
  takes this kernel only if no box can overflow its ``t``:
  ``(|o| + reach) |1/d| < 1e300`` on every axis, ``reach`` the largest coordinate
  of the root's box (every box lies in it).  Without a NaN, the order of ``min``
  and ``max`` is free too.
"""

from __future__ import annotations

import math

import numpy as np

from raycaster.batch.bvh_traversal import CHILDREN, MAX_CHILDREN, SHAPES, trace_nearer_first
from raycaster.batch.jit import njit
from raycaster.batch.kernels import MOLLER, area_hit, compiled_closer, dot3, moller_hit, ray_of
from raycaster.batch.result import BOX_TESTS, EARLY_EXITS, NODE_VISITS, PRIMITIVE_TESTS

__all__ = ["chunk_nearer_first"]

#: Masks a row index read from a link word: never negative, so numba's negative-index wrap is never needed.
ROW_BITS = (1 << 47) - 1
#: A ray takes the general kernel unless ``(|o| + reach) |1/d|`` is below this on every axis (no overflow).
NO_OVERFLOW = 1e300
#: Columns of a packed triangle row (see :mod:`raycaster.batch.kernels`).
TRIANGLE_COLUMNS = 17


@njit(nogil=True, error_model="numpy")
def chunk_nearer_first(pk: tuple, origins: np.ndarray, directions: np.ndarray, inverses: np.ndarray,
                       t_mins: np.ndarray, t_maxs: np.ndarray, tolerance: float, pad: float, inside: float,
                       fused: bool, depth: int, max_children: int, t_out: np.ndarray, p_out: np.ndarray,
                       counts: np.ndarray, first_ray: int, last_ray: int) -> None:
    """Rays ``first_ray:last_ray`` through a tree of at most two children a node (the arguments
    are :func:`~raycaster.batch.bvh.trace_many`'s): the nearer child first, the farther one waiting
    in its frame with its ``bv_t``, as in :func:`~raycaster.batch.bvh_traversal.trace_nearer_first`."""
    nodes, links, ids, tris, shapes = pk[0], pk[1], pk[2], pk[3], pk[4]
    nd, lk, tr = nodes.reshape(-1), links.reshape(-1), tris.reshape(-1)
    f_t, f_p = np.empty(depth + 2), np.empty(depth + 2, dtype=np.int64)      # the general kernel's frames
    f_far, f_far_t = np.empty(depth + 2, dtype=np.int64), np.empty(depth + 2)
    frame_t = np.empty(2 * depth + 4)                   # a frame: its min_t, the farther child's bv_t
    frame_i = np.empty(2 * depth + 4, dtype=np.int64)   # its min_shape, the farther child (-1: none)
    reach = 0.0                                         # the largest coordinate of the root's box
    if not lk[CHILDREN] & 1:
        for c in range(6):
            reach = max(reach, abs(nd[c]))
    for r in range(first_ray, last_ray):
        ox, oy, oz = origins[r, 0], origins[r, 1], origins[r, 2]
        dx, dy, dz = directions[r, 0], directions[r, 1], directions[r, 2]
        ix, iy, iz = inverses[r, 0], inverses[r, 1], inverses[r, 2]
        t_min, t_max = t_mins[r], t_maxs[r]
        parallel = tolerance * math.sqrt(dot3(dx, dy, dz, dx, dy, dz, fused))
        if (dx == 0.0 or dy == 0.0 or dz == 0.0 or ix == 0.0 or iy == 0.0 or iz == 0.0
                or not ((abs(ox) + reach) * abs(ix) < NO_OVERFLOW and (abs(oy) + reach) * abs(iy) < NO_OVERFLOW
                        and (abs(oz) + reach) * abs(iz) < NO_OVERFLOW)):    # parallel to a slab, or a t overflows
            answer = trace_nearer_first(pk, ray_of(r, origins, directions, inverses, t_mins, t_maxs, pad), parallel,
                                        inside, fused, f_t, f_p, f_far, f_far_t)
            t_out[r], p_out[r] = answer[0], answer[1]
            counts[r, NODE_VISITS], counts[r, BOX_TESTS] = answer[2], answer[3]
            counts[r, PRIMITIVE_TESTS], counts[r, EARLY_EXITS] = answer[4], answer[5]
            continue
        near_x = 0 if ix > 0.0 else 3                   # the column of each axis' near plane: lo or hi
        near_y = 1 if iy > 0.0 else 4
        near_z = 2 if iz > 0.0 else 5
        far_x, far_y, far_z = 3 - near_x, 5 - near_y, 7 - near_z
        visits, box_tests, tests, exits = 0, 1, 0, 0
        t_out[r], p_out[r] = np.inf, -1
        # the root's box
        bv_t = max(max((nd[near_x] - ox) * ix, t_min), max((nd[near_y] - oy) * iy, (nd[near_z] - oz) * iz))
        out_t = min(min((nd[far_x] - ox) * ix, (nd[far_y] - oy) * iy), (nd[far_z] - oz) * iz)
        out_t = min(out_t + abs(out_t) * pad, t_max)
        top, node = 0, 0
        going = (bv_t <= out_t) & ((lk[CHILDREN] & 1) == 0)
        while going:
            visits += 1                                 # a call of FindIntersection( ray , node )
            t, p = np.nan, -1
            row = node * 8
            own = lk[row + SHAPES]
            count = own & 0xFFFFFFFF
            if count:                                   # foreach shape in node
                start = (own >> 32) & ROW_BITS
                for k in range(start, start + count):
                    b = k * TRIANGLE_COLUMNS
                    if tr[b + 16] == MOLLER:
                        hit_t = moller_hit(tr[b], tr[b + 1], tr[b + 2], tr[b + 3], tr[b + 4], tr[b + 5], tr[b + 6],
                                           tr[b + 7], tr[b + 8], tr[b + 15], ox, oy, oz, dx, dy, dz, t_min, t_max,
                                           parallel, inside, fused)
                    else:
                        hit_t = area_hit(tr[b], tr[b + 1], tr[b + 2], tr[b + 3], tr[b + 4], tr[b + 5], tr[b + 6],
                                         tr[b + 7], tr[b + 8], tr[b + 9], tr[b + 10], tr[b + 11], tr[b + 12],
                                         tr[b + 13], tr[b + 14], tr[b + 15], ox, oy, oz, dx, dy, dz, t_min, t_max,
                                         parallel, inside, fused)
                    if hit_t == hit_t and compiled_closer(hit_t, shapes[k], t, p):
                        t, p = hit_t, shapes[k]
                tests += count
            near, far, near_t, far_t = -1, -1, 0.0, 0.0
            kids = lk[row + CHILDREN]
            n_kids = (kids >> 1) & MAX_CHILDREN
            if n_kids:                                  # intersections with the child bounding volumes
                first = (kids >> 16) & ROW_BITS
                box_tests += n_kids
                b = first * 8
                t0 = max(max((nd[b + near_x] - ox) * ix, t_min), max((nd[b + near_y] - oy) * iy,
                                                                     (nd[b + near_z] - oz) * iz))
                out_t = min(min((nd[b + far_x] - ox) * ix, (nd[b + far_y] - oy) * iy), (nd[b + far_z] - oz) * iz)
                out_t = min(out_t + abs(out_t) * pad, t_max)
                ok0 = (t0 <= out_t) & ((lk[b + CHILDREN] & 1) == 0)
                ok1, t1 = False, 0.0
                if n_kids == 2:
                    b += 8
                    t1 = max(max((nd[b + near_x] - ox) * ix, t_min), max((nd[b + near_y] - oy) * iy,
                                                                         (nd[b + near_z] - oz) * iz))
                    out_t = min(min((nd[b + far_x] - ox) * ix, (nd[b + far_y] - oy) * iy),
                                (nd[b + far_z] - oz) * iz)
                    out_t = min(out_t + abs(out_t) * pad, t_max)
                    ok1 = (t1 <= out_t) & ((lk[b + CHILDREN] & 1) == 0)
                if ok0 and ok1:                         # front to back, without a sort
                    if t1 < t0 or (t1 == t0 and ids[first + 1] < ids[first]):
                        near, near_t, far, far_t = first + 1, t1, first, t0
                    else:
                        near, near_t, far, far_t = first, t0, first + 1, t1
                elif ok0:
                    near, near_t = first, t0
                elif ok1:
                    near, near_t = first + 1, t1
            if near >= 0:
                if p >= 0 and t < near_t:               # if( min_t < bv_t[child] ) break
                    exits += 2 if far >= 0 else 1
                else:                                   # FindIntersection( ray , nearer child )
                    frame_t[2 * top], frame_t[2 * top + 1] = t, far_t
                    frame_i[2 * top], frame_i[2 * top + 1] = p, far
                    top += 1
                    node = near
                    continue
            while True:                                 # return { min_t , min_shape } to the callers
                if top == 0:
                    if p >= 0:
                        t_out[r], p_out[r] = t, p
                    going = False
                    break
                top -= 1
                min_t, min_p = frame_t[2 * top], frame_i[2 * top]
                if p >= 0 and compiled_closer(t, p, min_t, min_p):
                    min_t, min_p = t, p
                    frame_t[2 * top], frame_i[2 * top] = t, p
                far = frame_i[2 * top + 1]
                if far >= 0:
                    frame_i[2 * top + 1] = -1
                    if not (min_p >= 0 and min_t < frame_t[2 * top + 1]):
                        top += 1                        # FindIntersection( ray , farther child )
                        node = far
                        break
                    exits += 1                          # if( min_t < bv_t[child] ) break
                t, p = min_t, min_p
        counts[r, NODE_VISITS], counts[r, BOX_TESTS] = visits, box_tests
        counts[r, PRIMITIVE_TESTS], counts[r, EARLY_EXITS] = tests, exits
