"""A pixel-coordinate matplotlib axes to paint one draw list into, with the drawing primitives
the painters share: lines, arrows, markers, text and labels, each a named SVG group."""

from __future__ import annotations

import re
from typing import Any, Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.artist import Artist
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Polygon, Rectangle
from matplotlib.text import Text

from viz.drawlist import style
from viz.drawlist.items import DrawList
from viz.drawlist.layout import Layout
from viz.vector.text import DPI, FONT

Point = Sequence[float]            # a pixel position, (x, y)
Color = tuple[float, ...]          # RGB or RGBA in 0..1
DASHES = {"solid": "solid", "dashed": "dashed", "dotted": "dotted"}   # style dash names -> matplotlib's


def gid(kind: str, name: str) -> str:
    """An SVG id for an element of ``kind`` named ``name`` (unsafe characters replaced)."""
    return f"{kind}-" + (re.sub(r"[^A-Za-z0-9_.-]+", "-", name).strip("-") or "unnamed")


class Canvas:
    """One draw list's frame: its axes (pixels, y down), layout and the state painting needs.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        A full-frame axes whose data coordinates are the frame's pixels, y down.
    frame : Layout
        The frame's layout.
    drawlist : DrawList
        What to paint.
    """

    def __init__(self, ax: Axes, frame: Layout, drawlist: DrawList) -> None:
        self.ax, self.frame, self.d = ax, frame, drawlist
        self.u = frame.unit
        x0, y0, x1, y1 = frame.draw
        self.clip = Rectangle((x0, y0), x1 - x0, y1 - y0, transform=ax.transData, visible=False)
        self.pending = {v.node for v in drawlist.volumes if v.pending}   # on the stack, to visit later
        self.gids: set[str] = set()
        #: SVG attributes (``data-state``...) of the groups painted, by their ids: written in after saving.
        self.attributes: dict[str, dict[str, str]] = {}

    def pt(self, style_size: float) -> float:
        """A style size (pixels at 1080p) as matplotlib points in this frame."""
        return style_size * self.u * 72 / DPI

    def px(self, point: Sequence[float]) -> np.ndarray:
        """A world point (its first two coordinates) in pixels."""
        return self.frame.to_pixels(np.asarray(point[:2], dtype=float))[0]

    def unique(self, gid: str) -> str:
        """``gid``, or ``gid-2``, ``gid-3``...: SVG ids stay unique."""
        name, k = gid, 1
        while name in self.gids:
            k += 1
            name = f"{gid}-{k}"
        self.gids.add(name)
        return name

    def add(self, artist: Artist, gid: str | None = None, clip: bool = True, z: float = 1.0) -> Artist:
        """Add ``artist`` at zorder ``z``, named ``gid``, clipped to the drawing area if ``clip``."""
        artist.set_zorder(z)
        if gid:
            artist.set_gid(self.unique(gid))
        self.ax.add_artist(artist)
        if clip:
            artist.set_clip_path(self.clip)
        return artist

    def text(self, x: float, y: float, s: str, size: float, gid: str | None = None, **kw: Any) -> Text:
        """Text at ``size`` style pixels; ``bold`` as a keyword."""
        kw.setdefault("color", style.TEXT)
        weight = "bold" if kw.pop("bold", False) else "normal"
        t = self.ax.text(x, y, s, fontsize=self.pt(size), family=FONT, weight=weight, parse_math=False,
                         zorder=kw.pop("z", 10), **kw)
        if gid:
            t.set_gid(self.unique(gid))
        return t

    def line(self, a: Point, b: Point, color: Color, width: float, dash: str = "solid", gid: str | None = None,
             z: float = 3.0, clip: bool = True, **kw: Any) -> Artist:
        """A segment from pixel ``a`` to ``b``, ``width`` style pixels wide."""
        return self.add(Line2D([a[0], b[0]], [a[1], b[1]], color=color, lw=self.pt(width),
                               linestyle=DASHES[dash], **kw), gid, clip, z)

    def arrow(self, a: Point, b: Point, color: Color, width: float, head: float, gid: str | None = None,
              z: float = 3.0, clip: bool = True) -> None:
        """A shaft from ``a`` to ``b`` and a filled head at ``b`` (``width``, ``head`` in style pixels)."""
        a, b = np.asarray(a, float), np.asarray(b, float)
        length = float(np.hypot(*(b - a)))
        if length < 1e-9:
            return
        d = (b - a) / length
        n = np.array([-d[1], d[0]])
        head = min(head * self.u, 0.6 * length)
        base = b - d * head
        self.line(a, base + d * 0.5, color, width, gid=gid, z=z, clip=clip, solid_capstyle="butt")
        self.add(Polygon([base + n * head * 0.55, b, base - n * head * 0.55], closed=True, facecolor=color,
                         edgecolor="none"), None if gid is None else gid + "-head", clip, z)

    def marker(self, p: Point, radius: float, color: Color, gid: str | None = None, z: float = 6.0,
               clip: bool = True) -> None:
        """A filled dot (``radius`` style pixels) with a white ring and a thin dark edge: visible on any line."""
        u = self.u
        self.add(Circle(tuple(p), (radius + style.MARKER_EDGE) * u, facecolor=style.TEXT, edgecolor="none"), gid,
                 clip, z)
        self.add(Circle(tuple(p), (radius + style.MARKER_RING) * u, facecolor=style.BACKGROUND, edgecolor="none"),
                 None, clip, z)
        self.add(Circle(tuple(p), radius * u, facecolor=color, edgecolor="none"), None, clip, z)

    def label(self, x: float, y: float, s: str, size: float, gid: str, pending: bool = False, **kw: Any) -> None:
        """A label on a faint box of the background colour (text stays text: no halo), where
        :func:`viz.drawlist.labels.place_labels` put it; a pending node's name gets a dashed orange box."""
        bbox = dict(boxstyle=f"round,pad={style.LABEL_HALO}", facecolor=(*style.BACKGROUND, style.LABEL_BOX_ALPHA),
                    edgecolor="none")
        if pending:
            bbox.update(boxstyle=f"round,pad={style.PENDING_PAD}", edgecolor=style.PENDING_COLOR,
                        lw=self.pt(style.PENDING_WIDTH), linestyle=DASHES[style.PENDING_DASH])
        self.text(x, y, s, size, gid, bbox=bbox, **kw)
