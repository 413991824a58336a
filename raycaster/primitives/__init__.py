"""Ray-primitive tests, exactly as the slides teach them."""

from raycaster.primitives.base import Primitive, PrimitiveHit
from raycaster.primitives.balls import Circle, Sphere
from raycaster.primitives.shapes2d import Polygon, Segment
from raycaster.primitives.shapes3d import Triangle

__all__ = ["Primitive", "PrimitiveHit", "Segment", "Circle", "Polygon", "Triangle", "Sphere",
           "primitive_from_dict"]


def primitive_from_dict(data: dict) -> Primitive:
    """Rebuild a primitive from :meth:`Primitive.to_dict` output."""
    kind, label = data.get("kind"), data.get("label")
    if kind == "segment":
        return Segment(data["a"], data["b"], label)
    if kind == "circle":
        return Circle(data["center"], data["radius"], label)
    if kind == "polygon":
        return Polygon(data["points"], label)
    if kind == "triangle":
        return Triangle(*data["vertices"], label=label)
    if kind == "sphere":
        return Sphere(data["center"], data["radius"], label)
    raise ValueError(f"unknown primitive kind {kind!r} (expected: segment, circle, polygon, triangle, sphere)")
