"""What each label of a picture asks for: its text, size, preferred spots and its element's outline.

Used by :mod:`viz.drawlist.labels`, which places them.  A shape's letter
prefers the inside of a big circle or polygon and the side of a segment or a
small shape (:func:`shape_label_at`); a split line's number its second end, on
the side away from its arrow (:func:`plane_label_at`); a box's or cell's name a
corner of its own box, then an edge, then its middle.  Also here: what labels
keep clear of (the markers, the shapes' outlines and insides).
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from viz.drawlist import style
from viz.drawlist.glyphs import Label, label_box
from viz.drawlist.items import DrawList, ShapeItem, State
from viz.drawlist.layout import Layout

Box = tuple[float, float, float, float]     # x0, y0, x1, y1 in pixels, y down

#: The room a label keeps around its letters (its halo, or a pending node's dashed box), in font sizes.
PAD = 0.12
PENDING_PAD = style.PENDING_PAD + 0.05
#: At most this many boxes or cells are named: beyond it the names would be noise.
MAX_VOLUME_NAMES = 64


def _px(frame: Layout, point: Sequence[float]) -> np.ndarray:
    """A world point (its first two coordinates) in pixels."""
    return frame.to_pixels(np.asarray(point[:2], dtype=float))[0]


def _unit(v: np.ndarray) -> np.ndarray:
    return v / max(float(np.hypot(*v)), 1e-9)


def shape_label_at(s: ShapeItem, frame: Layout, size: float) -> tuple[float, float]:
    """The preferred pixel centre of shape ``s``'s letter, ``size`` pixels high, on ``frame``."""
    g = s.geometry
    at = _px(frame, s.label_at or g.get("center") or g.get("a"))
    if g["kind"] == "segment":
        a, b = _px(frame, g["a"]), _px(frame, g["b"])
        d = _unit(b - a)
        n = np.array([-d[1], d[0]])
        if n[1] > 0 or (abs(n[1]) < 1e-9 and n[0] < 0):
            n = -n   # above, or to the right of a vertical segment
        at = (a + b) / 2 + n * 0.85 * size
    elif g["kind"] == "polygon":
        pts = frame.to_pixels(np.array(g["points"]))
        if min(pts.max(axis=0) - pts.min(axis=0)) < 1.6 * size:
            at = np.array([pts[:, 0].max() + 0.6 * size, pts[:, 1].min()])
    else:   # a circle (a sphere, seen flat)
        r = float(g["radius"]) * frame.scale
        if r < 0.9 * size:
            at = at + (r + 0.6 * size) * np.array([0.75, -0.75])
    return float(at[0]), float(at[1])


def plane_label_at(a: np.ndarray, b: np.ndarray, arrow_from: np.ndarray, arrow_to: np.ndarray,
                   size: float) -> np.ndarray:
    """The pixel centre of a split line's number: the line drawn from ``a`` to ``b``, its arrow, all in pixels."""
    return b - _unit(b - a) * 0.9 * size - _unit(arrow_to - arrow_from) * 0.75 * size


def element_id(kind: str, name: str) -> str:
    """The SVG id of an element: ``shape-A``, ``plane-2``, ``volume-3``; a grid cell ``(1, 0)`` is ``cell-1-0``."""
    if kind == "volume" and re.fullmatch(r"\(\s*\d+(\s*,\s*\d+)*\s*\)", name):
        kind = "cell"
    return f"{kind}-" + (re.sub(r"[^A-Za-z0-9_.]+", "-", name).strip("-") or "unnamed")


@dataclass
class Want:
    """A label to place: its text, its preferred centres (best first), its element's point."""

    id: str
    kind: str
    text: str
    size: float
    spots: list[np.ndarray]
    element: np.ndarray                 # the element as a polyline, (k, 2): a leader ends on it
    color: tuple[float, float, float] = style.TEXT
    pending: bool = False
    avoid_shape: int | None = None      # its own shape's inside does not count as in the way
    must: bool = True                   # shape letters and line numbers are always drawn
    home: Box | None = None             # a label wholly inside this box needs no leader (its own box)


@lru_cache(maxsize=4096)
def relative_box(text: str, size: float, pending: bool) -> Box:
    """The room a label takes (bold, ``size`` pixels high), relative to its centre."""
    x0, y0, x1, y1 = label_box(Label(text, 0.0, 0.0, size, anchor="mm", bold=True))
    pad = (PENDING_PAD if pending else PAD) * size
    return x0 - pad, y0 - pad, x1 + pad, y1 + pad


def shape_wants(dl: DrawList, lay: Layout) -> list[Want]:
    """The shapes' letters (every one is drawn, even where no spot is free)."""
    size = style.LABEL_SIZE * lay.unit
    out = []
    for s in dl.shapes:
        if not s.label:
            continue
        points = outline(s, lay)
        if s.geometry["kind"] != "segment":
            points = np.vstack([points, _px(lay, s.label_at or s.geometry.get("center") or points[0])])
        out.append(Want(element_id("shape", s.label), "shape", s.label, size,
                          [np.array(shape_label_at(s, lay, size))], points, avoid_shape=inside(s.index)))
    return out


def plane_wants(dl: DrawList, lay: Layout) -> list[Want]:
    """The split lines' numbers: near the line's second end, away from its arrow, or across the line."""
    size = style.LABEL_SIZE * lay.unit
    pending = {v.node for v in dl.volumes if v.pending}
    out = []
    for p in dl.planes:
        if not p.name:
            continue
        a, b, f, t = lay.to_pixels(np.array([p.a[:2], p.b[:2], p.arrow_from[:2], p.arrow_to[:2]]))
        a, b = clip_to(a, b, lay.draw)
        at = plane_label_at(a, b, f, t, size)
        other_side = at + 1.5 * size * _unit(t - f)
        out.append(Want(element_id("plane", p.name), "plane", p.name, size, [at, other_side],
                          np.array([a, b]),
                           style.PLANE_COLOR, p.node in pending))
    return out


def volume_wants(dl: DrawList, lay: Layout) -> list[Want]:
    """Box and cell names inside a corner of their box, or else along an edge or in the middle of it.

    Partitions cut by split lines (k-d, BSP) name their leaves only; an inner
    octree/quadtree cell (the narration's "cell 2") is named too, at its top-right
    corner first: its top-left one is its first child's.
    """
    tiles = bool(dl.volumes) and dl.tiles_space
    outlines = [v for v in dl.volumes if not v.polygon]
    if len(outlines) > MAX_VOLUME_NAMES:
        return []
    size = style.NODE_LABEL_SIZE * lay.unit
    max_depth = max((v.depth for v in dl.volumes), default=0)
    out = []
    for v in sorted(outlines, key=lambda v: v.depth):
        inner = tiles and not v.leaf
        if not v.name or (inner and dl.planes):
            continue
        if dl.compact and v.state in (State.UNTESTED, State.SKIPPED) and not v.pending:
            continue    # a small picture (a compare pane) names only the boxes and cells the ray reached
        (ax, ay), (bx, by) = lay.to_pixels(np.array([v.lo[:2], v.hi[:2]]))
        grow = 0.0 if tiles else (max_depth - v.depth) * style.NEST_GAP * lay.unit
        x0, y0, x1, y1 = min(ax, bx) - grow, min(ay, by) - grow, max(ax, bx) + grow, max(ay, by) + grow
        rel = relative_box(v.name, size, v.pending)
        hw, hh = (rel[2] - rel[0]) / 2 + 0.2 * size, (rel[3] - rel[1]) / 2 + 0.2 * size
        left, right, top, bottom = x0 + hw, max(x1 - hw, x0 + hw), y0 + hh, max(y1 - hh, y0 + hh)
        middle, centre = (left + right) / 2, (top + bottom) / 2   # corners first, then edges, then the middle
        order = ((left, top), (right, top), (left, bottom), (right, bottom), (middle, top),
                 (left, centre), (middle, bottom), (right, centre), (middle, centre))
        if inner:
            order = ((right, top), (right, top + 2 * hh), (right, top + 4 * hh), (right, bottom)) + order
        spots = [np.array(p) for p in order]
        corners = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]])
        out.append(Want(element_id("volume", v.name), "volume", v.name, size, spots, corners,
                          pending=v.pending, must=False, home=(x0, y0, x1, y1)))
    return out


def marker_boxes(dl: DrawList, lay: Layout) -> list[Box]:
    """The closest-hit marker, the query point and the ray's origin: no label covers them."""
    ray = dl.ray
    if ray is None:
        return []
    u = lay.unit
    marks = [(ray.origin, style.RAY_ORIGIN_RADIUS + 2.0)]
    if ray.hit is not None or ray.point_query:
        marks.append((ray.hit if ray.hit is not None else ray.origin, style.HIT_RADIUS + style.MARKER_EDGE + 2.0))
    boxes = []
    for point, radius in marks:
        x, y = _px(lay, point)
        r = radius * u
        boxes.append((x - r, y - r, x + r, y + r))
    return boxes


def outline_boxes(dl: DrawList, lay: Layout) -> tuple[np.ndarray, np.ndarray]:
    """Small boxes along every shape's outline (a label over a line is hard to read), over the
    inside of circles and polygons and along the split lines' arrows, ``(n, 4)``, and whose each is:
    a shape's index (its outline), :func:`inside` of it (its inside), -1 (an arrow), ``(n,)``."""
    half = 2.0 * lay.unit
    step = 0.4 * style.LABEL_SIZE * lay.unit
    points = [dense(outline(s, lay), step) for s in dl.shapes]
    if not points and not dl.planes:
        return np.zeros((0, 4)), np.zeros(0, dtype=int)
    p = np.vstack(points + [np.zeros((0, 2))])
    owner = np.concatenate([np.full(len(q), s.index) for s, q in zip(dl.shapes, points)] + [np.zeros(0, dtype=int)])
    boxes = np.column_stack([p - half, p + half])
    solid = [(s.index, q) for s, q in zip(dl.shapes, points) if s.geometry["kind"] != "segment"]
    if solid:   # and the inside of circles and polygons (their bounding box)
        inner = np.array([[*q.min(axis=0), *q.max(axis=0)] for _, q in solid])
        boxes, owner = np.vstack([boxes, inner]), np.concatenate([owner, [inside(k) for k, _ in solid]])
    arrows = [dense(lay.to_pixels(np.array([q.arrow_from[:2], q.arrow_to[:2]])), step) for q in dl.planes]
    if arrows:  # and the split lines' arrows (owned by no shape: -1)
        a = np.vstack(arrows)
        boxes = np.vstack([boxes, np.column_stack([a - 2 * half, a + 2 * half])])
        owner = np.concatenate([owner, np.full(len(a), -1)])
    return boxes, owner


def inside(index: int) -> int:
    """The owner code of shape ``index``'s inside in :func:`outline_boxes` (its outline's is ``index``)."""
    return -2 - index


def outline(s: ShapeItem, lay: Layout) -> np.ndarray:
    """Shape ``s``'s outline in pixels as a polyline, ``(n, 2)`` (closed ones end where they start)."""
    g = s.geometry
    if g["kind"] == "segment":
        return lay.to_pixels(np.array([g["a"][:2], g["b"][:2]]))
    if g["kind"] == "polygon":
        ring = lay.to_pixels(np.array(g["points"]))
        return np.vstack([ring, ring[:1]])
    angles = np.linspace(0.0, 2 * np.pi, 33)
    c = _px(lay, g["center"])
    return c + float(g["radius"]) * lay.scale * np.column_stack([np.cos(angles), np.sin(angles)])


def dense(line: np.ndarray, step: float) -> np.ndarray:
    """Points along polyline ``line`` ``(n, 2)`` at most ``step`` pixels apart, its corners included."""
    line = np.asarray(line, dtype=float).reshape(-1, 2)
    if len(line) < 2:
        return line
    d = np.diff(line, axis=0)
    counts = np.maximum(1, np.ceil(np.hypot(d[:, 0], d[:, 1]) / max(step, 1e-6)).astype(int))
    segment = np.repeat(np.arange(len(d)), counts)
    starts = np.cumsum(counts) - counts
    t = (np.arange(int(counts.sum())) - np.repeat(starts, counts) + 1) / np.repeat(counts, counts)
    return np.vstack([line[:1], line[segment] + d[segment] * t[:, None]])


def clip_to(a: np.ndarray, b: np.ndarray, rect: tuple[float, float, float, float]) -> tuple[np.ndarray, np.ndarray]:
    """Segment ``a``-``b`` clipped to ``rect`` (Liang–Barsky); unchanged when it lies outside."""
    t0, t1, d = 0.0, 1.0, b - a
    for axis, lo, hi in ((0, rect[0], rect[2]), (1, rect[1], rect[3])):
        if abs(d[axis]) < 1e-12:
            continue
        u0, u1 = sorted(((lo - a[axis]) / d[axis], (hi - a[axis]) / d[axis]))
        t0, t1 = max(t0, u0), min(t1, u1)
    return (a + t0 * d, a + t1 * d) if t0 < t1 else (a, b)


def wants(dl: DrawList, lay: Layout) -> list[Want]:
    """Every label of 2D ``dl`` on ``lay``, in the order they are placed: shapes, split lines, boxes and cells."""
    return shape_wants(dl, lay) + plane_wants(dl, lay) + volume_wants(dl, lay)
