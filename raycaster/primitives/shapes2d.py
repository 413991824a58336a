"""The 2D primitives of the lessons: segments, circles and convex polygons.

Circles and polygons are hit on their boundary, like a 3D surface: a ray that
starts inside a circle hits it where it leaves.
"""

from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np
from numpy.typing import ArrayLike

from raycaster.geometry import AABB, Ray, Vector, as_point
from raycaster.primitives.base import (INSIDE_TOLERANCE, PARALLEL_TOLERANCE, Primitive, PrimitiveHit,
                                       cross2, dot)


def _point2(values: ArrayLike, what: str) -> Vector:
    point = as_point(values, what)
    if point.shape[0] != 2:
        raise ValueError(f"{what} must be a 2D point, got {point.shape[0]} components")
    return point


def intersect_segment(ray: Ray, a: Vector, b: Vector) -> tuple[float, float] | None:
    """Ray against the segment ``[a, b]``: ``(t, u)`` with ``p(t) = a + u (b - a)``.

    The ray meets the segment's supporting line at ``t = -(<p0, n> - d) / <v, n>``
    (the slide's algebraic method, with ``n`` perpendicular to ``b - a``);
    the hit counts if ``0 <= u <= 1``.  A ray running along the segment (the
    parallel case with the origin on the line) hits it where it first touches it.
    """
    edge = b - a
    normal = np.array([edge[1], -edge[0]])
    denominator = dot(ray.direction, normal)
    scale = math.hypot(*ray.direction) * math.hypot(*edge)
    if abs(denominator) <= PARALLEL_TOLERANCE * scale:
        # Parallel (to rounding): the ray runs along the line or never meets it.
        # |cross2(edge, o - a)| / |edge| is the origin's distance from the line.
        if abs(cross2(edge, ray.origin - a)) > PARALLEL_TOLERANCE * dot(edge, edge):
            return None  # parallel, off the line
        # Collinear: enter the segment at its nearer end (or at t_min if inside).
        vv = dot(ray.direction, ray.direction)
        ta, tb = dot(a - ray.origin, ray.direction) / vv, dot(b - ray.origin, ray.direction) / vv
        t = max(ray.t_min, min(ta, tb))
        if t > min(ray.t_max, max(ta, tb)):
            return None
        length2 = dot(edge, edge)
        u = dot(ray.at(t) - a, edge) / length2 if length2 > 0 else 0.0
        return t, min(max(u, 0.0), 1.0)
    t = -(dot(ray.origin, normal) - dot(a, normal)) / denominator
    if not (ray.t_min <= t <= ray.t_max):
        return None
    u = cross2(ray.origin - a, ray.direction) / -denominator
    if u < -INSIDE_TOLERANCE or u > 1.0 + INSIDE_TOLERANCE:
        return None
    return t, u


def segment_overlaps_box(a: Vector, b: Vector, box: AABB) -> bool:
    """Liang-Barsky: does the closed segment ``[a, b]`` touch the closed box?"""
    u0, u1 = 0.0, 1.0
    delta = b - a
    for axis in range(len(a)):
        if delta[axis] == 0.0:
            if a[axis] < box.lo[axis] or a[axis] > box.hi[axis]:
                return False
            continue
        with np.errstate(over="ignore"):   # a tiny step to a far side: +-inf, which compares right
            s0 = (box.lo[axis] - a[axis]) / delta[axis]
            s1 = (box.hi[axis] - a[axis]) / delta[axis]
        if s0 > s1:
            s0, s1 = s1, s0
        u0, u1 = max(u0, s0), min(u1, s1)
        if u0 > u1:
            return False
    return True


class Segment(Primitive):
    """The 2D line segment from ``a`` to ``b``."""

    kind = "segment"

    def __init__(self, a: ArrayLike, b: ArrayLike, label: str | None = None) -> None:
        self.a = _point2(a, f"segment {label or ''} point a".replace("  ", " "))
        self.b = _point2(b, f"segment {label or ''} point b".replace("  ", " "))
        self.label = label

    @property
    def dim(self) -> int:
        return 2

    @property
    def is_degenerate(self) -> bool:
        edge = self.b - self.a
        return not dot(edge, edge) > 0.0  # zero length, or too short to square

    def bounds(self) -> AABB:
        return AABB(np.minimum(self.a, self.b), np.maximum(self.a, self.b))

    def centroid(self) -> Vector:
        return (self.a + self.b) / 2

    def intersect(self, ray: Ray) -> PrimitiveHit | None:
        if self.is_degenerate:
            return None
        found = intersect_segment(ray, self.a, self.b)
        if found is None:
            return None
        t, _ = found
        edge = self.b - self.a
        normal = np.array([edge[1], -edge[0]]) / math.hypot(edge[0], edge[1])
        return PrimitiveHit(t, ray.at(t), normal)

    def overlaps_box(self, box: AABB) -> bool:
        return segment_overlaps_box(self.a, self.b, box)

    def contains_point(self, point: Vector, tolerance: float = 1e-9) -> bool:
        edge = self.b - self.a
        length2 = dot(edge, edge)
        if length2 == 0.0:
            return bool(np.linalg.norm(point - self.a) <= tolerance)
        u = min(max(dot(point - self.a, edge) / length2, 0.0), 1.0)
        return bool(np.linalg.norm(point - (self.a + u * edge)) <= tolerance)

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "label": self.label, "a": self.a.tolist(), "b": self.b.tolist()}


class Polygon(Primitive):
    """A convex polygon, given by its corners in order (either orientation)."""

    kind = "polygon"

    def __init__(self, points: Sequence[ArrayLike], label: str | None = None) -> None:
        name = f"polygon {label}" if label else "polygon"
        if len(points) < 3:
            raise ValueError(f"{name} needs at least 3 points, got {len(points)}")
        self.points = np.array([_point2(p, f"{name} point {i}") for i, p in enumerate(points)])
        self.label = label
        turns = [cross2(self.points[(i + 1) % len(points)] - self.points[i],
                        self.points[(i + 2) % len(points)] - self.points[(i + 1) % len(points)])
                 for i in range(len(points))]
        n = len(points)
        edges = [self.points[(i + 1) % n] - self.points[i] for i in range(n)]
        winding = sum(math.atan2(cross2(edges[i], edges[(i + 1) % n]), dot(edges[i], edges[(i + 1) % n]))
                      for i in range(n) if np.any(edges[i]) and np.any(edges[(i + 1) % n]))
        if not (all(t >= 0 for t in turns) or all(t <= 0 for t in turns)) or abs(winding) > 2 * math.pi + 1e-9:
            raise ValueError(f"{name} is not convex")
        self._area2 = sum(cross2(self.points[i], self.points[(i + 1) % len(points)])
                          for i in range(len(points)))

    @property
    def dim(self) -> int:
        return 2

    @property
    def is_degenerate(self) -> bool:
        return self._area2 == 0.0

    def edges(self) -> list[tuple[Vector, Vector]]:
        """The boundary as ``(a, b)`` pairs."""
        n = len(self.points)
        return [(self.points[i], self.points[(i + 1) % n]) for i in range(n)]

    def bounds(self) -> AABB:
        return AABB.of_points(self.points)

    def centroid(self) -> Vector:
        return self.points.mean(axis=0)

    def intersect(self, ray: Ray) -> PrimitiveHit | None:
        if self.is_degenerate:
            return None
        best: PrimitiveHit | None = None
        for a, b in self.edges():
            found = intersect_segment(ray, a, b)
            if found is not None and (best is None or found[0] < best.t):
                edge = b - a
                normal = np.array([edge[1], -edge[0]]) / math.hypot(edge[0], edge[1])
                if self._area2 < 0:
                    normal = -normal
                best = PrimitiveHit(found[0], ray.at(found[0]), normal)
        return best

    def overlaps_box(self, box: AABB) -> bool:
        # Separating axis theorem: the two box axes, then each edge normal.
        if np.any(self.points.max(axis=0) < box.lo) or np.any(self.points.min(axis=0) > box.hi):
            return False
        corners = np.array([[box.lo[0], box.lo[1]], [box.hi[0], box.lo[1]],
                            [box.hi[0], box.hi[1]], [box.lo[0], box.hi[1]]])
        for a, b in self.edges():
            axis = np.array([b[1] - a[1], a[0] - b[0]])
            own = self.points @ axis
            other = corners @ axis
            if own.max() < other.min() or other.max() < own.min():
                return False
        return True

    def contains_point(self, point: Vector, tolerance: float = 1e-9) -> bool:
        sign = 1.0 if self._area2 >= 0 else -1.0
        for a, b in self.edges():
            edge = b - a
            if sign * cross2(edge, point - a) < -tolerance * math.hypot(edge[0], edge[1]):
                return False
        return True

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "label": self.label, "points": self.points.tolist()}
