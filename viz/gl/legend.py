"""Around the drawing area: the legend with its counters, the title, the step counter,
the narration and the caption."""

from __future__ import annotations

import numpy as np

from viz.drawlist import style
from viz.drawlist.items import DrawList, State
from viz.gl.tessellate import Batch, arrow, fill_triangles, marker, rgba, stroke
from viz.gl.text import Text, text_width, wrap
from viz.drawlist.layout import Layout, legend_rows


def paint_legend(dl: DrawList, lay: Layout, batch: Batch, texts: list[Text]) -> None:
    """The legend column: a swatch and a label per row, shrunk to fit; then the counters.

    Parameters
    ----------
    dl : DrawList
        The frame's draw list (2D or 3D).
    lay : Layout
        The frame's layout; the legend goes in ``lay.legend``.
    batch : Batch
        Receives the swatches (not clipped to the drawing area).
    texts : list of Text
        Receives the row labels and the counters.
    """
    x0, y0, x1, _ = lay.legend
    u = lay.unit
    rows = legend_rows(dl)
    size = style.LEGEND_SIZE * u
    swatch = 2.0 * size
    widest = max([text_width(label, size) for label, _ in rows] + [1.0])
    size *= min(1.0, (x1 - x0 - swatch - 0.6 * size) / max(widest, 1.0))
    swatch, gap, row = 2.0 * size, 0.6 * size, 1.9 * size
    y = y0 + 0.3 * row
    for label, kind in rows:
        cy = y + row / 2
        sx0, sx1, sy0, sy1 = x0, x0 + swatch, cy - 0.45 * size, cy + 0.45 * size
        if isinstance(kind, State):
            lk = style.look(kind)
            rect = np.array([[sx0, sy0], [sx1, sy0], [sx1, sy1], [sx0, sy1]])
            if dl.dim == 3:   # the colour a triangle in this state is painted
                batch.add(fill_triangles(rect), rgba(style.mesh_color(kind)))
                batch.add(stroke(rect, 1.0 * u, closed=True), rgba(style.GREY))
            else:
                if lk.fill_alpha > 0:
                    batch.add(fill_triangles(rect), rgba(lk.color, lk.fill_alpha))
                batch.add(stroke(rect, lk.width * u, lk.dash, closed=True), rgba(lk.color))
        elif kind == "ray":
            batch.add(arrow(np.array([sx0, cy]), np.array([sx1, cy]), style.RAY_WIDTH * u, 0.6 * size),
                      rgba(style.RAY_COLOR))
        elif kind == "part":
            batch.add(stroke(np.array([[sx0, cy], [sx1, cy]]), style.RAY_PART_WIDTH * u), rgba(style.RAY_PART_COLOR))
        elif kind == "hit":
            hit = dl.ray is not None and (dl.ray.hit is not None or not dl.ray.point_query)
            marker(batch, np.array([(sx0 + sx1) / 2, cy]), 0.42 * size, style.HIT_COLOR if hit else style.RAY_COLOR,
                   min(u, size / style.LEGEND_SIZE))
        elif kind == "plane":
            batch.add(stroke(np.array([[sx0, cy + 0.35 * size], [sx1, cy + 0.35 * size]]), style.PLANE_WIDTH * u),
                      rgba(style.PLANE_COLOR))
            batch.add(arrow(np.array([(sx0 + sx1) / 2, cy + 0.35 * size]),
                            np.array([(sx0 + sx1) / 2, cy - 0.55 * size]), style.LEGEND_ARROW_WIDTH * u, 0.5 * size),
                      rgba(style.ARROW_COLOR))
        elif kind == "pending":
            texts.append(Text("n", ((sx0 + sx1) / 2, cy), 0.8 * size, style.TEXT, "mm", False, False, pending=True))
        texts.append(Text(label, (sx1 + gap, cy), size, style.TEXT, "lm", False, False))
        y += row
    counters = [(name, dl.counters.get(key, 0)) for key, name in style.COUNTER_NAMES.items()
                if dl.counters.get(key, 0) or key == "primitive_tests"]
    y += 0.6 * row
    for name, value in counters:
        texts.append(Text(name, (x0, y), size, style.GREY, "la", False, False))
        texts.append(Text(str(value), (x1, y), size, style.TEXT, "ra", True, False))
        y += 1.4 * size


def paint_captions(dl: DrawList, lay: Layout, texts: list[Text]) -> None:
    """The title and step counter on top; the narration (bold) and caption below the drawing.

    The title shrinks to leave room for the counter; narration and caption are
    wrapped and shrunk together (down to half size) until they fit above the
    bottom edge.
    """
    w, h, u = lay.width, lay.height, lay.unit
    margin = lay.title_at[0]
    counter = dl.counter
    counter_size = style.CAPTION_SIZE * u
    counter_w = text_width(counter, counter_size) if counter else 0.0
    title_size = style.TITLE_SIZE * u
    room = w - 2 * margin - counter_w - 2 * counter_size
    if dl.title:
        title_size *= min(1.0, room / max(text_width(dl.title, title_size, True), 1.0))
        texts.append(Text(dl.title, lay.title_at, title_size, style.TEXT, "la", True, False))
    if counter:
        cy = lay.title_at[1] + 0.55 * style.TITLE_SIZE * u
        texts.append(Text(counter, (w - margin, cy), counter_size, style.GREY, "rm", False, False))
    top, bottom, width = lay.narration_at[1], h - 0.01 * h, w - 2 * margin
    for shrink in (1.0, 0.9, 0.8, 0.7, 0.6, 0.5):
        n_size, c_size = style.NARRATION_SIZE * u * shrink, style.CAPTION_SIZE * u * shrink
        n_lines = wrap(dl.narration, n_size, width, True)
        c_lines = wrap(dl.caption, c_size, width)
        c_top = max(lay.caption_at[1], top + len(n_lines) * 1.25 * n_size + 0.3 * c_size) if n_lines else top
        if c_top + len(c_lines) * 1.25 * c_size <= bottom:
            break
    for k, line in enumerate(n_lines):
        texts.append(Text(line, (margin, top + k * 1.25 * n_size), n_size, style.TEXT, "la", True, False))
    for k, line in enumerate(c_lines):
        texts.append(Text(line, (margin, c_top + k * 1.25 * c_size), c_size, style.TEXT, "la", False, False))
