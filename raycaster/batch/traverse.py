"""The BVH's two FindIntersections, compiled, for many rays at once.

The reference recurses; here each recursive call is a *frame* on an explicit
stack holding what the call holds: its node, its own ``min_t`` and shape (the
slides keep a local minimum per call), and how far it has got through its
children.  A frame that finishes hands its result to the frame below, which
keeps it if it is closer, exactly as ``{ t , shape } = FindIntersection(...)``
followed by ``if( t < min_t )`` does.  The counters are the reference's:

- ``node_visits``: calls of FindIntersection (frames pushed);
- ``box_tests``: every slab test, the root's included;
- ``primitive_tests``: every ``Intersect( ray , shape )``;
- ``early_exits``: children skipped by ``if( min_t < bv_t ) break``.
"""

from __future__ import annotations

import math

import numpy as np

from raycaster.batch.jit import njit, prange
from raycaster.batch.kernels import dot3, slab3, test_triangle


@njit(inline="always")
def _closer(t: float, p: int, best_t: float, best_p: int) -> bool:
    """:func:`raycaster.hit.closer`: nearer, or as near with a smaller index."""
    return best_p < 0 or t < best_t or (t == best_t and p < best_p)


@njit(inline="always")
def _test_shapes(node: int, pk: tuple, ray: tuple, parallel: float, inside: float,
                 fused: bool) -> tuple[float, int, int]:
    """``foreach shape in node``: the nearest of the node's own shapes
    ``(t, shape, tests)``, ``(NaN, -1, tests)`` if none is hit."""
    info, tris, shapes = pk[0], pk[4], pk[5]
    best_t, best_p = np.nan, -1
    first, last = info[node, 2], info[node, 3]
    for k in range(first, last):
        shape = shapes[k]
        t = test_triangle(tris, k, ray, parallel, inside, fused)
        if t == t and _closer(t, shape, best_t, best_p):
            best_t, best_p = t, shape
    return best_t, best_p, last - first


@njit
def trace_ordered(pk: tuple, ray: tuple, parallel: float, inside: float, fused: bool, f_t: np.ndarray,
                  f_p: np.ndarray, f_k: np.ndarray, f_n: np.ndarray, c_t: np.ndarray,
                  c_node: np.ndarray) -> tuple[float, int, int, int, int, int]:
    """Ordering: test the root's box, then the slide's second FindIntersection.

    ``ray`` is ``(ox, oy, oz, dx, dy, dz, ix, iy, iz, t_min, t_max, pad)``; the
    ``f_*`` arrays are the frames (a call's own ``min_t``, shape, next child,
    children hit), ``c_*`` each frame's children sorted by ``bv_t``
    (``max_children`` slots a frame).  Returns ``(t, primitive, node_visits,
    box_tests, primitive_tests, early_exits)``; ``(inf, -1, ...)`` on a miss."""
    info, lo, hi, children = pk[0], pk[1], pk[2], pk[3]
    width = c_t.shape[0] // f_t.shape[0]
    visits, box_tests, tests, exits = 0, 1, 0, 0
    ok, _ = slab3(lo, hi, info, 0, ray)
    if not ok:
        return np.inf, -1, visits, box_tests, tests, exits
    top, node = 0, 0
    while True:
        if node >= 0:                       # enter `node`: a new call of FindIntersection
            visits += 1
            t, p, n = _test_shapes(node, pk, ray, parallel, inside, fused)
            f_t[top], f_p[top] = t, p
            tests += n
            base, n = top * width, 0
            for k in range(info[node, 0], info[node, 1]):
                child = children[k]
                box_tests += 1
                ok, t_box = slab3(lo, hi, info, child, ray)
                if ok:                      # insert, keeping (bv_t, child) sorted front to back
                    m = n
                    while m > 0 and (c_t[base + m - 1] > t_box
                                     or (c_t[base + m - 1] == t_box and info[c_node[base + m - 1], 5] > info[child, 5])):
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
        if p >= 0 and _closer(t, p, f_t[top], f_p[top]):
            f_t[top], f_p[top] = t, p


@njit
def trace_rejection(pk: tuple, ray: tuple, parallel: float, inside: float, fused: bool, f_node: np.ndarray,
                    f_t: np.ndarray, f_p: np.ndarray, f_k: np.ndarray) -> tuple[float, int, int, int, int, int]:
    """Trivial rejection: the slide's first FindIntersection (a box test first in every call)."""
    info, lo, hi, children = pk[0], pk[1], pk[2], pk[3]
    visits, box_tests, tests = 0, 0, 0
    top, node = -1, 0
    while True:
        if node >= 0:                       # a call of FindIntersection( ray , node )
            visits += 1
            box_tests += 1
            ok, _ = slab3(lo, hi, info, node, ray)
            if ok:
                top += 1
                f_node[top] = node
                t, p, n = _test_shapes(node, pk, ray, parallel, inside, fused)
                f_t[top], f_p[top] = t, p
                tests += n
                f_k[top] = info[node, 0]
            elif top < 0:                   # the root's box was missed
                return np.inf, -1, visits, box_tests, tests, 0
            node = -1
        k = f_k[top]
        if k < info[f_node[top], 1]:    # for each child_node of node
            f_k[top] = k + 1
            node = children[k]
            continue
        t, p = f_t[top], f_p[top]
        if top == 0:
            return (t if p >= 0 else np.inf), p, visits, box_tests, tests, 0
        top -= 1
        if p >= 0 and _closer(t, p, f_t[top], f_p[top]):
            f_t[top], f_p[top] = t, p


@njit(parallel=True)
def trace_many(pk: tuple, ordering: bool, origins: np.ndarray, directions: np.ndarray, inverses: np.ndarray,
               t_mins: np.ndarray, t_maxs: np.ndarray, tolerance: float, pad: float, inside: float,
               fused: bool, depth: int, max_children: int, t_out: np.ndarray, p_out: np.ndarray,
               counts: np.ndarray) -> None:
    """Trace every ray (rows of ``origins``/``directions``), in chunks across threads.

    ``tolerance`` is ``PARALLEL_TOLERANCE``.  Writes ``t_out`` (inf on a miss),
    ``p_out`` (-1 on a miss) and ``counts`` (one row of four counters per ray)."""
    count = origins.shape[0]
    chunk = 256
    frames = depth + 2
    for c in prange((count + chunk - 1) // chunk):
        f_node = np.empty(frames, dtype=np.int64)
        f_t = np.empty(frames)
        f_p = np.empty(frames, dtype=np.int64)
        f_k = np.empty(frames, dtype=np.int64)
        f_n = np.empty(frames, dtype=np.int64)
        c_t = np.empty(frames * max_children)
        c_node = np.empty(frames * max_children, dtype=np.int64)
        for r in range(c * chunk, min(count, (c + 1) * chunk)):
            dx, dy, dz = directions[r, 0], directions[r, 1], directions[r, 2]
            ray = (origins[r, 0], origins[r, 1], origins[r, 2], dx, dy, dz,
                   inverses[r, 0], inverses[r, 1], inverses[r, 2], t_mins[r], t_maxs[r], pad)
            parallel = tolerance * math.sqrt(dot3(dx, dy, dz, dx, dy, dz, fused))   # as Triangle computes it
            if ordering:
                t, p, visits, box_tests, tests, exits = trace_ordered(pk, ray, parallel, inside, fused, f_t, f_p, f_k,
                                                                  f_n, c_t, c_node)
            else:
                t, p, visits, box_tests, tests, exits = trace_rejection(pk, ray, parallel, inside, fused, f_node,
                                                                    f_t, f_p, f_k)
            t_out[r], p_out[r] = t, p
            counts[r, 0], counts[r, 1], counts[r, 2], counts[r, 3] = visits, box_tests, tests, exits
