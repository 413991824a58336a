"""The overlap tests of :mod:`~raycaster.structures.cell_overlap` as compiled
loops over (primitive, box) pairs, for numba.

Each function below is the scalar test it names, line for line: the same
float64 operations in the same order, with Python's ``min``/``max`` rules
(``max(a, b)`` keeps ``a`` unless ``b > a``).  numba compiles them without
fast-math, so nothing is reordered or fused into a multiply-add and every
pair rounds exactly as the scalar test does (``tests/test_cell_builds.py``
checks that pair by pair).  Without numba they run as plain Python.

A pair's verdict is :data:`NO`, :data:`YES`, or :data:`ASK` for a shape
these loops do not know (circles, spheres, polygons): the caller asks the
shape's own ``overlaps_box``.
"""

from __future__ import annotations

import numpy as np

from raycaster.batch.jit import njit

NO, YES, ASK = 0, 1, 2
#: Kinds of primitive, as :class:`~raycaster.structures.cell_overlap.OverlapTest` numbers them.
OTHER, TRIANGLE, SEGMENT = 0, 1, 2


@njit(nogil=True)
def _min3(a: float, b: float, c: float) -> float:
    low = b if b < a else a
    return c if c < low else low


@njit(nogil=True)
def _max3(a: float, b: float, c: float) -> float:
    high = b if b > a else a
    return c if c > high else high


@njit(nogil=True)
def _separates(nx: float, ny: float, nz: float, p: np.ndarray, hx: float, hy: float, hz: float) -> bool:
    """Does the axis ``n`` separate the triangle ``p`` (relative to the box centre) from the box?"""
    if nx == 0.0 and ny == 0.0 and nz == 0.0:
        return False
    d0 = nx * p[0, 0] + ny * p[0, 1] + nz * p[0, 2]
    d1 = nx * p[1, 0] + ny * p[1, 1] + nz * p[1, 2]
    d2 = nx * p[2, 0] + ny * p[2, 1] + nz * p[2, 2]
    radius = abs(nx) * hx + abs(ny) * hy + abs(nz) * hz
    return _min3(d0, d1, d2) > radius or _max3(d0, d1, d2) < -radius


@njit(nogil=True)
def triangle_overlaps_box(c: np.ndarray, normal: np.ndarray, has_normal: bool,
                          lo: np.ndarray, hi: np.ndarray) -> bool:
    """``Triangle.overlaps_box``: vertices ``c`` (3, 3), ``scaled_normal``, box ``[lo, hi]``."""
    # The three box axes: the bounding boxes must overlap.
    for axis in range(3):
        if (_max3(c[0, axis], c[1, axis], c[2, axis]) < lo[axis]
                or _min3(c[0, axis], c[1, axis], c[2, axis]) > hi[axis]):
            return False
    hx, hy, hz = (hi[0] - lo[0]) / 2, (hi[1] - lo[1]) / 2, (hi[2] - lo[2]) / 2
    p = np.empty((3, 3))
    for v in range(3):
        for axis in range(3):
            p[v, axis] = c[v, axis] - (lo[axis] + hi[axis]) / 2
    if has_normal and _separates(normal[0], normal[1], normal[2], p, hx, hy, hz):
        return False
    for u in range(3):
        w = (u + 1) % 3
        ex, ey, ez = p[w, 0] - p[u, 0], p[w, 1] - p[u, 1], p[w, 2] - p[u, 2]
        if (_separates(0.0, ez, -ey, p, hx, hy, hz) or _separates(-ez, 0.0, ex, p, hx, hy, hz)
                or _separates(ey, -ex, 0.0, p, hx, hy, hz)):   # edge x (x, y, z axis)
            return False
    return True


@njit(nogil=True)
def segment_overlaps_box(a: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> bool:
    """``segment_overlaps_box``: Liang-Barsky for the segment ``[a, b]`` and the box ``[lo, hi]``."""
    u0, u1 = 0.0, 1.0
    for axis in range(a.shape[0]):
        delta = b[axis] - a[axis]
        if delta == 0.0:
            if a[axis] < lo[axis] or a[axis] > hi[axis]:
                return False
            continue
        s0 = (lo[axis] - a[axis]) / delta
        s1 = (hi[axis] - a[axis]) / delta
        if s0 > s1:
            s0, s1 = s1, s0
        u0 = s0 if s0 > u0 else u0          # max(u0, s0)
        u1 = s1 if s1 < u1 else u1          # min(u1, s1)
        if u0 > u1:
            return False
    return True


@njit(nogil=True)
def _verdict(prim: int, kind: np.ndarray, slot: np.ndarray, corners: np.ndarray, normals: np.ndarray,
             has_normal: np.ndarray, ends: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> int:
    k = kind[prim]
    if k == TRIANGLE:
        s = slot[prim]
        return YES if triangle_overlaps_box(corners[s], normals[s], has_normal[s], lo, hi) else NO
    if k == SEGMENT:
        s = slot[prim]
        return YES if segment_overlaps_box(ends[s, 0], ends[s, 1], lo, hi) else NO
    return ASK


@njit(nogil=True)
def pair_verdicts(prims: np.ndarray, lo: np.ndarray, hi: np.ndarray, kind: np.ndarray, slot: np.ndarray,
                  corners: np.ndarray, normals: np.ndarray, has_normal: np.ndarray,
                  ends: np.ndarray) -> np.ndarray:
    """The verdict of ``prims[i]`` against the box ``[lo[i], hi[i]]``, for every ``i``."""
    out = np.empty(prims.shape[0], dtype=np.int8)
    for i in range(prims.shape[0]):
        out[i] = _verdict(prims[i], kind, slot, corners, normals, has_normal, ends, lo[i], hi[i])
    return out


@njit(nogil=True)
def member_verdicts(prims: np.ndarray, box: np.ndarray, box_lo: np.ndarray, box_hi: np.ndarray,
                    lo: np.ndarray, hi: np.ndarray, centroids: np.ndarray, kind: np.ndarray, slot: np.ndarray,
                    corners: np.ndarray, normals: np.ndarray, has_normal: np.ndarray,
                    ends: np.ndarray) -> np.ndarray:
    """:func:`~raycaster.structures.cell_overlap.box_members`' verdicts: pair ``i``
    is the shape ``prims[i]`` (bounding box ``[lo, hi]``, a point ``centroids``)
    and the box number ``box[i]``.  Surely out if the bounding boxes miss; surely
    in if the bounding box or the point lies in the box; else the exact test."""
    out = np.empty(prims.shape[0], dtype=np.int8)
    dim = lo.shape[1]
    for i in range(prims.shape[0]):
        p, b = prims[i], box[i]
        near, inside, point_in = True, True, True
        for axis in range(dim):
            blo, bhi = box_lo[b, axis], box_hi[b, axis]
            near = near and lo[p, axis] <= bhi and hi[p, axis] >= blo
            inside = inside and lo[p, axis] >= blo and hi[p, axis] <= bhi
            point_in = point_in and centroids[p, axis] >= blo and centroids[p, axis] <= bhi
        if not near:
            out[i] = NO
        elif inside or point_in:
            out[i] = YES
        else:
            out[i] = _verdict(p, kind, slot, corners, normals, has_normal, ends, box_lo[b], box_hi[b])
    return out
