"""``grid.intersect_many(origins, directions)``: the uniform grid's traversal for whole images.

One call traces many rays and returns, per ray, what the reference
``grid.intersect(ray, CountingRecorder())`` returns and counts: the same hit,
the same cells visited and the same primitive tests, ray for ray.

Two paths give those answers, as for the BVH (:mod:`raycaster.batch.bvh`):

- compiled (numba, the optional extra ``fast``) for scenes of 3D triangles:
  the reference's 3D DDA, line for line (:mod:`raycaster.batch.grid_traverse`),
  each ray on its own, across all cores;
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
class PackedGrid:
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
    """

    lo: NDArray[np.float64]
    hi: NDArray[np.float64]
    cell_size: NDArray[np.float64]
    resolution: NDArray[np.int64]
    starts: NDArray[np.int64]
    triangles: NDArray[np.float64]
    shapes: NDArray[np.int64]

    def arrays(self) -> tuple[np.ndarray, ...]:
        """The tuple the kernel takes: ``(lo, hi, cell_size, resolution, starts, triangles, shapes)``."""
        return (self.lo, self.hi, self.cell_size, self.resolution, self.starts, self.triangles, self.shapes)


_CACHE: "weakref.WeakKeyDictionary[Any, PackedGrid]" = weakref.WeakKeyDictionary()


def pack_grid(grid: Any) -> PackedGrid:
    """The arrays of a 3D ``grid`` (cached per structure: a grid does not change once built)."""
    packed = _CACHE.get(grid)
    if packed is not None:
        return packed
    lists = [grid.cells[index] for index in np.ndindex(*grid.resolution)]   # row-major, as node_id numbers them
    sizes = np.array([len(shapes) for shapes in lists], dtype=np.int64)
    starts = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
    shapes = np.fromiter((s for cell in lists for s in cell), dtype=np.int64, count=int(starts[-1]))
    packed = PackedGrid(np.array(grid.box.lo, dtype=np.float64), np.array(grid.box.hi, dtype=np.float64),
                        np.array(grid.cell_size, dtype=np.float64), np.array(grid.resolution, dtype=np.int64),
                        starts, np.ascontiguousarray(pack_triangles(grid.scene)[shapes]), shapes)
    _CACHE[grid] = packed
    return packed


def intersect_many(grid: Any, origins: ArrayLike, directions: ArrayLike, t_min: ArrayLike = 0.0,
                   t_max: ArrayLike = np.inf, method: str = "auto") -> BatchResult:
    """Trace many rays through a uniform grid.

    Parameters
    ----------
    grid : Grid
        A built :class:`~raycaster.structures.grid.Grid`.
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
        ``t`` (inf on a miss), ``primitive`` (-1 on a miss), ``cell_visits`` and
        ``primitive_tests``; the other counters are zero, as the reference's are.

    Raises
    ------
    ValueError
        On a malformed ray (naming the first bad row) or an unknown ``method``.
    """
    return run(grid, origins, directions, t_min, t_max, method, "grid traversal",
               lambda o, d, inverses, lo, hi: _compiled_many(grid, o, d, inverses, lo, hi))


def _compiled_many(grid: Any, o: np.ndarray, d: np.ndarray, inverses: np.ndarray, t_min: np.ndarray,
                   t_max: np.ndarray) -> BatchResult:
    from raycaster.batch.grid_traverse import trace_many

    count = len(o)
    t_out = np.full(count, np.inf)
    p_out = np.full(count, -1, dtype=np.int64)
    counts = np.zeros((count, 2), dtype=np.int64)
    if count and len(grid.scene):        # an empty scene: every ray misses, counting nothing
        trace_many(pack_grid(grid).arrays(), o, d, inverses, t_min, t_max, *triangle_constants(),
                   len(grid.scene), t_out, p_out, counts)
    zeros = np.zeros(count, dtype=np.int64)
    return BatchResult(t_out, p_out, zeros, zeros.copy(), counts[:, 1].copy(), zeros.copy(), method="compiled",
                       cell_visits=counts[:, 0].copy())
