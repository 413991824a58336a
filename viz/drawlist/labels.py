"""Where a label goes, in pixels: the same for every renderer (:mod:`viz.gl.flat`, :mod:`viz.vector.painter`).

A shape's letter sits inside a big circle or polygon and beside a segment (above
it, or right of a vertical one) or a small shape; a split line's number near its
second end, on the side away from its arrow; a label that would overlap one
placed before moves down by its height, at most eight times.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from viz.drawlist.items import ShapeItem
from viz.drawlist.layout import Layout

Box = tuple[float, float, float, float]


def _px(frame: Layout, point: Sequence[float]) -> np.ndarray:
    """A world point (its first two coordinates) in pixels."""
    return frame.to_pixels(np.asarray(point[:2], dtype=float))[0]


def _unit(v: np.ndarray) -> np.ndarray:
    return v / max(float(np.hypot(*v)), 1e-9)


def shape_label_at(s: ShapeItem, frame: Layout, size: float) -> tuple[float, float]:
    """The pixel centre of shape ``s``'s letter, ``size`` pixels high, on ``frame``."""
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
    """The ``y`` at which a ``w`` x ``h`` label anchored at ``(x, y)`` overlaps no label placed before; remembers it.

    ``left`` and ``top`` say where the anchor is in the label's box (0: its left or
    top edge, 0.5: its middle, 1: its right or bottom edge).  The label moves down
    by its height, at most eight times.
    """
    def box(y: float) -> Box:
        return x - left * w, y - top * h, x - left * w + w, y - top * h + h

    for _ in range(8):
        b = box(y)
        if not any(b[0] < t[2] and t[0] < b[2] and b[1] < t[3] and t[1] < b[3] for t in placed):
            break
        y += h
    placed.append(box(y))
    return y
