"""Glyphs (:mod:`viz.drawlist.glyphs`) as flat triangles and Pillow text, for PNG frames and the viewer."""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from PIL import Image, ImageDraw

from viz.drawlist.glyphs import Disc, Glyphs, Label, Polyline, Rect, font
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


@lru_cache(maxsize=4096)
def _ink(text: str, size: int, bold: bool, mono: bool, anchor: str) -> tuple[Image.Image, tuple[int, int]] | None:
    """The coverage mask of one label and the offset of its top-left from the anchor point (None if blank).

    Remembered: a slide draws the same code lines, legend and title on every frame.
    """
    face = font(size, bold, mono)
    x0, y0, x1, y1 = (int(math.floor(v)) for v in face.getbbox(text, anchor=anchor))
    if x1 <= x0 or y1 <= y0:
        return None
    mask = Image.new("L", (x1 - x0 + 1, y1 - y0 + 1), 0)
    ImageDraw.Draw(mask).text((-x0, -y0), text, font=face, fill=255, anchor=anchor)
    return mask, (x0, y0)


def draw_labels(image: Image.Image, texts: list[Text]) -> Image.Image:
    """``texts`` (labels without a halo) painted onto the opaque ``image`` from remembered masks:
    the same letters :func:`viz.gl.text.draw_texts` draws, at whole-pixel positions."""
    for t in texts:
        if not t.text.strip():
            continue
        ink = _ink(t.text, round(t.size), t.bold, t.mono, t.anchor)
        if ink is None:
            continue
        mask, (dx, dy) = ink
        x, y = round(t.xy[0]) + dx, round(t.xy[1]) + dy
        image.paste(tuple(round(255 * c) for c in t.color) + (255,), (x, y, x + mask.width, y + mask.height), mask)
    return image
