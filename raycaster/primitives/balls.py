"""Circles (2D) and spheres (3D): one shape, ``|p - c| = r``, in either dimension.

Both are hit on their boundary, like a surface: a ray that starts inside
hits where it leaves.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from raycaster.geometry import AABB, Ray, Vector, as_point
from raycaster.primitives.base import Primitive, PrimitiveHit, dot


def intersect_ball(ray: Ray, center: Vector, radius: float) -> PrimitiveHit | None:
    """Ray against a circle or sphere boundary: the smallest root of
    ``|p0 + t v - c|^2 = r^2`` in ``[t_min, t_max]`` (numerically stable form)."""
    oc = ray.origin - center
    a = dot(ray.direction, ray.direction)
    half_b = dot(oc, ray.direction)
    c = dot(oc, oc) - radius * radius
    discriminant = half_b * half_b - a * c
    if discriminant < 0.0:
        return None
    root = math.sqrt(discriminant)
    q = -(half_b + math.copysign(root, half_b))
    candidates = sorted([q / a, c / q] if q != 0.0 else [0.0, 0.0])
    for t in candidates:
        if ray.t_min <= t <= ray.t_max:
            point = ray.at(t)
            return PrimitiveHit(t, point, (point - center) / radius)
    return None


def ball_overlaps_box(center: Vector, radius: float, box: AABB) -> bool:
    """Does the closed disc/ball touch the closed box? (distance to the box <= r)."""
    nearest = np.clip(center, box.lo, box.hi)
    return bool(dot(nearest - center, nearest - center) <= radius * radius)


class Ball(Primitive):
    """The points at distance ``radius`` from ``center``; subclasses fix the dimension."""

    kind = "ball"
    dimension = 0

    def __init__(self, center: ArrayLike, radius: float, label: str | None = None) -> None:
        name = f"{self.kind} {label}" if label else self.kind
        self.center = as_point(center, f"{name} center")
        if self.center.shape[0] != self.dimension:
            raise ValueError(f"{name} center must be a {self.dimension}D point, got {self.center.shape[0]} components")
        self.radius = float(radius)
        if not math.isfinite(self.radius) or self.radius <= 0:
            raise ValueError(f"{name} radius must be a positive number, got {radius}")
        self.label = label

    @property
    def dim(self) -> int:
        return self.dimension

    def bounds(self) -> AABB:
        return AABB(self.center - self.radius, self.center + self.radius)

    def centroid(self) -> Vector:
        return self.center

    def intersect(self, ray: Ray) -> PrimitiveHit | None:
        return intersect_ball(ray, self.center, self.radius)

    def overlaps_box(self, box: AABB) -> bool:
        return ball_overlaps_box(self.center, self.radius, box)

    def contains_point(self, point: Vector, tolerance: float = 1e-9) -> bool:
        return bool(np.linalg.norm(point - self.center) <= self.radius + tolerance)

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "label": self.label, "center": self.center.tolist(),
                "radius": self.radius}


class Circle(Ball):
    """The circle of ``radius`` around ``center`` (2D, hit on its boundary)."""

    kind = "circle"
    dimension = 2


class Sphere(Ball):
    """The sphere of ``radius`` around ``center`` (3D, hit on its surface)."""

    kind = "sphere"
    dimension = 3
