"""The drawing area of an SVG/PDF frame: volumes, split lines, shapes and the ray.

Painted element by element as :mod:`viz.gl.flat` paints them, with the sizes
and colours of :mod:`viz.drawlist.style`, so a vector frame matches the PNG frame.
"""

from __future__ import annotations

import numpy as np
from matplotlib.patches import Circle, Polygon, Rectangle

from viz.drawlist import style
from viz.drawlist.items import DrawList, State
from viz.drawlist.labels import LEADER_COLOR, LEADER_WIDTH, element_id, place_labels
from viz.vector.canvas import DASHES, Canvas, gid

FLAT_BOX = 8.0   # the least width of a drawn box, pixels at 1080p (a flat box is drawn thickened)


def paint_scene(c: Canvas) -> None:
    """Paint the drawing area of ``c``'s draw list: volumes, planes, shapes, then the ray."""
    paint_volumes(c)
    paint_planes(c)
    paint_shapes(c)
    paint_labels(c)
    paint_ray(c)


def paint_labels(c: Canvas) -> None:
    """Every label of the picture where :func:`viz.drawlist.labels.place_labels` put it, with its leader line."""
    names = {"shape": "shape-label", "plane": "plane-name", "volume": "volume-name"}
    for label in place_labels(c.d, c.frame):
        name = gid(names[label.kind], label.text)
        if label.leader is not None:
            c.line(label.leader[0], label.leader[1], LEADER_COLOR, LEADER_WIDTH, gid=name + "-leader", z=3.5)
        c.label(label.x, label.y, label.text, label.size / c.u, name, ha="center", va="center",
                bold=True, color=label.color, pending=label.pending)


def volume_tiles(drawlist: DrawList) -> bool:
    """True when the volumes partition space (grid, octree, k-d, BSP) rather than bound shapes (BVH)."""
    return bool(drawlist.volumes) and drawlist.tiles_space


def paint_volumes(c: Canvas) -> None:
    """Boxes and cells outlined and filled by state; nested BVH boxes drawn apart; BSP regions filled."""
    tiles = volume_tiles(c.d)
    max_depth = max((v.depth for v in c.d.volumes), default=0)
    fills = c.d.fills   # at most one fill over any point: nesting shows by outline weight
    for v in sorted(c.d.volumes, key=lambda v: v.depth):
        lk = style.look(v.state)
        filled = v.node in fills
        if v.polygon:   # a BSP region: a fill only (none if not filled); its lines are the planes
            if len(v.polygon) >= 3:
                _stated(c, c.add(Polygon(c.frame.to_pixels(np.array(v.polygon)), closed=True, lw=0,
                                         facecolor=(*lk.color, lk.fill_alpha if filled else 0.0)),
                                 gid("region", v.name), z=0.5 + 0.01 * v.depth), v.state)
            continue
        (ax, ay), (bx, by) = c.px(v.lo), c.px(v.hi)
        grow = 0.0 if tiles else (max_depth - v.depth) * style.NEST_GAP * c.u   # a parent around its children
        x, y, w, h = min(ax, bx) - grow, min(ay, by) - grow, abs(bx - ax) + 2 * grow, abs(by - ay) + 2 * grow
        thin = FLAT_BOX * c.u     # a flat box is drawn thickened, as the slide says to build it
        x, w = (x - (thin - w) / 2, thin) if w < thin else (x, w)
        y, h = (y - (thin - h) / 2, thin) if h < thin else (y, h)
        _stated(c, c.add(Rectangle((x, y), w, h, facecolor=(*lk.color, lk.fill_alpha if filled else 0.0),
                                   edgecolor=lk.color, lw=c.pt(lk.width), linestyle=DASHES[lk.dash],
                                   joinstyle="miter"), element_id("volume", v.name),
                                   z=1 + 0.01 * v.depth), v.state)


def paint_planes(c: Canvas) -> None:
    """Split lines (orange while tested) with the arrow toward their right side (numbers: :func:`paint_labels`)."""
    for p in c.d.planes:
        lk = style.look(p.state)
        color = lk.color if p.state is State.TESTING else style.PLANE_COLOR
        ends = clip_segment(c.px(p.a), c.px(p.b), c.frame.draw)
        if ends is None:
            continue
        a, b = ends
        _stated(c, c.line(a, b, color, max(lk.width, style.PLANE_WIDTH), lk.dash, gid("plane", p.name), z=2,
                          solid_capstyle="butt"), p.state)
        c.arrow(c.px(p.arrow_from), c.px(p.arrow_to), style.ARROW_COLOR, style.ARROW_WIDTH, style.ARROW_HEAD,
                gid("plane-arrow", p.name), z=2.1)


def paint_shapes(c: Canvas) -> None:
    """Segments, circles and polygons outlined and filled by state (letters: :func:`paint_labels`)."""
    for s in c.d.shapes:
        lk = style.look(s.state)
        g, lw, kind = s.geometry, c.pt(lk.width), s.geometry.get("kind")
        if kind == "segment":
            artist = c.line(c.px(g["a"]), c.px(g["b"]), lk.color, lk.width, lk.dash, gid("shape", s.label),
                            solid_capstyle="round")
        elif kind in ("circle", "sphere"):
            artist = c.add(Circle(tuple(c.px(g["center"])), float(g["radius"]) * c.frame.scale,
                                  facecolor=_shape_fill(lk), edgecolor=lk.color, lw=lw,
                                  linestyle=DASHES[lk.dash]), gid("shape", s.label), z=3)
        elif kind == "polygon":
            artist = c.add(Polygon(c.frame.to_pixels(np.array(g["points"])), closed=True,
                                   facecolor=_shape_fill(lk), edgecolor=lk.color, lw=lw,
                                   linestyle=DASHES[lk.dash], joinstyle="round"), gid("shape", s.label), z=3)
        else:
            continue
        _stated(c, artist, s.state)


def _stated(c: Canvas, artist: object, state: State) -> None:
    """Write ``state`` into the SVG group of ``artist`` as ``data-state`` (the draw list's own word)."""
    name = artist.get_gid() if artist is not None else None  # type: ignore[attr-defined]
    if name:
        c.attributes[name] = {"data-state": state.value}


def _shape_fill(lk: style.Look) -> tuple[float, float, float, float]:
    """A shape's fill, opaque (its legend colour even over a filled box), or none."""
    return (*style.fill_color(lk), 1.0) if lk.fill_alpha > 0 else (0.0, 0.0, 0.0, 0.0)


def paint_ray(c: Canvas) -> None:
    """The ray thin with its head at the view's edge, the part under test thick, the closest hit."""
    r = c.d.ray
    if r is None:
        return
    if r.point_query:
        c.marker(c.px(r.origin), style.HIT_RADIUS, style.HIT_COLOR if r.hit is not None else style.RAY_COLOR,
                 "query-point")
        return
    o, e = c.px(r.origin), c.px(r.end)
    c.arrow(o, e, style.RAY_COLOR, style.RAY_WIDTH, style.ARROW_HEAD, "ray", z=4)
    if r.part is not None:
        c.line(c.px(r.part[0]), c.px(r.part[1]), style.RAY_PART_COLOR, style.RAY_PART_WIDTH, gid="ray-part",
               z=4.5, solid_capstyle="butt")
    c.add(Circle(tuple(o), style.RAY_ORIGIN_RADIUS * c.u, facecolor=style.RAY_COLOR, edgecolor="none"),
          "ray-origin", z=4.6)
    if r.hit is not None:
        c.marker(c.px(r.hit), style.HIT_RADIUS, style.HIT_COLOR, "closest-hit")


def clip_segment(a: np.ndarray, b: np.ndarray,
                 rect: tuple[float, float, float, float]) -> tuple[np.ndarray, np.ndarray] | None:
    """The part of segment ``a``-``b`` inside ``rect`` ``(x0, y0, x1, y1)`` (Liang–Barsky), or None."""
    t0, t1, d = 0.0, 1.0, b - a
    for axis, lo, hi in ((0, rect[0], rect[2]), (1, rect[1], rect[3])):
        if abs(d[axis]) < 1e-12:
            if not lo <= a[axis] <= hi:
                return None
            continue
        u0, u1 = sorted(((lo - a[axis]) / d[axis], (hi - a[axis]) / d[axis]))
        t0, t1 = max(t0, u0), min(t1, u1)
    return (a + t0 * d, a + t1 * d) if t0 < t1 else None
