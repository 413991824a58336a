"""The draw list as SVG and PDF, with text as text, so a frame can be edited in a slide tool.

``figure_for(drawlist, size)`` paints one 2D draw list into a matplotlib
:class:`~matplotlib.figure.Figure` (object API only, no pyplot state) whose
single full-frame axes has pixel coordinates with y down, so the rectangles of
:mod:`viz.layout` are used as they are.  ``render_svg`` writes one frame with
``svg.fonttype = "none"`` (every label is a ``<text>`` element, every element a
named ``<g id=...>`` group); ``render_pdf`` writes a handout, one page per draw
list, with ``pdf.fonttype = 42`` (embedded TrueType, selectable text).

Sizes in :mod:`viz.style` are pixels at a 1080-pixel-high frame: they are
scaled by ``layout.unit`` and turned into points at 100 dpi (``* 72 / 100``).
"""

from __future__ import annotations

import os
import re
from functools import lru_cache
from pathlib import Path
from typing import Iterable, Sequence

import numpy as np
from matplotlib import rc_context
from matplotlib.backends.backend_pdf import PdfPages
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Polygon, Rectangle

from viz import style
from viz.drawlist import DrawList, State
from viz.layout import Layout, layout

DPI = 100
FONT = "DejaVu Sans"
RC = {"svg.fonttype": "none", "pdf.fonttype": 42, "font.family": FONT, "svg.hashsalt": "rayviz",
      "text.usetex": False, "path.simplify": False}
DASHES = {"solid": "solid", "dashed": "dashed", "dotted": "dotted"}
# Sizes style lacks, in pixels at 1080p, the same as viz.gl's.
RAY_WIDTH = 2.0        # the whole ray, thin
PART_WIDTH = 6.0       # the part under test, thick
PENDING_COLOR = style.look(State.TESTING).color   # a pending node's name: to be tested later
FLAT_BOX = 8.0         # the least width of a drawn box, pixels at 1080p
TILE_TOLERANCE = 0.99  # leaves covering this much of their bounds make a partition (grid, k-d, BSP)
#: As viz.gl shows them: non-zero counts only, and always the shape tests.
COUNTER_NAMES = {"node_visits": "nodes visited", "box_tests": "box tests", "cell_visits": "cells visited",
                 "primitive_tests": "shape tests", "early_exits": "early exits"}


def render_svg(drawlist: DrawList, path: str | os.PathLike, size: tuple[int, int] = (1920, 1080)) -> Path:
    """Write ``drawlist`` as one SVG frame of ``size`` pixels; text stays ``<text>``."""
    _check_2d([drawlist])
    with rc_context(RC):
        fig = figure_for(drawlist, size)
        return _atomic(path, lambda tmp: fig.savefig(tmp, format="svg", dpi=DPI, metadata={"Date": None}))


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
    frame = layout(drawlist, width, height)
    fig = Figure(figsize=(width / DPI, height / DPI), dpi=DPI, facecolor=style.BACKGROUND)
    ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
    ax.set_xlim(0, width)
    ax.set_ylim(height, 0)
    ax.set_axis_off()
    _Painter(ax, frame, drawlist).paint()
    return fig


def _check_2d(drawlists: Sequence[DrawList]) -> None:
    if any(d.dim != 2 for d in drawlists):
        raise ValueError("SVG/PDF export is for 2D lessons; use png for 3D")


def _atomic(path: str | os.PathLike, write) -> Path:
    """Write through a temporary file beside ``path``: nothing half-written is left behind."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def _gid(kind: str, name: str) -> str:
    return f"{kind}-" + (re.sub(r"[^A-Za-z0-9_.-]+", "-", name).strip("-") or "unnamed")


@lru_cache(maxsize=2)
def _ft2font(bold: bool):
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
    """``text`` broken at spaces into lines no wider than ``max_width`` pixels (where words allow)."""
    space = text_width("a a", size_px, bold) - text_width("aa", size_px, bold)
    lines: list[str] = []
    for paragraph in text.splitlines() or [""]:
        line, width = "", 0.0
        for word in paragraph.split(" "):
            w = text_width(word, size_px, bold)
            if line and width + space + w > max_width:
                lines.append(line)
                line, width = word, w
            else:
                line, width = (f"{line} {word}", width + space + w) if line else (word, w)
        lines.append(line)
    return lines


class _Painter:
    """Paints one draw list into a pixel-coordinate axes, element by element as viz.gl does,
    so a vector frame matches the PNG frame."""

    def __init__(self, ax, frame: Layout, drawlist: DrawList) -> None:
        self.ax, self.frame, self.d = ax, frame, drawlist
        self.u = frame.unit
        x0, y0, x1, y1 = frame.draw
        self.clip = Rectangle((x0, y0), x1 - x0, y1 - y0, transform=ax.transData, visible=False)
        self.taken: list[tuple[float, float, float, float]] = []   # label boxes already placed
        self.pending = {v.node for v in drawlist.volumes if v.pending}   # on the stack, to visit later
        self.gids: set[str] = set()

    # helpers -----------------------------------------------------------------------------------
    def pt(self, style_size: float) -> float:
        """A style size (pixels at 1080p) as matplotlib points in this frame."""
        return style_size * self.u * 72 / DPI

    def px(self, point: Sequence[float]) -> np.ndarray:
        return self.frame.to_pixels(np.asarray(point[:2], dtype=float))[0]

    def unique(self, gid: str) -> str:
        """``gid``, or ``gid-2``, ``gid-3``...: SVG ids stay unique."""
        name, k = gid, 1
        while name in self.gids:
            k += 1
            name = f"{gid}-{k}"
        self.gids.add(name)
        return name

    def add(self, artist, gid: str | None = None, clip: bool = True, z: float = 1.0):
        artist.set_zorder(z)
        if gid:
            artist.set_gid(self.unique(gid))
        self.ax.add_artist(artist)
        if clip:
            artist.set_clip_path(self.clip)
        return artist

    def text(self, x: float, y: float, s: str, size: float, gid: str | None = None, **kw):
        """Text at ``size`` style pixels; ``bold`` as a keyword."""
        kw.setdefault("color", style.TEXT)
        weight = "bold" if kw.pop("bold", False) else "normal"
        t = self.ax.text(x, y, s, fontsize=self.pt(size), family=FONT, weight=weight, parse_math=False,
                         zorder=kw.pop("z", 10), **kw)
        if gid:
            t.set_gid(self.unique(gid))
        return t

    def line(self, a, b, color, width: float, dash: str = "solid", gid: str | None = None, z: float = 3.0,
             clip: bool = True, **kw):
        return self.add(Line2D([a[0], b[0]], [a[1], b[1]], color=color, lw=self.pt(width),
                               linestyle=DASHES[dash], **kw), gid, clip, z)

    def arrow(self, a, b, color, width: float, head: float, gid: str | None = None, z: float = 3.0,
              clip: bool = True) -> None:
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

    def marker(self, p, radius: float, color, gid: str | None = None, z: float = 6.0, clip: bool = True) -> None:
        """A filled dot with a white ring and a thin dark edge: visible on any line."""
        u = self.u
        self.add(Circle(tuple(p), (radius + 3.5) * u, facecolor=style.TEXT, edgecolor="none"), gid, clip, z)
        self.add(Circle(tuple(p), (radius + 2.5) * u, facecolor=style.BACKGROUND, edgecolor="none"), None, clip, z)
        self.add(Circle(tuple(p), radius * u, facecolor=color, edgecolor="none"), None, clip, z)

    def paint(self) -> None:
        self.volumes()
        self.planes()
        self.shapes()
        self.ray()
        self.legend()
        self.words()

    # the drawing area ---------------------------------------------------------------------------
    def volumes(self) -> None:
        """Boxes and cells outlined and filled by state; nested BVH boxes drawn apart; BSP regions filled."""
        tiles = _volume_tiles(self.d)
        max_depth = max((v.depth for v in self.d.volumes), default=0)
        outlines = [v for v in self.d.volumes if not v.polygon]
        for v in sorted(self.d.volumes, key=lambda v: v.depth):
            lk = style.look(v.state)
            filled = lk.fill_alpha > 0 and (not tiles or v.leaf or v.state is State.TESTING)
            if v.polygon:   # a BSP region: a fill only; its lines are the planes
                if filled and len(v.polygon) >= 3:
                    self.add(Polygon(self.frame.to_pixels(np.array(v.polygon)), closed=True, lw=0,
                                     facecolor=(*lk.color, lk.fill_alpha)), _gid("region", v.name),
                             z=0.5 + 0.01 * v.depth)
                continue
            (ax, ay), (bx, by) = self.px(v.lo), self.px(v.hi)
            grow = 0.0 if tiles else (max_depth - v.depth) * 5.0 * self.u   # a parent around its children
            x, y, w, h = min(ax, bx) - grow, min(ay, by) - grow, abs(bx - ax) + 2 * grow, abs(by - ay) + 2 * grow
            thin = FLAT_BOX * self.u     # a flat box is drawn thickened, as the slide says to build it
            x, w = (x - (thin - w) / 2, thin) if w < thin else (x, w)
            y, h = (y - (thin - h) / 2, thin) if h < thin else (y, h)
            self.add(Rectangle((x, y), w, h, facecolor=(*lk.color, lk.fill_alpha if filled else 0.0),
                               edgecolor=lk.color, lw=self.pt(lk.width), linestyle=DASHES[lk.dash],
                               joinstyle="miter"), _gid("volume", v.name), z=1 + 0.01 * v.depth)
            # Partitions name their leaves only: inner cells share corners with them.
            if v.name and len(outlines) <= 64 and (v.leaf or not tiles):
                size = style.LEGEND_SIZE
                at = np.array([x, y]) + 0.35 * size * self.u
                self.label(at[0], at[1], v.name, size, _gid("volume-name", v.name), ha="left", va="top",
                           bold=True, pending=v.pending)

    def planes(self) -> None:
        """Split lines (orange while tested) with the arrow toward their right side."""
        for p in self.d.planes:
            lk = style.look(p.state)
            color = lk.color if p.state is State.TESTING else style.PLANE_COLOR
            ends = _clip_segment(self.px(p.a), self.px(p.b), self.frame.draw)
            if ends is None:
                continue
            a, b = ends
            self.line(a, b, color, max(lk.width, 2.5), lk.dash, _gid("plane", p.name), z=2, solid_capstyle="butt")
            self.arrow(self.px(p.arrow_from), self.px(p.arrow_to), style.ARROW_COLOR, 2.5, 16,
                       _gid("plane-arrow", p.name), z=2.1)
            if p.name:      # near the second end, on the side away from the arrow
                along = (b - a) / max(float(np.hypot(*(b - a))), 1e-9)
                side = self.px(p.arrow_to) - self.px(p.arrow_from)
                side = side / max(float(np.hypot(*side)), 1e-9)
                size = style.LABEL_SIZE * self.u
                at = b - along * 0.9 * size - side * 0.75 * size
                self.label(at[0], at[1], p.name, style.LABEL_SIZE, _gid("plane-name", p.name), ha="center",
                           va="center", bold=True, color=style.PLANE_COLOR, pending=p.node in self.pending)

    def shapes(self) -> None:
        for s in self.d.shapes:
            lk = style.look(s.state)
            g, lw, kind = s.geometry, self.pt(lk.width), s.geometry.get("kind")
            if kind == "segment":
                self.line(self.px(g["a"]), self.px(g["b"]), lk.color, lk.width, lk.dash, _gid("shape", s.label),
                          solid_capstyle="round")
            elif kind in ("circle", "sphere"):
                self.add(Circle(tuple(self.px(g["center"])), float(g["radius"]) * self.frame.scale,
                                facecolor=(*lk.color, lk.fill_alpha), edgecolor=lk.color, lw=lw,
                                linestyle=DASHES[lk.dash]), _gid("shape", s.label), z=3)
            elif kind == "polygon":
                self.add(Polygon(self.frame.to_pixels(np.array(g["points"])), closed=True,
                                 facecolor=(*lk.color, lk.fill_alpha), edgecolor=lk.color, lw=lw,
                                 linestyle=DASHES[lk.dash], joinstyle="round"), _gid("shape", s.label), z=3)
            else:
                continue
            if s.label:
                x, y = self.shape_label_at(s)
                self.label(x, y, s.label, style.LABEL_SIZE, _gid("shape-label", s.label), ha="center",
                           va="center", bold=True)

    def shape_label_at(self, s) -> tuple[float, float]:
        """Inside big circles/polygons, beside segments (above, or right of a vertical one) and small shapes."""
        g, size = s.geometry, style.LABEL_SIZE * self.u
        at = self.px(s.label_at or g.get("center") or g.get("a"))
        if g["kind"] == "segment":
            a, b = self.px(g["a"]), self.px(g["b"])
            d = (b - a) / max(float(np.hypot(*(b - a))), 1e-9)
            n = np.array([-d[1], d[0]])
            if n[1] > 0 or (abs(n[1]) < 1e-9 and n[0] < 0):
                n = -n
            at = (a + b) / 2 + n * 0.85 * size
        elif g["kind"] == "polygon":
            pts = self.frame.to_pixels(np.array(g["points"]))
            if min(pts.max(axis=0) - pts.min(axis=0)) < 1.6 * size:
                at = np.array([pts[:, 0].max() + 0.6 * size, pts[:, 1].min()])
        else:
            r = float(g["radius"]) * self.frame.scale
            if r < 0.9 * size:
                at = at + (r + 0.6 * size) * np.array([0.75, -0.75])
        return float(at[0]), float(at[1])

    def ray(self) -> None:
        """The ray thin with its head at the view's edge, the part under test thick, the closest hit."""
        r = self.d.ray
        if r is None:
            return
        if r.point_query:
            self.marker(self.px(r.origin), 9, style.HIT_COLOR if r.hit is not None else style.RAY_COLOR,
                        "query-point")
            return
        o, e = self.px(r.origin), self.px(r.end)
        self.arrow(o, e, style.RAY_COLOR, RAY_WIDTH, 16, "ray", z=4)
        if r.part is not None:
            self.line(self.px(r.part[0]), self.px(r.part[1]), style.RAY_PART_COLOR, PART_WIDTH, gid="ray-part",
                      z=4.5, solid_capstyle="butt")
        self.add(Circle(tuple(o), 5 * self.u, facecolor=style.RAY_COLOR, edgecolor="none"), "ray-origin", z=4.6)
        if r.hit is not None:
            self.marker(self.px(r.hit), 9, style.HIT_COLOR, "closest-hit")

    # labels, legend, captions -------------------------------------------------------------------
    def label(self, x: float, y: float, s: str, size: float, gid: str, pending: bool = False, **kw) -> None:
        """A label on a faint white box (text stays text: no halo), nudged down off labels already
        placed; a pending node's name gets a dashed orange box."""
        w = text_width(s, size * self.u, kw.get("bold", False)) + 8 * self.u
        h = size * self.u * 1.25
        left = {"left": 0.0, "center": 0.5, "right": 1.0}[kw.get("ha", "left")]
        top = {"top": 0.0, "center": 0.5, "bottom": 1.0}[kw.get("va", "top")]
        for _ in range(8):
            box = (x - left * w, y - top * h, x - left * w + w, y - top * h + h)
            if not any(box[0] < t[2] and t[0] < box[2] and box[1] < t[3] and t[1] < box[3] for t in self.taken):
                break
            y += h
        self.taken.append(box)
        bbox = dict(boxstyle="round,pad=0.12", facecolor=(*style.BACKGROUND, 0.7), edgecolor="none")
        if pending:
            bbox.update(boxstyle="round,pad=0.3", edgecolor=PENDING_COLOR, lw=self.pt(2.5), linestyle="dashed")
        self.text(x, y, s, size, gid, bbox=bbox, **kw)

    def legend(self) -> None:
        x0, y0, x1, _ = self.frame.legend
        u, d = self.u, self.d
        rows: list[tuple[str, object]] = [(label, state) for state, label in d.legend]
        if d.ray is not None and not d.ray.point_query:
            rows += [("ray", "ray"), ("part under test", "part")]
        if d.ray is not None:
            rows.append(("query point" if d.ray.point_query else "closest hit", "hit"))
        if d.planes:
            rows.append(("split line", "plane"))
        if any(not v.leaf for v in d.volumes):   # a tree: nodes wait on a stack (the same rows every step)
            rows.append(("pending (to visit)", "pending"))
        size = style.LEGEND_SIZE * u
        widest = max([text_width(label, size) for label, _ in rows] + [1.0])
        size *= min(1.0, (x1 - x0 - 2.6 * size) / widest)      # shrink to fit a narrow legend column
        swatch, gap, row = 2.0 * size, 0.6 * size, 1.9 * size
        y = y0 + 0.3 * row
        for label, kind in rows:
            gid, cy = _gid("legend", label), y + row / 2
            sx0, sx1, sy0 = x0, x0 + swatch, cy - 0.45 * size
            if isinstance(kind, State):
                lk = style.look(kind)
                self.add(Rectangle((sx0, sy0), swatch, 0.9 * size, facecolor=(*lk.color, lk.fill_alpha),
                                   edgecolor=lk.color, lw=self.pt(lk.width), linestyle=DASHES[lk.dash]),
                         gid, clip=False)
            elif kind == "ray":
                self.arrow((sx0, cy), (sx1, cy), style.RAY_COLOR, RAY_WIDTH, 0.6 * size / u, gid, clip=False)
            elif kind == "part":
                self.line((sx0, cy), (sx1, cy), style.RAY_PART_COLOR, PART_WIDTH, gid=gid, clip=False,
                          solid_capstyle="butt")
            elif kind == "hit":
                hit = d.ray is not None and (d.ray.hit is not None or not d.ray.point_query)
                self.marker(((sx0 + sx1) / 2, cy), 0.42 * size / u, style.HIT_COLOR if hit else style.RAY_COLOR,
                            gid, clip=False)
            elif kind == "plane":
                self.line((sx0, cy + 0.35 * size), (sx1, cy + 0.35 * size), style.PLANE_COLOR, 2.5, gid=gid,
                          clip=False)
                self.arrow(((sx0 + sx1) / 2, cy + 0.35 * size), ((sx0 + sx1) / 2, cy - 0.55 * size),
                           style.ARROW_COLOR, 2.0, 0.5 * size / u, gid + "-arrow", clip=False)
            else:
                self.text((sx0 + sx1) / 2, cy, "n", size / u, gid, ha="center", va="center",
                          bbox=dict(boxstyle="round,pad=0.25", facecolor=style.BACKGROUND, edgecolor=PENDING_COLOR,
                                    lw=self.pt(2.5), linestyle="dashed"))
            self.text(sx1 + gap, cy, label, size / u, gid + "-text", va="center")
            y += row
        y += 0.6 * row
        for key, name in COUNTER_NAMES.items():
            value = d.counters.get(key, 0)
            if value or key == "primitive_tests":
                self.text(x0, y, name, size / u, _gid("counter", name), va="top", color=style.GREY)
                self.text(x1, y, str(value), size / u, _gid("counter-value", name), va="top", ha="right", bold=True)
                y += 1.4 * size

    def words(self) -> None:
        """Title and step counter on top; narration (bold) and caption below the drawing, shrunk together."""
        f, u, d = self.frame, self.u, self.d
        w, h, margin = f.width, f.height, f.title_at[0]
        counter = f"step {d.step + 1} / {d.steps}" if d.steps else ""
        counter_w = text_width(counter, style.CAPTION_SIZE * u) if counter else 0.0
        room = w - 2 * margin - counter_w - 2 * style.CAPTION_SIZE * u
        if d.title:
            title = style.TITLE_SIZE * min(1.0, room / max(text_width(d.title, style.TITLE_SIZE * u, True), 1.0))
            self.text(*f.title_at, d.title, title, "title", va="top", bold=True)
        if counter:
            self.text(w - margin, f.title_at[1] + 0.55 * style.TITLE_SIZE * u, counter, style.CAPTION_SIZE,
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
                n_lines, c_lines = _cut(n_lines[:n_room], n_size * u, width, True), []
            c_top = max(f.caption_at[1], top + len(n_lines) * 1.25 * n_size * u + 0.3 * c_size * u) \
                if n_lines else top
            c_room = max(0, int((bottom - c_top) / (1.25 * c_size * u)))
            if len(c_lines) > c_room:
                c_lines = _cut(c_lines[:c_room], c_size * u, width) if c_room else []
        for k, line in enumerate(n_lines):
            self.text(margin, top + k * 1.25 * n_size * u, line, n_size, "narration", va="top", bold=True)
        for k, line in enumerate(c_lines):
            self.text(margin, c_top + k * 1.25 * c_size * u, line, c_size, "caption", va="top")


def _cut(lines: list[str], size_px: float, width: float, bold: bool = False) -> list[str]:
    """``lines`` with the last one shortened to end in an ellipsis within ``width``."""
    last = lines[-1]
    while last and text_width(last + " …", size_px, bold) > width:
        last = last.rsplit(" ", 1)[0] if " " in last else last[:-1]
    return lines[:-1] + [last + " …"]


def _volume_tiles(drawlist: DrawList) -> bool:
    """True when the volumes partition space (grid, octree, k-d, BSP) rather than bound shapes (BVH);
    the same test as viz.gl."""
    if not drawlist.volumes:
        return False
    if any(v.polygon for v in drawlist.volumes):
        return True
    lo = np.min([v.lo[:2] for v in drawlist.volumes], axis=0)
    hi = np.max([v.hi[:2] for v in drawlist.volumes], axis=0)
    leaves = [v for v in drawlist.volumes if v.leaf] or drawlist.volumes
    area = sum(float(np.prod(np.subtract(v.hi[:2], v.lo[:2]))) for v in leaves)
    return area >= TILE_TOLERANCE * float(np.prod(hi - lo))


def _clip_segment(a: np.ndarray, b: np.ndarray, rect: tuple[float, float, float, float]):
    """The part of segment ``a``-``b`` inside ``rect`` (Liang–Barsky), or None."""
    t0, t1, d = 0.0, 1.0, b - a
    for axis, lo, hi in ((0, rect[0], rect[2]), (1, rect[1], rect[3])):
        if abs(d[axis]) < 1e-12:
            if not lo <= a[axis] <= hi:
                return None
            continue
        u0, u1 = sorted(((lo - a[axis]) / d[axis], (hi - a[axis]) / d[axis]))
        t0, t1 = max(t0, u0), min(t1, u1)
    return (a + t0 * d, a + t1 * d) if t0 < t1 else None
