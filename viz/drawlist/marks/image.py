"""The RayCast image panel: the image being cast, beside the scene, as glyphs.

A grid of ``columns`` x ``rows`` squares in the right part of the picture's
rectangle (so it is the same in every layout), each filled with its pixel's
colour once GetColor has run, the current pixel outlined; ``i`` counts the
columns (left to right) and ``j`` the rows (top to bottom), as on the slide.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from viz.drawlist import style
from viz.drawlist.glyphs import Glyphs, Label, Rect
from viz.drawlist.marks.kinds import ImageMark

if TYPE_CHECKING:
    from viz.drawlist.layout import Layout

#: The panel takes at most this share of the picture's width, and of its height.
PANEL_WIDTH = 0.3
PANEL_HEIGHT = 0.6
TEXT_SIZE = 28.0   # the panel's title (pixels at 1080p)
INDEX_SIZE = 24.0  # the column and row numbers


def panel_box(mark: ImageMark, lay: "Layout") -> tuple[float, float, float, float, float]:
    """``(x0, y0, x1, y1, cell)``: the pixel grid's rectangle in ``lay`` and the side of one pixel."""
    x0, y0, x1, y1 = lay.draw
    cell = min(PANEL_WIDTH * (x1 - x0) / mark.columns, PANEL_HEIGHT * (y1 - y0) / mark.rows)
    right = x1 - 0.5 * INDEX_SIZE * lay.unit
    top = (y0 + y1) / 2 - cell * mark.rows / 2
    return right - cell * mark.columns, top, right, top + cell * mark.rows, cell


def pixel_rect(mark: ImageMark, lay: "Layout", i: int, j: int) -> tuple[float, float, float, float]:
    """Pixel ``(i, j)``'s square in the panel."""
    gx0, gy0, _, _, cell = panel_box(mark, lay)
    return gx0 + i * cell, gy0 + j * cell, gx0 + (i + 1) * cell, gy0 + (j + 1) * cell


def image_panel(mark: ImageMark, lay: "Layout", gid: str) -> Glyphs:
    """The panel's glyphs: group ``gid`` (the grid and the pixels done) and ``gid-current`` (the outline)."""
    g = Glyphs()
    u = lay.unit
    gx0, gy0, gx1, gy1, cell = panel_box(mark, lay)
    pad = 0.4 * TEXT_SIZE * u
    g.add(Rect(gx0 - 2.2 * INDEX_SIZE * u, gy0 - 2.6 * TEXT_SIZE * u, gx1 + pad / 2, gy1 + pad,
               fill=style.BACKGROUND, fill_alpha=0.92, group=gid))
    for k, rgb in enumerate(mark.colors):
        j, i = divmod(k, mark.columns)
        g.add(Rect(*pixel_rect(mark, lay, i, j), fill=tuple(c / 255 for c in rgb), group=gid))  # type: ignore[arg-type]
    for j in range(mark.rows):
        for i in range(mark.columns):
            g.add(Rect(*pixel_rect(mark, lay, i, j), stroke=style.LIGHT_GREY, width=1.0 * u, group=gid))
    g.add(Rect(gx0, gy0, gx1, gy1, stroke=style.GREY, width=2.0 * u, group=gid))
    g.add(Label(f"{mark.label}: i across, j down", (gx0 + gx1) / 2, gy0 - 1.9 * TEXT_SIZE * u,
                TEXT_SIZE * u, anchor="mm", bold=True, group=gid))
    for i in range(mark.columns):
        g.add(Label(str(i), gx0 + (i + 0.5) * cell, gy0 - 0.6 * INDEX_SIZE * u, INDEX_SIZE * u, style.GREY, "mm",
                    group=gid))
    for j in range(mark.rows):
        g.add(Label(str(j), gx0 - 0.8 * INDEX_SIZE * u, gy0 + (j + 0.5) * cell, INDEX_SIZE * u, style.GREY, "mm",
                    group=gid))
    if mark.current is not None:
        i, j = mark.current
        x0, y0, x1, y1 = pixel_rect(mark, lay, i, j)
        current = g.group(f"{gid}-current", data_state="current")
        g.add(Rect(x0, y0, x1, y1, stroke=style.ORANGE, width=5.0 * u, group=current))
    return g
