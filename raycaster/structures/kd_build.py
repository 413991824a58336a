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
from raycaster.structures.kd_planes import SAH_BINS, median_position, sah_plane
from raycaster.structures.kd_sides import distribute, shape_arrays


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
def _sub_order(order: np.ndarray, edges: np.ndarray, members: np.ndarray,
               mark: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The rows of ``order`` and ``edges`` kept to ``members`` (still sorted);
    ``mark`` is all-False scratch."""
    for i in members:
        mark[i] = True
    sub, sub_edges = np.empty((6, len(members)), np.int64), np.empty((6, len(members)))
    for row in range(6):
        n = 0
        for k in range(order.shape[1]):
            i = order[row, k]
            if mark[i]:
                sub[row, n], sub_edges[row, n] = i, edges[row, k]
                n += 1
    for i in members:
        mark[i] = False
    return sub, sub_edges


@njit(nogil=True)
def _grow(a: np.ndarray, size: int) -> np.ndarray:
    """``a`` (1D) with room for ``size`` values at least."""
    if size <= len(a):
        return a
    bigger = np.empty(max(size, 2 * len(a)), a.dtype)
    for k in range(len(a)):
        bigger[k] = a[k]
    return bigger
@njit(nogil=True)
def _build(root_lo: np.ndarray, root_hi: np.ndarray, pad: float, max_prims: int, max_depth: int, sah: bool,
           root_order: np.ndarray, root_edges: np.ndarray, box_lo: np.ndarray, box_hi: np.ndarray,
           centroids: np.ndarray, kind: np.ndarray, corners: np.ndarray, normal: np.ndarray,
           degenerate: np.ndarray, radius: np.ndarray, fused: bool) -> tuple:
    capacity = 64
    axis_of, position_of = np.empty(capacity, np.int64), np.empty(capacity)
    left_of, right_of = np.empty(capacity, np.int64), np.empty(capacity, np.int64)
    parent_of, depth_of = np.empty(capacity, np.int64), np.empty(capacity, np.int64)
    lo_of, hi_of = np.empty(3 * capacity), np.empty(3 * capacity)   # node i's region at [3 i, 3 i + 3)
    count_of, leaf_prims = np.empty(capacity, np.int64), np.empty(capacity, np.int64)
    used = 0
    # The stack of nodes to make: shapes (and their sorted bounds), region, depth, parent, side
    # (0 left, 1 right).  Each split pushes its right child, then its left, so at most one
    # waiting right child per level above the current node: an entry's depth is at least its place.
    everything = np.empty(len(box_lo), np.int64)
    for i in range(len(box_lo)):
        everything[i] = i
    stack_prims, stack_order, stack_edges = [everything], [root_order], [root_edges]
    stack_region = np.empty((max_depth + 2, 6))       # lo, hi
    stack_info = np.empty((max_depth + 2, 3), np.int64)
    for k in range(3):
        stack_region[0, k], stack_region[0, 3 + k] = root_lo[k], root_hi[k]
    stack_info[0, 0], stack_info[0, 1], stack_info[0, 2] = 0, -1, 0
    mark = np.zeros(len(box_lo), np.bool_)
    nodes = 0
    while len(stack_prims):
        top = len(stack_prims) - 1
        prims, order, edges = stack_prims.pop(), stack_order.pop(), stack_edges.pop()
        rlo, rhi = np.empty(3), np.empty(3)
        for k in range(3):
            rlo[k], rhi[k] = stack_region[top, k], stack_region[top, 3 + k]
        depth, parent, side = stack_info[top, 0], stack_info[top, 1], stack_info[top, 2]
        node = nodes                                      # preorder: a node's id before its children's
        nodes += 1
        if node >= len(axis_of):
            size = 2 * len(axis_of)
            axis_of, position_of = _grow(axis_of, size), _grow(position_of, size)
            left_of, right_of = _grow(left_of, size), _grow(right_of, size)
            parent_of, depth_of, count_of = _grow(parent_of, size), _grow(depth_of, size), _grow(count_of, size)
            lo_of, hi_of = _grow(lo_of, 3 * size), _grow(hi_of, 3 * size)
        axis_of[node], left_of[node], right_of[node], position_of[node] = -1, -1, -1, 0.0
        parent_of[node], depth_of[node], count_of[node] = parent, depth, 0
        for k in range(3):
            lo_of[3 * node + k], hi_of[3 * node + k] = rlo[k], rhi[k]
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
            else:                                         # KdTree._median_split: the first axis from
                values = np.empty(len(prims))             # depth % 3 whose median plane separates
                for step in range(3):
                    position = median_position(prims, rlo, rhi, (depth + step) % 3, centroids, values)
                    if math.isnan(position):
                        continue
                    left, right = distribute(prims, rlo, rhi, (depth + step) % 3, position, pad, box_lo, box_hi,
                                             centroids, kind, corners, normal, degenerate, radius, fused)
                    if len(left) < len(prims) and len(right) < len(prims):
                        axis = (depth + step) % 3
                        break
        if axis < 0:                                      # a leaf: keep its shapes
            leaf_prims = _grow(leaf_prims, used + len(prims))
            for i in prims:
                leaf_prims[used] = i
                used += 1
            count_of[node] = len(prims)
            continue
        axis_of[node], position_of[node] = axis, position
        left_hi, right_lo = np.empty(3), np.empty(3)      # halves(region, axis, position)
        for k in range(3):
            left_hi[k], right_lo[k] = rhi[k], rlo[k]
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
        stack_prims.append(left)
        for k in range(3):
            stack_region[top, k], stack_region[top, 3 + k] = right_lo[k], rhi[k]
            stack_region[top + 1, k], stack_region[top + 1, 3 + k] = rlo[k], left_hi[k]
        stack_info[top, 0], stack_info[top, 1], stack_info[top, 2] = depth + 1, node, 1
        stack_info[top + 1, 0], stack_info[top + 1, 1], stack_info[top + 1, 2] = depth + 1, node, 0
    return (axis_of[:nodes], position_of[:nodes], left_of[:nodes], right_of[:nodes], parent_of[:nodes],
            depth_of[:nodes], lo_of[:3 * nodes], hi_of[:3 * nodes], count_of[:nodes], leaf_prims[:used])


def _sorted_bounds(box_lo: np.ndarray, box_hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each shape's bounds sorted along each axis: the order (rows 0 to 2 the low
    edges along x, y, z, rows 3 to 5 the high edges) and the sorted values."""
    bounds = np.concatenate([box_lo.T, box_hi.T])         # (6, n)
    order = np.argsort(bounds, axis=1)
    return np.ascontiguousarray(order, dtype=np.int64), np.take_along_axis(bounds, order, axis=1)


def build_arrays(scene: Scene, root_lo: np.ndarray, root_hi: np.ndarray, pad: float, max_prims: int,
                 max_depth: int, split: str) -> KdArrays:
    """The k-d tree of ``scene`` (see :func:`supported`) in the root region
    ``[root_lo, root_hi]``, as :meth:`KdTree._build` makes it.

    Every array reaches the kernel C-contiguous, in one dtype (float64, int64,
    bool), so that it compiles once."""
    kind, corners, normal, degenerate, radius = shape_arrays(scene)
    box_lo, box_hi, centroids = (np.ascontiguousarray(a, dtype=np.float64)
                                 for a in (scene.box_lo, scene.box_hi, scene.centroids))
    sah = split == "sah"
    if sah:                                               # sorted once at the root, kept sorted below
        order, edges = _sorted_bounds(box_lo, box_hi)
    else:
        order, edges = np.empty((6, 0), np.int64), np.empty((6, 0))
    (axis, position, left, right, parent, depth, lo, hi, counts, prims) = _build(
        np.array(root_lo, np.float64), np.array(root_hi, np.float64), float(pad), int(max_prims),
        int(max_depth), sah, order, edges, box_lo, box_hi, centroids,
        np.ascontiguousarray(kind, np.int64), np.ascontiguousarray(corners, np.float64),
        np.ascontiguousarray(normal, np.float64), np.ascontiguousarray(degenerate, np.bool_),
        np.ascontiguousarray(radius, np.float64), dot_mode() == "fma")
    start = np.zeros(len(axis) + 1, np.int64)
    np.cumsum(counts, out=start[1:])
    return KdArrays(axis, position, left, right, parent, depth, lo.reshape(-1, 3), hi.reshape(-1, 3), start, prims)
