"""One composition of a frame, for every output: the picture's rectangle and the panels round it.

``compose(drawlist, width, height)`` lays the draw list out
(:func:`viz.drawlist.layout.layout`) and builds everything outside the
picture as :class:`~viz.drawlist.glyphs.Glyphs`.  Renderers draw the picture
into ``Slide.picture`` as before, then paint ``Slide.glyphs``; so PNG, SVG,
PDF, GIF/MP4 and the viewer show the same slide, and sizes and overlaps can be
checked here without rendering.
"""

from __future__ import annotations

import importlib
import importlib.util
from dataclasses import dataclass
from typing import Callable, Iterable

from viz.drawlist import style
from viz.drawlist.glyphs import Glyphs, Label, Rect
from viz.drawlist.items import DrawList, State
from viz.drawlist.layout import BoxPx, Layout, layout as frame_layout
from viz.drawlist.legend_rows import legend_rows
from viz.slide.code import code_glyphs
from viz.slide.words import header_glyphs, legend_glyphs, words_glyphs


@dataclass
class Slide:
    """A composed frame: the picture's layout and the glyphs of every panel round it."""

    picture: Layout
    glyphs: Glyphs


def compose(drawlist: DrawList, width: int, height: int, layout: str | None = None,
            legend: Iterable[State] | None = None) -> Slide:
    """The slide of ``drawlist`` at ``width`` x ``height`` pixels.

    Parameters
    ----------
    drawlist : DrawList
        The frame (2D or 3D).  A ``compact`` one is the picture alone.
    width, height : int
        The frame's size in pixels; sizes scale with ``height / 1080``.
    layout : str, optional
        One of :data:`viz.drawlist.layout.LAYOUTS`; by default the draw list's own.
    legend : iterable of State, optional
        The states the legend lists (those the lesson uses); by default the draw list's legend.
    """
    lay = frame_layout(drawlist, width, height, layout, legend)
    glyphs = Glyphs()
    boxes, u = lay.boxes, lay.unit
    if drawlist.compact or not boxes:
        return Slide(lay, glyphs)
    glyphs.extend(header_glyphs(drawlist, boxes["title"], boxes["counters"], width - 2 * style.MARGIN * u, u))
    if "tree" in boxes:
        glyphs.extend(tree_panel(drawlist, boxes["tree"], u))
    if "code" in boxes:
        glyphs.extend(code_glyphs(drawlist, boxes["code"], u))
    glyphs.extend(legend_glyphs(drawlist, legend_rows(drawlist, legend), boxes["legend"], u))
    glyphs.extend(words_glyphs(drawlist, boxes["words"], u))
    return Slide(lay, glyphs)


def tree_painter() -> Callable[[object, BoxPx, float], Glyphs] | None:
    """``tree_glyphs(model, box, unit)`` of the tree diagram's module, where it is built."""
    for name in ("viz.drawlist.tree_layout", "viz.drawlist.tree"):
        if importlib.util.find_spec(name) is not None:
            module = importlib.import_module(name)
            if hasattr(module, "tree_glyphs"):
                return module.tree_glyphs  # type: ignore[no-any-return]
    return None


def tree_panel(dl: DrawList, box: BoxPx, u: float) -> Glyphs:
    """The tree diagram in ``box`` (:func:`viz.drawlist.tree.tree_glyphs` of ``dl.tree``), or, where
    no tree model is built yet, an empty frame the diagram will fill."""
    model = getattr(dl, "tree", None)
    draw = tree_painter() if model is not None else None
    if draw is not None:
        return draw(model, box, u)
    out = Glyphs()
    x0, y0, x1, y1 = box
    out.add(Rect(x0, y0, x1, y1, stroke=style.LIGHT_GREY, width=1.5 * u, dash="dashed", radius=6 * u, group="tree"))
    out.add(Label("tree diagram", (x0 + x1) / 2, (y0 + y1) / 2, style.SMALL_SIZE * u, style.GREY, "mm",
                  group="tree"))
    return out
