"""Where the picture's labels go, in pixels: placed once, drawn the same by every renderer.

:func:`place_labels` names every element of a 2D draw list that has a name —
shape letters, split-line numbers, box and cell names — and places each so
that no two labels overlap and none covers the closest-hit marker, the query
point or the ray's origin:

1. each label first tries its preferred spot: a shape's letter inside a big
   circle or polygon and beside a segment or a small shape
   (:func:`shape_label_at`); a split line's number near its second end, on
   the side away from its arrow (:func:`plane_label_at`); a box's name inside
   one of its corners;
2. where that spot is taken, it tries spots on rings around it, nearest
   first, keeping clear of the shapes' outlines where it can;
3. a label that had to move further than about its own height from its
   element gets a thin leader line to it.

Labels are placed in order of importance: shapes, split lines, then boxes and
cells from the root down (a compact picture names only the boxes and cells the
ray has reached).  A box or cell name that finds no free spot at all is
left out rather than drawn over another label.  :mod:`viz.gl.flat` (PNG, the
viewer) and :mod:`viz.vector.painter` (SVG, PDF) draw exactly these labels.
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
Point = tuple[float, float]

#: The room a label keeps around its letters (its halo, or a pending node's dashed box), in font sizes.
PAD = 0.12
PENDING_PAD = style.PENDING_PAD + 0.05
#: A label farther than this (in font sizes) from its element is tied to it by a leader line.
LEADER_AFTER = 0.7
LEADER_WIDTH = 1.5      # pixels at 1080p
LEADER_COLOR = style.GREY
#: The rings of candidate spots around a preferred one: radii in font sizes, spots per ring.
RINGS = (0.5, 0.9, 1.3, 1.8, 2.4, 3.0, 3.8, 4.8, 6.0, 7.5, 9.0)
SPOTS = 16
#: Spots on the first this many rings keep clear of the shapes' outlines too, where they can.
NEAR_RINGS = 4
#: At most this many boxes or cells are named: beyond it the names would be noise.
MAX_VOLUME_NAMES = 64


@dataclass(frozen=True)
class PlacedLabel:
    """One label of the picture, placed.

    ``(x, y)`` is the middle of the text (Pillow anchor ``"mm"``), ``size`` its
    height in pixels; ``box`` is the room it takes (its letters and their halo,
    or a pending node's dashed box); ``target`` the point of its element it
    names, where ``leader`` (when not None) ends.
    """

    id: str                 # the element's id: "shape-A", "plane-2", "volume-3", "cell-1-0"
    kind: str               # "shape", "plane" or "volume"
    text: str
    size: float
    x: float
    y: float
    box: Box
    target: Point
    leader: tuple[Point, Point] | None = None
    color: tuple[float, float, float] = style.TEXT
    pending: bool = False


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


def free_spot(placed: list[Box], x: float, y: float, w: float, h: float, left: float = 0.0,
              top: float = 0.0) -> float:
    """The old placement (kept for callers not yet on :func:`place_labels`): the ``y`` at which a
    ``w`` x ``h`` label anchored at ``(x, y)`` overlaps no label in ``placed``, moving down by its
    height at most eight times; remembers it."""
    def box(y: float) -> Box:
        return x - left * w, y - top * h, x - left * w + w, y - top * h + h

    for _ in range(8):
        b = box(y)
        if not any(b[0] < t[2] and t[0] < b[2] and b[1] < t[3] and t[1] < b[3] for t in placed):
            break
        y += h
    placed.append(box(y))
    return y


def element_id(kind: str, name: str) -> str:
    """The SVG id of an element: ``shape-A``, ``plane-2``, ``volume-3``; a grid cell ``(1, 0)`` is ``cell-1-0``."""
    if kind == "volume" and re.fullmatch(r"\(\s*\d+(\s*,\s*\d+)*\s*\)", name):
        kind = "cell"
    return f"{kind}-" + (re.sub(r"[^A-Za-z0-9_.]+", "-", name).strip("-") or "unnamed")


@dataclass
class _Want:
    """A label to place: its text, its preferred centres (best first), its element's point."""

    id: str
    kind: str
    text: str
    size: float
    spots: list[np.ndarray]
    element: np.ndarray                 # the element as a polyline, (k, 2): a leader ends on it
    color: tuple[float, float, float] = style.TEXT
    pending: bool = False
    avoid_shape: int | None = None      # its own shape's outline does not count as in the way
    must: bool = True                   # shape letters and line numbers are always drawn
    home: Box | None = None             # a label wholly inside this box needs no leader (its own box)


def place_labels(drawlist: DrawList, layout: Layout) -> list[PlacedLabel]:
    """Every label of the 2D ``drawlist``'s picture, placed on ``layout`` so that none overlaps another.

    Parameters
    ----------
    drawlist : DrawList
        A 2D draw list.
    layout : Layout
        The frame (or slide picture) it is drawn on: the world-to-pixel map,
        the drawing area and the unit of style sizes.

    Returns
    -------
    list of PlacedLabel
        Shapes first, then split lines, then boxes and cells; a box or cell
        name with no free spot is left out.
    """
    if drawlist.dim != 2:
        return []
    wants = _shape_wants(drawlist, layout) + _plane_wants(drawlist, layout) + _volume_wants(drawlist, layout)
    soft, owner = _outline_boxes(drawlist, layout)
    x0, y0, x1, y1 = layout.draw
    placed: list[PlacedLabel] = []
    taken = np.array(_marker_boxes(drawlist, layout), dtype=float).reshape(-1, 4)
    for want in wants:
        lines = soft[owner != want.avoid_shape] if want.avoid_shape is not None else soft
        k, box, centre = _choose(want, taken, lines, (x0, y0, x1, y1))
        if box is None:
            continue
        element = _dense(want.element, 0.25 * want.size)
        gaps = _distances(box, element)
        near = element[int(np.argmin(gaps))]
        target = (float(near[0]), float(near[1]))
        at_home = want.home is not None and want.home[0] <= box[0] and want.home[1] <= box[1] and \
            box[2] <= want.home[2] and box[3] <= want.home[3]
        far = float(gaps.min()) > LEADER_AFTER * want.size and not at_home
        leader = _leader(box, target) if far else None
        placed.append(PlacedLabel(want.id, want.kind, want.text, want.size, centre[0], centre[1], box, target,
                                  leader, want.color, want.pending))
        taken = np.vstack([taken, np.array(box)[None, :]])
    return placed


def _choose(want: _Want, taken: np.ndarray, lines: np.ndarray,
            area: Box) -> tuple[int, Box | None, Point]:
    """The candidate spot for ``want``: its index, its box (None: left out) and its centre.

    The first spot (best first) that is inside ``area``, overlaps no box of
    ``taken`` and, among the near ones, no box of ``lines`` (the shapes'
    outlines); failing that, the first spot free of ``taken``.
    """
    rel = np.asarray(_relative_box(want.text, want.size, want.pending))
    near = len(want.spots) + NEAR_RINGS * SPOTS
    for centres in (np.array(want.spots, dtype=float).reshape(-1, 2), _candidates(want)):
        boxes = centres[:, [0, 1, 0, 1]] + rel
        free = (boxes[:, 0] >= area[0]) & (boxes[:, 1] >= area[1]) & (boxes[:, 2] <= area[2]) & \
            (boxes[:, 3] <= area[3]) & ~_hits(boxes, taken)
        clear = free[:near] & ~_hits(boxes[:near], lines)
        choice = np.flatnonzero(clear) if clear.any() else np.flatnonzero(free)
        if len(centres) == len(want.spots) and not clear.any():
            continue    # the preferred spots are taken or on a line: look around
        if len(choice):
            k = int(choice[0])
            return k, tuple(float(v) for v in boxes[k]), (float(centres[k, 0]), float(centres[k, 1]))
    if want.must:   # no free spot at all: its preferred spot, over what is there
        box = tuple(float(v) for v in np.asarray(want.spots[0])[[0, 1, 0, 1]] + rel)
        return 0, box, (float(want.spots[0][0]), float(want.spots[0][1]))
    return -1, None, (0.0, 0.0)


@lru_cache(maxsize=4096)
def _relative_box(text: str, size: float, pending: bool) -> Box:
    """The room a label takes (bold, ``size`` pixels high), relative to its centre."""
    x0, y0, x1, y1 = label_box(Label(text, 0.0, 0.0, size, anchor="mm", bold=True))
    pad = (PENDING_PAD if pending else PAD) * size
    return x0 - pad, y0 - pad, x1 + pad, y1 + pad


def _candidates(want: _Want) -> np.ndarray:
    """Candidate centres, best first: the preferred spots, then rings around the first one, ``(n, 2)``."""
    angles = np.linspace(0.0, 2 * np.pi, SPOTS, endpoint=False)
    ring = np.column_stack([np.cos(angles), np.sin(angles)])
    rings = [want.spots[0] + r * want.size * ring for r in RINGS]
    return np.vstack([np.array(want.spots, dtype=float).reshape(-1, 2), *rings])


def _hits(boxes: np.ndarray, others: np.ndarray) -> np.ndarray:
    """For each of ``boxes`` ``(n, 4)``: does it overlap any of ``others`` ``(m, 4)``?"""
    if not len(others) or not len(boxes):
        return np.zeros(len(boxes), dtype=bool)
    o = others
    b = boxes[:, None, :]
    return ((b[..., 0] < o[:, 2]) & (o[:, 0] < b[..., 2]) & (b[..., 1] < o[:, 3]) & (o[:, 1] < b[..., 3])).any(axis=1)


def _distances(box: Box, points: np.ndarray) -> np.ndarray:
    """How far each of ``points`` ``(k, 2)`` is from ``box`` (0 inside it)."""
    dx = np.maximum.reduce([box[0] - points[:, 0], np.zeros(len(points)), points[:, 0] - box[2]])
    dy = np.maximum.reduce([box[1] - points[:, 1], np.zeros(len(points)), points[:, 1] - box[3]])
    return np.hypot(dx, dy)


def _leader(box: Box, p: Point) -> tuple[Point, Point]:
    """A line from the edge of ``box`` nearest the element's point ``p`` to ``p``."""
    start = (float(np.clip(p[0], box[0], box[2])), float(np.clip(p[1], box[1], box[3])))
    return start, p


def _shape_wants(dl: DrawList, lay: Layout) -> list[_Want]:
    size = style.LABEL_SIZE * lay.unit
    wants = []
    for s in dl.shapes:
        if not s.label:
            continue
        points = _outline(s, lay)
        if s.geometry["kind"] != "segment":
            points = np.vstack([points, _px(lay, s.label_at or s.geometry.get("center") or points[0])])
        wants.append(_Want(element_id("shape", s.label), "shape", s.label, size,
                           [np.array(shape_label_at(s, lay, size))], points, avoid_shape=s.index))
    return wants


def _plane_wants(dl: DrawList, lay: Layout) -> list[_Want]:
    size = style.LABEL_SIZE * lay.unit
    pending = {v.node for v in dl.volumes if v.pending}
    wants = []
    for p in dl.planes:
        if not p.name:
            continue
        a, b, f, t = lay.to_pixels(np.array([p.a[:2], p.b[:2], p.arrow_from[:2], p.arrow_to[:2]]))
        a, b = _clip_to(a, b, lay.draw)
        at = plane_label_at(a, b, f, t, size)
        other_side = at + 1.5 * size * _unit(t - f)
        wants.append(_Want(element_id("plane", p.name), "plane", p.name, size, [at, other_side],
                           np.array([a, b]),
                           style.PLANE_COLOR, p.node in pending))
    return wants


def _volume_wants(dl: DrawList, lay: Layout) -> list[_Want]:
    """Box and cell names inside a corner of their box, or else along an edge or in the middle of it
    (partitions name their leaves only)."""
    tiles = bool(dl.volumes) and dl.tiles_space
    outlines = [v for v in dl.volumes if not v.polygon]
    if len(outlines) > MAX_VOLUME_NAMES:
        return []
    size = style.NODE_LABEL_SIZE * lay.unit
    max_depth = max((v.depth for v in dl.volumes), default=0)
    wants = []
    for v in sorted(outlines, key=lambda v: v.depth):
        if not v.name or not (v.leaf or not tiles):
            continue
        if dl.compact and v.state in (State.UNTESTED, State.SKIPPED) and not v.pending:
            continue    # a small picture (a compare pane) names only the boxes and cells the ray reached
        (ax, ay), (bx, by) = lay.to_pixels(np.array([v.lo[:2], v.hi[:2]]))
        grow = 0.0 if tiles else (max_depth - v.depth) * style.NEST_GAP * lay.unit
        x0, y0, x1, y1 = min(ax, bx) - grow, min(ay, by) - grow, max(ax, bx) + grow, max(ay, by) + grow
        rel = _relative_box(v.name, size, v.pending)
        hw, hh = (rel[2] - rel[0]) / 2 + 0.2 * size, (rel[3] - rel[1]) / 2 + 0.2 * size
        left, right, top, bottom = x0 + hw, max(x1 - hw, x0 + hw), y0 + hh, max(y1 - hh, y0 + hh)
        middle, centre = (left + right) / 2, (top + bottom) / 2   # corners first, then edges, then the middle
        spots = [np.array(p) for p in ((left, top), (right, top), (left, bottom), (right, bottom), (middle, top),
                                       (left, centre), (middle, bottom), (right, centre), (middle, centre))]
        corners = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]])
        wants.append(_Want(element_id("volume", v.name), "volume", v.name, size, spots, corners,
                           pending=v.pending, must=False, home=(x0, y0, x1, y1)))
    return wants


def _marker_boxes(dl: DrawList, lay: Layout) -> list[Box]:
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


def _outline_boxes(dl: DrawList, lay: Layout) -> tuple[np.ndarray, np.ndarray]:
    """Small boxes along every shape's outline (a label over a line is hard to read) and over the
    inside of circles and polygons, ``(n, 4)``, and their shape's index, ``(n,)``."""
    half = 2.0 * lay.unit
    step = 0.4 * style.LABEL_SIZE * lay.unit
    points = [_dense(_outline(s, lay), step) for s in dl.shapes]
    if not points:
        return np.zeros((0, 4)), np.zeros(0, dtype=int)
    p = np.vstack(points)
    owner = np.repeat([s.index for s in dl.shapes], [len(q) for q in points])
    boxes = np.column_stack([p - half, p + half])
    solid = [(s.index, q) for s, q in zip(dl.shapes, points) if s.geometry["kind"] != "segment"]
    if solid:   # and the inside of circles and polygons (their bounding box)
        inner = np.array([[*q.min(axis=0), *q.max(axis=0)] for _, q in solid])
        boxes, owner = np.vstack([boxes, inner]), np.concatenate([owner, [k for k, _ in solid]])
    return boxes, owner


def _outline(s: ShapeItem, lay: Layout) -> np.ndarray:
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


def _dense(line: np.ndarray, step: float) -> np.ndarray:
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


def _clip_to(a: np.ndarray, b: np.ndarray, rect: tuple[float, float, float, float]) -> tuple[np.ndarray, np.ndarray]:
    """Segment ``a``-``b`` clipped to ``rect`` (Liang–Barsky); unchanged when it lies outside."""
    t0, t1, d = 0.0, 1.0, b - a
    for axis, lo, hi in ((0, rect[0], rect[2]), (1, rect[1], rect[3])):
        if abs(d[axis]) < 1e-12:
            continue
        u0, u1 = sorted(((lo - a[axis]) / d[axis], (hi - a[axis]) / d[axis]))
        t0, t1 = max(t0, u0), min(t1, u1)
    return (a + t0 * d, a + t1 * d) if t0 < t1 else (a, b)
