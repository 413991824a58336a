"""Where the compiled k-d tree build cuts a node: the planes of ``KdTree._median_split``
and ``KdTree._sah_split`` over arrays (see :mod:`~raycaster.structures.kd_build`).

Every number is computed with the reference's operations in the reference's
order, so every comparison goes the same way.  The kernels are plain loops
over scalars: numba compiles numpy's sort, ``searchsorted`` and array
assignments slowly (seconds each on a fresh cache), and a loop says what it
does.  The median needs only the two middle values, so :func:`_select` finds
them (Hoare's selection, linear time) instead of sorting; ``searchsorted``
is :func:`_count_at_most` and :func:`_count_below`, binary searches.  No kernel is
called with a constant argument (numba would compile it again for that constant).
"""

from __future__ import annotations

import math

import numpy as np

from raycaster.batch.jit import njit

#: How many candidate planes the SAH build prices per axis (as ``kdtree.SAH_BINS``).
SAH_BINS = 32


@njit(nogil=True)
def _area(e0: float, e1: float, e2: float) -> float:
    """The surface area of a box of extents ``e0, e1, e2`` (``AABB.surface_area``)."""
    return 2.0 * (e0 * e1 + e1 * e2 + e2 * e0)


@njit(nogil=True)
def _merged_unique(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.unique(np.concatenate((a, b)))`` of two sorted arrays, by merging them."""
    out = np.empty(len(a) + len(b))
    i = j = n = 0
    while i < len(a) or j < len(b):
        if j >= len(b) or (i < len(a) and a[i] <= b[j]):
            value = a[i]
            i += 1
        else:
            value = b[j]
            j += 1
        if n == 0 or value != out[n - 1]:
            out[n] = value
            n += 1
    return out[:n]


@njit(nogil=True)
def _count_at_most(a: np.ndarray, value: float) -> int:
    """``np.searchsorted(a, value, side="right")`` in a sorted ``a``: how many are ``<= value``."""
    lo, hi = 0, len(a)
    while lo < hi:
        mid = (lo + hi) // 2
        if a[mid] <= value:
            lo = mid + 1
        else:
            hi = mid
    return lo


@njit(nogil=True)
def _count_below(a: np.ndarray, value: float) -> int:
    """``np.searchsorted(a, value, side="left")`` in a sorted ``a``: how many are ``< value``."""
    lo, hi = 0, len(a)
    while lo < hi:
        mid = (lo + hi) // 2
        if a[mid] < value:
            lo = mid + 1
        else:
            hi = mid
    return lo


@njit(nogil=True)
def sah_plane(edges: np.ndarray, rlo: np.ndarray, rhi: np.ndarray, pad: float) -> tuple[int, float]:
    """``KdTree._sah_split``'s choice: ``(axis, position)``, axis -1 if a leaf is cheaper.

    ``edges`` holds the node's shapes' bounds, sorted: the low edges along
    each axis in rows 0 to 2, the high edges in rows 3 to 5 (kept sorted from
    the root down, so no node sorts)."""
    count = edges.shape[1]
    best_cost, best_axis, best_position = float(count), -1, 0.0
    extent = np.zeros(3)                                      # AABB.extent: max(hi - lo, 0), 0 if empty
    if not (rlo[0] > rhi[0] or rlo[1] > rhi[1] or rlo[2] > rhi[2]):
        for k in range(3):
            d = rhi[k] - rlo[k]
            extent[k] = 0.0 if d < 0.0 else d
    node_area = _area(extent[0], extent[1], extent[2])
    half = np.empty(3)                                        # a half's extent
    for axis in range(3):
        los, his = edges[axis], edges[3 + axis]
        unique = _merged_unique(los, his)
        candidates = np.empty(max(len(unique) - 1, 0))
        n = 0
        for k in range(len(unique) - 1):
            middle = (unique[k] + unique[k + 1]) / 2          # between consecutive bound edges
            if middle > rlo[axis] and middle < rhi[axis]:
                candidates[n] = middle
                n += 1
        if n > SAH_BINS:                                      # np.linspace(0, n - 1, SAH_BINS).astype(int)
            step = (n - 1) / (SAH_BINS - 1)
            for k in range(SAH_BINS - 1):
                candidates[k] = candidates[int(k * step)]     # int(k * step) >= k: read before written
            candidates[SAH_BINS - 1] = candidates[n - 1]
            n = SAH_BINS
        lowest, where, is_nan = math.inf, -1, False
        for k in range(n):
            n_left = _count_at_most(los, candidates[k] + pad)
            n_right = count - _count_below(his, candidates[k] - pad)
            half[0], half[1], half[2] = extent[0], extent[1], extent[2]
            half[axis] = candidates[k] - rlo[axis]
            left_area = _area(half[0], half[1], half[2])
            half[axis] = rhi[axis] - candidates[k]
            right_area = _area(half[0], half[1], half[2])
            cost = 1.0 + (left_area * n_left + right_area * n_right) / node_area
            if n_left >= count or n_right >= count:
                cost = math.inf                               # no progress on a side
            if math.isnan(cost):
                is_nan = True
            elif where < 0 or cost < lowest:
                lowest, where = cost, k
        if n and not is_nan and lowest < best_cost:           # costs.min() < best_cost
            best_cost, best_axis, best_position = lowest, axis, candidates[where]
    return best_axis, best_position


@njit(nogil=True)
def _select(a: np.ndarray, k: int) -> float:
    """The ``k``-th smallest of ``a`` (``np.sort(a)[k]``), reordering ``a`` so that
    every value before index ``k`` is at most it (Hoare's selection)."""
    lo, hi = 0, len(a) - 1
    while lo < hi:
        pivot = a[(lo + hi) // 2]
        i, j = lo, hi
        while i <= j:
            while a[i] < pivot:
                i += 1
            while a[j] > pivot:
                j -= 1
            if i <= j:
                a[i], a[j] = a[j], a[i]
                i += 1
                j -= 1
        if k <= j:
            hi = j
        elif k >= i:
            lo = i
        else:                                                 # a[j + 1:i] all equal the pivot
            break
    return a[k]


@njit(nogil=True)
def _middle(values: np.ndarray) -> float:
    """``(v[half - 1] + v[half]) / 2`` of the sorted ``values`` (``half = len // 2``);
    ``values`` is reordered."""
    half = len(values) // 2
    upper = _select(values, half)
    lower = values[len(values) - 1] if half == 0 else values[0]   # v[-1] when half is 0
    for k in range(1, half):
        if values[k] > lower:
            lower = values[k]
    return (lower + upper) / 2


@njit(nogil=True)
def median_position(prims: np.ndarray, rlo: np.ndarray, rhi: np.ndarray, axis: int, centroids: np.ndarray,
                    values: np.ndarray) -> float:
    """``KdTree._median_split``'s plane along ``axis``: between the two middle centroids
    (clipped to the region), else the region's middle; NaN if neither lies strictly inside.
    ``values`` is scratch of ``len(prims)``."""
    lo, hi = rlo[axis], rhi[axis]
    for j in range(len(prims)):                               # np.clip(centroids[prims, axis], lo, hi)
        value = centroids[prims[j], axis]
        value = lo if value < lo else value
        values[j] = hi if value > hi else value
    position = _middle(values)
    if not lo < position < hi:
        position = (lo + hi) / 2
    return position if lo < position < hi else math.nan
