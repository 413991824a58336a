"""What a batch traversal returns, and the checks its rays get (those of :class:`Ray`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from raycaster.events import Counters

IntArray = NDArray[np.int64]


#: The counter columns every kernel writes, one row a ray: the fields of :class:`Counters`, in order.
COUNTERS: tuple[str, ...] = tuple(Counters().to_dict())
NODE_VISITS, BOX_TESTS, CELL_VISITS, PRIMITIVE_TESTS, EARLY_EXITS = range(len(COUNTERS))


@dataclass
class BatchResult:
    """Per-ray answers and counters of a batch traversal.

    Attributes
    ----------
    t : (n,) float ndarray
        The closest hit's ray parameter, ``inf`` on a miss.
    primitive : (n,) int ndarray
        The closest hit's primitive index, -1 on a miss.
    node_visits, box_tests, cell_visits, primitive_tests, early_exits : (n,) int ndarray
        What the reference's :class:`~raycaster.events.CountingRecorder` counts
        (zero where the structure has no such step: a BVH visits no cells).
    method : str
        Which path traced the rays: ``"compiled"`` or ``"reference"``.
    """

    t: NDArray[np.float64]
    primitive: IntArray
    node_visits: IntArray
    box_tests: IntArray
    cell_visits: IntArray
    primitive_tests: IntArray
    early_exits: IntArray
    method: str = "compiled"

    def __len__(self) -> int:
        return len(self.t)

    @classmethod
    def of_counts(cls, t: NDArray[np.float64], primitive: IntArray, counts: IntArray,
                  method: str = "compiled") -> BatchResult:
        """A result from ``(n,)`` answers and ``(n, 5)`` counts, one column a counter of :data:`COUNTERS`."""
        return cls(t, primitive, *(counts[:, k].copy() for k in range(len(COUNTERS))), method=method)

    def counters(self, index: int) -> Counters:
        """Ray ``index``'s counters, as the reference reports them."""
        return Counters(**{name: int(getattr(self, name)[index]) for name in COUNTERS})

    def counter_arrays(self) -> dict[str, IntArray]:
        """Every counter, by name (the names of :class:`~raycaster.events.Counters`)."""
        return {name: getattr(self, name) for name in COUNTERS}


def check_rays(origins: ArrayLike, directions: ArrayLike, t_min: ArrayLike, t_max: ArrayLike,
               dim: int | None) -> tuple[NDArray[np.float64], ...]:
    """The rays as contiguous float arrays, checked as :class:`~raycaster.geometry.Ray` checks one.

    Parameters
    ----------
    origins, directions : (n, dim) array_like
    t_min, t_max : float or (n,) array_like
    dim : int or None
        The scene's dimension (``None``: 2 or 3, as the arrays say).

    Returns
    -------
    origins, directions : (n, dim) float ndarray
    t_min, t_max : (n,) float ndarray

    Raises
    ------
    ValueError
        Naming the first offending row.
    """
    o = np.ascontiguousarray(origins, dtype=np.float64)
    d = np.ascontiguousarray(directions, dtype=np.float64)
    if o.ndim != 2 or o.shape != d.shape or o.shape[1] not in (2, 3):
        raise ValueError(f"origins and directions must be (n, 2) or (n, 3) arrays of one shape, "
                         f"got {o.shape} and {d.shape}")
    if dim is not None and o.shape[1] != dim:
        raise ValueError(f"{o.shape[1]}D rays cannot be cast into a {dim}D scene")
    n = len(o)
    lo = np.ascontiguousarray(np.broadcast_to(np.asarray(t_min, dtype=np.float64), (n,)))
    hi = np.ascontiguousarray(np.broadcast_to(np.asarray(t_max, dtype=np.float64), (n,)))

    with np.errstate(over="ignore", under="ignore", invalid="ignore"):
        length2 = np.sum(d * d, axis=1)
        if (np.isfinite(o).all() and np.isfinite(lo).all() and (length2 > 0.0).all() and np.isfinite(length2).all()
                and (hi > lo).all()):        # every check below passes (a NaN fails hi > lo): no row to name
            return o, d, lo, hi

    def fail(mask: NDArray[np.bool_], message: str) -> None:
        bad = np.flatnonzero(mask)
        if len(bad):
            raise ValueError(f"ray {int(bad[0])}: {message}")

    fail(~np.isfinite(o).all(axis=1), "origin has a NaN or infinite component")
    fail(~np.isfinite(d).all(axis=1), "direction has a NaN or infinite component")
    fail(~(d != 0.0).any(axis=1), "direction is the zero vector")
    fail((length2 == 0.0) | ~np.isfinite(length2), "direction is too small or too large to square")
    fail(~np.isfinite(lo), "t_min must be finite")
    fail(np.isnan(hi), "t_max is NaN")
    fail(~(hi > lo), "t_max must be greater than t_min")
    return o, d, lo, hi
