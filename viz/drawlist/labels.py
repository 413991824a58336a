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
A 3D view's labels, already projected to pixel points, are placed the same
way by :func:`place_at_points`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from viz.drawlist import style
from viz.drawlist.items import DrawList
from viz.drawlist.label_spots import Box, Want, dense, element_id, marker_boxes, outline_boxes, \
    plane_label_at, relative_box, shape_label_at, wants

if TYPE_CHECKING:
    from viz.drawlist.layout import Layout

__all__ = ["PlacedLabel", "place_labels", "place_at_points", "shape_label_at", "plane_label_at", "element_id",
           "LEADER_COLOR", "LEADER_WIDTH"]

Point = tuple[float, float]

#: A label farther than this (in font sizes) from its element is tied to it by a leader line.
LEADER_AFTER = 0.7
LEADER_WIDTH = 1.5      # pixels at 1080p
LEADER_COLOR = style.GREY
#: The rings of candidate spots around a preferred one: radii in font sizes, spots per ring.
RINGS = (0.5, 0.9, 1.3, 1.8, 2.4, 3.0, 3.8, 4.8, 6.0, 7.5, 9.0)
SPOTS = 16
#: Spots on the first this many rings keep clear of the shapes' outlines too, where they can.
NEAR_RINGS = 4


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
    soft, owner = outline_boxes(drawlist, layout)
    return place(wants(drawlist, layout), layout.draw, marker_boxes(drawlist, layout), soft, owner)


def place_at_points(requests: list[tuple[str, str, float, Point]], area: Box,
                    avoid: list[Box] | None = None) -> list[PlacedLabel]:
    """Labels of things seen at pixel points (a 3D view's boxes and shapes), placed as :func:`place_labels` does.

    Parameters
    ----------
    requests : list of (id, text, size, (x, y))
        Each label's element id, text, height in pixels and the pixel point it names.
    area : (x0, y0, x1, y1)
        The drawing area the labels stay inside.
    avoid : list of boxes, optional
        What no label may cover (the markers of the closest hit or the ray's origin).

    Returns
    -------
    list of PlacedLabel
        Those of ``requests`` that found a free spot, in order.
    """
    wanted = [Want(gid, "volume", text, size, [np.array(at, dtype=float)], np.array([at], dtype=float), must=False)
              for gid, text, size, at in requests]
    return place(wanted, area, avoid or [], np.zeros((0, 4)), np.zeros(0, dtype=int))


def place(requests: list[Want], area: Box, avoid: list[Box], soft: np.ndarray, owner: np.ndarray) -> list[PlacedLabel]:
    """Place ``requests`` in order inside ``area``: none over another, over ``avoid``, and where it can be,
    none over ``soft`` (boxes along the shapes' outlines, ``(n, 4)``, of the shapes ``owner``)."""
    placed: list[PlacedLabel] = []
    taken = np.array(avoid, dtype=float).reshape(-1, 4)
    for want in requests:
        lines = soft[owner != want.avoid_shape] if want.avoid_shape is not None else soft
        k, box, centre = _choose(want, taken, lines, area)
        if box is None:
            continue
        element = dense(want.element, 0.25 * want.size)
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


def _choose(want: Want, taken: np.ndarray, lines: np.ndarray,
            area: Box) -> tuple[int, Box | None, Point]:
    """The candidate spot for ``want``: its index, its box (None: left out) and its centre.

    The first spot (best first) that is inside ``area``, overlaps no box of
    ``taken`` and, among the near ones, no box of ``lines`` (the shapes'
    outlines); failing that, the first spot free of ``taken``.
    """
    rel = np.asarray(relative_box(want.text, want.size, want.pending))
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


def _candidates(want: Want) -> np.ndarray:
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
