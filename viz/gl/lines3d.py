"""The wide lines of a 3D frame: a small mesh's edges, the boxes, the ray; and the boxes' names.

Lines come in batches, each with its own depth bias (:func:`~viz.gl.instanced.row_bias`)
so that later batches win over coincident earlier ones: a small mesh's edges,
then the boxes one batch per state (their instance rows, drawn in one
instanced call), then the ray's pieces.  Each line row holds both ends of a
line: position, rgba, width in pixels, dash code, depth bias.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from raycaster.primitives.base import cross3
from viz.drawlist import style
from viz.drawlist.label_spots import relative_box
from viz.drawlist.items import DrawList, State
from viz.gl.camera import Projection
from viz.gl.instanced import box_instances, row_bias, shown_volumes
from viz.gl.tessellate import RGBA, rgba
from viz.gl.text import Text
from viz.drawlist.layout import Layout

MAX_EDGE_TRIANGLES = 200   # meshes up to this size get their edges drawn
MAX_BOX_NAMES = 32         # frames with at most this many boxes name them all; bigger ones name these:
NAMED_STATES = (State.CURRENT, State.PATH, State.TESTING)
NAME_GAP = 0.4             # font sizes kept between two boxes' names side by side
NAME_TRIES = 4             # lines a name may move down to find room


class _Rows:
    """Batches of wide lines, numbered in drawing order (each batch has its own :func:`row_bias`)."""

    def __init__(self, first: int = 0) -> None:
        self.next = first
        self.parts: list[np.ndarray] = []

    def add(self, a: np.ndarray, b: np.ndarray, color: RGBA, width: float, dash: float) -> None:
        a, b = np.asarray(a, float).reshape(-1, 3), np.asarray(b, float).reshape(-1, 3)
        attrs = np.broadcast_to(np.array([*color, width, dash, row_bias(self.next)]), (len(a), 7))
        self.parts.append(np.stack([np.hstack([a, attrs]), np.hstack([b, attrs])], axis=1).reshape(-1, 10))
        self.next += 1

    def data(self) -> np.ndarray:
        return np.concatenate(self.parts).astype(np.float32) if self.parts else np.zeros((0, 10), np.float32)


@dataclass
class FrameLines:
    """The lines of one 3D frame, in drawing order.

    Attributes
    ----------
    edges : (2k, 10) float32
        A small mesh's edges: both ends of each, position, rgba, width (pixels), dash code, depth bias.
    boxes : (n, 13) float32
        One instance row per box (:func:`viz.gl.instanced.box_instances`).
    ray : (2j, 10) float32
        The ray, its arrowhead and the part under test (drawn again where surfaces hide them).
    """

    edges: np.ndarray
    boxes: np.ndarray
    ray: np.ndarray


def edge_lines(dl: DrawList, unit: float) -> np.ndarray:
    """The edges of a mesh of at most ``MAX_EDGE_TRIANGLES`` triangles, as the first batch of lines."""
    rows = _Rows()
    if dl.triangles is not None and 0 < len(dl.triangles) <= MAX_EDGE_TRIANGLES:
        tri = np.asarray(dl.triangles, float)
        rows.add(tri.reshape(-1, 3), np.roll(tri, -1, axis=1).reshape(-1, 3), rgba(style.GREY), 1.5 * unit, 0.0)
    return rows.data()


def ray_lines(dl: DrawList, cam: Projection, unit: float, first_row: int) -> np.ndarray:
    """The ray (thin, around the thick part under test), its arrowhead facing the camera, and the part."""
    rows = _Rows(first_row)
    ray = dl.ray
    if ray is None or ray.point_query:
        return rows.data()
    origin, end = np.asarray(ray.origin, float), np.asarray(ray.end, float)
    d = end - origin
    length = float(np.linalg.norm(d))
    pieces = [(0.0, 1.0)]
    if ray.part is not None and length > 0:   # the thin ray around the thick part, never under it
        s0, s1 = sorted(float(np.dot(np.asarray(q, float) - origin, d)) / length ** 2 for q in ray.part)
        pieces = [(a, b) for a, b in ((0.0, s0), (s1, 1.0)) if b > a]
    for a, b in pieces:
        rows.add(origin + a * d, origin + b * d, rgba(style.RAY_COLOR), style.RAY_WIDTH * unit, 0.0)
    side = cross3(d, cam.eye - end)
    if length > 0 and np.linalg.norm(side) > 0:   # an arrowhead in the plane facing the camera
        d, side = d / length, side / np.linalg.norm(side)
        head = min(style.ARROW_HEAD * unit / cam.pixels_per_unit(end), 0.3 * length)
        rows.add(np.array([end, end]), np.array([end - head * (d - 0.55 * side), end - head * (d + 0.55 * side)]),
                 rgba(style.RAY_COLOR), style.ARROW_WIDTH * unit, 0.0)
    if ray.part is not None:
        rows.add(ray.part[0], ray.part[1], rgba(style.RAY_PART_COLOR), style.RAY_PART_WIDTH * unit, 0.0)
    return rows.data()


def lines(dl: DrawList, cam: Projection, lay: Layout) -> FrameLines:
    """The wide lines of a 3D frame: small meshes' edges, the boxes shown, the ray."""
    edges = edge_lines(dl, lay.unit)
    first = 1 if len(edges) else 0
    boxes, batches = box_instances(shown_volumes(dl), lay.unit, first)
    return FrameLines(edges, boxes, ray_lines(dl, cam, lay.unit, first + batches))


def box_names(dl: DrawList, cam: Projection, lay: Layout, texts: list[Text]) -> None:
    """The boxes' names at a top corner of each, into ``texts``, when there are at most ``MAX_BOX_NAMES`` boxes.

    Nested boxes often share that corner: a name that would touch one already placed (within
    :data:`NAME_GAP` font sizes sideways: "1" beside "3" reads "13") moves down a line, up to
    :data:`NAME_TRIES` times, and is left out if it still finds no room."""
    u = lay.unit
    size = style.LEGEND_SIZE * u
    many = len(dl.volumes) > MAX_BOX_NAMES   # then only the boxes on the ray's way so far are named
    placed: list[tuple[float, float, float, float]] = []
    for v in shown_volumes(dl) if many else dl.volumes:
        if not v.name or (many and v.state not in NAMED_STATES):
            continue
        lo, hi = np.asarray(v.lo, float), np.asarray(v.hi, float)
        at, front = cam.project(np.array([[lo[0], hi[1], hi[2]]]))
        if not front[0]:
            continue
        x0, y0, x1, y1 = relative_box(v.name, size, v.pending)
        x, y = float(at[0, 0]), float(at[0, 1]) - 0.6 * size
        for _ in range(NAME_TRIES):
            room = (x - NAME_GAP * size, y + y0, x + (x1 - x0) + NAME_GAP * size, y + y1)
            if not any(room[0] < b[2] and b[0] < room[2] and room[1] < b[3] and b[1] < room[3] for b in placed):
                placed.append(room)
                texts.append(Text(v.name, (x, y), size, style.TEXT, "lm", True, pending=v.pending))
                break
            y += y1 - y0
