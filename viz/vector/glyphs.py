"""Glyphs (:mod:`viz.drawlist.glyphs`) as matplotlib artists, for SVG and PDF frames.

Every glyph group becomes one SVG ``<g id=...>`` holding its glyphs' elements
(a :class:`GroupArtist`); the group's attributes (``data-state``...) are
written into that element after saving by :func:`add_group_attributes`.
"""

from __future__ import annotations

import html
import re
from typing import Any

import numpy as np
from matplotlib.artist import Artist
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, FancyBboxPatch, Polygon, Rectangle

from viz.drawlist import style
from viz.drawlist.glyphs import Disc, Glyphs, Label, Polyline, Rect
from viz.vector.canvas import DASHES, Canvas
from viz.vector.text import DPI, FONT

#: matplotlib's text alignment for the first and second letter of a Pillow anchor.
H_ALIGN = {"l": "left", "m": "center", "r": "right"}
V_ALIGN = {"a": "top", "t": "top", "m": "center", "s": "baseline", "b": "bottom", "d": "bottom"}


class GroupArtist(Artist):
    """Artists drawn inside one SVG group ``<g id=gid>`` (other backends just draw them)."""

    def __init__(self, gid: str, children: list[Artist]) -> None:
        super().__init__()
        self.children = children
        self.set_gid(gid)

    def draw(self, renderer: Any) -> None:   # noqa: D102 (matplotlib's signature)
        renderer.open_group(self.get_gid(), gid=self.get_gid())
        for child in self.children:
            child.draw(renderer)
        renderer.close_group(self.get_gid())


def _pt(pixels: float) -> float:
    """A width in pixels as matplotlib points (100 dpi)."""
    return pixels * 72 / DPI


def arrow_head(width: float) -> float:
    """The length in pixels of a glyph arrow's head for a shaft ``width`` pixels wide (as :mod:`viz.gl.glyphs`)."""
    return max(3.0 * width, 10.0)


def artists_of(glyph: Any, ax: Any) -> list[Artist]:
    """The matplotlib artists that draw ``glyph`` in pixel axes ``ax`` (y down)."""
    g = glyph
    if isinstance(g, Polyline) and g.arrow and len(g.points) >= 2 and g.color is not None:
        points = np.asarray(g.points, dtype=float).reshape(-1, 2)
        a, b = points[-2], points[-1]
        length = float(np.hypot(*(b - a)))
        if length < 1e-9:
            return []
        d = (b - a) / length
        n = np.array([-d[1], d[0]])
        head = min(arrow_head(g.width), 0.6 * length)
        base = b - d * head
        shaft = np.vstack([points[:-1], base + d * 0.5])
        return [Line2D(shaft[:, 0], shaft[:, 1], color=g.color, lw=_pt(g.width), linestyle=DASHES[g.dash],
                       solid_capstyle="butt"),
                Polygon([base + n * head * 0.55, b, base - n * head * 0.55], closed=True, facecolor=g.color,
                        edgecolor="none")]
    one = _artist_of(g)
    return [] if one is None else [one]


def _artist_of(g: Any) -> Artist | None:
    """The one matplotlib artist of a glyph that is not an arrow."""
    if isinstance(g, Rect):
        face = (*g.fill, g.fill_alpha) if g.fill is not None else "none"
        edge = g.stroke if g.stroke is not None and g.width > 0 else "none"
        if g.radius > 0:
            return FancyBboxPatch((g.x0 + g.radius, g.y0 + g.radius), g.x1 - g.x0 - 2 * g.radius,
                                  g.y1 - g.y0 - 2 * g.radius, boxstyle=f"round,pad={g.radius}",
                                  facecolor=face, edgecolor=edge, lw=_pt(g.width), linestyle=DASHES[g.dash])
        return Rectangle((g.x0, g.y0), g.x1 - g.x0, g.y1 - g.y0, facecolor=face, edgecolor=edge, lw=_pt(g.width),
                         linestyle=DASHES[g.dash], joinstyle="miter")
    if isinstance(g, Disc):
        face = (*g.fill, g.fill_alpha) if g.fill is not None else "none"
        edge = g.stroke if g.stroke is not None and g.width > 0 else "none"
        return Circle((g.x, g.y), g.r, facecolor=face, edgecolor=edge, lw=_pt(g.width), linestyle=DASHES[g.dash])
    if isinstance(g, Polyline):
        points = np.asarray(g.points, dtype=float).reshape(-1, 2)
        if g.closed or g.fill is not None:
            face = (*g.fill, g.fill_alpha) if g.fill is not None else "none"
            edge = g.color if g.color is not None and g.width > 0 else "none"
            return Polygon(points, closed=g.closed, facecolor=face, edgecolor=edge, lw=_pt(g.width),
                           linestyle=DASHES[g.dash], joinstyle="round")
        return Line2D(points[:, 0], points[:, 1], color=g.color, lw=_pt(g.width), linestyle=DASHES[g.dash],
                      solid_capstyle="butt")
    if isinstance(g, Label):
        from matplotlib.text import Text

        bbox = None
        if g.halo:
            bbox = dict(boxstyle=f"round,pad={style.LABEL_HALO}", facecolor=(*style.BACKGROUND, style.LABEL_BOX_ALPHA),
                        edgecolor="none")
        return Text(g.x, g.y, g.text, fontsize=_pt(g.size), family="DejaVu Sans Mono" if g.mono else FONT,
                    weight="bold" if g.bold else "normal", color=g.color, ha=H_ALIGN.get(g.anchor[0], "left"),
                    va=V_ALIGN.get(g.anchor[1], "top"), parse_math=False, bbox=bbox)
    return None


def paint_glyphs(c: Canvas, glyphs: Glyphs, z: float = 8.0) -> None:
    """Add ``glyphs`` to canvas ``c``, unclipped, each group as one named SVG group, at zorder ``z``."""
    ax = c.ax
    runs: list[tuple[str | None, list[Artist]]] = []
    for glyph in glyphs.items:
        artists = artists_of(glyph, ax)
        if not artists:
            continue
        for artist in artists:
            artist.set_transform(ax.transData)
        if glyph.group is not None and runs and runs[-1][0] == glyph.group:
            runs[-1][1].extend(artists)
        else:
            runs.append((glyph.group, artists))
    for k, (gid, artists) in enumerate(runs):
        for a in artists:
            a.set_figure(ax.figure)
            a.axes = ax
        if gid is None:
            for a in artists:
                c.add(a, None, clip=False, z=z + 1e-6 * k)
            continue
        group = GroupArtist(c.unique(gid), artists)
        group.set_figure(ax.figure)
        c.add(group, None, clip=False, z=z + 1e-6 * k)
        c.attributes[group.get_gid()] = glyphs.groups.get(gid, {})


def add_group_attributes(svg: str, attributes: dict[str, dict[str, str]]) -> str:
    """``svg`` with each ``<g id="ID">`` given the attributes ``attributes[ID]`` (``data-state``...)."""
    if not attributes:
        return svg

    def add(match: re.Match) -> str:
        gid = match.group(1)
        attrs = attributes.get(gid)
        if not attrs:
            return match.group(0)
        extra = "".join(f' {name}="{html.escape(str(value), quote=True)}"' for name, value in attrs.items())
        return f'<g id="{gid}"{extra}'

    return re.sub(r'<g id="([^"]+)"', add, svg)
