"""Which sides of a k-d tree's plane a node's shapes go to, compiled:
``KdTree._distribute`` over arrays, with ``Triangle.overlaps_box`` and
``ball_overlaps_box`` operation for operation, so that every comparison goes
the way the reference's does (see :mod:`~raycaster.structures.kd_build`).
"""

from __future__ import annotations

import numpy as np

from raycaster.batch.jit import fma, njit
from raycaster.scene import Scene


def shape_arrays(scene: Scene) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per shape: kind (0 triangle, 1 sphere), corners ``(n, 3, 3)`` (a sphere's
    centre in row 0), the triangle's unnormalised normal ``(v2 - v1) x (v3 - v1)``
    (as ``Triangle`` computes it), degenerate flags, and radii."""
    n = len(scene)
    kind = np.zeros(n, dtype=np.int64)
    corners = np.zeros((n, 3, 3))
    radius = np.zeros(n)
    degenerate = np.zeros(n, dtype=np.bool_)
    if n and bool(np.all(scene.is_triangle)):   # all triangles (a mesh scene: without making them)
        corners[:] = scene.triangles          # a scene holds no degenerate triangle: it drops them
        shapes: list = []
    else:
        shapes = list(scene)
    for i, shape in enumerate(shapes):
        if shape.kind == "triangle":
            corners[i] = shape.vertices
            degenerate[i] = shape.is_degenerate
        else:
            kind[i], corners[i, 0], radius[i] = 1, shape.center, shape.radius
    e1, e2 = corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]
    normal = np.stack([e1[:, 1] * e2[:, 2] - e1[:, 2] * e2[:, 1],   # cross3, component by component
                       e1[:, 2] * e2[:, 0] - e1[:, 0] * e2[:, 2],
                       e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]], axis=1)
    return kind, corners, normal, degenerate, radius


# Python's min() and max() of three floats (the first wins a tie; NaN as Python treats it).

@njit(nogil=True)
def _min3(a: float, b: float, c: float) -> float:
    m = a
    if b < m:
        m = b
    if c < m:
        m = c
    return m


@njit(nogil=True)
def _max3(a: float, b: float, c: float) -> float:
    m = a
    if b > m:
        m = b
    if c > m:
        m = c
    return m


@njit(nogil=True)
def _triangle_overlaps(v: np.ndarray, normal: np.ndarray, degenerate: bool,
                       lo: np.ndarray, hi: np.ndarray) -> bool:
    """``Triangle.overlaps_box``, operation for operation."""
    ax, ay, az = v[0, 0], v[0, 1], v[0, 2]
    bx, by, bz = v[1, 0], v[1, 1], v[1, 2]
    cx, cy, cz = v[2, 0], v[2, 1], v[2, 2]
    if (_max3(ax, bx, cx) < lo[0] or _min3(ax, bx, cx) > hi[0] or _max3(ay, by, cy) < lo[1]
            or _min3(ay, by, cy) > hi[1] or _max3(az, bz, cz) < lo[2] or _min3(az, bz, cz) > hi[2]):
        return False
    mx, my, mz = (lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2
    hx, hy, hz = (hi[0] - lo[0]) / 2, (hi[1] - lo[1]) / 2, (hi[2] - lo[2]) / 2
    p = np.empty((3, 3))
    p[0, 0], p[0, 1], p[0, 2] = ax - mx, ay - my, az - mz
    p[1, 0], p[1, 1], p[1, 2] = bx - mx, by - my, bz - mz
    p[2, 0], p[2, 1], p[2, 2] = cx - mx, cy - my, cz - mz
    axes = np.empty((10, 3))
    count = 0
    if not degenerate:
        axes[0, 0], axes[0, 1], axes[0, 2] = normal[0], normal[1], normal[2]
        count = 1
    for k in range(3):
        u, w = p[k], p[(k + 1) % 3]
        ex, ey, ez = w[0] - u[0], w[1] - u[1], w[2] - u[2]
        axes[count, 0], axes[count, 1], axes[count, 2] = 0.0, ez, -ey        # edge x (x axis)
        axes[count + 1, 0], axes[count + 1, 1], axes[count + 1, 2] = -ez, 0.0, ex
        axes[count + 2, 0], axes[count + 2, 1], axes[count + 2, 2] = ey, -ex, 0.0
        count += 3
    for k in range(count):
        nx, ny, nz = axes[k, 0], axes[k, 1], axes[k, 2]
        if nx == 0.0 and ny == 0.0 and nz == 0.0:
            continue
        d0 = nx * p[0, 0] + ny * p[0, 1] + nz * p[0, 2]
        d1 = nx * p[1, 0] + ny * p[1, 1] + nz * p[1, 2]
        d2 = nx * p[2, 0] + ny * p[2, 1] + nz * p[2, 2]
        radius = abs(nx) * hx + abs(ny) * hy + abs(nz) * hz
        if _min3(d0, d1, d2) > radius or _max3(d0, d1, d2) < -radius:
            return False
    return True


@njit(nogil=True)
def _sphere_overlaps(center: np.ndarray, radius: float, fused: bool, lo: np.ndarray, hi: np.ndarray) -> bool:
    """``ball_overlaps_box``: the clamped centre's squared distance, rounded as ``np.dot`` rounds it."""
    g = np.empty(3)
    for k in range(3):
        g[k] = min(max(center[k], lo[k]), hi[k]) - center[k]   # np.clip(center, lo, hi) - center
    if fused:
        squared = fma(g[2], g[2], fma(g[1], g[1], g[0] * g[0]))
    else:
        squared = ((0.0 + g[0] * g[0]) + g[1] * g[1]) + g[2] * g[2]
    return squared <= radius * radius


@njit(nogil=True)
def _touches(i: int, kind: np.ndarray, corners: np.ndarray, normal: np.ndarray, degenerate: np.ndarray,
             radius: np.ndarray, centroids: np.ndarray, fused: bool, lo: np.ndarray, hi: np.ndarray) -> bool:
    """Does shape ``i`` touch the box ``[lo, hi]``: ``box.contains(centroid) or shape.overlaps_box(box)``."""
    inside = True
    for k in range(3):
        if not (lo[k] <= centroids[i, k] and centroids[i, k] <= hi[k]):
            inside = False
    if inside:
        return True
    if kind[i] == 0:
        return _triangle_overlaps(corners[i], normal[i], degenerate[i], lo, hi)
    return _sphere_overlaps(corners[i, 0], radius[i], fused, lo, hi)


@njit(nogil=True)
def distribute(prims: np.ndarray, rlo: np.ndarray, rhi: np.ndarray, axis: int, position: float, pad: float,
               box_lo: np.ndarray, box_hi: np.ndarray, centroids: np.ndarray, kind: np.ndarray,
               corners: np.ndarray, normal: np.ndarray, degenerate: np.ndarray, radius: np.ndarray,
               fused: bool) -> tuple[np.ndarray, np.ndarray]:
    """``KdTree._distribute``: the shapes of the left and the right side of the plane."""
    outer_lo, outer_hi = np.empty(3), np.empty(3)             # the region, padded
    left_lo, left_hi, right_lo, right_hi = np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    for k in range(3):                                        # the halves, padded
        outer_lo[k], outer_hi[k] = rlo[k] - pad, rhi[k] + pad
        left_lo[k], left_hi[k] = rlo[k] - pad, (position if k == axis else rhi[k]) + pad
        right_lo[k], right_hi[k] = (position if k == axis else rlo[k]) - pad, rhi[k] + pad
    on_left, on_right = np.empty(len(prims), np.bool_), np.empty(len(prims), np.bool_)
    n_left = n_right = 0
    for j in range(len(prims)):
        i = prims[j]
        only_left = box_hi[i, axis] < position - pad
        only_right = box_lo[i, axis] > position + pad
        left, right = not only_right, not only_left
        if left and right:
            within = True
            for k in range(3):
                if k != axis and not (box_lo[i, k] >= outer_lo[k] and box_hi[i, k] <= outer_hi[k]):
                    within = False
            if not within:
                left = _touches(i, kind, corners, normal, degenerate, radius, centroids, fused, left_lo, left_hi)
                right = not left or _touches(i, kind, corners, normal, degenerate, radius, centroids, fused,
                                             right_lo, right_hi)
        on_left[j], on_right[j] = left, right
        n_left += left
        n_right += right
    lefts, rights = np.empty(n_left, np.int64), np.empty(n_right, np.int64)
    n_left = n_right = 0
    for j in range(len(prims)):                               # prims[on_left], prims[on_right]
        if on_left[j]:
            lefts[n_left] = prims[j]
            n_left += 1
        if on_right[j]:
            rights[n_right] = prims[j]
            n_right += 1
    return lefts, rights
