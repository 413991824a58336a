"""Text on a PNG frame: Pillow draws it over the read-back pixels.

Labels, the legend, the title, the narration and the caption are collected as
:class:`Text` items while a frame is painted and drawn last, in one
transparent layer, with a halo of the background colour so that they read on
any line.  A pending node's name also gets a dashed box, drawn with the scene
(:func:`pending_boxes`).
"""

from __future__ import annotations

from dataclasses import dataclass
from PIL import Image, ImageDraw, ImageFont

from viz.drawlist import style
from viz.drawlist.glyphs import font as glyph_font
from viz.drawlist.layout import wrap_words
from viz.gl.tessellate import Batch, rgba, rounded_rect, stroke


@dataclass
class Text:
    """One line of text at pixel ``xy``, placed by its Pillow ``anchor``; ``size`` in pixels."""

    text: str
    xy: tuple[float, float]
    size: float
    color: tuple[float, float, float] = style.TEXT
    anchor: str = "la"
    bold: bool = False
    halo: bool = True
    pending: bool = False   # a node waiting on the stack: boxed (see pending_boxes)
    mono: bool = False      # DejaVu Sans Mono (pseudocode)


def font(size: int, bold: bool = False, mono: bool = False) -> ImageFont.FreeTypeFont:
    """The style's face (DejaVu Sans, or Sans Mono) at ``size`` pixels, bold where the bold face is installed."""
    return glyph_font(size, bold, mono)


def text_width(text: str, size: float, bold: bool = False) -> float:
    """The width in pixels of one line of ``text`` at ``size`` pixels."""
    return float(font(round(size), bold).getlength(text))


def wrap(text: str, size: float, width: float, bold: bool = False) -> list[str]:
    """Greedy word wrap of ``text`` to lines no wider than ``width`` pixels (where words allow).

    Parameters
    ----------
    text : str
        Paragraphs separated by newlines.
    size : float
        Font size in pixels.
    width : float
        The widest line allowed, in pixels.
    bold : bool
        Measure with the bold face.

    Returns
    -------
    list of str
        The non-empty lines.
    """
    return wrap_words(text, width, lambda line: text_width(line, size, bold))


def text_box(t: Text) -> tuple[float, float, float, float]:
    """The pixel rectangle ``(x0, y0, x1, y1)`` that ``t`` covers."""
    x0, y0, x1, y1 = font(round(t.size), t.bold, t.mono).getbbox(t.text, anchor=t.anchor)
    return (x0 + t.xy[0], y0 + t.xy[1], x1 + t.xy[0], y1 + t.xy[1])


def pending_boxes(batch: Batch, texts: list[Text], unit: float) -> None:
    """A dashed box round every pending name in ``texts``: this node is on the stack, to visit later.

    ``unit`` is pixels per style pixel; the look is :mod:`viz.drawlist.style`'s ``PENDING_*``.
    """
    for t in texts:
        if t.pending and t.text:
            x0, y0, x1, y1 = text_box(t)
            pad = style.PENDING_PAD * t.size
            outline = rounded_rect(x0 - pad, y0 - pad, x1 + pad, y1 + pad, pad)
            batch.add(stroke(outline, style.PENDING_WIDTH * unit, style.PENDING_DASH, closed=True),
                      rgba(style.PENDING_COLOR))


def draw_texts(image: Image.Image, texts: list[Text]) -> Image.Image:
    """``texts`` composited over ``image`` (straight alpha) through a transparent layer."""
    if not texts:
        return image
    layer = Image.new("RGBA", image.size, (0, 0, 0, 0))
    draw = ImageDraw.Draw(layer)
    halo = tuple(round(255 * c) for c in style.BACKGROUND) + (255,)
    for t in texts:
        if not t.text:
            continue
        face = font(round(t.size), t.bold, t.mono)
        fill = tuple(round(255 * c) for c in t.color) + (255,)
        width = max(1, round(t.size * style.LABEL_HALO)) if t.halo else 0
        draw.text(t.xy, t.text, font=face, fill=fill, anchor=t.anchor, stroke_width=width,
                  stroke_fill=halo if t.halo else None)
    return Image.alpha_composite(image, layer)
