"""What every primitive offers, and the small vector helpers they share."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any

import numpy as np

from raycaster.geometry import AABB, Ray, Vector

#: Relative tolerance of inside/outside decisions (barycentric weights,
#: segment parameters), so that a ray through a shared edge or vertex finds
#: a primitive on one side or the other and never falls through the gap.
INSIDE_TOLERANCE = 1e-12

#: A ray whose direction makes a smaller relative angle with a line or plane
#: than this is treated as parallel to it: the intersection would be at a
#: huge ``t`` decided by rounding alone.
PARALLEL_TOLERANCE = 1e-12


def dot(a: Vector, b: Vector) -> float:
    """``<a, b>`` as a Python float."""
    return float(np.dot(a, b))


def cross2(a: Vector, b: Vector) -> float:
    """The 2D cross product ``a.x b.y - a.y b.x`` (a signed area, doubled)."""
    return float(a[0] * b[1] - a[1] * b[0])


def cross3(a: Vector, b: Vector) -> Vector:
    """The 3D cross product ``a x b``."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


@dataclass(frozen=True)
class PrimitiveHit:
    """Where a ray meets one primitive.

    Attributes
    ----------
    t : float
        The ray parameter of the hit.
    point : (dim,) ndarray
        ``p(t)``.
    normal : (dim,) ndarray
        The unit surface normal at the hit (not flipped toward the ray).
    barycentric : tuple of float or None
        ``(alpha, beta, gamma)`` for a triangle, ``None`` otherwise.
    """

    t: float
    point: Vector
    normal: Vector
    barycentric: tuple[float, float, float] | None = None


class Primitive(ABC):
    """A shape a ray can hit.  Subclasses are 2D or 3D, never both.

    Every primitive has a ``label`` (``A``, ``B``, ``C``... in the lessons);
    a :class:`~raycaster.scene.Scene` assigns one if it has none.
    """

    kind: str = "primitive"
    label: str | None

    @property
    @abstractmethod
    def dim(self) -> int:
        """2 or 3."""

    @abstractmethod
    def bounds(self) -> AABB:
        """The tight axis-aligned bounding box."""

    @abstractmethod
    def intersect(self, ray: Ray) -> PrimitiveHit | None:
        """The first hit with ``ray.t_min <= t <= ray.t_max``, or ``None``."""

    @abstractmethod
    def overlaps_box(self, box: AABB) -> bool:
        """Conservative overlap test with a closed box (used to list a
        primitive in every grid cell / tree region it touches)."""

    @abstractmethod
    def contains_point(self, point: Vector, tolerance: float = 1e-9) -> bool:
        """Point query (BSP Example 1): is ``point`` on or in the shape?"""

    @abstractmethod
    def to_dict(self) -> dict[str, Any]:
        """JSON-ready description: ``{"kind": ..., "label": ..., ...}``."""

    @property
    def is_degenerate(self) -> bool:
        """True for shapes no ray can hit (zero-area triangle, zero-length segment...)."""
        return False

    def centroid(self) -> Vector:
        """A representative interior point (the centre of the bounds by default)."""
        return self.bounds().center

    def name(self) -> str:
        """The label, or the kind if there is none."""
        return self.label if self.label else self.kind
