"""The 2D painter: a draw list's volumes, split lines, shapes and ray as flat triangles.

:func:`paint_scene` fills a :class:`~viz.gl.tessellate.Batch` in painter's
order (fills, outlines and names, split lines, shapes, the ray) and collects
the labels as :class:`~viz.gl.text.Text` items, in the pixel space of the
frame's :class:`~viz.drawlist.layout.Layout`.
"""

from __future__ import annotations

import numpy as np

from viz.drawlist import style
from viz.drawlist.items import DrawList, PlaneItem, ShapeItem, State
from viz.gl.tessellate import Batch, arrow, circle_points, discs, fill_triangles, marker, rgba, stroke
from viz.gl.text import Text, text_box, text_width
from viz.drawlist.labels import free_spot, plane_label_at, shape_label_at
from viz.drawlist.layout import Layout


def volume_tiles(dl: DrawList) -> bool:
    """True when the volumes partition space (grid, octree, k-d, BSP) rather than bound shapes (BVH)."""
    return bool(dl.volumes) and dl.tiles_space


def paint_scene(dl: DrawList, lay: Layout, batch: Batch, texts: list[Text]) -> None:
    """Paint the 2D ``dl`` into ``batch`` and append its labels to ``texts``.

    Parameters
    ----------
    dl : DrawList
        A 2D draw list.
    lay : Layout
        The frame's layout: the world-to-pixel map and the unit of style sizes.
    batch : Batch
        Receives the triangles, bottom first.
    texts : list of Text
        Receives the names of volumes, shapes and split lines.
    """
    u = lay.unit
    px = lay.to_pixels
    tiles = volume_tiles(dl)
    max_depth = max((v.depth for v in dl.volumes), default=0)
    outlines = []
    for v in sorted(dl.volumes, key=lambda v: v.depth):
        lk = style.look(v.state)
        if v.polygon:
            corners = px(np.asarray(v.polygon))
        else:
            (x0, y1), (x1, y0) = px(np.array([v.lo[:2], v.hi[:2]]))
            grow = 0.0 if tiles else (max_depth - v.depth) * style.NEST_GAP * u
            x0, y0, x1, y1 = x0 - grow, y0 - grow, x1 + grow, y1 + grow
            corners = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
            outlines.append((v, corners))
        if lk.fill_alpha > 0 and (not tiles or v.leaf or v.state is State.TESTING):
            batch.add(fill_triangles(corners), rgba(lk.color, lk.fill_alpha))
    for s in dl.shapes:
        lk = style.look(s.state)
        if lk.fill_alpha > 0 and s.geometry["kind"] in ("circle", "polygon"):
            batch.add(fill_triangles(_shape_outline(s.geometry, lay)), rgba(lk.color, lk.fill_alpha))
    pending = {v.node for v in dl.volumes if v.pending}   # on the stack, to visit later
    labels = [_shape_label(s, lay) for s in dl.shapes if s.label] + \
        [_plane_label(p, lay, p.node in pending) for p in dl.planes]
    placed = [text_box(t) for t in labels]
    for v, corners in outlines:
        lk = style.look(v.state)
        batch.add(stroke(corners, lk.width * u, lk.dash, closed=True), rgba(lk.color))
        # Partitions name their leaves only: inner cells share corners with them (k-d ones have split lines).
        if v.name and len(outlines) <= 64 and (v.leaf or not tiles):
            size = style.LEGEND_SIZE * u
            x, y = corners[0] + 0.35 * size
            y = free_spot(placed, x, y, text_width(v.name, size, True), 1.05 * size)
            texts.append(Text(v.name, (x, y), size, style.TEXT, "la", True, pending=v.pending))
        elif v.name and len(outlines) <= 64 and not dl.planes:   # an inner octree cell: its top-right corner,
            size = style.LEGEND_SIZE * u                          # below the inner cells around it there
            row = sum(1 for o, _ in outlines if not o.leaf and o.depth < v.depth and o.hi[:2] == v.hi[:2])
            x, y = corners[1] + np.array([-0.35, 0.35 + 1.1 * row]) * size
            texts.append(Text(v.name, (x, y), size, style.TEXT, "ra", True, pending=v.pending))
    for p in dl.planes:
        lk = style.look(p.state)
        color = lk.color if p.state is State.TESTING else style.PLANE_COLOR
        a, b = px(np.array([p.a[:2], p.b[:2]]))
        batch.add(stroke(np.array([a, b]), max(lk.width, style.PLANE_WIDTH) * u, lk.dash), rgba(color))
        f, t = px(np.array([p.arrow_from[:2], p.arrow_to[:2]]))
        batch.add(arrow(f, t, style.ARROW_WIDTH * u, style.ARROW_HEAD * u), rgba(style.ARROW_COLOR))
    for s in dl.shapes:
        lk = style.look(s.state)
        g = s.geometry
        if g["kind"] == "segment":
            batch.add(stroke(px(np.array([g["a"], g["b"]])), lk.width * u, lk.dash), rgba(lk.color))
        else:
            batch.add(stroke(_shape_outline(g, lay), lk.width * u, lk.dash, closed=True,
                             joints=g["kind"] != "circle"), rgba(lk.color))
    texts += labels
    _paint_ray(dl, lay, batch)


def _plane_label(p: PlaneItem, lay: Layout, pending: bool = False) -> Text:
    """A split line's number near its second end, on the side away from its arrow."""
    a, b, f, t = lay.to_pixels(np.array([p.a[:2], p.b[:2], p.arrow_from[:2], p.arrow_to[:2]]))
    size = style.LABEL_SIZE * lay.unit
    where = plane_label_at(a, b, f, t, size)
    return Text(p.name, (float(where[0]), float(where[1])), size, style.PLANE_COLOR, "mm", True, pending=pending)


def _shape_outline(g: dict, lay: Layout) -> np.ndarray:
    """A circle's or polygon's outline in pixels, ``(n, 2)``."""
    if g["kind"] == "circle":
        return circle_points(lay.to_pixels(np.array(g["center"][:2]))[0], g["radius"] * lay.scale)
    return lay.to_pixels(np.asarray(g["points"]))


def _shape_label(s: ShapeItem, lay: Layout) -> Text:
    """A shape's letter: inside big circles/polygons, beside segments and small shapes."""
    size = style.LABEL_SIZE * lay.unit
    return Text(s.label, shape_label_at(s, lay, size), size, style.TEXT, "mm", True)


def _paint_ray(dl: DrawList, lay: Layout, batch: Batch) -> None:
    """The ray with its head at the view's edge, the part under test, the origin and the closest hit."""
    ray, u = dl.ray, lay.unit
    if ray is None:
        return
    if ray.point_query:
        p = lay.to_pixels(np.asarray(ray.origin[:2]))[0]
        color = style.HIT_COLOR if ray.hit is not None else style.RAY_COLOR
        marker(batch, p, style.HIT_RADIUS * u, color, u)
        return
    o, e = lay.to_pixels(np.array([ray.origin[:2], ray.end[:2]]))
    batch.add(arrow(o, e, style.RAY_WIDTH * u, style.ARROW_HEAD * u), rgba(style.RAY_COLOR))
    if ray.part is not None:
        a, b = lay.to_pixels(np.array([ray.part[0][:2], ray.part[1][:2]]))
        batch.add(stroke(np.array([a, b]), style.RAY_PART_WIDTH * u), rgba(style.RAY_PART_COLOR))
    batch.add(discs(o, style.RAY_ORIGIN_RADIUS * u), rgba(style.RAY_COLOR))
    if ray.hit is not None:
        marker(batch, lay.to_pixels(np.asarray(ray.hit[:2]))[0], style.HIT_RADIUS * u, style.HIT_COLOR, u)
