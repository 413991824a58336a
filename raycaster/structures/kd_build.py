"""The k-d tree's build as one compiled loop: the same tree as
:class:`~raycaster.structures.kdtree.KdTree`'s recursive build, node for node.

:meth:`KdTree._build` (the reference, and the oracle of the tests) makes a node,
finds its plane (the median of the centroids, or the cheapest SAH plane),
hands each shape to the sides it touches, and recurses left then right.
:func:`build_arrays` does the same steps over arrays, with an explicit stack in
place of the recursion (popping the left child first keeps the preorder ids),
and compiles with numba where it is installed (:func:`~raycaster.batch.jit.njit`;
without numba it runs as plain Python and gives the same tree, slowly).

Every number is computed with the reference's operations in the reference's
order (the SAH's candidates, its subsample of :data:`SAH_BINS` of them, the
costs; in :mod:`~raycaster.structures.kd_sides`, the triangles'
separating-axis test of ``Triangle.overlaps_box`` and the spheres' clamp and
``np.dot``, fused or not as ``dot_mode`` finds), so every comparison goes the
same way.  Triangles and spheres only (3D meshes);
a scene with other shapes is built by the reference.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from raycaster.batch.jit import HAVE_NUMBA, dot_mode, njit
from raycaster.scene import Scene
from raycaster.structures.kd_sides import distribute, shape_arrays

#: How many candidate planes the SAH build prices per axis (as ``kdtree.SAH_BINS``).
SAH_BINS = 32


class KdArrays(NamedTuple):
    """The built tree, one row per node in preorder: leaves list
    ``prims[start[i]:start[i + 1]]``; inner nodes have ``left >= 0``."""

    axis: np.ndarray        # (k,) int64, -1 for a leaf
    position: np.ndarray    # (k,) float64
    left: np.ndarray        # (k,) int64, -1 for a leaf
    right: np.ndarray       # (k,) int64
    parent: np.ndarray      # (k,) int64, -1 for the root
    depth: np.ndarray       # (k,) int64
    region_lo: np.ndarray   # (k, 3) float64
    region_hi: np.ndarray   # (k, 3) float64
    start: np.ndarray       # (k + 1,) int64 offsets into prims
    prims: np.ndarray       # int64 shape indices of the leaves


def supported(scene: Scene) -> bool:
    """Can :func:`build_arrays` build this scene? (3D triangles and spheres;
    spheres need a known rounding of ``np.dot``.)"""
    if len(scene) == 0 or scene.dim != 3:
        return False
    if bool(np.all(scene.is_triangle)):   # a mesh scene knows without making its triangles
        return True
    kinds = {p.kind for p in scene}
    return kinds <= {"triangle"} or (kinds <= {"triangle", "sphere"} and dot_mode() is not None)


@njit(nogil=True)
def _extent(rlo: np.ndarray, rhi: np.ndarray) -> np.ndarray:
    """``AABB.extent``: ``max(hi - lo, 0)``, zero for an empty box."""
    empty = False
    for k in range(3):
        if rlo[k] > rhi[k]:
            empty = True
    return np.zeros(3) if empty else np.maximum(rhi - rlo, 0.0)


@njit(nogil=True)
def _area(e: np.ndarray) -> float:
    return 2.0 * (e[0] * e[1] + e[1] * e[2] + e[2] * e[0])


@njit(nogil=True)
def _area_with(e: np.ndarray, axis: int, length: float) -> float:
    """``_area`` of the extent ``e`` with ``e[axis]`` replaced by ``length`` (a half's box)."""
    e0, e1, e2 = (length if axis == 0 else e[0]), (length if axis == 1 else e[1]), (length if axis == 2 else e[2])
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
def sah_plane(edges: np.ndarray, rlo: np.ndarray, rhi: np.ndarray, pad: float) -> tuple[int, float]:
    """``KdTree._sah_split``'s choice: ``(axis, position)``, axis -1 if a leaf is cheaper.

    ``edges`` holds the node's shapes' bounds, sorted: the low edges along
    each axis in rows 0 to 2, the high edges in rows 3 to 5 (kept sorted from
    the root down, so no node sorts)."""
    count = edges.shape[1]
    best_cost, best_axis, best_position = float(count), -1, 0.0
    extent = _extent(rlo, rhi)
    node_area = _area(extent)
    for axis in range(3):
        los, his = edges[axis], edges[3 + axis]
        unique = _merged_unique(los, his)
        middles = (unique[:-1] + unique[1:]) / 2        # between consecutive bound edges
        candidates = middles[(middles > rlo[axis]) & (middles < rhi[axis])]
        if len(candidates) > SAH_BINS:                    # np.linspace(0, n - 1, SAH_BINS).astype(int)
            step = (len(candidates) - 1) / (SAH_BINS - 1)
            pick = np.empty(SAH_BINS, np.int64)
            for k in range(SAH_BINS - 1):
                pick[k] = int(k * step)
            pick[SAH_BINS - 1] = len(candidates) - 1
            candidates = candidates[pick]
        if len(candidates) == 0:
            continue
        n_left = np.searchsorted(los, candidates + pad, side="right")
        n_right = count - np.searchsorted(his, candidates - pad, side="left")
        lowest, where, is_nan = math.inf, -1, False
        for k in range(len(candidates)):
            left_area = _area_with(extent, axis, candidates[k] - rlo[axis])
            right_area = _area_with(extent, axis, rhi[axis] - candidates[k])
            cost = 1.0 + (left_area * n_left[k] + right_area * n_right[k]) / node_area
            if n_left[k] >= count or n_right[k] >= count:
                cost = math.inf                           # no progress on a side
            if math.isnan(cost):
                is_nan = True
            elif where < 0 or cost < lowest:
                lowest, where = cost, k
        if not is_nan and lowest < best_cost:             # costs.min() < best_cost
            best_cost, best_axis, best_position = lowest, axis, candidates[where]
    return best_axis, best_position


@njit(nogil=True)
def _sub_order(order: np.ndarray, edges: np.ndarray, members: np.ndarray,
               mark: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The rows of ``order`` and ``edges`` kept to ``members`` (still sorted);
    ``mark`` is all-False scratch."""
    mark[members] = True
    sub, sub_edges = np.empty((6, len(members)), np.int64), np.empty((6, len(members)))
    for row in range(6):
        n = 0
        for k in range(order.shape[1]):
            i = order[row, k]
            if mark[i]:
                sub[row, n], sub_edges[row, n] = i, edges[row, k]
                n += 1
    mark[members] = False
    return sub, sub_edges


@njit(nogil=True)
def median_plane(prims: np.ndarray, rlo: np.ndarray, rhi: np.ndarray, depth: int, pad: float,
                 box_lo: np.ndarray, box_hi: np.ndarray, centroids: np.ndarray, kind: np.ndarray,
                 corners: np.ndarray, normal: np.ndarray, degenerate: np.ndarray, radius: np.ndarray,
                 fused: bool) -> tuple[int, float, np.ndarray, np.ndarray]:
    """``KdTree._median_split``: the first axis from ``depth % 3`` whose median plane separates."""
    for step in range(3):
        axis = (depth + step) % 3
        lo, hi = rlo[axis], rhi[axis]
        values = np.sort(np.minimum(np.maximum(centroids[prims, axis], lo), hi))   # np.clip
        half = len(values) // 2
        position = (values[half - 1] + values[half]) / 2
        if not lo < position < hi:
            position = (lo + hi) / 2
        if not lo < position < hi:
            continue
        left, right = distribute(prims, rlo, rhi, axis, position, pad, box_lo, box_hi, centroids, kind,
                                 corners, normal, degenerate, radius, fused)
        if len(left) < len(prims) and len(right) < len(prims):
            return axis, position, left, right
    empty = np.empty(0, np.int64)
    return -1, 0.0, empty, empty


@njit(nogil=True)
def _grow(a: np.ndarray, size: int) -> np.ndarray:
    """``a`` (1D) with room for ``size`` rows at least."""
    if size <= len(a):
        return a
    bigger = np.empty(max(size, 2 * len(a)), a.dtype)
    bigger[:len(a)] = a
    return bigger


@njit(nogil=True)
def _grow_rows(a: np.ndarray, size: int) -> np.ndarray:
    """``a`` (2D) with room for ``size`` rows at least."""
    if size <= len(a):
        return a
    bigger = np.empty((max(size, 2 * len(a)), a.shape[1]), a.dtype)
    bigger[:len(a)] = a
    return bigger


@njit(nogil=True)
def _build(root_lo: np.ndarray, root_hi: np.ndarray, pad: float, max_prims: int, max_depth: int, sah: bool,
           box_lo: np.ndarray, box_hi: np.ndarray, centroids: np.ndarray, kind: np.ndarray,
           corners: np.ndarray, normal: np.ndarray, degenerate: np.ndarray, radius: np.ndarray,
           fused: bool) -> tuple:
    capacity = 64
    axis_of = np.full(capacity, -1, np.int64)
    position_of = np.zeros(capacity)
    left_of, right_of = np.full(capacity, -1, np.int64), np.full(capacity, -1, np.int64)
    parent_of, depth_of = np.full(capacity, -1, np.int64), np.zeros(capacity, np.int64)
    lo_of, hi_of = np.zeros((capacity, 3)), np.zeros((capacity, 3))
    count_of = np.zeros(capacity, np.int64)
    leaf_prims = np.empty(64, np.int64)
    used = 0
    # The stack of nodes to make: (shapes, region, depth, parent, 0 left / 1 right).
    stack_prims = [np.arange(len(box_lo))]
    mark = np.zeros(len(box_lo), np.bool_)
    root_order = np.empty((6, len(box_lo) if sah else 0), np.int64)
    root_edges = np.empty((6, len(box_lo) if sah else 0))
    if sah:                                               # each shape's bounds, sorted along each axis
        for axis in range(3):
            root_order[axis], root_order[3 + axis] = np.argsort(box_lo[:, axis]), np.argsort(box_hi[:, axis])
            root_edges[axis], root_edges[3 + axis] = box_lo[root_order[axis], axis], box_hi[root_order[3 + axis], axis]
    stack_order, stack_edges = [root_order], [root_edges]
    stack_lo, stack_hi = [root_lo.copy()], [root_hi.copy()]
    stack_info = [(0, -1, 0)]
    nodes = 0
    while len(stack_prims):
        prims, order, edges = stack_prims.pop(), stack_order.pop(), stack_edges.pop()
        rlo, rhi = stack_lo.pop(), stack_hi.pop()
        depth, parent, side = stack_info.pop()
        node = nodes                                      # preorder: a node's id before its children's
        nodes += 1
        if node >= len(axis_of):
            size = 2 * len(axis_of)
            axis_of, position_of = _grow(axis_of, size), _grow(position_of, size)
            left_of, right_of = _grow(left_of, size), _grow(right_of, size)
            parent_of, depth_of = _grow(parent_of, size), _grow(depth_of, size)
            lo_of, hi_of, count_of = _grow_rows(lo_of, size), _grow_rows(hi_of, size), _grow(count_of, size)
        axis_of[node], left_of[node], right_of[node], position_of[node] = -1, -1, -1, 0.0
        parent_of[node], depth_of[node], lo_of[node], hi_of[node] = parent, depth, rlo, rhi
        count_of[node] = 0
        if parent >= 0:
            if side == 0:
                left_of[parent] = node
            else:
                right_of[parent] = node
        axis, position = -1, 0.0
        left, right = prims[:0], prims[:0]
        if not (len(prims) <= max_prims or depth >= max_depth):
            if sah:
                axis, position = sah_plane(edges, rlo, rhi, pad)
                if axis >= 0:
                    left, right = distribute(prims, rlo, rhi, axis, position, pad, box_lo, box_hi, centroids,
                                             kind, corners, normal, degenerate, radius, fused)
            else:
                axis, position, left, right = median_plane(prims, rlo, rhi, depth, pad, box_lo, box_hi,
                                                           centroids, kind, corners, normal, degenerate,
                                                           radius, fused)
        if axis < 0:                                      # a leaf: keep its shapes
            leaf_prims = _grow(leaf_prims, used + len(prims))
            leaf_prims[used:used + len(prims)] = prims
            used += len(prims)
            count_of[node] = len(prims)
            continue
        axis_of[node], position_of[node] = axis, position
        left_hi, right_lo = rhi.copy(), rlo.copy()        # halves(region, axis, position)
        left_hi[axis] = right_lo[axis] = position
        right_order, left_order = np.empty((6, 0), np.int64), np.empty((6, 0), np.int64)
        right_edges, left_edges = np.empty((6, 0)), np.empty((6, 0))
        if sah and depth + 1 < max_depth:                 # a child that may split needs its sorted bounds
            if len(right) > max_prims:
                right_order, right_edges = _sub_order(order, edges, right, mark)
            if len(left) > max_prims:
                left_order, left_edges = _sub_order(order, edges, left, mark)
        stack_order.append(right_order)
        stack_edges.append(right_edges)
        stack_order.append(left_order)
        stack_edges.append(left_edges)
        stack_prims.append(right)                         # the right child waits: left is made first
        stack_lo.append(right_lo)
        stack_hi.append(rhi)
        stack_info.append((depth + 1, node, 1))
        stack_prims.append(left)
        stack_lo.append(rlo)
        stack_hi.append(left_hi)
        stack_info.append((depth + 1, node, 0))
    return (axis_of[:nodes], position_of[:nodes], left_of[:nodes], right_of[:nodes], parent_of[:nodes],
            depth_of[:nodes], lo_of[:nodes], hi_of[:nodes], count_of[:nodes], leaf_prims[:used])


def build_arrays(scene: Scene, root_lo: np.ndarray, root_hi: np.ndarray, pad: float, max_prims: int,
                 max_depth: int, split: str) -> KdArrays:
    """The k-d tree of ``scene`` (see :func:`supported`) in the root region
    ``[root_lo, root_hi]``, as :meth:`KdTree._build` makes it."""
    kind, corners, normal, degenerate, radius = shape_arrays(scene)
    fused = dot_mode() == "fma"
    (axis, position, left, right, parent, depth, lo, hi, counts, prims) = _build(
        np.asarray(root_lo, np.float64), np.asarray(root_hi, np.float64), float(pad), int(max_prims),
        int(max_depth), split == "sah", scene.box_lo, scene.box_hi, scene.centroids, kind, corners, normal,
        degenerate, radius, fused)
    start = np.zeros(len(axis) + 1, np.int64)
    np.cumsum(counts, out=start[1:])
    return KdArrays(axis, position, left, right, parent, depth, lo, hi, start, prims)
