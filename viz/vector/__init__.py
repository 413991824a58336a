"""The draw list as SVG and PDF, with text as text, so a frame can be edited in a slide tool.

``figure_for(drawlist, size)`` paints one 2D draw list into a matplotlib
:class:`~matplotlib.figure.Figure` (object API only, no pyplot state) whose
single full-frame axes has pixel coordinates with y down, so the rectangles of
:mod:`viz.drawlist.layout` are used as they are.  ``render_svg`` writes one frame with
``svg.fonttype = "none"`` (every label is a ``<text>`` element, every element a
named ``<g id=...>`` group); ``render_pdf`` writes a handout, one page per draw
list, with ``pdf.fonttype = 42`` (embedded TrueType, selectable text).

Sizes in :mod:`viz.drawlist.style` are pixels at a 1080-pixel-high frame: they are
scaled by ``layout.unit`` and turned into points at 100 dpi (``* 72 / 100``).

The frame is a slide (:func:`viz.slide.compose.compose`): the picture is
painted into ``Slide.picture`` and the panels round it (tree, pseudocode,
legend, words) are ``Slide.glyphs``, painted by :mod:`~viz.vector.glyphs`.

Modules: :mod:`~viz.vector.canvas` (the axes and its drawing primitives),
:mod:`~viz.vector.painter` (the picture), :mod:`~viz.vector.glyphs` (the
panels), :mod:`~viz.vector.text` (measuring and wrapping text).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Callable, Iterable, Sequence

from matplotlib import rc_context
from matplotlib.backends.backend_pdf import PdfPages
from matplotlib.figure import Figure

from viz.drawlist import style
from viz.drawlist.items import DrawList
from viz.slide.compose import compose
from viz.vector.canvas import Canvas
from viz.drawlist.marks import mark_glyphs
from viz.vector.glyphs import add_group_attributes, paint_glyphs
from viz.vector.painter import paint_scene
from viz.vector.text import DPI, FONT, text_width, wrap

__all__ = ["figure_for", "render_svg", "render_pdf", "text_width", "wrap", "DPI", "FONT", "RC"]

RC = {"svg.fonttype": "none", "pdf.fonttype": 42, "font.family": FONT, "svg.hashsalt": "rayviz",
      "text.usetex": False, "path.simplify": False}


def render_svg(drawlist: DrawList, path: str | os.PathLike, size: tuple[int, int] = (1920, 1080)) -> Path:
    """Write ``drawlist`` as one SVG frame of ``size`` pixels; text stays ``<text>``."""
    _check_2d([drawlist])
    with rc_context(RC):
        fig = figure_for(drawlist, size)

        def write(tmp: Path) -> None:
            fig.savefig(tmp, format="svg", dpi=DPI, metadata={"Date": None})
            attributes = getattr(fig, "rayviz_attributes", {})
            if attributes:
                tmp.write_text(add_group_attributes(tmp.read_text(encoding="utf-8"), attributes), encoding="utf-8")

        return _atomic(path, write)


def render_pdf(drawlists: Iterable[DrawList], path: str | os.PathLike,
               size: tuple[int, int] = (1920, 1080)) -> Path:
    """Write a handout: one PDF page per draw list, each with its step's narration."""
    drawlists = list(drawlists)
    if not drawlists:
        raise ValueError("render_pdf needs at least one draw list")
    _check_2d(drawlists)

    def write(tmp: Path) -> None:
        with PdfPages(tmp, metadata={"Creator": "rayviz", "CreationDate": None}) as pages:
            for drawlist in drawlists:
                pages.savefig(figure_for(drawlist, size))

    with rc_context(RC):
        return _atomic(path, write)


def figure_for(drawlist: DrawList, size: tuple[int, int] = (1920, 1080)) -> Figure:
    """A matplotlib figure of the 2D ``drawlist`` at ``size`` pixels (100 dpi)."""
    _check_2d([drawlist])
    width, height = (int(v) for v in size)
    if width <= 0 or height <= 0:
        raise ValueError(f"size must be positive, got {width}x{height}")
    slide = compose(drawlist, width, height)
    frame = slide.picture
    fig = Figure(figsize=(width / DPI, height / DPI), dpi=DPI, facecolor=style.BACKGROUND)
    ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
    ax.set_xlim(0, width)
    ax.set_ylim(height, 0)
    ax.set_axis_off()
    canvas = Canvas(ax, frame, drawlist)
    paint_scene(canvas)
    paint_glyphs(canvas, mark_glyphs(drawlist, frame))   # the picture's marks: n, d, t, bv_t...
    paint_glyphs(canvas, slide.glyphs)                   # the slide around it: tree, code, words, legend
    fig.rayviz_attributes = canvas.attributes   # type: ignore[attr-defined]
    return fig


def _check_2d(drawlists: Sequence[DrawList]) -> None:
    if any(d.dim != 2 for d in drawlists):
        raise ValueError("SVG/PDF export is for 2D lessons; use png for 3D")


def _atomic(path: str | os.PathLike, write: Callable[[Path], object]) -> Path:
    """Write through a temporary file beside ``path``: nothing half-written is left behind."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path
