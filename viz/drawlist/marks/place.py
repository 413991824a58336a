"""Marks in pixels: ``mark_glyphs(drawlist, layout)`` draws every mark of a draw list as glyphs.

World points go to pixels with the frame's own map (``layout.to_pixels`` in
2D, the 3D frame's projection in 3D).  Each mark is one group ``mark-<name>``
(with ``data-state`` where it has a state).  Labels are at least
:data:`LABEL_SIZE` pixels high at 1080p and placed one by one, in the order
of the marks: each at the first spot around its anchor that stays inside the
picture and overlaps none of the shapes' labels, the hit marker, nor a label
placed before it.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Callable

import numpy as np

from viz.drawlist import style
from viz.drawlist.glyphs import BoxPx, Disc, Glyphs, Label, Polyline, Rect, label_box, measure, overlaps
from viz.drawlist.marks.image import image_panel
from viz.drawlist.marks.kinds import (AreaMark, BandMark, DimensionMark, GridMark, ImageMark, Mark, PointMark,
                                      TickMark, VectorMark)

if TYPE_CHECKING:
    from viz.drawlist.items import DrawList
    from viz.drawlist.layout import Layout

#: Label height in pixels at 1080p: a shape's label is at least 28 px (issue 13).
LABEL_SIZE = 28.0
#: Stroke widths, arrowheads, dots and ticks, in pixels at 1080p.
LINE = 3.0
HEAD = 18.0
DOT = 6.0
TICK = 22.0
#: The colour of each role.
COLORS = {"normal": style.PLANE_COLOR, "vector": style.RAY_COLOR, "t": style.HIT_COLOR, "min_t": style.HIT_COLOR,
          "bv_t": style.BLUE, "alpha": style.BLUE, "beta": style.PURPLE, "gamma": style.YELLOW}
#: A sub-triangle is filled with its colour lightened this much towards white, opaque: one colour, not a blend.
AREA_TINT = 0.45


def _tint(color: tuple[float, float, float]) -> tuple[float, float, float]:
    return tuple((1 - AREA_TINT) * c + AREA_TINT for c in color)  # type: ignore[return-value]

Project = Callable[[object], np.ndarray]


def projector(dl: "DrawList", lay: "Layout", project: Project | None = None) -> Project:
    """World ``(n, dim)`` points to pixel ``(n, 2)`` points, as the frame draws them: ``lay.to_pixels`` in 2D;
    in 3D the frame's own projection, which the 3D renderer passes (``viz.gl.camera.Projection``)."""
    if project is not None:
        return project
    if dl.dim != 2:
        raise ValueError("3D marks need the frame's projection (mark_glyphs(drawlist, layout, project))")
    return lambda points: lay.to_pixels(np.asarray(points, dtype=float).reshape(-1, 2))


def _unit(v: np.ndarray) -> np.ndarray:
    return v / max(float(np.hypot(*v)), 1e-9)


class Placer:
    """Labels placed one by one, clear of ``avoid`` boxes and of each other, inside ``inside``."""

    def __init__(self, avoid: list[BoxPx], inside: BoxPx, size: float) -> None:
        self.placed = list(avoid)
        self.inside = inside
        self.size = size

    def place(self, text: str, anchor: np.ndarray, prefer: np.ndarray | None, group: str,
              color: tuple[float, float, float] = style.TEXT, centred: bool = False) -> Label:
        """The label ``text`` near pixel ``anchor``: tried towards ``prefer`` first (on ``anchor`` if ``centred``)."""
        probe = Label(text, 0.0, 0.0, self.size, color, "mm", halo=True, group=group)
        x0, y0, x1, y1 = label_box(probe)
        w, h = x1 - x0, y1 - y0
        gap = 0.35 * self.size
        directions = [np.array([dx, dy], float) for dx, dy in
                      ((1, -1), (1, 0), (0, -1), (-1, -1), (-1, 0), (1, 1), (0, 1), (-1, 1))]
        if prefer is not None:
            p = _unit(np.asarray(prefer, float))
            directions.sort(key=lambda d: -float(np.dot(_unit(d), p)))
        spots = [np.asarray(anchor, float)] if centred else []
        for ring in (1.0, 2.0, 3.5, 5.5, 8.0):
            spots += [anchor + d * (np.array([w / 2, h / 2]) + gap * ring) for d in directions]
        best: tuple[float, Label, BoxPx] | None = None
        for spot in spots:
            label = Label(text, float(spot[0]), float(spot[1]), self.size, color, "mm", halo=True, group=group)
            box = label_box(label)
            outside = max(self.inside[0] - box[0], box[2] - self.inside[2], self.inside[1] - box[1],
                          box[3] - self.inside[3], 0.0)
            hits = sum(overlaps(box, other) for other in self.placed)
            if not outside and not hits:
                self.placed.append(box)
                return label
            score = 1000.0 * outside + hits   # else the spot that leaves the picture least, then overlaps least
            if best is None or score < best[0]:
                best = (score, label, box)
        assert best is not None
        self.placed.append(best[2])
        return best[1]


def occupied(dl: "DrawList", lay: "Layout", project: Project) -> list[BoxPx]:
    """The pixel boxes marks' labels keep clear of: the shapes' and volumes' labels, the ray and the hit marker."""
    from viz.drawlist.labels import shape_label_at

    u = lay.unit
    size = style.LABEL_SIZE * u
    boxes: list[BoxPx] = []
    for s in dl.shapes:
        if not s.label:
            continue
        if dl.dim == 2:
            x, y = shape_label_at(s, lay, size)
        elif s.label_at:
            x, y = project([s.label_at])[0]
        else:
            continue
        boxes.append(label_box(Label(s.label, float(x), float(y), size, anchor="mm", bold=True)))
    if dl.dim == 2 and len(dl.volumes) <= 64:   # the volumes' names, at their top-left corners
        deepest = max((v.depth for v in dl.volumes), default=0)
        name_size = style.LEGEND_SIZE * u
        for v in dl.volumes:
            if v.polygon or not v.name or (dl.tiles_space and not v.leaf):
                continue
            grow = 0.0 if dl.tiles_space else (deepest - v.depth) * style.NEST_GAP * u
            x, y = lay.to_pixels(np.array([[v.lo[0], v.hi[1]]]))[0] - grow + 0.35 * name_size
            boxes.append((x, y, x + measure(v.name, name_size, bold=True), y + 1.05 * name_size))
    if dl.ray is not None and not dl.ray.point_query:   # the ray's line, as a row of small boxes
        a, b = project([dl.ray.origin, dl.ray.end])
        steps = max(2, int(np.hypot(*(b - a)) / (8 * u)))
        half = 2.0 * u
        boxes += [(x - half, y - half, x + half, y + half) for x, y in np.linspace(a, b, steps)]
    if dl.ray is not None and dl.ray.hit is not None:
        (x, y), r = project([dl.ray.hit])[0], (style.HIT_RADIUS + style.MARKER_EDGE + 2) * u
        boxes.append((x - r, y - r, x + r, y + r))
    return boxes


def mark_glyphs(dl: "DrawList", lay: "Layout", project: Project | None = None) -> Glyphs:
    """Every mark of ``dl`` as glyphs in ``lay``'s pixels.

    Parameters
    ----------
    dl : DrawList
    lay : Layout
        The picture's layout (its ``draw`` rectangle, ``unit`` and, in 2D, ``to_pixels``).
    project : callable, optional
        3D only: world ``(n, 3)`` points to pixels ``(n, 2)``, the frame's projection
        (``lambda p: camera_3d(dl, lay).project(p)[0]``).
    """
    glyphs = Glyphs()
    if not dl.marks:
        return glyphs
    project = projector(dl, lay, project)
    u = lay.unit
    placer = Placer(occupied(dl, lay, project), lay.draw, LABEL_SIZE * u)
    for mark in dl.marks:   # each mark's lines, then its labels: one SVG group each
        gid = glyphs.group(f"mark-{mark.name}", **({"data_state": mark.state.value}
                                                   if getattr(mark, "state", None) is not None else {}))
        for label in _draw(mark, gid, glyphs, placer, project, lay):
            glyphs.add(label)
    return glyphs


def _draw(mark: Mark, gid: str, g: Glyphs, placer: Placer, project: Project, lay: "Layout") -> list[Label]:
    """Add ``mark``'s lines to ``g``; return its labels (placed)."""
    u = lay.unit
    if isinstance(mark, PointMark):
        (p,) = project([mark.at])
        if mark.dot:
            g.add(Disc(float(p[0]), float(p[1]), DOT * u, fill=style.TEXT, group=gid))
        prefer = np.array([1.0, -1.0])
        if mark.toward:
            prefer = project([np.asarray(mark.at) + 1e-3 * np.asarray(mark.toward)])[0] - p
        return [placer.place(mark.label, p, prefer, gid, centred=not mark.dot and not mark.toward)]
    if isinstance(mark, VectorMark):
        a, b = project([mark.start, mark.end])
        color = COLORS[mark.role]
        _arrow(g, a, b, color, u, gid, (LINE + 1.5 if mark.role == "vector" else LINE) * u)
        if mark.role == "normal":   # beyond its tip
            return [placer.place(mark.label, b, b - a, gid, color)]
        side = _unit(np.array([(b - a)[1], -(b - a)[0]]))   # beside it (a direction lies on its ray)
        side = side if side[1] < 0 or (side[1] == 0 and side[0] < 0) else -side
        return [placer.place(mark.label, (a + 2 * b) / 3, side, gid, color)]
    if isinstance(mark, TickMark):
        (p,) = project([mark.at])
        ahead = project([np.asarray(mark.at) + 1e-3 * np.asarray(mark.along)])[0] - p
        across = _unit(np.array([-ahead[1], ahead[0]]))
        if across[1] > 0:
            across = -across   # up the screen
        color = COLORS[mark.role]
        g.add(Polyline((_pt(p - across * TICK * u), _pt(p + across * TICK * u)), color, 1.5 * LINE * u, group=gid))
        side = across if mark.role != "bv_t" else -across   # bv_t below the ray, t and min_t above it
        return [placer.place(mark.label, p + side * TICK * u, side, gid, color)]
    if isinstance(mark, AreaMark):
        corners = project(mark.corners)
        color = COLORS[mark.role]
        g.add(Polyline(tuple(_pt(c) for c in corners), color, 3.0 * u, "dashed" if mark.negative else "solid",
                       closed=True, fill=_tint(color), group=gid))
        return [placer.place(mark.label, corners.mean(axis=0), None, gid, style.TEXT, centred=True)]
    if isinstance(mark, DimensionMark):
        a, b = project([mark.a, mark.b])
        across = _unit(np.array([-(b - a)[1], (b - a)[0]]))
        g.add(Polyline((_pt(a), _pt(b)), style.TEXT, 2.0 * u, group=gid))
        for end in (a, b):
            g.add(Polyline((_pt(end - across * 10 * u), _pt(end + across * 10 * u)), style.TEXT, 2.0 * u, group=gid))
        return [placer.place(mark.label, (a + b) / 2, across if across[1] > 0 else -across, gid)]
    if isinstance(mark, BandMark):
        return _band(mark, gid, g, placer, project, u)
    if isinstance(mark, GridMark):
        return _grid(mark, gid, g, placer, project, u)
    if isinstance(mark, ImageMark):
        g.extend(image_panel(mark, lay, gid))
        return []
    return []


def _pt(p: np.ndarray) -> tuple[float, float]:
    return float(p[0]), float(p[1])


def _arrow(g: Glyphs, a: np.ndarray, b: np.ndarray, color: tuple, u: float, gid: str, width: float) -> None:
    """A shaft ``width`` pixels wide from ``a`` to the base of a filled head at ``b`` (the same in every painter)."""
    d = _unit(b - a)
    head = min(HEAD * u, 0.6 * float(np.hypot(*(b - a))))
    base = b - d * head
    side = np.array([-d[1], d[0]]) * head * 0.45
    g.add(Polyline((_pt(a), _pt(base)), color, width, group=gid))
    g.add(Polyline((_pt(b), _pt(base + side), _pt(base - side)), color, 1.0 * u, closed=True, fill=color, group=gid))


def _times(factor: float) -> str:
    """An exaggeration factor as a power of ten (``10⁹``)."""
    power = int(math.floor(math.log10(max(factor, 1.0))))
    if power <= 2:
        return f"{factor:.0f}"
    return "10" + str(power).translate(str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹"))


def _band(mark: BandMark, gid: str, g: Glyphs, placer: Placer, project: Project, u: float) -> list[Label]:
    """A flat box drawn ``exaggerate`` pixels thick across its thin axis, with a dimension bar and its label."""
    lo, hi = np.asarray(mark.lo, float), np.asarray(mark.hi, float)
    a, b = project([lo, hi])
    real = abs(float((b - a)[0 if mark.axis == 0 else 1]))
    half = mark.exaggerate * u / 2
    x0, x1, y0, y1 = min(a[0], b[0]), max(a[0], b[0]), min(a[1], b[1]), max(a[1], b[1])
    mid = ((x0 + x1) / 2, (y0 + y1) / 2)
    if mark.axis == 0:
        x0, x1 = mid[0] - half, mid[0] + half
    else:
        y0, y1 = mid[1] - half, mid[1] + half
    color = style.VERMILLION
    g.add(Rect(x0, y0, x1, y1, fill=color, fill_alpha=0.18, stroke=color, width=1.5 * u, dash="dashed", group=gid))
    if not mark.labelled:
        return []
    end = np.array([x1 + 12 * u, y0]) if mark.axis == 1 else np.array([x0, y0 - 12 * u])
    if mark.axis == 1:   # the bar across the band (vertical), just past its right end; the label below the band
        g.add(Polyline(((end[0], y0), (end[0], y1)), color, 2.0 * u, group=gid))
        for y in (y0, y1):
            g.add(Polyline(((end[0] - 6 * u, y), (end[0] + 6 * u, y)), color, 2.0 * u, group=gid))
        anchor, prefer = np.array([mid[0], y1]), np.array([0.0, 1.0])
    else:   # the bar across it (horizontal), just above its top; the label to its right
        g.add(Polyline(((x0, end[1]), (x1, end[1])), color, 2.0 * u, group=gid))
        for x in (x0, x1):
            g.add(Polyline(((x, end[1] - 6 * u), (x, end[1] + 6 * u)), color, 2.0 * u, group=gid))
        anchor, prefer = np.array([x1, mid[1]]), np.array([1.0, 0.0])
    text = mark.label.replace("{times}", _times(2 * half / max(real, 1e-30)))
    return [placer.place(text, anchor, prefer, gid, color)]


def _grid(mark: GridMark, gid: str, g: Glyphs, placer: Placer, project: Project, u: float) -> list[Label]:
    """The image plane: its pixel grid, the current pixel filled."""
    tl, tr, br, bl = (np.asarray(c, float) for c in mark.corners)

    def at(s: float, r: float) -> np.ndarray:   # s across (0 left .. 1 right), r down (0 top .. 1 bottom)
        return (1 - r) * ((1 - s) * tl + s * tr) + r * ((1 - s) * bl + s * br)

    def cell(i: int, j: int) -> tuple[tuple[float, float], ...]:
        corners = [at(i / mark.columns, j / mark.rows), at((i + 1) / mark.columns, j / mark.rows),
                   at((i + 1) / mark.columns, (j + 1) / mark.rows), at(i / mark.columns, (j + 1) / mark.rows)]
        return tuple(_pt(p) for p in project(corners))

    for k, rgb in enumerate(mark.colors):   # the pixels cast so far, in their colours
        j, i = divmod(k, mark.columns)
        g.add(Polyline(cell(i, j), None, 0.0, closed=True, fill=tuple(c / 255 for c in rgb), group=gid))  # type: ignore[arg-type]
    if mark.current is not None:
        g.add(Polyline(cell(*mark.current), style.ORANGE, 4.0 * u, closed=True, group=gid))
    for k in range(mark.columns + 1):
        a, b = project([at(k / mark.columns, 0.0), at(k / mark.columns, 1.0)])
        g.add(Polyline((_pt(a), _pt(b)), style.GREY, 1.5 * u, group=gid))
    for k in range(mark.rows + 1):
        a, b = project([at(0.0, k / mark.rows), at(1.0, k / mark.rows)])
        g.add(Polyline((_pt(a), _pt(b)), style.GREY, 1.5 * u, group=gid))
    corner = project([at(0.0, 0.0)])[0]
    return [placer.place(mark.label, corner, np.array([-1.0, -0.3]), gid)]
