"""Glyphs (:mod:`viz.drawlist.glyphs`) as flat triangles and Pillow text, for PNG frames and the viewer."""

from __future__ import annotations

import numpy as np

from viz.drawlist.glyphs import Disc, Glyphs, Label, Polyline, Rect
from viz.gl.tessellate import Batch, arrow, circle_points, fill_triangles, rgba, rounded_rect, stroke
from viz.gl.text import Text


def paint_glyphs(glyphs: Glyphs, batch: Batch, texts: list[Text]) -> None:
    """Add ``glyphs`` to ``batch`` (shapes, in order) and to ``texts`` (labels, drawn after every shape)."""
    for g in glyphs.items:
        if isinstance(g, Rect):
            outline = rounded_rect(g.x0, g.y0, g.x1, g.y1, g.radius) if g.radius > 0 else \
                np.array([[g.x0, g.y0], [g.x1, g.y0], [g.x1, g.y1], [g.x0, g.y1]], dtype=float)
            _fill_and_stroke(batch, outline, g.fill, g.fill_alpha, g.stroke, g.width, g.dash, True)
        elif isinstance(g, Disc):
            _fill_and_stroke(batch, circle_points(np.array([g.x, g.y]), g.r), g.fill, g.fill_alpha, g.stroke,
                             g.width, g.dash, True)
        elif isinstance(g, Polyline):
            points = np.asarray(g.points, dtype=float).reshape(-1, 2)
            if g.arrow and len(points) >= 2 and g.color is not None:
                if len(points) > 2:
                    batch.add(stroke(points[:-1], g.width, g.dash), rgba(g.color))
                head = max(3.0 * g.width, 10.0)   # as viz.vector.glyphs.arrow_head
                batch.add(arrow(points[-2], points[-1], g.width, head), rgba(g.color))
                continue
            _fill_and_stroke(batch, points, g.fill, g.fill_alpha, g.color, g.width, g.dash, g.closed)
        elif isinstance(g, Label):
            texts.append(Text(g.text, (g.x, g.y), g.size, g.color, g.anchor, g.bold, halo=g.halo, mono=g.mono))


def _fill_and_stroke(batch: Batch, points: np.ndarray, fill: tuple | None, alpha: float, color: tuple | None,
                     width: float, dash: str, closed: bool) -> None:
    if fill is not None and alpha > 0 and len(points) >= 3:
        batch.add(fill_triangles(points), rgba(fill, alpha))
    if color is not None and width > 0 and len(points) >= 2:
        batch.add(stroke(points, width, dash, closed=closed), rgba(color))
