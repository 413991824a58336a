"""The octree's FindIntersection and Traverse, compiled, for many rays at once.

The reference (:meth:`raycaster.structures.octree.Octree.intersect`) recurses,
sharing one ``min_t`` between all calls.  Here the pending calls are entries
``(cell, cell_t)`` on an explicit stack: a node's hit children are sorted front
to back by ``cell_t`` (ties: child order), exactly as the reference sorts
them, and pushed far to near, so the nearest is popped, and its whole subtree
traversed, before the next sibling: the reference's order of calls.

The bail-out ``if( min_t < cell_t[child_cell] ) break`` is checked as each
entry is popped.  That prunes what the reference prunes: once it holds for a
child, it holds for every later sibling too (their ``cell_t`` is no smaller
and nothing is traversed between them, so ``min_t`` does not change), and the
reference counts one early exit for each of them, as this does.

The counters are the reference's:

- ``node_visits``: calls of Traverse (entries popped and not pruned);
- ``box_tests``: every slab test, the root's included;
- ``primitive_tests``: every ``Intersect( ray , shape )`` (leaves have no mailbox);
- ``early_exits``: children skipped by the bail-out.
"""

from __future__ import annotations

import math

import numpy as np

from raycaster.batch.jit import njit, prange
from raycaster.batch.kernels import dot3, slab3, test_triangle
from raycaster.batch.traverse import _closer


@njit
def trace_octree(pk: tuple, ray: tuple, parallel: float, inside: float, fused: bool, s_node: np.ndarray,
                 s_t: np.ndarray, c_node: np.ndarray, c_t: np.ndarray) -> tuple[float, int, int, int, int, int]:
    """FindIntersection( ray , tree ) for one ray.

    ``pk`` is :meth:`~raycaster.batch.octree.PackedOctree.arrays`; ``ray`` is
    ``(ox, oy, oz, dx, dy, dz, ix, iy, iz, t_min, t_max, pad)``; ``s_*`` the
    stack (a cell and its ``cell_t``), ``c_*`` scratch for one node's sorted
    children.  Returns ``(t, primitive, node_visits, box_tests,
    primitive_tests, early_exits)``; ``(inf, -1, ...)`` on a miss."""
    info, lo, hi, children, tris, shapes = pk[0], pk[1], pk[2], pk[3], pk[4], pk[5]
    visits, box_tests, tests, exits = 0, 1, 0, 0
    best_t, best_p = np.inf, -1                             # { min_t , first_shape } = { inf , NULL }
    ok, t_root = slab3(lo, hi, info, 0, ray)                # if( intersect( ray , tree.root.box ) )
    if not ok:
        return np.inf, -1, visits, box_tests, tests, exits
    s_node[0], s_t[0], top = 0, t_root, 1                   # Traverse( ray , tree.root , min_t , first_shape )
    while top > 0:
        top -= 1
        node, cell_t = s_node[top], s_t[top]
        if best_p >= 0 and best_t < cell_t:                 # if( min_t < cell_t[child_cell] ) break
            exits += 1
            continue
        visits += 1
        if info[node, 0] == info[node, 1]:                  # if( node is a leaf )
            for k in range(info[node, 2], info[node, 3]):   # foreach shape in node
                shape = shapes[k]
                tests += 1
                t = test_triangle(tris, k, ray, parallel, inside, fused)   # t = Intersect( ray , shape )
                if t == t and _closer(t, shape, best_t, best_p):          # if( t < min_t )
                    best_t, best_p = t, shape
            continue
        n = 0
        for k in range(info[node, 0], info[node, 1]):       # foreach child_cell of node
            child = children[k]
            box_tests += 1
            ok, t_box = slab3(lo, hi, info, child, ray)     # cell_t[child_cell] = intersect( ray , child_cell.box )
            if ok:                                          # insert, keeping cell_t sorted (ties: child order)
                m = n
                while m > 0 and c_t[m - 1] > t_box:
                    c_t[m], c_node[m] = c_t[m - 1], c_node[m - 1]
                    m -= 1
                c_t[m], c_node[m] = t_box, child
                n += 1
        for m in range(n - 1, -1, -1):                      # for each intersected child_cell, near first
            s_node[top], s_t[top] = c_node[m], c_t[m]
            top += 1
    return (best_t if best_p >= 0 else np.inf), best_p, visits, box_tests, tests, exits


@njit(parallel=True)
def trace_many(pk: tuple, origins: np.ndarray, directions: np.ndarray, inverses: np.ndarray,
               t_mins: np.ndarray, t_maxs: np.ndarray, tolerance: float, pad: float, inside: float,
               fused: bool, stack: int, max_children: int, t_out: np.ndarray, p_out: np.ndarray,
               counts: np.ndarray) -> None:
    """Trace every ray (rows of ``origins``/``directions``), in chunks across threads.

    ``tolerance`` is ``PARALLEL_TOLERANCE``, ``stack`` the most entries the
    stack can hold.  Writes ``t_out`` (inf on a miss), ``p_out`` (-1 on a
    miss) and ``counts`` (one row of four counters per ray)."""
    count = origins.shape[0]
    chunk = 256
    for c in prange((count + chunk - 1) // chunk):
        s_node = np.empty(stack, dtype=np.int64)
        s_t = np.empty(stack)
        c_node = np.empty(max_children, dtype=np.int64)
        c_t = np.empty(max_children)
        for r in range(c * chunk, min(count, (c + 1) * chunk)):
            dx, dy, dz = directions[r, 0], directions[r, 1], directions[r, 2]
            ray = (origins[r, 0], origins[r, 1], origins[r, 2], dx, dy, dz,
                   inverses[r, 0], inverses[r, 1], inverses[r, 2], t_mins[r], t_maxs[r], pad)
            parallel = tolerance * math.sqrt(dot3(dx, dy, dz, dx, dy, dz, fused))   # as Triangle computes it
            t, p, visits, box_tests, tests, exits = trace_octree(pk, ray, parallel, inside, fused, s_node, s_t,
                                                                 c_node, c_t)
            t_out[r], p_out[r] = t, p
            counts[r, 0], counts[r, 1], counts[r, 2], counts[r, 3] = visits, box_tests, tests, exits
