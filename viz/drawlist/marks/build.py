"""The marks of one step: ``marks_for(scene, structure, trace, step)``.

Each builder reads the scene, the structure and the events up to ``step``
only, so nothing is marked before the step that computes it:

- the naive loop narrating its arithmetic (``explain``): a line's ``n``, ``d``
  and the ray's ``p0``, ``v`` from the start; the hit's ``t`` (or ``<v, n> = 0``)
  from the step that tests the line; a triangle's ``v1, v2, v3`` from the start,
  its point ``p`` and the sub-triangles of ``α, β, γ`` from the step that tests it;
- a BVH that orders its children: the ``bv_t`` of each child of the node being
  processed, on the ray, once its box is tested (or once the sort step stores
  ``data["bv_t"]``), and ``min_t`` once there is a hit;
- a BVH with flat boxes: each flat box drawn thick, labelled with its thickening;
- an image query (RayCast): the eye, the image plane with the current pixel, and
  the image so far.
"""

from __future__ import annotations

import math

import numpy as np

from raycaster.camera import Camera
from raycaster.events import EventKind
from raycaster.geometry import Ray
from raycaster.narration import fmt
from raycaster.primitives import Segment, Triangle
from raycaster.primitives.base import cross3, dot
from raycaster.scene import Scene
from raycaster.structures import Structure
from raycaster.trace import Trace
from viz.drawlist.marks.kinds import (AreaMark, BandMark, DimensionMark, GridMark, ImageMark, Mark, PointMark,
                                      TickMark, VectorMark)
from viz.drawlist.states import node_views


def _t(values: object) -> tuple[float, ...]:
    """A point as a tuple of Python floats."""
    return tuple(float(x) for x in values)  # type: ignore[union-attr]


def marks_for(scene: Scene, structure: Structure, trace: Trace, step: int) -> list[Mark]:
    """The world-space marks of ``trace`` at event ``step`` (0-based; clamped to the trace)."""
    if not trace.events:
        return []
    step = max(0, min(step, len(trace.events) - 1))
    events = trace.events[: step + 1]
    event = events[-1]
    marks: list[Mark] = []
    if "camera" in event.data and "size" in event.data:
        return image_marks(event.data) + triangle_names(scene)
    if trace.ray is None:
        return marks
    if structure.kind == "naive" and structure.params.get("explain"):
        marks += ray_marks(trace.ray, scene)
        for index, primitive in enumerate(scene.primitives):
            tested = any(e.kind is EventKind.PRIM_TEST and e.primitive == index for e in events)
            if isinstance(primitive, Segment):
                marks += plane_marks(primitive, trace.ray, tested)
            elif isinstance(primitive, Triangle):
                now = event.kind is EventKind.PRIM_TEST and event.primitive == index
                marks += triangle_marks(primitive, trace.ray, tested, now)
    if structure.kind == "bvh" and scene.dim == 2:   # the ticks' labels first: they go nearest the ray
        if structure.params.get("ordering"):
            marks += bv_t_marks(structure, trace.ray, events)
        marks += flat_box_marks(structure, events)
    return marks


def _scale(scene: Scene, ray: Ray) -> float:
    """A length for arrows: a tenth of the scene and the ray's origin across."""
    lo = np.minimum(scene.bounds.lo, ray.origin)
    hi = np.maximum(scene.bounds.hi, ray.origin)
    return 0.1 * max(float(np.max(hi - lo)), 1e-9)


def ray_marks(ray: Ray, scene: Scene) -> list[Mark]:
    """``p0`` at the ray's origin and ``v`` drawn from it (as long as ``v`` is, if that shows)."""
    p0, v = ray.origin, ray.direction
    length = float(np.linalg.norm(v))
    arrow = v if length >= _scale(scene, ray) else v / length * 2 * _scale(scene, ray)
    return [PointMark("p0", "p0", _t(p0), toward=_t(-v)), VectorMark("v", "v", _t(p0), _t(p0 + arrow), role="vector")]


def line_plane(segment: Segment) -> tuple[np.ndarray, float]:
    """The plane (a line in 2D) of ``segment`` as the narration writes it: unit ``n`` and ``d`` with
    ``<p, n> = d`` (the same ``n`` and ``d`` as :mod:`raycaster.primitives.explain`)."""
    edge = segment.b - segment.a
    n = np.array([edge[1], -edge[0]]) / float(np.hypot(edge[0], edge[1]))
    return n, dot(segment.a, n)


def plane_marks(segment: Segment, ray: Ray, tested: bool) -> list[Mark]:
    """Ray-plane: ``n`` at the plane, ``d`` from the origin along ``n``; once tested, ``t`` and ``p(t)`` at the
    hit, or ``<v, n> = 0`` on the parallel ray."""
    name = segment.label or "line"
    n, d = line_plane(segment)
    foot = d * n                                  # the plane's point nearest the origin: <foot, n> = d
    length = 0.12 * float(np.linalg.norm(segment.b - segment.a))
    marks: list[Mark] = [VectorMark(f"n-{name}", "n", _t(foot), _t(foot + length * n), role="normal")]
    if np.any(ray.origin != 0.0):   # d is measured from the origin: mark it where p0 is elsewhere
        marks.append(PointMark("origin", "0", (0.0, 0.0), toward=_t(-n)))
    if abs(d) > 1e-12:
        marks.append(DimensionMark(f"d-{name}", f"d = {fmt(d)}", _t(np.zeros(2)), _t(foot)))
    if not tested:
        return marks
    vn, pn = dot(ray.direction, n), dot(ray.origin, n)
    if vn == 0.0:   # n again at p0: v is perpendicular to it
        p0 = ray.origin
        marks.append(VectorMark(f"n-at-p0-{name}", "n", _t(p0), _t(p0 + length * n), role="normal"))
        marks.append(PointMark(f"parallel-{name}", "<v, n> = 0", _t(p0), dot=False, toward=_t(n + ray.direction)))
        return marks
    t = -(pn - d) / vn
    if ray.t_min <= t <= ray.t_max:
        p = ray.at(t)
        marks.append(TickMark(f"t-{name}", f"t = {fmt(t)}", _t(p), _t(ray.direction), role="t"))
        below = n - 0.8 * ray.direction / float(np.linalg.norm(ray.direction))   # beside the plane, off the ray
        marks.append(PointMark(f"p-{name}", "p(t) = p0 + t v", _t(p), dot=False, toward=_t(below)))
    return marks


def sub_triangles(triangle: Triangle, p: np.ndarray) -> list[tuple[str, tuple[np.ndarray, ...], float]]:
    """The slide's signed-area sub-triangles of ``p``: ``(weight name, corners, weight)`` for α (opposite v1),
    β (opposite v2) and γ (opposite v3); each weight is its signed area over the triangle's."""
    v1, v2, v3 = triangle.vertices
    n = triangle.normal
    whole = dot(cross3(v2 - v1, v3 - v1), n)
    parts = [("α", (p, v2, v3)), ("β", (v1, p, v3)), ("γ", (v1, v2, p))]
    return [(weight, corners, dot(cross3(corners[1] - corners[0], corners[2] - corners[0]), n) / whole)
            for weight, corners in parts]


def triangle_marks(triangle: Triangle, ray: Ray, tested: bool, now: bool = True) -> list[Mark]:
    """Ray-triangle: ``v1, v2, v3`` and ``n``; once tested, the plane's point ``p`` and its ``t``, and at the
    step that tests it (``now``) the three sub-triangles shaded as α, β, γ are computed (a negative one
    dashed); or ``<v, n> = 0`` on a parallel ray."""
    name = triangle.label or "triangle"
    centroid = triangle.vertices.mean(axis=0)
    v1, v2 = triangle.vertices[0], triangle.vertices[1]
    marks: list[Mark] = [PointMark(f"label-{name}", name, _t((v1 + v2) / 2), dot=False,
                                   toward=_t((v1 + v2) / 2 - centroid))]   # the triangle's name, outside its edge
    marks += [PointMark(f"{name}-v{k + 1}", f"v{k + 1}", _t(v), toward=_t(v - centroid))
              for k, v in enumerate(triangle.vertices)]
    size = float(np.max(np.ptp(triangle.vertices, axis=0)))
    marks.append(VectorMark(f"n-{name}", "n", _t(centroid), _t(centroid + 0.35 * size * triangle.normal),
                            role="normal"))
    if not tested:
        return marks
    vn = dot(ray.direction, triangle.normal)
    if vn == 0.0:
        marks.append(PointMark(f"parallel-{name}", "<v, n> = 0", _t(ray.origin + 0.6 * ray.direction), dot=False))
        return marks
    t = -(dot(ray.origin, triangle.normal) - triangle.d) / vn
    if not ray.t_min <= t <= ray.t_max:
        return marks
    p = ray.at(t)
    marks.append(TickMark(f"t-{name}", f"t = {fmt(t)}", _t(p), _t(ray.direction), role="t"))
    roles = {"α": "alpha", "β": "beta", "γ": "gamma"}
    parts = sorted(sub_triangles(triangle, p) if now else [], key=lambda part: part[2] < 0)   # negative ones on top
    for weight, corners, value in parts:
        marks.append(AreaMark(f"{name}-{roles[weight]}", f"{weight} = {fmt(value)}", tuple(_t(c) for c in corners),
                              role=roles[weight], negative=value < 0))
    marks.append(PointMark(f"{name}-p", "p", _t(p)))
    return marks


def bv_t(events: list) -> dict[int, float]:
    """Each child box's distance along the ray as of the last event: the sort step's ``data["bv_t"]``
    (``[[node, t], ...]``) where there is one, else the entry ``t`` of each box test that hit."""
    found: dict[int, float] = {}
    for e in events:
        if "bv_t" in e.data:
            found.update({int(node): float(t) for node, t in e.data["bv_t"]})
        elif e.kind is EventKind.BOX_TEST and e.data.get("hit") and e.node is not None and e.t_range is not None:
            found.setdefault(e.node, float(e.t_range[0]))
    return found


def bv_t_array(structure: Structure, events: list) -> int | None:
    """The node whose ``bv_t[]`` the step is about: the parent of the node pruned at a prune step, else the
    parent of the box tested (or sorted) last; ``None`` before any child box is tested."""
    nodes = node_views(structure)
    event = events[-1]
    if event.kind is EventKind.PRUNE and event.node is not None:
        return nodes[event.node].parent
    for e in reversed(events):
        if "bv_t" in e.data and e.data["bv_t"]:
            return nodes[int(e.data["bv_t"][0][0])].parent
        if e.kind is EventKind.BOX_TEST and e.node is not None and nodes[e.node].parent is not None:
            return nodes[e.node].parent
    return None


def bv_t_marks(structure: Structure, ray: Ray, events: list) -> list[Mark]:
    """BVH ordering: a tick on the ray at the ``bv_t`` of each child of the node being processed
    ("bv_t[3] = 4.2": the slide's array is a node's own), and ``min_t`` once there is a hit."""
    nodes = node_views(structure)
    parent = bv_t_array(structure, events)
    marks: list[Mark] = []
    sorted_ = any("bv_t" in e.data and e.data["bv_t"] for e in events)   # the sort step has happened
    order = 0
    for node, t in sorted(bv_t(events).items(), key=lambda item: item[1]):
        if parent is None or nodes[node].parent != parent or not math.isfinite(t):
            continue
        order += 1
        at = ray.at(max(t, ray.t_min))
        rank = f"{order}{'st' if order == 1 else 'nd' if order == 2 else 'rd' if order == 3 else 'th'}: " \
            if sorted_ else ""   # once sorted, the order in which the children are processed
        marks.append(TickMark(f"bv_t-{nodes[node].name}", f"{rank}bv_t[{nodes[node].name}] = {fmt(t)}", _t(at),
                              _t(ray.direction), role="bv_t"))
    best = events[-1].best
    if best is not None:
        marks.append(TickMark("min_t", f"min_t = {fmt(best[0])}", _t(ray.at(best[0])), _t(ray.direction),
                              role="min_t"))
    return marks


def flat_box_marks(structure: Structure, events: list) -> list[Mark]:
    """The WARNING: each box whose shapes are flat across an axis, drawn thick; the label on the box tested
    last (or the first flat box before any test)."""
    tight = getattr(structure, "tight_boxes", None)
    if tight is None:
        return []
    boxes = structure.node_boxes
    nodes = node_views(structure)
    flat = []
    for node, box in enumerate(tight):
        if box.is_empty:
            continue
        thin = [axis for axis in range(box.dim) if box.hi[axis] - box.lo[axis] == 0.0]
        if thin:
            flat.append((node, thin[0]))
    tested = [e.node for e in events if e.kind is EventKind.BOX_TEST and e.node is not None]
    flat_ids = [node for node, _ in flat]
    labelled = next((node for node in reversed(tested) if node in flat_ids), flat_ids[0] if flat_ids else None)
    marks: list[Mark] = []
    for node, axis in flat:
        lo, hi, _ = boxes[node]
        thickness = float(hi[axis] - lo[axis])
        words = (f"box {nodes[node].name} thickened by ε = {thickness / 2:.0e}: drawn ×{{times}}" if thickness > 0
                 else f"box {nodes[node].name} is flat: width 0")
        marks.append(BandMark(f"flat-{nodes[node].name}", words, _t(lo), _t(hi), axis, thickness,
                              labelled=node == labelled))
    return marks


def triangle_names(scene: Scene) -> list[Mark]:
    """The names of a 3D scene's triangles (the picture names balls, not the triangles of a mesh)."""
    return [PointMark(f"label-{p.label}", p.label, _t((p.centroid() + p.vertices[2]) / 2), dot=False)
            for p in scene.primitives if isinstance(p, Triangle) and p.label]   # towards v3, off its middle


def image_marks(data: dict) -> list[Mark]:
    """RayCast: the eye, the image plane (pixels, the current one filled) and the image beside the scene."""
    cam = data["camera"]
    camera = Camera(cam["eye"], cam["target"], cam["up"], cam["fov"])
    width, height = (int(v) for v in data["size"])
    forward, right, up = camera.frame()
    distance = 0.45 * float(np.linalg.norm(camera.target - camera.eye))
    half_h = distance * math.tan(math.radians(camera.fov) / 2)
    half_w = half_h * width / height
    middle = camera.eye + distance * forward
    corners = tuple(_t(middle + sx * half_w * right + sy * half_h * up)        # top-left, clockwise
                    for sx, sy in ((-1, 1), (1, 1), (1, -1), (-1, -1)))
    pixel = tuple(int(v) for v in data["pixel"]) if "pixel" in data else None
    colors = tuple(tuple(int(c) for c in rgb) for rgb in data.get("image", ()))
    if data.get("stage") == "setup":   # step 0: the scene and the camera; the image comes at the next step
        return [PointMark("eye", "eye", _t(camera.eye))]
    return [PointMark("eye", "eye", _t(camera.eye)),
            GridMark("image-plane", "image plane", corners, width, height, pixel, colors),  # type: ignore[arg-type]
            ImageMark("image", "image", width, height, colors, pixel)]  # type: ignore[arg-type]
