"""Rays, planes and axis-aligned boxes, in 2D and in 3D.

The dimension is never a separate code path: it is ``len(origin)``.

A ray is the half-line of the slides,

    p(t) = p0 + t * v,   t_min <= t <= t_max,

a plane (a line in 2D) is the zero set of ``Phi(p) = <p, n> - d``, and an
axis-aligned box is the product of one interval ``[lo_i, hi_i]`` per axis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

Vector = NDArray[np.float64]

#: Machine epsilon of a double rounded to nearest (half an ulp of 1.0).
MACHINE_EPSILON = np.finfo(np.float64).eps / 2


def gamma(n: int) -> float:
    """Bound on the relative error of ``n`` floating-point operations.

    This is the ``gamma_n = n eps / (1 - n eps)`` of Higham, used by pbrt and
    by Ize (2013) to pad the far end of a slab interval.
    """
    return n * MACHINE_EPSILON / (1 - n * MACHINE_EPSILON)


def as_point(values: ArrayLike, what: str = "point") -> Vector:
    """Return ``values`` as a finite 2D or 3D float vector, or raise ``ValueError``.

    Parameters
    ----------
    values : (2,) or (3,) array_like
        The coordinates.
    what : str
        The name used in the error message (``"origin"``, ``"vertex a"``...).
    """
    try:
        point = np.array(values, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(f"{what} must be a sequence of 2 or 3 numbers, got {values!r}") from None
    if point.shape[0] not in (2, 3):
        raise ValueError(f"{what} must have 2 or 3 components, got {point.shape[0]}")
    if not np.all(np.isfinite(point)):
        raise ValueError(f"{what} has a NaN or infinite component: {point.tolist()}")
    return point


@dataclass(frozen=True, eq=False)
class Ray:
    """The ray ``p(t) = origin + t * direction`` for ``t_min <= t <= t_max``.

    Parameters
    ----------
    origin : (dim,) array_like
        The start point ``p0``; ``dim`` is 2 or 3.
    direction : (dim,) array_like
        The direction ``v``; it need not be unit length, but it must not be zero.
    t_min, t_max : float
        The parameter interval; ``t_max`` may be infinite, ``t_min`` may not.

    Raises
    ------
    ValueError
        On a NaN or infinite component, a zero direction, a dimension mismatch,
        or ``t_max <= t_min``; the message says which.
    """

    origin: Vector
    direction: Vector
    t_min: float = 0.0
    t_max: float = math.inf
    inv_direction: Vector = field(init=False, repr=False)

    def __post_init__(self) -> None:
        origin = as_point(self.origin, "ray origin")
        direction = as_point(self.direction, "ray direction")
        if origin.shape != direction.shape:
            raise ValueError(
                f"ray origin has {origin.shape[0]} components but direction has {direction.shape[0]}"
            )
        if not np.any(direction != 0.0):
            raise ValueError("ray direction is the zero vector")
        length2 = float(np.dot(direction, direction))
        if length2 == 0.0 or not math.isfinite(length2):
            raise ValueError(f"ray direction {direction.tolist()} is too {'small' if length2 == 0 else 'large'} "
                             "to square without underflow/overflow")
        t_min, t_max = float(self.t_min), float(self.t_max)
        if math.isnan(t_min) or math.isinf(t_min):
            raise ValueError(f"ray t_min must be finite, got {t_min}")
        if math.isnan(t_max):
            raise ValueError("ray t_max is NaN")
        if t_max <= t_min:
            raise ValueError(f"ray t_max ({t_max}) must be greater than t_min ({t_min})")
        with np.errstate(divide="ignore", over="ignore"):  # 1/d of a subnormal d is inf: "parallel"
            inv = np.where(direction != 0.0, 1.0 / np.where(direction != 0.0, direction, 1.0), np.inf)
        object.__setattr__(self, "origin", origin)
        object.__setattr__(self, "direction", direction)
        object.__setattr__(self, "t_min", t_min)
        object.__setattr__(self, "t_max", t_max)
        object.__setattr__(self, "inv_direction", inv)
        # Plain-float copies for the slab test (Python floats overflow to inf quietly).
        object.__setattr__(self, "_floats", (tuple(origin.tolist()), tuple(direction.tolist()), tuple(inv.tolist())))

    @property
    def dim(self) -> int:
        """The dimension, 2 or 3."""
        return int(self.origin.shape[0])

    def at(self, t: float) -> Vector:
        """The point ``p(t) = p0 + t v``."""
        return self.origin + t * self.direction

    def to_dict(self) -> dict:
        """A JSON-ready description of the ray (``inf`` as the string ``"inf"``)."""
        return {
            "origin": self.origin.tolist(),
            "direction": self.direction.tolist(),
            "t_min": self.t_min,
            "t_max": self.t_max if math.isfinite(self.t_max) else "inf",
        }

    @classmethod
    def from_dict(cls, data: dict) -> "Ray":
        """Inverse of :meth:`to_dict`."""
        t_max = data.get("t_max", math.inf)
        return cls(data["origin"], data["direction"], float(data.get("t_min", 0.0)),
                   math.inf if t_max == "inf" else float(t_max))


@dataclass(frozen=True, eq=False)
class Plane:
    """The plane (a line in 2D) ``Phi(p) = <p, n> - d = 0``.

    The "right" side of the slides is where ``Phi > 0``: the side the normal
    points to.
    """

    normal: Vector
    d: float

    def __post_init__(self) -> None:
        normal = as_point(self.normal, "plane normal")
        if not np.any(normal != 0.0):
            raise ValueError("plane normal is the zero vector")
        object.__setattr__(self, "normal", normal)
        object.__setattr__(self, "d", float(self.d))

    @classmethod
    def through(cls, point: ArrayLike, normal: ArrayLike) -> "Plane":
        """The plane with the given normal through ``point``."""
        n = as_point(normal, "plane normal")
        return cls(n, float(np.dot(as_point(point), n)))

    @classmethod
    def line_through(cls, a: ArrayLike, b: ArrayLike) -> "Plane":
        """The 2D line through ``a`` and ``b``; its right side is on your right
        as you walk from ``a`` to ``b``."""
        pa, pb = as_point(a, "line point a"), as_point(b, "line point b")
        if pa.shape[0] != 2 or pb.shape[0] != 2:
            raise ValueError("Plane.line_through takes two 2D points")
        dx, dy = pb - pa
        if dx == 0 and dy == 0:
            raise ValueError("the two points of a line coincide")
        return cls.through(pa, [dy, -dx])

    @property
    def dim(self) -> int:
        """The dimension of the space the plane lives in."""
        return int(self.normal.shape[0])

    def phi(self, point: ArrayLike) -> float:
        """The signed value ``<p, n> - d``: positive on the right side."""
        return float(np.dot(point, self.normal) - self.d)

    def intersect_t(self, ray: Ray) -> float | None:
        """The slide's algebraic method: ``t = -(<p0, n> - d) / <v, n>``.

        Returns ``None`` when the ray is parallel to the plane (``<v, n> = 0``),
        whatever ``t_min``/``t_max`` say; the caller clips ``t``.
        """
        denominator = float(np.dot(ray.direction, self.normal))
        if denominator == 0.0:
            return None
        return -(float(np.dot(ray.origin, self.normal)) - self.d) / denominator

    def to_dict(self) -> dict:
        """JSON-ready description."""
        return {"normal": self.normal.tolist(), "d": self.d}


@dataclass(frozen=True, eq=False)
class AABB:
    """An axis-aligned box ``[lo, hi]``; ``lo > hi`` on any axis means empty."""

    lo: Vector
    hi: Vector

    def __post_init__(self) -> None:
        object.__setattr__(self, "lo", np.asarray(self.lo, dtype=np.float64).reshape(-1))
        object.__setattr__(self, "hi", np.asarray(self.hi, dtype=np.float64).reshape(-1))

    @classmethod
    def empty(cls, dim: int) -> "AABB":
        """The empty box (the identity of :meth:`union`)."""
        return cls(np.full(dim, np.inf), np.full(dim, -np.inf))

    @classmethod
    def of_points(cls, points: ArrayLike) -> "AABB":
        """The smallest box around ``points`` (an ``(n, dim)`` array)."""
        pts = np.asarray(points, dtype=np.float64)
        return cls(pts.min(axis=0), pts.max(axis=0))

    @classmethod
    def union_of(cls, boxes: Sequence["AABB"], dim: int) -> "AABB":
        """The smallest box around all ``boxes``."""
        if not boxes:
            return cls.empty(dim)
        return cls(np.min([b.lo for b in boxes], axis=0), np.max([b.hi for b in boxes], axis=0))

    @property
    def dim(self) -> int:
        """The dimension."""
        return int(self.lo.shape[0])

    @property
    def is_empty(self) -> bool:
        """True if the box contains no point."""
        return bool(np.any(self.lo > self.hi))

    @property
    def extent(self) -> Vector:
        """``hi - lo`` per axis (zero for an empty box)."""
        return np.maximum(self.hi - self.lo, 0.0) if not self.is_empty else np.zeros(self.dim)

    @property
    def center(self) -> Vector:
        """The centre point."""
        return (self.lo + self.hi) / 2

    def surface_area(self) -> float:
        """Surface area in 3D, perimeter in 2D (what SAH weighs by)."""
        e = self.extent
        if self.dim == 2:
            return float(2 * (e[0] + e[1]))
        return float(2 * (e[0] * e[1] + e[1] * e[2] + e[2] * e[0]))

    def union(self, other: "AABB") -> "AABB":
        """The smallest box around both."""
        return AABB(np.minimum(self.lo, other.lo), np.maximum(self.hi, other.hi))

    def overlaps(self, other: "AABB") -> bool:
        """True if the closed boxes share a point."""
        return bool(np.all(self.lo <= other.hi) and np.all(other.lo <= self.hi))

    def contains(self, point: ArrayLike) -> bool:
        """True if ``point`` lies in the closed box."""
        p = np.asarray(point, dtype=np.float64)
        return bool(np.all(self.lo <= p) and np.all(p <= self.hi))

    def padded(self, amount: float) -> "AABB":
        """The box grown by ``amount`` on every side."""
        return AABB(self.lo - amount, self.hi + amount)

    def thickened(self, min_extent: float) -> "AABB":
        """The slide's WARNING: a box that is flat (singular) along an axis is
        thickened to ``min_extent`` along it, so no slab has zero width."""
        lo, hi = self.lo.copy(), self.hi.copy()
        thin = (hi - lo) < min_extent
        mid = (lo + hi) / 2
        lo[thin] = mid[thin] - min_extent / 2
        hi[thin] = mid[thin] + min_extent / 2
        return AABB(lo, hi)

    def intersect(self, ray: Ray) -> tuple[float, float] | None:
        """Robust slab test: the ``[t_near, t_far]`` the ray spends in the box.

        Each axis clips the ray's interval to the slab ``lo_i <= p_i <= hi_i``.
        A direction component of exactly +-0 is handled on its own (the ray is
        parallel to that slab: inside it for every ``t`` or for none), so no
        ``0 * inf`` NaN can arise.  The far end is padded by ``2 gamma(3) |t_far|``
        (Ize 2013) so that rounding never makes a grazing ray miss.

        Returns
        -------
        (t_near, t_far) or None
            The clipped interval, or ``None`` if the ray misses the box.
        """
        if self.is_empty:
            return None
        t_near, t_far = ray.t_min, ray.t_max
        pad = 2.0 * gamma(3)
        origin, direction, inverse = ray._floats  # type: ignore[attr-defined]
        box_lo, box_hi = self.lo.tolist(), self.hi.tolist()
        for axis in range(ray.dim):
            o, d = origin[axis], direction[axis]
            lo, hi = box_lo[axis], box_hi[axis]
            inv = inverse[axis]
            if d == 0.0 or math.isinf(inv):
                # Parallel to this slab (or so nearly that 1/d overflows): inside it always, or never.
                if o < lo or o > hi:
                    return None
                continue
            t0, t1 = (lo - o) * inv, (hi - o) * inv
            if t0 > t1:
                t0, t1 = t1, t0
            t1 += abs(t1) * pad
            t_near = t0 if t0 > t_near else t_near
            t_far = t1 if t1 < t_far else t_far
            if t_near > t_far:
                return None
        return (float(t_near), float(t_far))

    def to_dict(self) -> dict:
        """JSON-ready description."""
        return {"lo": self.lo.tolist(), "hi": self.hi.tolist()}
