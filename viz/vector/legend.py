"""Around the drawing area of an SVG/PDF frame: the legend with its counters, the title,
the step counter, the narration and the caption (as :mod:`viz.gl.legend` draws them)."""

from __future__ import annotations

from matplotlib.patches import Rectangle

from viz.drawlist import style
from viz.drawlist.items import State
from viz.drawlist.layout import legend_rows
from viz.vector.canvas import DASHES, Canvas, gid
from viz.vector.text import cut, text_width, wrap


def paint_legend(c: Canvas) -> None:
    """The legend column: a swatch and a label per row, shrunk to fit; then the counters."""
    x0, y0, x1, _ = c.frame.legend
    u, d = c.u, c.d
    rows = legend_rows(d)
    size = style.LEGEND_SIZE * u
    widest = max([text_width(label, size) for label, _ in rows] + [1.0])
    size *= min(1.0, (x1 - x0 - 2.6 * size) / widest)      # shrink to fit a narrow legend column
    swatch, gap, row = 2.0 * size, 0.6 * size, 1.9 * size
    y = y0 + 0.3 * row
    for label, kind in rows:
        name, cy = gid("legend", label), y + row / 2
        sx0, sx1, sy0 = x0, x0 + swatch, cy - 0.45 * size
        if isinstance(kind, State):
            lk = style.look(kind)
            c.add(Rectangle((sx0, sy0), swatch, 0.9 * size, facecolor=(*lk.color, lk.fill_alpha),
                            edgecolor=lk.color, lw=c.pt(lk.width), linestyle=DASHES[lk.dash]), name, clip=False)
        elif kind == "ray":
            c.arrow((sx0, cy), (sx1, cy), style.RAY_COLOR, style.RAY_WIDTH, 0.6 * size / u, name, clip=False)
        elif kind == "part":
            c.line((sx0, cy), (sx1, cy), style.RAY_PART_COLOR, style.RAY_PART_WIDTH, gid=name, clip=False,
                   solid_capstyle="butt")
        elif kind == "hit":
            hit = d.ray is not None and (d.ray.hit is not None or not d.ray.point_query)
            c.marker(((sx0 + sx1) / 2, cy), 0.42 * size / u, style.HIT_COLOR if hit else style.RAY_COLOR,
                     name, clip=False)
        elif kind == "plane":
            c.line((sx0, cy + 0.35 * size), (sx1, cy + 0.35 * size), style.PLANE_COLOR, style.PLANE_WIDTH, gid=name,
                   clip=False)
            c.arrow(((sx0 + sx1) / 2, cy + 0.35 * size), ((sx0 + sx1) / 2, cy - 0.55 * size),
                    style.ARROW_COLOR, style.LEGEND_ARROW_WIDTH, 0.5 * size / u, name + "-arrow", clip=False)
        else:   # pending: a name in the dashed box pending names get
            c.text((sx0 + sx1) / 2, cy, "n", size / u, name, ha="center", va="center",
                   bbox=dict(boxstyle="round,pad=0.25", facecolor=style.BACKGROUND, edgecolor=style.PENDING_COLOR,
                             lw=c.pt(style.PENDING_WIDTH), linestyle=DASHES[style.PENDING_DASH]))
        c.text(sx1 + gap, cy, label, size / u, name + "-text", va="center")
        y += row
    y += 0.6 * row
    for key, counter in style.COUNTER_NAMES.items():
        value = d.counters.get(key, 0)
        if value or key == "primitive_tests":
            c.text(x0, y, counter, size / u, gid("counter", counter), va="top", color=style.GREY)
            c.text(x1, y, str(value), size / u, gid("counter-value", counter), va="top", ha="right", bold=True)
            y += 1.4 * size


def paint_words(c: Canvas) -> None:
    """Title and step counter on top; narration (bold) and caption below the drawing, shrunk together.

    Text still too long at half size is cut: the caption first, then the
    narration, each ending in an ellipsis.
    """
    f, u, d = c.frame, c.u, c.d
    w, h, margin = f.width, f.height, f.title_at[0]
    counter = d.counter
    counter_w = text_width(counter, style.CAPTION_SIZE * u) if counter else 0.0
    room = w - 2 * margin - counter_w - 2 * style.CAPTION_SIZE * u
    if d.title:
        title = style.TITLE_SIZE * min(1.0, room / max(text_width(d.title, style.TITLE_SIZE * u, True), 1.0))
        c.text(*f.title_at, d.title, title, "title", va="top", bold=True)
    if counter:
        c.text(w - margin, f.title_at[1] + 0.55 * style.TITLE_SIZE * u, counter, style.CAPTION_SIZE,
               "step-counter", ha="right", va="center", color=style.GREY)
    top, bottom, width = f.narration_at[1], h - 0.01 * h, w - 2 * margin
    for shrink in (1.0, 0.9, 0.8, 0.7, 0.6, 0.5):
        n_size, c_size = style.NARRATION_SIZE * shrink, style.CAPTION_SIZE * shrink
        n_lines = [x for x in wrap(d.narration, n_size * u, width, True) if x]
        c_lines = [x for x in wrap(d.caption, c_size * u, width) if x]
        c_top = max(f.caption_at[1], top + len(n_lines) * 1.25 * n_size * u + 0.3 * c_size * u) \
            if n_lines else top
        if c_top + len(c_lines) * 1.25 * c_size * u <= bottom:
            break
    else:   # still too long at half size: cut the caption, then the narration, with an ellipsis
        n_room = max(1, int((bottom - top) / (1.25 * n_size * u)))
        if len(n_lines) > n_room:
            n_lines, c_lines = cut(n_lines[:n_room], n_size * u, width, True), []
        c_top = max(f.caption_at[1], top + len(n_lines) * 1.25 * n_size * u + 0.3 * c_size * u) \
            if n_lines else top
        c_room = max(0, int((bottom - c_top) / (1.25 * c_size * u)))
        if len(c_lines) > c_room:
            c_lines = cut(c_lines[:c_room], c_size * u, width) if c_room else []
    for k, line in enumerate(n_lines):
        c.text(margin, top + k * 1.25 * n_size * u, line, n_size, "narration", va="top", bold=True)
    for k, line in enumerate(c_lines):
        c.text(margin, c_top + k * 1.25 * c_size * u, line, c_size, "caption", va="top")
