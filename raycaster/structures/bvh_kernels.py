"""The BVH builder's loops, on flat arrays (compiled with numba where it is installed).

:func:`build_arrays` makes the same tree as :func:`raycaster.structures.bvh_build.build_tree`
(the readable reference, one node at a time in numpy): every node owns the range
``perm[start:start + count]`` of one permutation of the primitives, a split
reorders its range in place (stably, as the reference orders its index arrays)
and the node's two children take the two halves.  Nodes are numbered breadth
first, so the queue is the node table itself.  Without numba the same functions
run as plain Python, with the same answer (slowly: fine for a lesson's scene).

Compiling them cold costs seconds, not a minute, because each kernel is compiled
once, for the one signature given with it (C-contiguous ``int64`` and ``float64``
arrays, fixed at the Python boundary, ``bvh_store.store_of_tree``), and because
they stay away from what makes numba slow to compile: ``np.sort``/``np.argsort``
(one small stable merge sort, :func:`_sort_by`, instead), slice and row
assignments (their shape check formats an error message: loops instead),
``np.where`` and array expressions.  Every kernel links and optimises again the
code of each helper it calls, so the helpers that only kernels call are compiled
without the wrappers that call them from Python (:data:`HELPER`), the few-line
ones are copied into their callers (:data:`INLINE`), and one ``np.empty`` form
serves each kind of array (each form is a compile of its own).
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

#: The kernels' signatures (numba's notation): C-contiguous arrays of int64 and float64.
I1, B1, F1, F2 = "int64[::1]", "boolean[::1]", "float64[::1]", "float64[:, ::1]"

#: numba's options for a kernel called from Python, and for a helper only other kernels call: a
#: helper gets no wrapper to be called from Python (numba's ``cpython`` and ``cfunc`` wrappers: about
#: a tenth of the cold compile), and it cannot be called from Python.  Neither needs the ``cfunc`` one.
KERNEL = {"nogil": True, "no_cfunc_wrapper": True}
HELPER = {**KERNEL, "no_cpython_wrapper": True}
#: ... and for a few-line helper: numba copies it into each kernel that calls it (typed there, no
#: signature) instead of compiling a kernel of its own, which every caller would link and optimise again.
INLINE = {"inline": "always"}


@njit(f"float64({F1}, {F1})", **HELPER)
def box_area(lo: NDArray[np.float64], hi: NDArray[np.float64]) -> float:
    """Surface area (perimeter in 2D) of the box ``[lo, hi]`` (zero if empty)."""
    if lo.shape[0] == 2:
        return 2.0 * (max(hi[0] - lo[0], 0.0) + max(hi[1] - lo[1], 0.0))
    ex, ey, ez = max(hi[0] - lo[0], 0.0), max(hi[1] - lo[1], 0.0), max(hi[2] - lo[2], 0.0)
    return 2.0 * (ex * ey + ey * ez + ez * ex)


@njit(**INLINE)
def _empty_box(dim: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """An empty box: ``lo`` all ``inf``, ``hi`` all ``-inf``."""
    lo, hi = np.empty(dim), np.empty(dim)
    for a in range(dim):
        lo[a], hi[a] = np.inf, -np.inf
    return lo, hi


@njit(f"int64({I1}, int64, int64, {F2})", **HELPER)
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


@njit(f"void({I1}, int64, int64, {F2}, int64, {I1})", **HELPER)
def _sort_by(perm: NDArray[np.int64], s: int, k: int, cent: NDArray[np.float64], axis: int,
             tmp: NDArray[np.int64]) -> None:
    """Sort ``perm[s:s+k]`` by centroid along ``axis`` (``-1``: by the primitives' numbers), stably:
    equal keys keep their order (what ``np.argsort(key, kind="stable")`` gives).  A bottom-up merge
    sort: runs of ``width`` merged pairwise from one array into the other, ``tmp`` the other."""
    src, dst, width, swapped = perm[s:s + k], tmp[:k], 1, False
    while width < k:
        for first in range(0, k, 2 * width):
            mid, end = min(first + width, k), min(first + 2 * width, k)
            a, b = first, mid
            for out in range(first, end):
                if b < end and a < mid:      # the right run's head first only if strictly smaller
                    right = cent[src[b], axis] < cent[src[a], axis] if axis >= 0 else src[b] < src[a]
                else:                        # one run is used up: the other's head
                    right = b < end
                if right:
                    dst[out], b = src[b], b + 1
                else:
                    dst[out], a = src[a], a + 1
        src, dst, width, swapped = dst, src, 2 * width, not swapped
    if swapped:                                                  # the sorted range is in tmp
        for j in range(k):
            perm[s + j] = tmp[j]


@njit(**INLINE)
def split_median(perm: NDArray[np.int64], s: int, k: int, cent: NDArray[np.float64], tmp: NDArray[np.int64]) -> int:
    """Object median along the widest axis: sort the range, cut it in half."""
    _sort_by(perm, s, k, cent, _widest_axis(perm, s, k, cent), tmp)
    return k // 2


@njit(f"int64({I1}, int64, int64, {B1}, {I1})", **HELPER)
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
    for j in range(k):
        perm[s + j] = tmp[j]
    return n_left


@njit(f"int64({I1}, int64, int64, {F2}, {I1})", **HELPER)
def split_midpoint(perm: NDArray[np.int64], s: int, k: int, cent: NDArray[np.float64], tmp: NDArray[np.int64]) -> int:
    """Spatial middle of the widest axis; 0 (no cut: the builder takes the median) if one side would be empty."""
    axis = _widest_axis(perm, s, k, cent)
    lo, hi = np.inf, -np.inf
    for j in range(s, s + k):
        lo, hi = min(lo, cent[perm[j], axis]), max(hi, cent[perm[j], axis])
    middle = (hi + lo) / 2
    left = np.empty(k, dtype=np.bool_)
    for j in range(k):
        left[j] = cent[perm[s + j], axis] < middle
    n_left = _partition(perm, s, k, left, tmp)      # all on one side: the order is as it was
    return 0 if n_left == k else n_left


@njit(f"void({I1}, int64, int64, {F2}, {F2}, {F1}, boolean)", **HELPER)
def _sweep(perm: NDArray[np.int64], s: int, k: int, lo: NDArray[np.float64], hi: NDArray[np.float64],
           areas: NDArray[np.float64], backwards: bool) -> None:
    """``areas[j]``: the area of the box around ``perm[s:s+j+1]`` (``backwards``: around ``perm[s+j:s+k]``)."""
    dim = lo.shape[1]
    box_lo, box_hi = _empty_box(dim)
    for step in range(k):
        j = k - 1 - step if backwards else step
        p = perm[s + j]
        for a in range(dim):
            box_lo[a], box_hi[a] = min(box_lo[a], lo[p, a]), max(box_hi[a], hi[p, a])
        areas[j] = box_area(box_lo, box_hi)


@njit(f"int64({I1}, int64, int64, {F2}, {F2}, {F2}, {I1})", **HELPER)
def split_sweep(perm: NDArray[np.int64], s: int, k: int, cent: NDArray[np.float64], lo: NDArray[np.float64],
                hi: NDArray[np.float64], tmp: NDArray[np.int64]) -> int:
    """Exact SAH: on each axis sort by centroid and try all ``k - 1`` cuts, keeping the cheapest
    ``SA(left) N(left) + SA(right) N(right)`` (ties: the earlier axis, then the earlier cut).
    Two primitives can only be cut one way, at the median of the widest axis: 0 (no cut, the range
    as it was; the builder takes the median), as where no cut has a finite cost."""
    if k <= 2:
        return 0
    original = perm[s:s + k].copy()
    left, right = np.empty(k), np.empty(k)
    best, best_axis, best_cut = np.inf, -1, -1
    for axis in range(cent.shape[1]):
        for j in range(k):
            perm[s + j] = original[j]
        _sort_by(perm, s, k, cent, axis, tmp)
        _sweep(perm, s, k, lo, hi, left, False)
        _sweep(perm, s, k, lo, hi, right, True)
        for cut in range(1, k):
            cost = left[cut - 1] * cut + right[cut] * (k - cut)
            if cost < best:
                best, best_axis, best_cut = cost, axis, cut
    for j in range(k):
        perm[s + j] = original[j]
    if best_axis < 0:
        return 0
    _sort_by(perm, s, k, cent, best_axis, tmp)
    return best_cut


@njit(f"int64({I1}, int64, int64, {F2}, {F2}, {F2}, int64, {I1})", **HELPER)
def split_binned(perm: NDArray[np.int64], s: int, k: int, cent: NDArray[np.float64], lo: NDArray[np.float64],
                 hi: NDArray[np.float64], bins: int, tmp: NDArray[np.int64]) -> int:
    """Binned SAH: the cheapest of ``bins - 1`` planes per axis (ties: the earlier axis, then the
    lower plane); 0 (no cut: the builder takes the median) where no axis has any spread or no plane
    leaves both sides filled."""
    dim = cent.shape[1]
    cmin, cmax = _empty_box(dim)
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
        for b in range(bins):
            counts[b] = 0
            for a in range(dim):
                bin_lo[b, a], bin_hi[b, a] = np.inf, -np.inf
        for j in range(s, s + k):
            p = perm[j]
            b = min(int((cent[p, axis] - cmin[axis]) / extent * bins), bins - 1)
            counts[b] += 1
            for a in range(dim):
                bin_lo[b, a], bin_hi[b, a] = min(bin_lo[b, a], lo[p, a]), max(bin_hi[b, a], hi[p, a])
        for a in range(dim):                                  # sweep from the right: bins (i, bins)
            box_lo[a], box_hi[a] = np.inf, -np.inf
        n = 0
        for b in range(bins - 1, 0, -1):
            for a in range(dim):
                box_lo[a], box_hi[a] = min(box_lo[a], bin_lo[b, a]), max(box_hi[a], bin_hi[b, a])
            n += counts[b]
            right_area[b], right_n[b] = box_area(box_lo, box_hi), n
        for a in range(dim):                                  # ... and from the left: bins [0, i]
            box_lo[a], box_hi[a] = np.inf, -np.inf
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
        return 0
    left = np.empty(k, dtype=np.bool_)
    extent = cmax[best_axis] - cmin[best_axis]
    for j in range(k):
        b = min(int((cent[perm[s + j], best_axis] - cmin[best_axis]) / extent * bins), bins - 1)
        left[j] = b <= best_plane
    return _partition(perm, s, k, left, tmp)


@njit(f"float64({I1}, int64, int64, {F2}, {F2})", **HELPER)
def range_area(perm: NDArray[np.int64], s: int, k: int, lo: NDArray[np.float64], hi: NDArray[np.float64]) -> float:
    """The area of the box around the primitives ``perm[s:s+k]``."""
    dim = lo.shape[1]
    box_lo, box_hi = _empty_box(dim)
    for j in range(s, s + k):
        for a in range(dim):
            box_lo[a], box_hi[a] = min(box_lo[a], lo[perm[j], a]), max(box_hi[a], hi[perm[j], a])
    return box_area(box_lo, box_hi)


@njit(f"UniTuple({I1}, 6)({F2}, {F2}, int64, int64, int64, boolean, int64, int64, int64)", **KERNEL)
def build_arrays(lo: NDArray[np.float64], hi: NDArray[np.float64], split: int, leaf_size: int, bins: int,
                 stop_sah: bool, sweep_above: int, wide_above: int,
                 wide_bins: int) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64],
                                          NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]:
    """Top-down build, numbered breadth first: ``(perm, start, count, first_child, parent, depth)``.

    Node ``i`` covers ``perm[start[i]:start[i] + count[i]]``; its children are
    ``first_child[i]`` and the next (``-1``: a leaf, its range sorted).  A group of
    at most ``leaf_size`` primitives is a leaf (``stop_sah``: if one primitive, or
    if the SAH prefers a leaf to its best split).  SAH groups of more than
    ``sweep_above`` or at most :data:`SMALL_SAH` primitives use the exact sweep, the
    others ``bins`` bins (groups of more than ``wide_above``: at least ``wide_bins``)."""
    n, dim = lo.shape
    cent = np.empty((n, dim))
    for p in range(n):
        for a in range(dim):
            cent[p, a] = (lo[p, a] + hi[p, a]) / 2
    cap = max(2 * n - 1, 1)
    perm, tmp = np.empty(n, dtype=np.int64), np.empty(n, dtype=np.int64)
    for p in range(n):
        perm[p] = p
    start, count = np.empty(cap, dtype=np.int64), np.empty(cap, dtype=np.int64)
    first_child, parent = np.empty(cap, dtype=np.int64), np.empty(cap, dtype=np.int64)
    depth = np.empty(cap, dtype=np.int64)
    for i in range(cap):                             # a node's row is filled as it is made
        first_child[i], parent[i] = -1, -1
    start[0], count[0], depth[0], made, head = 0, n, 0, 1, 0
    while head < made:
        node, head = head, head + 1
        s, k = start[node], count[node]
        if k <= leaf_size and (not stop_sah or k == 1):
            _sort_by(perm, s, k, cent, -1, tmp)
            continue
        if split == SAH and (k <= SMALL_SAH or k > sweep_above):
            cut = split_sweep(perm, s, k, cent, lo, hi, tmp)
        elif split == SAH:
            cut = split_binned(perm, s, k, cent, lo, hi, bins if k <= wide_above else max(bins, wide_bins), tmp)
        elif split == MIDPOINT:
            cut = split_midpoint(perm, s, k, cent, tmp)
        else:
            cut = 0
        if cut == 0:                                 # the median (or no cut found: the median)
            cut = split_median(perm, s, k, cent, tmp)
        if k <= leaf_size:                           # stop_sah: is a leaf cheaper than this split?
            area = range_area(perm, s, k, lo, hi)
            cost = range_area(perm, s, cut, lo, hi) * cut + range_area(perm, s + cut, k - cut, lo, hi) * (k - cut)
            if area <= 0.0 or k * area <= area + cost:
                _sort_by(perm, s, k, cent, -1, tmp)
                continue
        first_child[node] = made
        start[made], count[made] = s, cut                      # the left part, then the right
        start[made + 1], count[made + 1] = s + cut, k - cut
        parent[made], parent[made + 1] = node, node
        depth[made], depth[made + 1] = depth[node] + 1, depth[node] + 1
        made += 2
    return perm, start[:made], count[:made], first_child[:made], parent[:made], depth[:made]


@njit(f"UniTuple({F2}, 2)({I1}, {I1}, {I1}, {I1}, {I1}, {F2}, {F2})", **KERNEL)
def node_boxes(perm: NDArray[np.int64], prim_start: NDArray[np.int64], prim_count: NDArray[np.int64],
               first_child: NDArray[np.int64], child_count: NDArray[np.int64], lo: NDArray[np.float64],
               hi: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Each node's tight box around its own primitives and its children's boxes, bottom up
    (children are numbered after their parent); empty: ``lo = inf``, ``hi = -inf``."""
    m, dim = prim_start.shape[0], lo.shape[1]
    box_lo, box_hi = np.empty((m, dim)), np.empty((m, dim))
    for node in range(m - 1, -1, -1):
        for a in range(dim):
            box_lo[node, a], box_hi[node, a] = np.inf, -np.inf
        for j in range(prim_start[node], prim_start[node] + prim_count[node]):
            for a in range(dim):
                box_lo[node, a] = min(box_lo[node, a], lo[perm[j], a])
                box_hi[node, a] = max(box_hi[node, a], hi[perm[j], a])
        for c in range(first_child[node], first_child[node] + child_count[node]):
            for a in range(dim):
                box_lo[node, a], box_hi[node, a] = min(box_lo[node, a], box_lo[c, a]), max(box_hi[node, a], box_hi[c, a])
    return box_lo, box_hi

