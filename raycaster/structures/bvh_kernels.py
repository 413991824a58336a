"""The BVH builder's loops, on flat arrays (compiled with numba where it is installed).

:func:`build_arrays` makes the same tree as :func:`raycaster.structures.bvh_build.build_tree`
(the readable reference, one node at a time in numpy): every node owns the range
``perm[start:start + count]`` of one permutation of the primitives, a split
reorders its range in place (stably, as the reference orders its index arrays)
and the node's two children take the two halves.  Nodes are numbered breadth
first, so the queue is the node table itself.  Without numba the same functions
run as plain Python, with the same answer (slowly: fine for a lesson's scene).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from raycaster.batch.jit import njit

#: ``split`` as the kernels take it.
MEDIAN, MIDPOINT, SAH = 0, 1, 2
SPLITS = {"median": MEDIAN, "midpoint": MIDPOINT, "sah": SAH}

#: Groups of at most this many primitives use the exact SAH sweep (every cut between sorted centroids).
SMALL_SAH = 6


@njit(nogil=True)
def box_area(lo: NDArray[np.float64], hi: NDArray[np.float64]) -> float:
    """Surface area (perimeter in 2D) of the box ``[lo, hi]`` (zero if empty)."""
    if lo.shape[0] == 2:
        return 2.0 * (max(hi[0] - lo[0], 0.0) + max(hi[1] - lo[1], 0.0))
    ex, ey, ez = max(hi[0] - lo[0], 0.0), max(hi[1] - lo[1], 0.0), max(hi[2] - lo[2], 0.0)
    return 2.0 * (ex * ey + ey * ez + ez * ex)


@njit(nogil=True)
def _widest_axis(perm: NDArray[np.int64], s: int, k: int, cent: NDArray[np.float64]) -> int:
    """The first axis along which the centroids of ``perm[s:s+k]`` spread the most."""
    best, axis = -1.0, 0
    for a in range(cent.shape[1]):
        lo, hi = np.inf, -np.inf
        for j in range(s, s + k):
            v = cent[perm[j], a]
            lo, hi = min(lo, v), max(hi, v)
        if hi - lo > best:
            best, axis = hi - lo, a
    return axis


@njit(nogil=True)
def _sort_by(perm: NDArray[np.int64], s: int, k: int, cent: NDArray[np.float64], axis: int,
             tmp: NDArray[np.int64]) -> None:
    """Sort ``perm[s:s+k]`` by centroid along ``axis``, stably."""
    key = np.empty(k)
    for j in range(k):
        key[j] = cent[perm[s + j], axis]
    order = np.argsort(key, kind="mergesort")
    for j in range(k):
        tmp[j] = perm[s + order[j]]
    perm[s:s + k] = tmp[:k]


@njit(nogil=True)
def split_median(perm: NDArray[np.int64], s: int, k: int, cent: NDArray[np.float64], tmp: NDArray[np.int64]) -> int:
    """Object median along the widest axis: sort the range, cut it in half."""
    _sort_by(perm, s, k, cent, _widest_axis(perm, s, k, cent), tmp)
    return k // 2


@njit(nogil=True)
def _partition(perm: NDArray[np.int64], s: int, k: int, left: NDArray[np.bool_], tmp: NDArray[np.int64]) -> int:
    """Put the range's ``left[j]`` ones first, keeping the order on each side; their number."""
    n_left = 0
    for j in range(k):
        if left[j]:
            tmp[n_left] = perm[s + j]
            n_left += 1
    r = n_left
    for j in range(k):
        if not left[j]:
            tmp[r] = perm[s + j]
            r += 1
    perm[s:s + k] = tmp[:k]
    return n_left


@njit(nogil=True)
def split_midpoint(perm: NDArray[np.int64], s: int, k: int, cent: NDArray[np.float64], tmp: NDArray[np.int64]) -> int:
    """Spatial middle of the widest axis (the median if one side would be empty)."""
    axis = _widest_axis(perm, s, k, cent)
    lo, hi = np.inf, -np.inf
    for j in range(s, s + k):
        lo, hi = min(lo, cent[perm[j], axis]), max(hi, cent[perm[j], axis])
    middle = (hi + lo) / 2
    left = np.empty(k, dtype=np.bool_)
    for j in range(k):
        left[j] = cent[perm[s + j], axis] < middle
    n_left = _partition(perm, s, k, left, tmp)
    if n_left == 0 or n_left == k:
        return split_median(perm, s, k, cent, tmp)
    return n_left


@njit(nogil=True)
def _sweep(perm: NDArray[np.int64], s: int, k: int, lo: NDArray[np.float64], hi: NDArray[np.float64],
           areas: NDArray[np.float64], backwards: bool) -> None:
    """``areas[j]``: the area of the box around ``perm[s:s+j+1]`` (``backwards``: around ``perm[s+j:s+k]``)."""
    dim = lo.shape[1]
    box_lo, box_hi = np.full(dim, np.inf), np.full(dim, -np.inf)
    for step in range(k):
        j = k - 1 - step if backwards else step
        p = perm[s + j]
        for a in range(dim):
            box_lo[a], box_hi[a] = min(box_lo[a], lo[p, a]), max(box_hi[a], hi[p, a])
        areas[j] = box_area(box_lo, box_hi)


@njit(nogil=True)
def split_sweep(perm: NDArray[np.int64], s: int, k: int, cent: NDArray[np.float64], lo: NDArray[np.float64],
                hi: NDArray[np.float64], tmp: NDArray[np.int64]) -> int:
    """Exact SAH: on each axis sort by centroid and try all ``k - 1`` cuts, keeping the cheapest
    ``SA(left) N(left) + SA(right) N(right)`` (ties: the earlier axis, then the earlier cut).
    Two primitives can only be cut one way: at the median of the widest axis."""
    if k <= 2:
        return split_median(perm, s, k, cent, tmp)
    original = perm[s:s + k].copy()
    left, right = np.empty(k), np.empty(k)
    best, best_axis, best_cut = np.inf, -1, -1
    for axis in range(cent.shape[1]):
        perm[s:s + k] = original
        _sort_by(perm, s, k, cent, axis, tmp)
        _sweep(perm, s, k, lo, hi, left, False)
        _sweep(perm, s, k, lo, hi, right, True)
        for cut in range(1, k):
            cost = left[cut - 1] * cut + right[cut] * (k - cut)
            if cost < best:
                best, best_axis, best_cut = cost, axis, cut
    perm[s:s + k] = original
    if best_axis < 0:
        return split_median(perm, s, k, cent, tmp)
    _sort_by(perm, s, k, cent, best_axis, tmp)
    return best_cut


@njit(nogil=True)
def split_binned(perm: NDArray[np.int64], s: int, k: int, cent: NDArray[np.float64], lo: NDArray[np.float64],
                 hi: NDArray[np.float64], bins: int, tmp: NDArray[np.int64]) -> int:
    """Binned SAH: the cheapest of ``bins - 1`` planes per axis (ties: the earlier axis, then the
    lower plane); the median where no axis has any spread or no plane leaves both sides filled."""
    dim = cent.shape[1]
    cmin, cmax = np.full(dim, np.inf), np.full(dim, -np.inf)
    for j in range(s, s + k):
        for a in range(dim):
            cmin[a], cmax[a] = min(cmin[a], cent[perm[j], a]), max(cmax[a], cent[perm[j], a])
    best, best_axis, best_plane = np.inf, -1, -1
    bin_lo, bin_hi = np.empty((bins, dim)), np.empty((bins, dim))
    counts = np.empty(bins, dtype=np.int64)
    right_area, right_n = np.empty(bins), np.empty(bins, dtype=np.int64)
    box_lo, box_hi = np.empty(dim), np.empty(dim)
    for axis in range(dim):
        extent = cmax[axis] - cmin[axis]
        if not extent > 0:
            continue
        bin_lo[:] = np.inf
        bin_hi[:] = -np.inf
        counts[:] = 0
        for j in range(s, s + k):
            p = perm[j]
            b = min(int((cent[p, axis] - cmin[axis]) / extent * bins), bins - 1)
            counts[b] += 1
            for a in range(dim):
                bin_lo[b, a], bin_hi[b, a] = min(bin_lo[b, a], lo[p, a]), max(bin_hi[b, a], hi[p, a])
        box_lo[:] = np.inf                                    # sweep from the right: bins (i, bins)
        box_hi[:] = -np.inf
        n = 0
        for b in range(bins - 1, 0, -1):
            for a in range(dim):
                box_lo[a], box_hi[a] = min(box_lo[a], bin_lo[b, a]), max(box_hi[a], bin_hi[b, a])
            n += counts[b]
            right_area[b], right_n[b] = box_area(box_lo, box_hi), n
        box_lo[:] = np.inf                                    # ... and from the left: bins [0, i]
        box_hi[:] = -np.inf
        n = 0
        for plane in range(bins - 1):
            for a in range(dim):
                box_lo[a], box_hi[a] = min(box_lo[a], bin_lo[plane, a]), max(box_hi[a], bin_hi[plane, a])
            n += counts[plane]
            if n > 0 and right_n[plane + 1] > 0:
                cost = box_area(box_lo, box_hi) * n + right_area[plane + 1] * right_n[plane + 1]
                if cost < best:
                    best, best_axis, best_plane = cost, axis, plane
    if best_axis < 0:
        return split_median(perm, s, k, cent, tmp)
    left = np.empty(k, dtype=np.bool_)
    extent = cmax[best_axis] - cmin[best_axis]
    for j in range(k):
        b = min(int((cent[perm[s + j], best_axis] - cmin[best_axis]) / extent * bins), bins - 1)
        left[j] = b <= best_plane
    return _partition(perm, s, k, left, tmp)


@njit(nogil=True)
def range_area(perm: NDArray[np.int64], s: int, k: int, lo: NDArray[np.float64], hi: NDArray[np.float64]) -> float:
    """The area of the box around the primitives ``perm[s:s+k]``."""
    dim = lo.shape[1]
    box_lo, box_hi = np.full(dim, np.inf), np.full(dim, -np.inf)
    for j in range(s, s + k):
        for a in range(dim):
            box_lo[a], box_hi[a] = min(box_lo[a], lo[perm[j], a]), max(box_hi[a], hi[perm[j], a])
    return box_area(box_lo, box_hi)


@njit(nogil=True)
def build_arrays(lo: NDArray[np.float64], hi: NDArray[np.float64], split: int, leaf_size: int, bins: int,
                 stop_sah: bool, sweep_above: int) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64],
                                            NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]:
    """Top-down build, numbered breadth first: ``(perm, start, count, first_child, parent, depth)``.

    Node ``i`` covers ``perm[start[i]:start[i] + count[i]]``; its children are
    ``first_child[i]`` and the next (``-1``: a leaf, its range sorted).  A group of
    at most ``leaf_size`` primitives is a leaf (``stop_sah``: if one primitive, or
    if the SAH prefers a leaf to its best split).  SAH groups of more than
    ``sweep_above`` or at most :data:`SMALL_SAH` primitives use the exact sweep, the
    others ``bins`` bins."""
    n = lo.shape[0]
    cent = (lo + hi) / 2
    cap = max(2 * n - 1, 1)
    perm = np.arange(n)
    start, count = np.zeros(cap, dtype=np.int64), np.zeros(cap, dtype=np.int64)
    first_child, parent = np.full(cap, -1, dtype=np.int64), np.full(cap, -1, dtype=np.int64)
    depth = np.zeros(cap, dtype=np.int64)
    tmp = np.empty(n, dtype=np.int64)
    count[0], made, head = n, 1, 0
    while head < made:
        node, head = head, head + 1
        s, k = start[node], count[node]
        if k <= leaf_size and (not stop_sah or k == 1):
            perm[s:s + k] = np.sort(perm[s:s + k])
            continue
        if split == SAH and (k <= SMALL_SAH or k > sweep_above):
            cut = split_sweep(perm, s, k, cent, lo, hi, tmp)
        elif split == SAH:
            cut = split_binned(perm, s, k, cent, lo, hi, bins, tmp)
        elif split == MIDPOINT:
            cut = split_midpoint(perm, s, k, cent, tmp)
        else:
            cut = split_median(perm, s, k, cent, tmp)
        if k <= leaf_size:                           # stop_sah: is a leaf cheaper than this split?
            area = range_area(perm, s, k, lo, hi)
            cost = range_area(perm, s, cut, lo, hi) * cut + range_area(perm, s + cut, k - cut, lo, hi) * (k - cut)
            if area <= 0.0 or k * area <= area + cost:
                perm[s:s + k] = np.sort(perm[s:s + k])
                continue
        first_child[node] = made
        start[made], count[made] = s, cut                      # the left part, then the right
        start[made + 1], count[made + 1] = s + cut, k - cut
        parent[made], parent[made + 1] = node, node
        depth[made], depth[made + 1] = depth[node] + 1, depth[node] + 1
        made += 2
    return perm, start[:made], count[:made], first_child[:made], parent[:made], depth[:made]


@njit(nogil=True)
def node_boxes(perm: NDArray[np.int64], prim_start: NDArray[np.int64], prim_count: NDArray[np.int64],
               first_child: NDArray[np.int64], child_count: NDArray[np.int64], lo: NDArray[np.float64],
               hi: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Each node's tight box around its own primitives and its children's boxes, bottom up
    (children are numbered after their parent); empty: ``lo = inf``, ``hi = -inf``."""
    m, dim = prim_start.shape[0], lo.shape[1]
    box_lo, box_hi = np.full((m, dim), np.inf), np.full((m, dim), -np.inf)
    for node in range(m - 1, -1, -1):
        for j in range(prim_start[node], prim_start[node] + prim_count[node]):
            for a in range(dim):
                box_lo[node, a] = min(box_lo[node, a], lo[perm[j], a])
                box_hi[node, a] = max(box_hi[node, a], hi[perm[j], a])
        for c in range(first_child[node], first_child[node] + child_count[node]):
            for a in range(dim):
                box_lo[node, a], box_hi[node, a] = min(box_lo[node, a], box_lo[c, a]), max(box_hi[node, a], box_hi[c, a])
    return box_lo, box_hi

