"""The arithmetic of a primitive test, in the slides' notation, for lessons
that teach the test itself (ray-plane, ray-triangle)."""

from __future__ import annotations

import numpy as np

from raycaster.geometry import Ray
from raycaster.primitives.base import Primitive, dot
from raycaster.primitives.shapes2d import Segment
from raycaster.primitives.shapes3d import Triangle


def _n(x: float) -> str:
    return f"{x:.4g}"


def explain(primitive: Primitive, ray: Ray) -> str | None:
    """One sentence that shows how the test reached its answer, or ``None``
    for primitives whose test the lessons do not spell out."""
    if isinstance(primitive, Segment):
        return _explain_line(primitive, ray)
    if isinstance(primitive, Triangle):
        return _explain_triangle(primitive, ray)
    return None


def _explain_line(segment: Segment, ray: Ray) -> str:
    edge = segment.b - segment.a
    n = np.array([edge[1], -edge[0]]) / float(np.hypot(edge[0], edge[1]))
    d = dot(segment.a, n)
    vn, pn = dot(ray.direction, n), dot(ray.origin, n)
    name = segment.name()
    if vn == 0.0:
        return f"Line {name}: <v, n> = 0, the ray is parallel to it: no intersection"
    t = -(pn - d) / vn
    head = f"Line {name}: t = -(<p0, n> - d) / <v, n> = -({_n(pn)} - {_n(d)}) / {_n(vn)} = {_n(t)}"
    if t < ray.t_min or t > ray.t_max:
        return head + ", behind the ray: no intersection"
    found = segment.intersect(ray)
    return head + (": hit" if found is not None else ", outside the segment: missed")


def _explain_triangle(triangle: Triangle, ray: Ray) -> str:
    name = triangle.name()
    vn = dot(ray.direction, triangle.normal)
    if vn == 0.0:
        return f"Triangle {name}: <v, n> = 0, the ray is parallel to its plane: no intersection"
    t = -(dot(ray.origin, triangle.normal) - triangle.d) / vn
    if t < ray.t_min or t > ray.t_max:
        return f"Triangle {name}: the plane is hit at t = {_n(t)}, behind the ray: no intersection"
    alpha, beta, gamma = triangle.barycentric(ray.at(t))
    weights = f"α = {_n(alpha)}, β = {_n(beta)}, γ = {_n(gamma)}"
    if triangle.intersect_area(ray) is not None:
        return f"Triangle {name}: plane hit at t = {_n(t)}; {weights}, all ≥ 0: inside, hit"
    negative = ", ".join(f"{s} < 0" for s, w in zip("αβγ", (alpha, beta, gamma)) if w < 0)
    return f"Triangle {name}: plane hit at t = {_n(t)}; {weights}: {negative}, outside: missed"
