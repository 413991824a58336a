"""Small multiples (:mod:`viz.export.multiples`) as SVG and PDF, text kept as text.

One matplotlib figure per frame: each pane's picture painted by
:mod:`viz.vector.painter` into its own pixel axes (its SVG ids prefixed with
the structure's kind, ``grid-shape-A``, so ids stay unique in the file), then
the panels (title, step, caption, pane names and counters) as glyphs over the
whole frame, each pane's header a ``<g id="pane-grid">`` group.
:func:`render_svg` and :func:`render_pdf` take plain draw lists too, and hand
those to :mod:`viz.vector`.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Iterable

from matplotlib import rc_context
from matplotlib.backends.backend_pdf import PdfPages
from matplotlib.figure import Figure

from viz import vector
from viz.drawlist import style
from viz.drawlist.items import DrawList
from viz.drawlist.layout import layout
from viz.export.multiples import MultiFrame, grid, pane_drawlist, panel_glyphs
from viz.vector.canvas import Canvas
from viz.vector.glyphs import add_group_attributes, paint_glyphs
from viz.vector.painter import paint_scene
from viz.vector.text import DPI


class PaneCanvas(Canvas):
    """A canvas whose SVG ids all start with ``prefix``: six panes hold six shapes named A."""

    prefix = ""

    def unique(self, gid: str) -> str:  # noqa: D102 (Canvas.unique, prefixed)
        return super().unique(self.prefix + gid)


def _axes(fig: Figure, box: tuple[float, float, float, float], width: int, height: int):  # type: ignore[no-untyped-def]
    """Axes over pixel ``box`` of the frame, in its own pixels (y down)."""
    x0, y0, x1, y1 = box
    ax = fig.add_axes((x0 / width, 1 - y1 / height, (x1 - x0) / width, (y1 - y0) / height))
    ax.set_xlim(0, x1 - x0)
    ax.set_ylim(y1 - y0, 0)
    ax.set_axis_off()
    return ax


def figure_for(frame: MultiFrame, size: tuple[int, int] = (1920, 1080)) -> Figure:
    """A matplotlib figure of the small-multiples ``frame`` at ``size`` pixels (100 dpi)."""
    width, height = (int(v) for v in size)
    g = grid(frame, width, height)
    fig = Figure(figsize=(width / DPI, height / DPI), dpi=DPI, facecolor=style.BACKGROUND)
    attributes: dict[str, dict[str, str]] = {}
    for pane, box in zip(frame.panes, g.pictures):
        dl = pane_drawlist(pane, box, g.unit)
        canvas = PaneCanvas(_axes(fig, box, width, height), layout(dl, box[2] - box[0], box[3] - box[1]), dl)
        canvas.prefix = f"{pane.kind}-"
        paint_scene(canvas)
        attributes.update(canvas.attributes)
    first = frame.panes[0].drawlist
    canvas = Canvas(_axes(fig, (0, 0, width, height), width, height), layout(first, width, height), first)
    paint_glyphs(canvas, panel_glyphs(frame, g))
    attributes.update(canvas.attributes)
    fig.rayviz_attributes = attributes   # type: ignore[attr-defined]
    return fig


def render_svg(item: MultiFrame | DrawList, path: str | os.PathLike, size: tuple[int, int] = (1920, 1080)) -> Path:
    """Write ``item`` as one SVG frame (a plain draw list: :func:`viz.vector.render_svg`)."""
    if not isinstance(item, MultiFrame):
        return vector.render_svg(item, path, size=size)
    with rc_context(vector.RC):
        fig = figure_for(item, size)

        def write(tmp: Path) -> None:
            fig.savefig(tmp, format="svg", dpi=DPI, metadata={"Date": None})
            tmp.write_text(add_group_attributes(tmp.read_text(encoding="utf-8"), fig.rayviz_attributes),  # type: ignore[attr-defined]
                           encoding="utf-8")

        return vector._atomic(path, write)


def render_pdf(items: Iterable[MultiFrame | DrawList], path: str | os.PathLike,
               size: tuple[int, int] = (1920, 1080)) -> Path:
    """Write a handout, one page per frame (plain draw lists only: :func:`viz.vector.render_pdf`)."""
    items = list(items)
    if not any(isinstance(item, MultiFrame) for item in items):
        return vector.render_pdf(items, path, size=size)  # type: ignore[arg-type]

    def write(tmp: Path) -> None:
        with PdfPages(tmp, metadata={"Creator": "rayviz", "CreationDate": None}) as pages:
            for item in items:
                pages.savefig(figure_for(item, size) if isinstance(item, MultiFrame) else
                              vector.figure_for(item, size))

    with rc_context(vector.RC):
        return vector._atomic(path, write)
