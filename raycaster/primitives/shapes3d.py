"""The 3D primitives: triangles (two methods, as in the lecture) and spheres."""

from __future__ import annotations

import math
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike

from raycaster.geometry import AABB, Ray, Vector, as_point
from raycaster.primitives.base import INSIDE_TOLERANCE, PARALLEL_TOLERANCE, Primitive, PrimitiveHit, cross3, dot

TriangleMethod = Literal["area", "moller"]


def _point3(values: ArrayLike, what: str) -> Vector:
    point = as_point(values, what)
    if point.shape[0] != 3:
        raise ValueError(f"{what} must be a 3D point, got {point.shape[0]} components")
    return point


def scaled_normals(corners: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(v2 - v1) x (v3 - v1)`` and its length (twice the area) of every triangle of an
    ``(m, 3, 3)`` array of corners, with the very operations :class:`Triangle` uses, so
    bit for bit the same numbers (a length of 0 or infinity: a degenerate triangle)."""
    v1, v2, v3 = corners[:, 0], corners[:, 1], corners[:, 2]
    with np.errstate(over="ignore", invalid="ignore"):
        a, b = v2 - v1, v3 - v1
        scaled = np.stack([a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1], a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2],
                           a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]], axis=1)
        length = np.sqrt(scaled[:, 0] * scaled[:, 0] + scaled[:, 1] * scaled[:, 1] + scaled[:, 2] * scaled[:, 2])
    return scaled, length


class Triangle(Primitive):
    """The triangle with vertices ``v1, v2, v3`` (given as ``a, b, c``).

    Parameters
    ----------
    a, b, c : (3,) array_like
        The vertices.
    label : str, optional
        The name shown in lessons.
    method : {"area", "moller"}
        ``"area"`` is the slide's method (intersect the plane, then barycentric
        weights from ratios of signed areas); ``"moller"`` is Moller-Trumbore.
    """

    kind = "triangle"

    def __init__(self, a: ArrayLike, b: ArrayLike, c: ArrayLike, label: str | None = None,
                 method: TriangleMethod = "area") -> None:
        name = f"triangle {label}" if label else "triangle"
        self.vertices = np.array([_point3(a, f"{name} vertex a"), _point3(b, f"{name} vertex b"),
                                  _point3(c, f"{name} vertex c")])
        if method not in ("area", "moller"):
            raise ValueError(f"{name}: unknown method {method!r} (expected: area, moller)")
        self.label = label
        self.method: TriangleMethod = method
        v1, v2, v3 = self.vertices
        with np.errstate(over="ignore", invalid="ignore"):   # an overflowing normal is degenerate, not a warning
            scaled_normal = cross3(v2 - v1, v3 - v1)
        sx, sy, sz = (float(x) for x in scaled_normal)  # |n|^2 in this order, as a mesh scene sums it
        length = math.sqrt(sx * sx + sy * sy + sz * sz)
        self._degenerate = not (length > 0.0 and math.isfinite(length))
        # n = (v2 - v1) x (v3 - v1) / |(v2 - v1) x (v3 - v1)|, and the plane <p, n> = d.
        self.normal = scaled_normal / length if not self._degenerate else np.zeros(3)
        self.d = dot(v1, self.normal)
        self._double_area = length
        self._scaled_normal = scaled_normal
        self._corners = tuple(tuple(float(x) for x in v) for v in self.vertices)

    @property
    def dim(self) -> int:
        return 3

    @property
    def is_degenerate(self) -> bool:
        return self._degenerate

    def bounds(self) -> AABB:
        return AABB(self.vertices.min(axis=0), self.vertices.max(axis=0))

    def centroid(self) -> Vector:
        return self.vertices.mean(axis=0)

    def barycentric(self, p: Vector) -> tuple[float, float, float]:
        """``(alpha, beta, gamma)`` with ``p = alpha v1 + beta v2 + gamma v3``,
        from ratios of signed areas, e.g.
        ``alpha = <(v2 - p) x (v3 - p), n> / <(v2 - v1) x (v3 - v1), n>``.

        The code uses the equal area ``(v2 - p) x (v3 - v2)`` (add ``(v2 - p) x
        (v2 - p) = 0``), which does not cancel catastrophically when ``p`` is
        far from the triangle."""
        v1, v2, v3 = self.vertices
        n = self.normal
        whole = self._double_area  # <(v2 - v1) x (v3 - v1), n>
        alpha = dot(cross3(v2 - p, v3 - v2), n) / whole
        beta = dot(cross3(v3 - p, v1 - v3), n) / whole
        gamma = dot(cross3(v1 - p, v2 - v1), n) / whole
        return alpha, beta, gamma

    def intersect(self, ray: Ray) -> PrimitiveHit | None:
        if self._degenerate:
            return None
        if self.method == "moller":
            return self.intersect_moller_trumbore(ray)
        return self.intersect_area(ray)

    def intersect_area(self, ray: Ray) -> PrimitiveHit | None:
        """The slide's method: 1. intersect the plane, 2. inside iff all weights >= 0."""
        if self._degenerate:
            return None
        # t = -(<p0, n> - d) / <v, n>, with n = (v2 - v1) x (v3 - v1) left unnormalised
        # (the same t) so that a ray parallel to a lattice triangle gives exactly 0.
        n = self._scaled_normal
        denominator = dot(ray.direction, n)  # <v, n>
        if abs(denominator) <= PARALLEL_TOLERANCE * math.sqrt(dot(ray.direction, ray.direction)) * self._double_area:
            return None  # parallel to (or inside) the plane, to rounding
        t = -dot(ray.origin - self.vertices[0], n) / denominator
        if not (ray.t_min <= t <= ray.t_max):
            return None
        p = ray.at(t)
        weights = self.barycentric(p)
        if min(weights) < -INSIDE_TOLERANCE:
            return None
        return PrimitiveHit(t, p, self.normal, weights)

    def intersect_moller_trumbore(self, ray: Ray) -> PrimitiveHit | None:
        """Moller-Trumbore: solve ``p0 + t v = (1 - u - w) v1 + u v2 + w v3`` by Cramer's rule."""
        if self._degenerate:
            return None
        v1, v2, v3 = self.vertices
        e1, e2 = v2 - v1, v3 - v1
        pvec = cross3(ray.direction, e2)
        det = dot(e1, pvec)  # = -<v, (v2 - v1) x (v3 - v1)>
        if abs(det) <= PARALLEL_TOLERANCE * math.sqrt(dot(ray.direction, ray.direction)) * self._double_area:
            return None
        inv_det = 1.0 / det
        tvec = ray.origin - v1
        u = dot(tvec, pvec) * inv_det
        if u < -INSIDE_TOLERANCE or u > 1.0 + INSIDE_TOLERANCE:
            return None
        qvec = cross3(tvec, e1)
        w = dot(ray.direction, qvec) * inv_det
        if w < -INSIDE_TOLERANCE or u + w > 1.0 + INSIDE_TOLERANCE:
            return None
        t = dot(e2, qvec) * inv_det
        if not (ray.t_min <= t <= ray.t_max):
            return None
        return PrimitiveHit(t, ray.at(t), self.normal, (1.0 - u - w, u, w))

    def overlaps_box(self, box: AABB) -> bool:
        """Separating-axis test (Akenine-Moller): box axes, the triangle's
        normal, and the nine edge-by-axis cross products.  Plain floats: this
        runs for every (triangle, cell) pair while a grid or tree is built."""
        lo, hi = box.lo, box.hi
        (ax, ay, az), (bx, by, bz), (cx, cy, cz) = self._corners
        # The three box axes: the bounding boxes must overlap.
        if (max(ax, bx, cx) < lo[0] or min(ax, bx, cx) > hi[0] or max(ay, by, cy) < lo[1]
                or min(ay, by, cy) > hi[1] or max(az, bz, cz) < lo[2] or min(az, bz, cz) > hi[2]):
            return False
        mx, my, mz = (lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2
        hx, hy, hz = (hi[0] - lo[0]) / 2, (hi[1] - lo[1]) / 2, (hi[2] - lo[2]) / 2
        p = ((ax - mx, ay - my, az - mz), (bx - mx, by - my, bz - mz), (cx - mx, cy - my, cz - mz))
        axes = [tuple(float(x) for x in self._scaled_normal)] if not self._degenerate else []
        for (ux, uy, uz), (wx, wy, wz) in ((p[0], p[1]), (p[1], p[2]), (p[2], p[0])):
            ex, ey, ez = wx - ux, wy - uy, wz - uz
            axes += [(0.0, ez, -ey), (-ez, 0.0, ex), (ey, -ex, 0.0)]  # edge x (x, y, z axis)
        for nx, ny, nz in axes:
            if nx == 0.0 and ny == 0.0 and nz == 0.0:
                continue
            d0 = nx * p[0][0] + ny * p[0][1] + nz * p[0][2]
            d1 = nx * p[1][0] + ny * p[1][1] + nz * p[1][2]
            d2 = nx * p[2][0] + ny * p[2][1] + nz * p[2][2]
            radius = abs(nx) * hx + abs(ny) * hy + abs(nz) * hz
            if min(d0, d1, d2) > radius or max(d0, d1, d2) < -radius:
                return False
        return True

    def contains_point(self, point: Vector, tolerance: float = 1e-9) -> bool:
        if self._degenerate:
            return False
        if abs(dot(point, self.normal) - self.d) > tolerance:
            return False
        # A weight times (double area / opposite edge length) is the distance to that edge's line,
        # so the tolerance is a length here too, as for the other shapes.
        v1, v2, v3 = self.vertices
        opposite = (np.linalg.norm(v3 - v2), np.linalg.norm(v1 - v3), np.linalg.norm(v2 - v1))
        weights = self.barycentric(np.asarray(point, dtype=float))
        return all(w * self._double_area / length >= -tolerance for w, length in zip(weights, opposite))

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "label": self.label, "vertices": self.vertices.tolist()}

    # What the batch path reads (raycaster.batch.packing) ---------------------

    @property
    def scaled_normal(self) -> Vector:
        """``(v2 - v1) x (v3 - v1)``, unnormalised, as :meth:`intersect_area` uses it (a copy)."""
        return self._scaled_normal.copy()

    @property
    def double_area(self) -> float:
        """``|(v2 - v1) x (v3 - v1)|``: twice the area, the weights' denominator."""
        return float(self._double_area)
