"""Glyphs: the few pixel-space marks every panel outside the picture is made of.

The tree diagram, the pseudocode, the narration, the legend and the counters of
a slide (and the picture's annotations, once placed in pixels) are lists of
glyphs: rectangles, polylines, discs and one-line labels, each in one named
*group* (an SVG ``<g id=...>``) that may carry attributes such as
``data-state``.  Both renderers draw glyphs the same way
(:mod:`viz.gl.glyphs` for PNG and the viewer, :mod:`viz.vector.glyphs` for
SVG and PDF), so a panel is laid out once, here, in pixels, and text sizes and
label overlaps can be checked on the glyphs without rendering.

Text is measured with Pillow and DejaVu Sans (Mono for code), the face every
output draws with.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Union

from PIL import ImageFont

from viz.drawlist import style

RGB = tuple[float, float, float]
Point = tuple[float, float]
BoxPx = tuple[float, float, float, float]   # x0, y0, x1, y1 in pixels, y down


@dataclass(frozen=True)
class Rect:
    """A rectangle from ``(x0, y0)`` to ``(x1, y1)`` (pixels, y down), optionally rounded, filled and/or outlined."""

    x0: float
    y0: float
    x1: float
    y1: float
    fill: RGB | None = None
    fill_alpha: float = 1.0
    stroke: RGB | None = None
    width: float = 0.0          # stroke width in pixels
    dash: str = "solid"         # "solid", "dashed" or "dotted"
    radius: float = 0.0         # corner radius in pixels
    group: str | None = None


@dataclass(frozen=True)
class Polyline:
    """Connected segments through ``points`` (pixels); ``closed`` joins the last to the first; may be filled."""

    points: tuple[Point, ...]
    color: RGB | None = style.TEXT
    width: float = 1.0
    dash: str = "solid"
    closed: bool = False
    fill: RGB | None = None
    fill_alpha: float = 1.0
    arrow: bool = False         # a filled arrowhead at the last point
    group: str | None = None


@dataclass(frozen=True)
class Disc:
    """A circle at ``(x, y)`` of radius ``r`` pixels, filled and/or outlined."""

    x: float
    y: float
    r: float
    fill: RGB | None = None
    fill_alpha: float = 1.0
    stroke: RGB | None = None
    width: float = 0.0
    dash: str = "solid"
    group: str | None = None


@dataclass(frozen=True)
class Label:
    """One line of text at ``(x, y)`` placed by its Pillow ``anchor`` (``"la"`` left/top, ``"mm"`` middle,
    ``"ls"`` left/baseline...), ``size`` pixels high."""

    text: str
    x: float
    y: float
    size: float
    color: RGB = style.TEXT
    anchor: str = "la"
    bold: bool = False
    mono: bool = False
    halo: bool = False          # a ring of the background colour round the letters (labels over lines)
    group: str | None = None


Glyph = Union[Rect, Polyline, Disc, Label]


@dataclass
class Glyphs:
    """Glyphs in painting order, and the attributes of their groups.

    ``groups`` maps a group id (``"node-3"``, ``"code-line-11"``) to its SVG
    attributes (``{"data-state": "current"}``); every id a glyph names should
    be listed, even with no attributes, so renderers know the groups.
    """

    items: list[Glyph] = field(default_factory=list)
    groups: dict[str, dict[str, str]] = field(default_factory=dict)

    def add(self, glyph: Glyph) -> Glyph:
        """Append ``glyph``; returns it."""
        self.items.append(glyph)
        if glyph.group is not None:
            self.groups.setdefault(glyph.group, {})
        return glyph

    def group(self, gid: str, **attrs: str) -> str:
        """Declare group ``gid`` with ``attrs`` (underscores become dashes: ``data_state`` -> ``data-state``)."""
        self.groups.setdefault(gid, {}).update({k.replace("_", "-"): v for k, v in attrs.items()})
        return gid

    def extend(self, other: "Glyphs") -> None:
        """Append ``other``'s glyphs and groups."""
        self.items += other.items
        for gid, attrs in other.groups.items():
            self.groups.setdefault(gid, {}).update(attrs)

    def labels(self) -> list[Label]:
        """The text glyphs."""
        return [g for g in self.items if isinstance(g, Label)]


@lru_cache(maxsize=8)
def font_file(bold: bool = False, mono: bool = False) -> str:
    """The path of the DejaVu face: Sans or Sans Mono, regular or bold."""
    path = Path(style.font_path())
    stem = "DejaVuSansMono" if mono else "DejaVuSans"
    candidate = path.with_name(stem + ("-Bold" if bold else "") + ".ttf")
    return str(candidate if candidate.is_file() else path)


@lru_cache(maxsize=128)
def font(size: int, bold: bool = False, mono: bool = False) -> ImageFont.FreeTypeFont:
    """The face at ``size`` pixels (Pillow)."""
    return ImageFont.truetype(font_file(bold, mono), max(int(size), 4))


def measure(text: str, size: float, bold: bool = False, mono: bool = False) -> float:
    """The width in pixels of one line of ``text`` at ``size`` pixels."""
    return _measure(text, round(size), bold, mono)


@lru_cache(maxsize=8192)
def _measure(text: str, size: int, bold: bool, mono: bool) -> float:
    """:func:`measure`, remembered: a slide measures the same title, code and legend on every frame."""
    return float(font(size, bold, mono).getlength(text))


def label_box(label: Label) -> BoxPx:
    """The pixel rectangle the letters of ``label`` cover."""
    x0, y0, x1, y1 = font(round(label.size), label.bold, label.mono).getbbox(label.text or " ", anchor=label.anchor)
    return (x0 + label.x, y0 + label.y, x1 + label.x, y1 + label.y)


def overlaps(a: BoxPx, b: BoxPx, slack: float = 0.0) -> bool:
    """True when boxes ``a`` and ``b`` overlap by more than ``slack`` pixels each way."""
    return a[0] + slack < b[2] and b[0] + slack < a[2] and a[1] + slack < b[3] and b[1] + slack < a[3]
