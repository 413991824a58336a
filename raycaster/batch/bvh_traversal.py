"""The BVH's FindIntersections, compiled: one ray at a time, on the packed nodes of
:class:`~raycaster.batch.bvh.PackedBVH` (``nodes``: one row, one cache line, a node).

The reference recurses; here each recursive call is a *frame* on an explicit
stack holding what the call holds: its own ``min_t`` and shape (the slides keep
a local minimum per call) and the children it has still to visit.  A frame that
finishes hands its result to the frame below, which keeps it if it is closer,
exactly as ``{ t , shape } = FindIntersection(...)`` followed by
``if( t < min_t )`` does.  The counters are the reference's:

- ``node_visits``: calls of FindIntersection (frames entered);
- ``box_tests``: every slab test, the root's included;
- ``primitive_tests``: every ``Intersect( ray , shape )``;
- ``early_exits``: children skipped by ``if( min_t < bv_t ) break``.

Three kernels: :func:`trace_nearer_first` (ordering, at most two children a
node: the nearer child first, without a sort), :func:`trace_ordered` (ordering,
any number of children: sorted by insertion) and :func:`trace_rejection`
(trivial rejection).  Every one returns ``(t, primitive, node_visits,
box_tests, primitive_tests, early_exits)``, ``(inf, -1, ...)`` on a miss.
"""

from __future__ import annotations

import numpy as np

from raycaster.batch.jit import njit
from raycaster.batch.kernels import compiled_closer, slab3_row, test_triangle

#: Columns of a node's row read as int64 (``links``, the same memory as ``nodes``): its children,
#: ``first_child << 16 | count << 1 | empty``, and its shapes, ``first_row << 32 | count``.
CHILDREN, SHAPES = 6, 7
#: The most children a node may have (``count`` has 15 bits).
MAX_CHILDREN = 2 ** 15 - 1


@njit(inline="always")
def slab_node(nodes: np.ndarray, links: np.ndarray, node: int, ray: tuple) -> tuple[bool, float]:
    """The slab test of node ``node``'s box: ``(hit, t_near)``, a miss if the box is empty (bit 0 of its children)."""
    if links[node, CHILDREN] & 1:
        return False, 0.0
    return slab3_row(nodes, node, ray)


@njit(inline="always", error_model="numpy")
def nearest_shape(links: np.ndarray, tris: np.ndarray, shapes: np.ndarray, node: int, ray: tuple, parallel: float,
                  inside: float, fused: bool) -> tuple[float, int, int]:
    """``foreach shape in node``: the nearest of the node's own shapes
    ``(t, shape, tests)``, ``(NaN, -1, tests)`` if none is hit."""
    best_t, best_p = np.nan, -1
    first = links[node, SHAPES] >> 32
    last = first + (links[node, SHAPES] & 0xFFFFFFFF)
    for k in range(first, last):
        t = test_triangle(tris, k, ray, parallel, inside, fused)
        if t == t and compiled_closer(t, shapes[k], best_t, best_p):
            best_t, best_p = t, shapes[k]
    return best_t, best_p, last - first


@njit(error_model="numpy")
def trace_nearer_first(pk: tuple, ray: tuple, parallel: float, inside: float, fused: bool, f_t: np.ndarray,
                       f_p: np.ndarray, f_far: np.ndarray, f_far_t: np.ndarray) -> tuple[float, int, int, int, int, int]:
    """Ordering on a tree of at most two children a node: the root's box, then the
    slide's second FindIntersection.  Both children's boxes are tested; the nearer
    is visited first (a tie in ``bv_t`` goes to the smaller node id, as the
    reference's sort does) and the farther waits in the frame, with its ``bv_t``:
    ``f_far`` (-1: none) and ``f_far_t``."""
    nodes, links, ids, tris, shapes = pk[0], pk[1], pk[2], pk[3], pk[4]
    visits, box_tests, tests, exits = 0, 1, 0, 0
    ok, _ = slab_node(nodes, links, 0, ray)
    if not ok:
        return np.inf, -1, visits, box_tests, tests, exits
    top, node = 0, 0
    while True:
        visits += 1                                 # a call of FindIntersection( ray , node )
        t, p, n = nearest_shape(links, tris, shapes, node, ray, parallel, inside, fused)
        tests += n
        near, far, near_t, far_t = -1, -1, 0.0, 0.0
        first, count = links[node, CHILDREN] >> 16, (links[node, CHILDREN] >> 1) & MAX_CHILDREN
        if count:                                   # intersections with the child bounding volumes
            box_tests += count
            ok, t0 = slab_node(nodes, links, first, ray)
            ok1, t1 = False, 0.0
            if count == 2:
                ok1, t1 = slab_node(nodes, links, first + 1, ray)
            if ok and ok1:                          # front to back, without a sort
                if t1 < t0 or (t1 == t0 and ids[first + 1] < ids[first]):
                    near, near_t, far, far_t = first + 1, t1, first, t0
                else:
                    near, near_t, far, far_t = first, t0, first + 1, t1
            elif ok:
                near, near_t = first, t0
            elif ok1:
                near, near_t = first + 1, t1
        if near >= 0:
            if p >= 0 and t < near_t:               # if( min_t < bv_t[child] ) break
                exits += 2 if far >= 0 else 1
            else:                                   # FindIntersection( ray , nearer child )
                f_t[top], f_p[top], f_far[top], f_far_t[top] = t, p, far, far_t
                top += 1
                node = near
                continue
        while True:                                 # return { min_t , min_shape } to the callers
            if top == 0:
                return (t if p >= 0 else np.inf), p, visits, box_tests, tests, exits
            top -= 1
            if p >= 0 and compiled_closer(t, p, f_t[top], f_p[top]):
                f_t[top], f_p[top] = t, p
            far = f_far[top]
            if far >= 0:
                f_far[top] = -1
                if not (f_p[top] >= 0 and f_t[top] < f_far_t[top]):
                    top += 1                        # FindIntersection( ray , farther child )
                    node = far
                    break
                exits += 1                          # if( min_t < bv_t[child] ) break
            t, p = f_t[top], f_p[top]


@njit(error_model="numpy")
def trace_ordered(pk: tuple, ray: tuple, parallel: float, inside: float, fused: bool, f_t: np.ndarray,
                  f_p: np.ndarray, f_k: np.ndarray, f_n: np.ndarray, c_t: np.ndarray,
                  c_node: np.ndarray) -> tuple[float, int, int, int, int, int]:
    """Ordering on a tree of any number of children a node: the root's box, then the
    slide's second FindIntersection.

    The ``f_*`` arrays are the frames (a call's own ``min_t``, shape, next child,
    children hit), ``c_*`` each frame's children sorted by ``bv_t``
    (``len(c_t) // len(f_t)`` slots a frame)."""
    nodes, links, ids, tris, shapes = pk[0], pk[1], pk[2], pk[3], pk[4]
    width = c_t.shape[0] // f_t.shape[0]
    visits, box_tests, tests, exits = 0, 1, 0, 0
    ok, _ = slab_node(nodes, links, 0, ray)
    if not ok:
        return np.inf, -1, visits, box_tests, tests, exits
    top, node = 0, 0
    while True:
        if node >= 0:                       # enter `node`: a new call of FindIntersection
            visits += 1
            t, p, n = nearest_shape(links, tris, shapes, node, ray, parallel, inside, fused)
            f_t[top], f_p[top] = t, p
            tests += n
            base, n = top * width, 0
            first, count = links[node, CHILDREN] >> 16, (links[node, CHILDREN] >> 1) & MAX_CHILDREN
            for child in range(first, first + count):
                box_tests += 1
                ok, t_box = slab_node(nodes, links, child, ray)
                if ok:                      # insert, keeping (bv_t, child) sorted front to back
                    m = n
                    while m > 0 and (c_t[base + m - 1] > t_box
                                     or (c_t[base + m - 1] == t_box and ids[c_node[base + m - 1]] > ids[child])):
                        c_t[base + m], c_node[base + m] = c_t[base + m - 1], c_node[base + m - 1]
                        m -= 1
                    c_t[base + m], c_node[base + m] = t_box, child
                    n += 1
            f_k[top], f_n[top] = 0, n
            node = -1
        k, n, base = f_k[top], f_n[top], top * width
        if k < n:
            if f_p[top] >= 0 and f_t[top] < c_t[base + k]:   # if( min_t < bv_t[child] ) break
                exits += n - k
                f_k[top] = n
            else:                                           # FindIntersection( ray , child )
                f_k[top] = k + 1
                node = c_node[base + k]
                top += 1
                continue
        t, p = f_t[top], f_p[top]                           # return { min_t , min_shape }
        if top == 0:
            return (t if p >= 0 else np.inf), p, visits, box_tests, tests, exits
        top -= 1
        if p >= 0 and compiled_closer(t, p, f_t[top], f_p[top]):
            f_t[top], f_p[top] = t, p


@njit(error_model="numpy")
def trace_rejection(pk: tuple, ray: tuple, parallel: float, inside: float, fused: bool, f_node: np.ndarray,
                    f_t: np.ndarray, f_p: np.ndarray, f_k: np.ndarray) -> tuple[float, int, int, int, int, int]:
    """Trivial rejection: the slide's first FindIntersection (a box test first in every call)."""
    nodes, links, ids, tris, shapes = pk[0], pk[1], pk[2], pk[3], pk[4]
    visits, box_tests, tests = 0, 0, 0
    top, node = -1, 0
    while True:
        if node >= 0:                       # a call of FindIntersection( ray , node )
            visits += 1
            box_tests += 1
            ok, _ = slab_node(nodes, links, node, ray)
            if ok:
                top += 1
                f_node[top] = node
                t, p, n = nearest_shape(links, tris, shapes, node, ray, parallel, inside, fused)
                f_t[top], f_p[top] = t, p
                tests += n
                f_k[top] = 0
            elif top < 0:                   # the root's box was missed
                return np.inf, -1, visits, box_tests, tests, 0
            node = -1
        k, parent = f_k[top], f_node[top]
        if k < (links[parent, CHILDREN] >> 1) & MAX_CHILDREN:   # for each child_node of node
            f_k[top] = k + 1
            node = (links[parent, CHILDREN] >> 16) + k
            continue
        t, p = f_t[top], f_p[top]
        if top == 0:
            return (t if p >= 0 else np.inf), p, visits, box_tests, tests, 0
        top -= 1
        if p >= 0 and compiled_closer(t, p, f_t[top], f_p[top]):
            f_t[top], f_p[top] = t, p
