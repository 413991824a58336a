"""The uniform grid's FindIntersection, compiled, for many rays at once.

The reference (:meth:`raycaster.structures.grid.Grid.intersect`) is already a
loop, so the kernel is the same loop, line for line:

1. clip the ray to the grid's box (``{ t_in , t_out } = intersect( ray , grid.bBox )``);
2. ``cell = grid.cellOf( ray( t_in ) )``, then per axis ``step``, ``tDelta``
   and ``tMax`` (Amanatides & Woo), stepping into the neighbour when the ray
   starts on a boundary heading out of its cell;
3. walk at most ``sum(resolution)`` cells: test the cell's shapes not tested
   yet (the mailbox: ``stamp[shape] == ray`` means "already tested"), stop if
   the closest hit lies inside the cell (``min_t <= t_exit``), else step along
   the axis with the smallest ``tMax``.

Every number is computed from the same operands in the same order as the
reference does (Python floats and numpy scalars round alike), so the cells
visited, the shapes tested and the hit are the reference's.  The counters:

- ``cell_visits``: cells walked through (the reference's CELL_VISIT events);
- ``primitive_tests``: every ``Intersect( ray , shape )`` (each shape at most once).

The grid box test is no counted box test (the reference records none).
"""

from __future__ import annotations

import math

import numpy as np

from raycaster.batch.jit import njit, prange
from raycaster.batch.kernels import dot3, slab3_span, test_triangle
from raycaster.batch.traverse import _closer


@njit
def trace_grid(pk: tuple, ray: tuple, ray_id: int, parallel: float, inside: float, fused: bool,
               stamp: np.ndarray, cell: np.ndarray, step: np.ndarray, t_delta: np.ndarray,
               t_max: np.ndarray) -> tuple[float, int, int, int]:
    """FindIntersection( ray , grid ) for one ray.

    ``pk`` is :meth:`~raycaster.batch.grid.PackedGrid.arrays`; ``ray`` is
    ``(ox, oy, oz, dx, dy, dz, ix, iy, iz, t_min, t_max, pad)``; ``stamp`` the
    mailbox (one slot per scene primitive, ``ray_id`` once tested by this ray);
    ``cell``, ``step``, ``t_delta``, ``t_max`` three-slot scratch arrays.
    Returns ``(t, primitive, cell_visits, primitive_tests)``, ``(inf, -1, ...)`` on a miss."""
    box_lo, box_hi, cell_size, resolution, starts, tris, shapes = pk[0], pk[1], pk[2], pk[3], pk[4], pk[5], pk[6]
    visits, tests = 0, 0
    best_t, best_p = np.inf, -1                               # { min_t , first_shape } = { inf , NULL }
    ok, t_in, t_out = slab3_span(box_lo, box_hi, ray)          # { t_in , t_out } = intersect( ray , grid.bBox )
    if not ok:
        return np.inf, -1, visits, tests
    for a in range(3):                                          # cell = grid.cellOf( ray( t_in ) )
        index = np.floor(((ray[a] + t_in * ray[3 + a]) - box_lo[a]) / cell_size[a])
        cell[a] = int(min(max(index, 0.0), float(resolution[a] - 1)))
    for a in range(3):                                          # for each axis a
        v = ray[3 + a]
        step[a], t_delta[a], t_max[a] = 0, np.inf, np.inf
        if v == 0.0:
            continue                                            # parallel to this axis: never steps along it
        step[a] = 1 if v > 0 else -1
        t_delta[a] = cell_size[a] / abs(v)
        plane = box_lo[a] + float(cell[a] + (1 if step[a] > 0 else 0)) * cell_size[a]
        t_max[a] = (plane - ray[a]) / v
        # A ray starting on a cell boundary, heading out of the cell, starts in the neighbour.
        if t_max[a] <= t_in and 0 <= cell[a] + step[a] < resolution[a]:
            cell[a] += step[a]
            t_max[a] += t_delta[a]
    t_enter = t_in
    for _ in range(resolution[0] + resolution[1] + resolution[2]):   # while( cell is inside the grid )
        node = (cell[0] * resolution[1] + cell[1]) * resolution[2] + cell[2]
        a = 0                                                   # a = axis with the smallest tMax[a]
        if t_max[1] < t_max[a]:
            a = 1
        if t_max[2] < t_max[a]:
            a = 2
        t_exit = max(t_enter, min(t_max[a], t_out))            # the ray leaves the cell at t_exit
        visits += 1
        for k in range(starts[node], starts[node + 1]):         # foreach shape in cell not tested yet
            shape = shapes[k]
            if stamp[shape] == ray_id:
                continue
            stamp[shape] = ray_id
            tests += 1
            t = test_triangle(tris, k, ray, parallel, inside, fused)   # t = Intersect( ray , shape )
            if t == t and _closer(t, shape, best_t, best_p):    # if( t < min_t )
                best_t, best_p = t, shape
        if best_p >= 0 and best_t <= t_exit:                    # if( min_t <= t_exit ) break
            return best_t, best_p, visits, tests
        if t_max[a] >= t_out:
            break                                               # the ray leaves the grid (or ends) in this cell
        cell[a] += step[a]                                      # cell[a] += step[a]
        if not 0 <= cell[a] < resolution[a]:
            break
        t_max[a] += t_delta[a]                                  # tMax[a] += tDelta[a]
        t_enter = t_exit
    return (best_t if best_p >= 0 else np.inf), best_p, visits, tests


@njit(parallel=True)
def trace_many(pk: tuple, origins: np.ndarray, directions: np.ndarray, inverses: np.ndarray,
               t_mins: np.ndarray, t_maxs: np.ndarray, tolerance: float, pad: float, inside: float,
               fused: bool, primitives: int, t_out: np.ndarray, p_out: np.ndarray, counts: np.ndarray) -> None:
    """Trace every ray (rows of ``origins``/``directions``), in chunks across threads.

    ``tolerance`` is ``PARALLEL_TOLERANCE``, ``primitives`` the scene's size (the
    mailbox's).  Writes ``t_out`` (inf on a miss), ``p_out`` (-1 on a miss) and
    ``counts`` (``cell_visits``, ``primitive_tests`` per ray)."""
    count = origins.shape[0]
    chunk = 1024                            # one mailbox a chunk: its slots are stamped with the ray's index
    for c in prange((count + chunk - 1) // chunk):
        stamp = np.full(primitives, -1, dtype=np.int64)
        cell = np.empty(3, dtype=np.int64)
        step = np.empty(3, dtype=np.int64)
        t_delta = np.empty(3)
        t_max = np.empty(3)
        for r in range(c * chunk, min(count, (c + 1) * chunk)):
            dx, dy, dz = directions[r, 0], directions[r, 1], directions[r, 2]
            ray = (origins[r, 0], origins[r, 1], origins[r, 2], dx, dy, dz,
                   inverses[r, 0], inverses[r, 1], inverses[r, 2], t_mins[r], t_maxs[r], pad)
            parallel = tolerance * math.sqrt(dot3(dx, dy, dz, dx, dy, dz, fused))   # as Triangle computes it
            t, p, visits, tests = trace_grid(pk, ray, r, parallel, inside, fused, stamp, cell, step, t_delta,
                                             t_max)
            t_out[r], p_out[r] = t, p
            counts[r, 0], counts[r, 1] = visits, tests
