"""Measuring text for SVG/PDF frames: FreeType widths (no Agg canvas), wrapping, cutting."""

from __future__ import annotations

from functools import lru_cache
from typing import TYPE_CHECKING

from viz.drawlist import style
from viz.drawlist.layout import wrap_words

if TYPE_CHECKING:
    from matplotlib.ft2font import FT2Font

DPI = 100                 # style pixels are turned into points at this resolution (``* 72 / DPI``)
FONT = "DejaVu Sans"      # the face of every output (viz.drawlist.style.font_path)


@lru_cache(maxsize=2)
def _ft2font(bold: bool) -> FT2Font:
    from matplotlib import font_manager
    from matplotlib.ft2font import FT2Font

    path = font_manager.findfont(font_manager.FontProperties(family=FONT, weight="bold")) if bold \
        else style.font_path()
    return FT2Font(path)


@lru_cache(maxsize=4096)
def text_width(text: str, size_px: float, bold: bool = False) -> float:
    """Width in pixels of one line of ``text`` at ``size_px`` (measured with FreeType, no Agg)."""
    font = _ft2font(bold)
    font.set_size(size_px * 72 / DPI, DPI)
    font.set_text(text, 0.0)
    return font.get_width_height()[0] / 64.0


def wrap(text: str, size_px: float, max_width: float, bold: bool = False) -> list[str]:
    """``text`` broken at spaces into lines no wider than ``max_width`` pixels (where words allow).

    Parameters
    ----------
    text : str
        Paragraphs separated by newlines.
    size_px : float
        Font size in pixels.
    max_width : float
        The widest line allowed, in pixels.
    bold : bool
        Measure with the bold face.

    Returns
    -------
    list of str
        The non-empty lines.
    """
    return wrap_words(text, max_width, lambda line: text_width(line, size_px, bold))


def cut(lines: list[str], size_px: float, width: float, bold: bool = False) -> list[str]:
    """``lines`` with the last one shortened to end in an ellipsis within ``width`` pixels."""
    last = lines[-1]
    while last and text_width(last + " …", size_px, bold) > width:
        last = last.rsplit(" ", 1)[0] if " " in last else last[:-1]
    return lines[:-1] + [last + " …"]
