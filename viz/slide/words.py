"""The words and keys round the picture, as glyphs: title, step counter, counters, legend,
narration and caption.

Sizes are :mod:`viz.drawlist.style`'s, in pixels at 1080p: the narration is
the largest text on the slide (``NARRATION_SIZE``), nothing is smaller than
``MIN_TEXT``.
"""

from __future__ import annotations

from typing import Sequence

from viz.drawlist import style
from viz.drawlist.glyphs import Disc, Glyphs, Label, Polyline, Rect
from viz.drawlist.items import DrawList, State
from viz.drawlist.layout import LINE, BoxPx, counter_texts, header_lines, narration_lines
from viz.drawlist.legend_rows import legend_flow, legend_item_width


def header_glyphs(dl: DrawList, title_box: BoxPx, counters_box: BoxPx, width: float, u: float) -> Glyphs:
    """The title (bold, top left) and, on the right, the step counter over the counters
    (``width``: the frame's width less its margins, as the layout measured the header)."""
    out = Glyphs()
    lines, size, *_ = header_lines(dl, width, u)
    for k, line in enumerate(lines):
        out.add(Label(line, title_box[0], title_box[1] + k * LINE * size, size, style.TEXT, "la", bold=True,
                      group="title"))
    texts = counter_texts(dl)
    y = counters_box[1]
    for k, text in enumerate(texts):
        size = (style.CAPTION_SIZE if k == 0 else style.SMALL_SIZE) * u
        out.add(Label(text, counters_box[2], y, size, style.TEXT if k == 0 else style.GREY, "ra", bold=k == 0,
                      group="step-counter" if k == 0 else "counters"))
        y += LINE * size
    return out


def words_glyphs(dl: DrawList, box: BoxPx, u: float) -> Glyphs:
    """The narration (bold, large) and the caption under it, wrapped to ``box``'s width."""
    out = Glyphs()
    x0, y0, x1, _ = box
    n_size, n_lines, c_size, c_lines = narration_lines(dl, x1 - x0, u)
    y = y0
    for line in n_lines:
        out.add(Label(line, x0, y, n_size, style.TEXT, "la", bold=True, group="narration"))
        y += LINE * n_size
    y += 0.3 * c_size if c_lines else 0.0
    for line in c_lines:
        out.add(Label(line, x0, y, c_size, style.TEXT, "la", group="caption"))
        y += LINE * c_size
    return out


def legend_glyphs(dl: DrawList, rows: Sequence[tuple[str, object]], box: BoxPx, u: float) -> Glyphs:
    """The legend flowed left to right in ``box``: a swatch and a label per row.

    A state's row is group ``legend-<state>`` with ``data-state``; the others
    ``legend-ray``, ``legend-part``, ``legend-hit``, ``legend-plane``, ``legend-pending``.
    """
    out = Glyphs()
    x0, y0, x1, _ = box
    size = style.SMALL_SIZE * u
    for k, line in enumerate(legend_flow(rows, x1 - x0, u)):
        x, cy = x0, y0 + (k + 0.5) * 1.6 * size
        for index in line:
            label, kind = rows[index]
            if isinstance(kind, State):
                gid = out.group(f"legend-{kind.value}", data_state=kind.value)
            else:
                gid = out.group(f"legend-{kind}")
            _swatch(out, dl, kind, (x, cy - 0.45 * size, x + 2.0 * size, cy + 0.45 * size), size, u, gid)
            out.add(Label(label, x + 2.5 * size, cy, size, style.TEXT, "lm", group=gid))
            x += legend_item_width(label, size)
    return out


def _swatch(out: Glyphs, dl: DrawList, kind: object, box: BoxPx, size: float, u: float, gid: str) -> None:
    """The legend's swatch of ``kind`` (a State, or "ray", "part", "hit", "plane", "pending") in ``box``."""
    sx0, sy0, sx1, sy1 = box
    cx, cy = (sx0 + sx1) / 2, (sy0 + sy1) / 2
    if isinstance(kind, State):
        lk = style.look(kind)
        if dl.dim == 3:   # the colour a triangle in this state is painted
            out.add(Rect(sx0, sy0, sx1, sy1, fill=style.mesh_color(kind), stroke=style.GREY, width=u, group=gid))
        else:
            out.add(Rect(sx0, sy0, sx1, sy1, fill=lk.color if lk.fill_alpha > 0 else None, fill_alpha=lk.fill_alpha,
                         stroke=lk.color, width=max(lk.width * u, 1.5), dash=lk.dash, group=gid))
    elif kind == "ray":
        out.add(Polyline(((sx0, cy), (sx1, cy)), style.RAY_COLOR, style.RAY_WIDTH * u, arrow=True, group=gid))
    elif kind == "part":
        out.add(Polyline(((sx0, cy), (sx1, cy)), style.RAY_PART_COLOR, style.RAY_PART_WIDTH * u, group=gid))
    elif kind == "hit":
        hit = dl.ray is not None and (dl.ray.hit is not None or not dl.ray.point_query)
        r = 0.42 * size
        out.add(Disc(cx, cy, r + style.MARKER_EDGE * u, fill=style.TEXT, group=gid))
        out.add(Disc(cx, cy, r + style.MARKER_RING * u, fill=style.BACKGROUND, group=gid))
        out.add(Disc(cx, cy, r, fill=style.HIT_COLOR if hit else style.RAY_COLOR, group=gid))
    elif kind == "plane":
        out.add(Polyline(((sx0, sy1), (sx1, sy1)), style.PLANE_COLOR, style.PLANE_WIDTH * u, group=gid))
        out.add(Polyline(((cx, sy1), (cx, sy0 - 0.2 * size)), style.ARROW_COLOR, style.LEGEND_ARROW_WIDTH * u,
                         arrow=True, group=gid))
    elif kind == "pending":   # a name in the dashed box pending names get
        pad = style.PENDING_PAD * size
        out.add(Rect(cx - 0.45 * size, cy - 0.5 * size, cx + 0.45 * size, cy + 0.5 * size, stroke=style.PENDING_COLOR,
                     width=style.PENDING_WIDTH * u, dash=style.PENDING_DASH, radius=pad, group=gid))
        out.add(Label("n", cx, cy, size, style.TEXT, "mm", group=gid))
