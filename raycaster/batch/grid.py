"""The uniform grid for whole images: its packed form and its FindIntersection, compiled.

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

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Mapping

import numpy as np
from numpy.typing import NDArray

from raycaster.batch.jit import njit, prange
from raycaster.batch.kernels import (compiled_closer, parallel_of, ray_of, slab3_span, test_triangle,
                                     triangle_constants)
from raycaster.batch.packing import Answers, Packed, Rays, packer, rows_of
from raycaster.batch.result import CELL_VISITS, PRIMITIVE_TESTS

if TYPE_CHECKING:
    from raycaster.structures.grid import Grid

__all__ = ["PackedGrid", "pack", "trace_many"]


@dataclass(frozen=True, eq=False)
class PackedGrid(Packed):
    """The arrays the grid kernel reads, all taken from the built grid as it stands.

    Attributes
    ----------
    lo, hi : (3,) float ndarray
        The grid's box (``grid.box``).
    cell_size : (3,) float ndarray
        ``grid.cell_size``.
    resolution : (3,) int ndarray
        Cells per axis.
    starts : (cells + 1,) int ndarray
        Cell ``c`` (row-major, :meth:`~raycaster.structures.grid.Grid.node_id`)
        lists rows ``starts[c]:starts[c + 1]`` of ``triangles`` and ``shapes``.
    triangles : (references, 17) float ndarray
        One row per primitive reference, cell after cell (see :mod:`raycaster.batch.kernels`).
    shapes : (references,) int ndarray
        The scene index of each row's primitive, in the cell's order.
    primitives : int
        The scene's size (the mailbox's).
    """

    lo: NDArray[np.float64]
    hi: NDArray[np.float64]
    cell_size: NDArray[np.float64]
    resolution: NDArray[np.int64]
    starts: NDArray[np.int64]
    triangles: NDArray[np.float64]
    shapes: NDArray[np.int64]
    primitives: int

    def arrays(self) -> tuple[np.ndarray, ...]:
        """The tuple the kernel takes: ``(lo, hi, cell_size, resolution, starts, triangles, shapes)``."""
        return (self.lo, self.hi, self.cell_size, self.resolution, self.starts, self.triangles, self.shapes)

    def trace(self, rays: Rays, answers: Answers, params: Mapping[str, Any]) -> None:
        """:func:`trace_many` of the rays (an empty scene: every ray misses, counting nothing)."""
        if self.primitives:
            trace_many(self.arrays(), *rays, *triangle_constants(), self.primitives, *answers)


@packer("grid", "grid traversal")
def pack(grid: Grid) -> PackedGrid:
    """The arrays of a built 3D :class:`~raycaster.structures.grid.Grid`."""
    starts = np.array(grid.cell_start, dtype=np.int64)     # row-major, as node_id numbers them
    shapes = np.array(grid.cell_prims, dtype=np.int64)
    return PackedGrid(np.array(grid.box.lo, dtype=np.float64), np.array(grid.box.hi, dtype=np.float64),
                      np.array(grid.cell_size, dtype=np.float64), np.array(grid.resolution, dtype=np.int64),
                      starts, rows_of(grid.scene, shapes), shapes, primitives=len(grid.scene))


@njit
def trace_grid(pk: tuple, ray: tuple, ray_id: int, parallel: float, inside: float, fused: bool,
               stamp: np.ndarray, cell: np.ndarray, step: np.ndarray, t_delta: np.ndarray,
               t_max: np.ndarray) -> tuple[float, int, int, int]:
    """FindIntersection( ray , grid ) for one ray.

    ``pk`` is :meth:`PackedGrid.arrays`; ``ray`` is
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
            if t == t and compiled_closer(t, shape, best_t, best_p):    # if( t < min_t )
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

    ``tolerance``, ``pad``, ``inside`` and ``fused`` are :func:`~raycaster.batch.kernels.triangle_constants`,
    ``primitives`` the scene's size (the mailbox's).  Writes ``t_out`` (inf on a miss), ``p_out`` (-1 on a
    miss) and ``counts`` (``cell_visits`` and ``primitive_tests`` of a row of counters a ray)."""
    count = origins.shape[0]
    chunk = 1024                            # one mailbox a chunk: its slots are stamped with the ray's index
    for c in prange((count + chunk - 1) // chunk):
        stamp = np.full(primitives, -1, dtype=np.int64)
        cell = np.empty(3, dtype=np.int64)
        step = np.empty(3, dtype=np.int64)
        t_delta = np.empty(3)
        t_max = np.empty(3)
        for r in range(c * chunk, min(count, (c + 1) * chunk)):
            ray = ray_of(r, origins, directions, inverses, t_mins, t_maxs, pad)
            parallel = parallel_of(ray, tolerance, fused)
            t, p, visits, tests = trace_grid(pk, ray, r, parallel, inside, fused, stamp, cell, step, t_delta,
                                             t_max)
            t_out[r], p_out[r] = t, p
            counts[r, CELL_VISITS], counts[r, PRIMITIVE_TESTS] = visits, tests
