"""Building a BSP tree: planes given by a lesson, or chosen from the shapes.

A node's region is the intersection of the half-spaces on the path from the
root.  A shape belongs to every leaf whose region it touches (shapes that
straddle a plane belong to both sides), found by clipping the shape against
those half-spaces.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from raycaster.geometry import AABB, Plane, Vector
from raycaster.primitives import Circle, Polygon, Primitive, Segment, Sphere, Triangle

#: A half-space: ``(plane, +1)`` is the right side ``Phi >= 0``, ``(plane, -1)`` the left.
HalfSpace = tuple[Plane, int]


@dataclass
class BSPNode:
    """A node while building: a plane and two children, or a leaf's shapes."""

    plane: Plane | None = None
    number: int | None = None           # the plane's number on the slides
    left: int | None = None
    right: int | None = None
    primitives: list[int] = field(default_factory=list)
    parent: int | None = None
    side: str | None = None             # which side of the parent this node lies on
    depth: int = 0
    region: list[HalfSpace] = field(default_factory=list)


def _clip_points(points: np.ndarray, region: Sequence[HalfSpace], pad: float) -> np.ndarray:
    """Sutherland-Hodgman: the part of a convex polygon (or a segment, as a
    two-point polygon) inside every half-space, each grown by ``pad``."""
    for plane, sign in region:
        if len(points) == 0:
            break
        values = sign * (points @ plane.normal - plane.d) + pad * float(np.linalg.norm(plane.normal))
        if np.all(values >= 0):
            continue
        kept = []
        n = len(points)
        closed = n > 2
        for i in range(n if closed else n - 1):
            p, q = points[i], points[(i + 1) % n]
            vp, vq = values[i], values[(i + 1) % n]
            if vp >= 0:
                kept.append(p)
            if (vp >= 0) != (vq >= 0):
                kept.append(p + (q - p) * (vp / (vp - vq)))
        if not closed and values[-1] >= 0:
            kept.append(points[-1])
        points = np.array(kept) if kept else np.zeros((0, points.shape[1]))
    return points


def shape_points(primitive: Primitive) -> np.ndarray:
    """The corners a shape is clipped by: a segment's ends, a polygon's or
    triangle's corners; a circle's or sphere's centre (tested with its radius)."""
    if isinstance(primitive, Segment):
        return np.array([primitive.a, primitive.b])
    if isinstance(primitive, Polygon):
        return primitive.points
    if isinstance(primitive, Triangle):
        return primitive.vertices
    if isinstance(primitive, (Circle, Sphere)):
        return primitive.center[None, :]
    raise TypeError(f"cannot clip a {primitive.kind}")  # pragma: no cover


def split_shape(primitive: Primitive, points: np.ndarray, plane: Plane,
                pad: float) -> tuple[np.ndarray | None, np.ndarray | None]:
    """The parts of a (clipped) shape on the left and on the right of ``plane``;
    ``None`` for a side it does not touch.  A shape on or across the plane
    touches both sides (a shape lying in the plane too: a ray may run along
    it from either side).  Exact for segments, polygons and triangles;
    conservative for circles and spheres (their centre, within a radius)."""
    if isinstance(primitive, (Circle, Sphere)):
        distance = plane.phi(points[0]) / float(np.linalg.norm(plane.normal))
        reach = primitive.radius + pad
        return (points if distance <= reach else None), (points if distance >= -reach else None)
    values = points @ plane.normal - plane.d
    reach = pad * float(np.sqrt(plane.normal @ plane.normal))
    if values.min() > reach:
        return None, points   # wholly on the right
    if values.max() < -reach:
        return points, None   # wholly on the left
    left = _clip_points(points, [(plane, -1)], pad)
    right = _clip_points(points, [(plane, +1)], pad)
    return (left if len(left) else None), (right if len(right) else None)


def parse_planes(specs: Sequence[Any], dim: int) -> list[tuple[Plane, int | None, str | None]]:
    """Read the lesson's numbered planes: ``(plane, parent number, side)``.

    Each spec is a dict with ``through`` (two 2D points: the right side is on
    your right walking from the first to the second), or ``normal`` with ``d``
    or ``point``; and, except for plane 1 (the root), ``parent`` (a plane
    number) and ``side`` (``"left"`` or ``"right"`` of the parent).
    """
    parsed: list[tuple[Plane, int | None, str | None]] = []
    used: set[tuple[int, str]] = set()
    for k, spec in enumerate(specs):
        where = f"bsp: planes[{k}]"
        if isinstance(spec, Plane):
            spec = {"normal": spec.normal, "d": spec.d}
        if not isinstance(spec, dict):
            raise ValueError(f"{where}: expected a table with 'through' or 'normal'")
        try:
            if "through" in spec:
                a, b = spec["through"]
                plane = Plane.line_through(a, b)
            elif "normal" in spec and "point" in spec:
                plane = Plane.through(spec["point"], spec["normal"])
            elif "normal" in spec:
                plane = Plane(spec["normal"], spec.get("d", 0.0))
            else:
                raise ValueError("needs 'through', or 'normal' with 'd' or 'point'")
        except (TypeError, ValueError) as error:
            raise ValueError(f"{where}: {error}") from None
        if plane.dim != dim:
            raise ValueError(f"{where}: a {plane.dim}D plane in a {dim}D scene")
        parent, side = spec.get("parent"), spec.get("side")
        check_link(where, k, parent, side, used, "plane", "plane 1 is the root", "child")
        parsed.append((plane, parent, side))
    return parsed


def check_link(where: str, k: int, parent: Any, side: Any, used: set[tuple[int, str]], noun: str,
               root: str, child: str) -> None:
    """Item ``k`` (0-based) of a tree given by hand hangs on the ``side`` of an earlier item ``parent``
    (1-based), a place no other item took; item 0 is the root (``root`` says so) and has no parent.

    Shared by the BSP's given planes and the k-d tree's given splits; records the place in ``used``.
    Raises ``ValueError`` naming ``where``'s field.
    """
    if k == 0:
        if parent is not None:
            raise ValueError(f"{where}.parent: {root} and has no parent")
        return
    if not isinstance(parent, int) or not 1 <= parent <= k:
        raise ValueError(f"{where}.parent: must be the number of an earlier {noun} (1 to {k}), got {parent!r}")
    if side not in ("left", "right"):
        raise ValueError(f"{where}.side: must be 'left' or 'right', got {side!r}")
    if (parent, side) in used:
        raise ValueError(f"{where}: {noun} {parent} already has a {child} on its {side}")
    used.add((parent, side))


def candidate_planes(primitive: Primitive) -> list[Plane]:
    """The supporting lines/planes of a shape (none for circles and spheres)."""
    if isinstance(primitive, Segment):
        return [Plane.line_through(primitive.a, primitive.b)]
    if isinstance(primitive, Polygon):
        return [Plane.line_through(a, b) for a, b in primitive.edges() if np.any(a != b)]
    if isinstance(primitive, Triangle):
        return [Plane(primitive.normal, primitive.d)]
    return []


def axis_plane(centroids: np.ndarray, depth: int) -> Plane | None:
    """An axis-aligned plane through the median centroid (axes alternate)."""
    dim = centroids.shape[1]
    for k in range(dim):
        axis = (depth + k) % dim
        values = np.sort(centroids[:, axis])
        middle = (values[(len(values) - 1) // 2] + values[len(values) // 2]) / 2
        if values[0] < values[-1]:
            if middle == values[-1]:
                middle = (values[0] + values[-1]) / 2
            normal = np.zeros(dim)
            normal[axis] = 1.0
            return Plane(normal, middle)
    return None


def region_polygon(region: Sequence[HalfSpace], box: AABB) -> np.ndarray:
    """The 2D region clipped to ``box``: its corners in order (for drawing)."""
    corners = np.array([[box.lo[0], box.lo[1]], [box.hi[0], box.lo[1]],
                        [box.hi[0], box.hi[1]], [box.lo[0], box.hi[1]]])
    return _clip_points(corners, region, 0.0)


def point_side(plane: Plane, point: Vector) -> str:
    """``"right"`` if ``Phi(point) > 0`` (where the arrow points), else ``"left"``."""
    return "right" if plane.phi(point) > 0 else "left"
