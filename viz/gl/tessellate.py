"""Flat shapes as triangles on the CPU, in pixel space (y down).

Nothing here relies on ``glLineWidth``: a stroke is two triangles per
segment (round joints and caps as small discs), dashes and dots are cut on
the CPU, so widths are exact at any frame size.  Every function returns the
corners of its triangles as an ``(3k, 2)`` float array, ready for a
:class:`Batch`.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from viz.drawlist import style

RGBA = tuple[float, float, float, float]


def rgba(color: tuple[float, ...], alpha: float = 1.0) -> RGBA:
    """``color`` (RGB, or more) with ``alpha``, as four floats."""
    return (float(color[0]), float(color[1]), float(color[2]), float(alpha))


def segment_quads(p0: np.ndarray, p1: np.ndarray, width: float) -> np.ndarray:
    """Two triangles per segment ``p0[i] -> p1[i]``.

    Parameters
    ----------
    p0, p1 : (k, 2) float
        The segments' ends; segments shorter than 1e-9 are dropped.
    width : float
        The stroke width in pixels.

    Returns
    -------
    (6k, 2) float
        Triangle corners.
    """
    d = p1 - p0
    length = np.hypot(d[:, 0], d[:, 1])
    keep = length > 1e-9
    p0, p1, d, length = p0[keep], p1[keep], d[keep], length[keep]
    n = np.column_stack([-d[:, 1], d[:, 0]]) * (0.5 * width / length)[:, None]
    a, b, c, e = p0 + n, p0 - n, p1 + n, p1 - n
    return np.stack([a, b, c, c, b, e], axis=1).reshape(-1, 2)


def discs(centers: np.ndarray, radius: float, segments: int | None = None) -> np.ndarray:
    """Filled discs as triangle fans: ``(3 * segments * k, 2)`` corners.

    Parameters
    ----------
    centers : (k, 2) float, or (2,) float
        The discs' centres.
    radius : float
        Their radius in pixels.
    segments : int, optional
        Triangles per disc; by default more for bigger discs (8 to 96).
    """
    centers = np.asarray(centers, dtype=float).reshape(-1, 2)
    n = segments or int(min(max(radius * 2.0, 8), 96))
    ring = radius * _unit_ring(n)
    c = np.broadcast_to(centers[:, None, :], (len(centers), n, 2))
    tris = np.stack([c, centers[:, None, :] + ring[None, :-1], centers[:, None, :] + ring[None, 1:]], axis=2)
    return tris.reshape(-1, 2)


@lru_cache(maxsize=128)
def _unit_ring(n: int) -> np.ndarray:
    """``n + 1`` points round the unit circle, the first repeated last (read-only: shared)."""
    angles = np.linspace(0.0, 2 * np.pi, n + 1)
    ring = np.column_stack([np.cos(angles), np.sin(angles)])
    ring.flags.writeable = False
    return ring


def circle_points(center: np.ndarray, radius: float) -> np.ndarray:
    """A circle of ``radius`` pixels as a polygon, closed by implication: ``(n, 2)``, 64 <= n <= 720."""
    n = int(np.clip(2 * np.pi * radius / 3.0, 64, 720))
    angles = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    return np.asarray(center, float) + radius * np.column_stack([np.cos(angles), np.sin(angles)])


def rounded_rect(x0: float, y0: float, x1: float, y1: float, radius: float) -> np.ndarray:
    """The outline of a rectangle with round corners of ``radius`` pixels: ``(n, 2)``, closed by implication."""
    radius = max(0.0, min(radius, (x1 - x0) / 2, (y1 - y0) / 2))
    centers = np.array([[x1 - radius, y1 - radius], [x0 + radius, y1 - radius],
                        [x0 + radius, y0 + radius], [x1 - radius, y0 + radius]])
    quarter = np.linspace(0.0, 0.5 * np.pi, 7)
    angles = quarter[None, :] + 0.5 * np.pi * np.arange(4)[:, None]   # one quarter turn per corner
    arcs = centers[:, None, :] + radius * np.stack([np.cos(angles), np.sin(angles)], axis=-1)
    return arcs.reshape(-1, 2)


def _is_convex(points: np.ndarray) -> bool:
    d = np.roll(points, -1, axis=0) - points
    cross = d[:, 0] * np.roll(d[:, 1], -1) - d[:, 1] * np.roll(d[:, 0], -1)
    return bool(np.all(cross >= -1e-9) or np.all(cross <= 1e-9))


def fill_triangles(points: np.ndarray) -> np.ndarray:
    """A simple polygon's interior, ``points`` ``(n, 2)``: a fan when convex, ear clipping otherwise."""
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(points) < 3:
        return np.zeros((0, 2))
    if _is_convex(points):
        first = np.broadcast_to(points[0], (len(points) - 2, 2))
        return np.stack([first, points[1:-1], points[2:]], axis=1).reshape(-1, 2)
    return _ear_clip(points)


def _ear_clip(points: np.ndarray) -> np.ndarray:
    """Ear clipping of a simple polygon (small polygons only: O(n^2) Python)."""
    area = 0.5 * float(np.sum(points[:, 0] * np.roll(points[:, 1], -1) - np.roll(points[:, 0], -1) * points[:, 1]))
    order = list(range(len(points))) if area > 0 else list(range(len(points)))[::-1]
    tris = []

    def cross(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
        return float((a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]))

    guard = 0
    while len(order) > 3 and guard < 10 * len(points):
        guard += 1
        for k in range(len(order)):
            i, j, m = order[k - 1], order[k], order[(k + 1) % len(order)]
            a, b, c = points[i], points[j], points[m]
            if cross(a, b, c) <= 0:
                continue
            inside = any(cross(a, b, points[q]) > 0 and cross(b, c, points[q]) > 0 and cross(c, a, points[q]) > 0
                         for q in order if q not in (i, j, m))
            if not inside:
                tris.append((a, b, c))
                del order[k]
                break
        else:
            break
    if len(order) >= 3:
        tris += [(points[order[0]], points[order[k]], points[order[k + 1]]) for k in range(1, len(order) - 1)]
    return np.asarray(tris, dtype=float).reshape(-1, 2)


def stroke(points: np.ndarray, width: float, dash: str = "solid", closed: bool = False,
           joints: bool = True) -> np.ndarray:
    """A polyline of ``width`` pixels as triangles; dashes by splitting segments.

    Parameters
    ----------
    points : (n, 2) float
        The polyline's corners.
    width : float
        Stroke width in pixels.
    dash : {"solid", "dashed", "dotted"}
        Dashes scale with the width; dots are small discs.
    closed : bool
        Join the last corner to the first.
    joints : bool
        Round joints and caps (solid strokes of 1.5 pixels or more).
    """
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    if closed:
        points = np.vstack([points, points[:1]])
    step = np.hypot(*np.diff(points, axis=0).T)
    points = np.vstack([points[:1], points[1:][step > 1e-9]])
    if len(points) < 2:
        return np.zeros((0, 2))
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(points, axis=0).T))])
    total = s[-1]
    if dash == "dotted":
        dot = max(1.6 * width, 3.0)
        period = 2.4 * dot
        count = max(int(total // period), 1)
        at = (np.arange(count) + 0.5) * (total / count)
        centers = np.column_stack([np.interp(at, s, points[:, 0]), np.interp(at, s, points[:, 1])])
        return discs(centers, dot / 2, 12)
    if dash == "dashed":
        on, off = max(4.0 * width, 6.0), max(2.5 * width, 4.0)
        period = on + off
        k = np.arange(int(total // period) + 2) * period
        marks = np.concatenate([k, k + on])
        s_all = np.union1d(s, marks[(marks > 0) & (marks < total)])
        p = np.column_stack([np.interp(s_all, s, points[:, 0]), np.interp(s_all, s, points[:, 1])])
        keep = ((s_all[:-1] + s_all[1:]) / 2) % period < on
        return segment_quads(p[:-1][keep], p[1:][keep], width)
    quads = segment_quads(points[:-1], points[1:], width)
    if not joints or width < 1.5:
        return quads
    corners = points[:-1] if closed else points   # joints, and round caps at open ends
    return np.vstack([quads, discs(corners, width / 2, 10)])


def arrow(a: np.ndarray, b: np.ndarray, width: float, head: float) -> np.ndarray:
    """A shaft of ``width`` pixels from ``a`` to ``b`` with a filled head, ``head`` pixels long, at ``b``."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    d = b - a
    length = float(np.hypot(*d))
    if length < 1e-9:
        return np.zeros((0, 2))
    u = d / length
    n = np.array([-u[1], u[0]])
    head = min(head, 0.6 * length)
    base = b - u * head
    tip = np.array([base + n * head * 0.55, b, base - n * head * 0.55])
    return np.vstack([segment_quads(a[None], (base + u * 0.5)[None], width), tip])


class Batch:
    """Triangles in pixel space with a colour each, drawn in insertion order."""

    def __init__(self) -> None:
        self.parts: list[tuple[np.ndarray, RGBA]] = []

    def add(self, corners: np.ndarray, color: RGBA) -> None:
        """Add triangles, ``corners`` ``(3k, 2)``, all of ``color``."""
        if len(corners):
            self.parts.append((np.asarray(corners, dtype=np.float32).reshape(-1, 2), color))

    def data(self) -> np.ndarray:
        """Every corner as a row of position and colour: ``(n, 6)`` float32."""
        if not self.parts:
            return np.zeros((0, 6), dtype=np.float32)
        xy = np.concatenate([p for p, _ in self.parts])
        colors = np.repeat(np.asarray([c for _, c in self.parts], dtype=np.float32),
                           [len(p) for p, _ in self.parts], axis=0)
        return np.hstack([xy, colors]).astype(np.float32)


def marker(batch: Batch, p: np.ndarray, radius: float, color: tuple, u: float) -> None:
    """A filled dot of ``radius`` pixels with a white ring and a thin dark edge: visible on any line.

    ``u`` scales the ring and the edge (pixels per style pixel).
    """
    batch.add(discs(p, radius + style.MARKER_EDGE * u), rgba(style.TEXT))
    batch.add(discs(p, radius + style.MARKER_RING * u), rgba(style.BACKGROUND))
    batch.add(discs(p, radius), rgba(color))
