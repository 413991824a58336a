"""The answer of a ray query: which primitive, where, and what the test found."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from raycaster.geometry import Vector
from raycaster.primitives import PrimitiveHit


@dataclass(frozen=True, eq=False)
class Hit:
    """The closest intersection of a ray with a scene.

    Attributes
    ----------
    t : float
        Ray parameter of the hit.
    primitive : int
        Index of the primitive in the scene.
    point : (dim,) ndarray
        ``p(t)``.
    normal : (dim,) ndarray
        Unit normal of the primitive at the hit.
    barycentric : tuple of float or None
        ``(alpha, beta, gamma)`` when the primitive is a triangle.
    label : str or None
        The primitive's label.
    """

    t: float
    primitive: int
    point: Vector
    normal: Vector
    barycentric: tuple[float, float, float] | None = None
    label: str | None = None

    @classmethod
    def of(cls, found: PrimitiveHit, primitive: int, label: str | None) -> "Hit":
        """Wrap a primitive test's result with the primitive's index and label."""
        return cls(found.t, primitive, found.point, found.normal, found.barycentric, label)

    def key(self) -> tuple[float, int]:
        """Sort key of "closer": smaller t first, then smaller primitive index."""
        return (self.t, self.primitive)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {"t": self.t, "primitive": self.primitive, "label": self.label,
                "point": np.asarray(self.point).tolist(), "normal": np.asarray(self.normal).tolist(),
                "barycentric": list(self.barycentric) if self.barycentric else None}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "Hit":
        """Inverse of :meth:`to_dict`."""
        bary = d.get("barycentric")
        return cls(float(d["t"]), int(d["primitive"]), np.asarray(d["point"], dtype=float),
                   np.asarray(d["normal"], dtype=float), tuple(bary) if bary else None, d.get("label"))


def closer(t: float, primitive: int, best: Hit | None) -> bool:
    """Is a hit at ``t`` on ``primitive`` closer than ``best``?  Ties in t go
    to the smaller primitive index, so every structure answers like naive."""
    return best is None or t < best.t or (t == best.t and primitive < best.primitive)
