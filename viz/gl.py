"""The OpenGL renderer of a draw list: moderngl, offscreen through EGL.

``FrameRenderer().render(drawlist, size)`` draws one frame into a 4x MSAA
framebuffer, resolves it and reads it back as a Pillow RGBA image; text
(labels, legend, title, narration, caption, step counter) is drawn with
Pillow on top.  Nothing relies on ``glLineWidth``: strokes are tessellated on
the CPU into triangles (2D), or widened into screen-space quads by a geometry
shader (3D), so widths are exact at any size up to 3840x2160.

The framebuffer holds premultiplied colour (at an antialiased edge the
resolved colour is scaled by its coverage); transparent frames are
un-premultiplied before they leave, so PNGs carry straight alpha and no dark
fringes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from viz import style
from viz.drawlist import STATE_CODES, DrawList, State
from viz.layout import Layout, layout

MIN_SIZE = (16, 16)
MAX_SIZE = (3840, 2160)
RGBA = tuple[float, float, float, float]

_VERTEX_2D = """
#version 330
uniform vec2 u_size;
in vec2 in_pos;
in vec4 in_color;
out vec4 v_color;
void main() {
    gl_Position = vec4(in_pos.x / u_size.x * 2.0 - 1.0, 1.0 - in_pos.y / u_size.y * 2.0, 0.0, 1.0);
    v_color = in_color;
}
"""
_FRAGMENT_2D = """
#version 330
in vec4 v_color;
out vec4 f_color;
void main() { f_color = v_color; }
"""
_VERTEX_MESH = """
#version 330
uniform mat4 u_mvp;
in vec3 in_pos;
in vec3 in_normal;
in vec3 in_color;
out vec3 v_normal;
out vec3 v_color;
void main() {
    gl_Position = u_mvp * vec4(in_pos, 1.0);
    v_normal = in_normal;
    v_color = in_color;
}
"""
_FRAGMENT_MESH = """
#version 330
uniform vec3 u_key;     // towards the key light
uniform vec3 u_fill;    // towards the fill light
in vec3 v_normal;
in vec3 v_color;
out vec4 f_color;
void main() {
    vec3 n = normalize(v_normal);
    float light = 0.32 + 0.72 * abs(dot(n, u_key)) + 0.10 * abs(dot(n, u_fill));  // two-sided Lambert
    f_color = vec4(min(v_color * light, vec3(1.0)), 1.0);
}
"""
_VERTEX_LINE = """
#version 330
uniform mat4 u_mvp;
uniform float u_bias;
in vec3 in_pos;
in vec4 in_color;
in float in_width;
in float in_dash;
in float in_bias;     // pulls a line towards the camera: later lines win over coincident ones
out vec4 g_color;
out float g_width;
out float g_dash;
void main() {
    gl_Position = u_mvp * vec4(in_pos, 1.0);
    gl_Position.z -= (u_bias + in_bias) * gl_Position.w;
    g_color = in_color;
    g_width = in_width;
    g_dash = in_dash;
}
"""
_GEOMETRY_LINE = """
#version 330
layout(lines) in;
layout(triangle_strip, max_vertices = 4) out;
uniform vec2 u_viewport;
in vec4 g_color[];
in float g_width[];
in float g_dash[];
out vec4 v_color;
noperspective out float v_s;
flat out float v_dash;
flat out float v_width;
void main() {
    vec4 a = gl_in[0].gl_Position;
    vec4 b = gl_in[1].gl_Position;
    const float eps = 1e-5;
    if (a.w < eps && b.w < eps) return;
    if (a.w < eps) a = mix(a, b, (eps - a.w) / (b.w - a.w));
    else if (b.w < eps) b = mix(b, a, (eps - b.w) / (a.w - b.w));
    vec2 pa = a.xy / a.w * 0.5 * u_viewport;
    vec2 pb = b.xy / b.w * 0.5 * u_viewport;
    vec2 d = pb - pa;
    float len = length(d);
    d = len > 1e-6 ? d / len : vec2(1.0, 0.0);
    float h = 0.5 * g_width[0];
    vec2 n = vec2(-d.y, d.x) * h;
    vec2 e = d * h;
    vec2 to_ndc = 2.0 / u_viewport;
    v_color = g_color[0]; v_dash = g_dash[0]; v_width = g_width[0];
    v_s = -h; gl_Position = vec4(a.xy + (n - e) * to_ndc * a.w, a.zw); EmitVertex();
    v_s = -h; gl_Position = vec4(a.xy + (-n - e) * to_ndc * a.w, a.zw); EmitVertex();
    v_s = len + h; gl_Position = vec4(b.xy + (n + e) * to_ndc * b.w, b.zw); EmitVertex();
    v_s = len + h; gl_Position = vec4(b.xy + (-n + e) * to_ndc * b.w, b.zw); EmitVertex();
    EndPrimitive();
}
"""
_FRAGMENT_LINE = """
#version 330
in vec4 v_color;
noperspective in float v_s;
flat in float v_dash;
flat in float v_width;
out vec4 f_color;
void main() {
    if (v_dash > 0.5) {
        float on = v_dash > 1.5 ? max(1.6 * v_width, 3.0) : max(4.0 * v_width, 6.0);
        float off = v_dash > 1.5 ? 1.4 * on : max(2.5 * v_width, 4.0);
        if (mod(max(v_s, 0.0), on + off) > on) discard;
    }
    f_color = v_color;
}
"""

_DASH_CODES = {"solid": 0.0, "dashed": 1.0, "dotted": 2.0}
_TILE_TOLERANCE = 0.99   # leaves covering this much of their bounds make a partition (grid, k-d, BSP)
_MAX_EDGE_TRIANGLES = 200   # meshes up to this size get their edges drawn
_UNTESTED_MESH = style.LIGHT_GREY


def _rgba(color: tuple[float, ...], alpha: float = 1.0) -> RGBA:
    return (float(color[0]), float(color[1]), float(color[2]), float(alpha))


def _check_size(size: tuple[int, int]) -> tuple[int, int]:
    try:
        width, height = (int(v) for v in size)
    except (TypeError, ValueError):
        raise ValueError(f"size must be (width, height), got {size!r}") from None
    if not (MIN_SIZE[0] <= width <= MAX_SIZE[0] and MIN_SIZE[1] <= height <= MAX_SIZE[1]):
        raise ValueError(f"frame size {width}x{height} is outside {MIN_SIZE[0]}..{MAX_SIZE[0]} x "
                         f"{MIN_SIZE[1]}..{MAX_SIZE[1]}")
    return width, height


# ---------------------------------------------------------------- tessellation (pixel space, y down)

def _segment_quads(p0: np.ndarray, p1: np.ndarray, width: float) -> np.ndarray:
    """Two triangles per segment ``p0[i] -> p1[i]``: ``(6k, 2)`` corners."""
    d = p1 - p0
    length = np.hypot(d[:, 0], d[:, 1])
    keep = length > 1e-9
    p0, p1, d, length = p0[keep], p1[keep], d[keep], length[keep]
    n = np.column_stack([-d[:, 1], d[:, 0]]) * (0.5 * width / length)[:, None]
    a, b, c, e = p0 + n, p0 - n, p1 + n, p1 - n
    return np.stack([a, b, c, c, b, e], axis=1).reshape(-1, 2)


def _discs(centers: np.ndarray, radius: float, segments: int | None = None) -> np.ndarray:
    """Filled discs as triangle fans: ``(3 * segments * k, 2)`` corners."""
    centers = np.asarray(centers, dtype=float).reshape(-1, 2)
    n = segments or int(np.clip(radius * 2.0, 8, 96))
    angles = np.linspace(0.0, 2 * np.pi, n + 1)
    ring = radius * np.column_stack([np.cos(angles), np.sin(angles)])
    c = np.broadcast_to(centers[:, None, :], (len(centers), n, 2))
    tris = np.stack([c, centers[:, None, :] + ring[None, :-1], centers[:, None, :] + ring[None, 1:]], axis=2)
    return tris.reshape(-1, 2)


def _circle_points(center: np.ndarray, radius: float) -> np.ndarray:
    """A circle of ``radius`` pixels as a closed-by-implication polygon (64+ corners)."""
    n = int(np.clip(2 * np.pi * radius / 3.0, 64, 720))
    angles = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    return np.asarray(center, float) + radius * np.column_stack([np.cos(angles), np.sin(angles)])


def _is_convex(points: np.ndarray) -> bool:
    d = np.roll(points, -1, axis=0) - points
    cross = d[:, 0] * np.roll(d[:, 1], -1) - d[:, 1] * np.roll(d[:, 0], -1)
    return bool(np.all(cross >= -1e-9) or np.all(cross <= 1e-9))


def _fill_triangles(points: np.ndarray) -> np.ndarray:
    """A polygon's interior: a fan when convex, ear clipping otherwise."""
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(points) < 3:
        return np.zeros((0, 2))
    if _is_convex(points):
        first = np.broadcast_to(points[0], (len(points) - 2, 2))
        return np.stack([first, points[1:-1], points[2:]], axis=1).reshape(-1, 2)
    return _ear_clip(points)


def _ear_clip(points: np.ndarray) -> np.ndarray:
    """Ear clipping of a simple polygon (small polygons only: O(n^2) Python)."""
    area = 0.5 * float(np.sum(points[:, 0] * np.roll(points[:, 1], -1) - np.roll(points[:, 0], -1) * points[:, 1]))
    order = list(range(len(points))) if area > 0 else list(range(len(points)))[::-1]
    tris = []

    def cross(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
        return float((a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]))

    guard = 0
    while len(order) > 3 and guard < 10 * len(points):
        guard += 1
        for k in range(len(order)):
            i, j, m = order[k - 1], order[k], order[(k + 1) % len(order)]
            a, b, c = points[i], points[j], points[m]
            if cross(a, b, c) <= 0:
                continue
            inside = any(cross(a, b, points[q]) > 0 and cross(b, c, points[q]) > 0 and cross(c, a, points[q]) > 0
                         for q in order if q not in (i, j, m))
            if not inside:
                tris.append((a, b, c))
                del order[k]
                break
        else:
            break
    if len(order) >= 3:
        tris += [(points[order[0]], points[order[k]], points[order[k + 1]]) for k in range(1, len(order) - 1)]
    return np.asarray(tris, dtype=float).reshape(-1, 2)


def _stroke(points: np.ndarray, width: float, dash: str = "solid", closed: bool = False,
            joints: bool = True) -> np.ndarray:
    """A polyline of ``width`` pixels as triangles; dashes by splitting segments."""
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    if closed:
        points = np.vstack([points, points[:1]])
    step = np.hypot(*np.diff(points, axis=0).T)
    points = np.vstack([points[:1], points[1:][step > 1e-9]])
    if len(points) < 2:
        return np.zeros((0, 2))
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(points, axis=0).T))])
    total = s[-1]
    if dash == "dotted":
        dot = max(1.6 * width, 3.0)
        period = 2.4 * dot
        count = max(int(total // period), 1)
        at = (np.arange(count) + 0.5) * (total / count)
        centers = np.column_stack([np.interp(at, s, points[:, 0]), np.interp(at, s, points[:, 1])])
        return _discs(centers, dot / 2, 12)
    if dash == "dashed":
        on, off = max(4.0 * width, 6.0), max(2.5 * width, 4.0)
        period = on + off
        k = np.arange(int(total // period) + 2) * period
        marks = np.concatenate([k, k + on])
        s_all = np.union1d(s, marks[(marks > 0) & (marks < total)])
        p = np.column_stack([np.interp(s_all, s, points[:, 0]), np.interp(s_all, s, points[:, 1])])
        keep = ((s_all[:-1] + s_all[1:]) / 2) % period < on
        return _segment_quads(p[:-1][keep], p[1:][keep], width)
    quads = _segment_quads(points[:-1], points[1:], width)
    if not joints or width < 1.5:
        return quads
    corners = points[:-1] if closed else points   # joints, and round caps at open ends
    return np.vstack([quads, _discs(corners, width / 2, 10)])


def _arrow(a: np.ndarray, b: np.ndarray, width: float, head: float) -> np.ndarray:
    """A shaft from ``a`` to ``b`` with a filled triangular head at ``b``."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    d = b - a
    length = float(np.hypot(*d))
    if length < 1e-9:
        return np.zeros((0, 2))
    u = d / length
    n = np.array([-u[1], u[0]])
    head = min(head, 0.6 * length)
    base = b - u * head
    tip = np.array([base + n * head * 0.55, b, base - n * head * 0.55])
    return np.vstack([_segment_quads(a[None], (base + u * 0.5)[None], width), tip])


class _Batch:
    """Triangles in pixel space with a colour each, drawn in insertion order."""

    def __init__(self) -> None:
        self.parts: list[tuple[np.ndarray, RGBA]] = []

    def add(self, corners: np.ndarray, color: RGBA) -> None:
        if len(corners):
            self.parts.append((np.asarray(corners, dtype=np.float32).reshape(-1, 2), color))

    def data(self) -> np.ndarray:
        if not self.parts:
            return np.zeros((0, 6), dtype=np.float32)
        xy = np.concatenate([p for p, _ in self.parts])
        colors = np.repeat(np.asarray([c for _, c in self.parts], dtype=np.float32),
                           [len(p) for p, _ in self.parts], axis=0)
        return np.hstack([xy, colors]).astype(np.float32)


# ---------------------------------------------------------------- text (Pillow, drawn after read-back)

@dataclass
class _Text:
    text: str
    xy: tuple[float, float]
    size: float
    color: tuple[float, float, float] = style.TEXT
    anchor: str = "la"
    bold: bool = False
    halo: bool = True


@lru_cache(maxsize=64)
def _font(size: int, bold: bool = False) -> ImageFont.FreeTypeFont:
    path = Path(style.font_path())
    if bold and path.with_name(path.stem + "-Bold.ttf").is_file():
        path = path.with_name(path.stem + "-Bold.ttf")
    return ImageFont.truetype(str(path), max(int(size), 4))


def _text_width(text: str, size: float, bold: bool = False) -> float:
    return float(_font(round(size), bold).getlength(text))


def _wrap(text: str, size: float, width: float, bold: bool = False) -> list[str]:
    """Greedy word wrap of ``text`` to lines no wider than ``width`` pixels."""
    lines: list[str] = []
    for paragraph in text.splitlines() or [""]:
        line = ""
        for word in paragraph.split():
            trial = f"{line} {word}".strip()
            if line and _text_width(trial, size, bold) > width:
                lines.append(line)
                line = word
            else:
                line = trial
        lines.append(line)
    return [line for line in lines if line] or []


def _draw_texts(image: Image.Image, texts: list[_Text]) -> Image.Image:
    """Composite ``texts`` over ``image`` (straight alpha) through a transparent layer."""
    if not texts:
        return image
    layer = Image.new("RGBA", image.size, (0, 0, 0, 0))
    draw = ImageDraw.Draw(layer)
    halo = tuple(round(255 * c) for c in style.BACKGROUND) + (255,)
    for t in texts:
        if not t.text:
            continue
        font = _font(round(t.size), t.bold)
        fill = tuple(round(255 * c) for c in t.color) + (255,)
        stroke = max(1, round(t.size * 0.12)) if t.halo else 0
        draw.text(t.xy, t.text, font=font, fill=fill, anchor=t.anchor, stroke_width=stroke,
                  stroke_fill=halo if t.halo else None)
    return Image.alpha_composite(image, layer)


# ---------------------------------------------------------------- 2D scene

def _volume_tiles(dl: DrawList) -> bool:
    """True when the volumes partition space (grid, octree, k-d, BSP) rather than bound shapes (BVH)."""
    if not dl.volumes:
        return False
    if any(v.polygon for v in dl.volumes):
        return True
    lo = np.min([v.lo[:2] for v in dl.volumes], axis=0)
    hi = np.max([v.hi[:2] for v in dl.volumes], axis=0)
    leaves = [v for v in dl.volumes if v.leaf] or dl.volumes
    area = sum(float(np.prod(np.subtract(v.hi[:2], v.lo[:2]))) for v in leaves)
    return area >= _TILE_TOLERANCE * float(np.prod(hi - lo))


def _scene_2d(dl: DrawList, lay: Layout, batch: _Batch, texts: list[_Text]) -> None:
    u = lay.unit
    px = lay.to_pixels
    tiles = _volume_tiles(dl)
    max_depth = max((v.depth for v in dl.volumes), default=0)
    outlines = []
    for v in sorted(dl.volumes, key=lambda v: v.depth):
        lk = style.look(v.state)
        if v.polygon:
            corners = px(np.asarray(v.polygon))
        else:
            (x0, y1), (x1, y0) = px(np.array([v.lo[:2], v.hi[:2]]))
            grow = 0.0 if tiles else (max_depth - v.depth) * 5.0 * u
            x0, y0, x1, y1 = x0 - grow, y0 - grow, x1 + grow, y1 + grow
            corners = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
            outlines.append((v, corners))
        if lk.fill_alpha > 0 and (not tiles or v.leaf or v.state is State.TESTING):
            batch.add(_fill_triangles(corners), _rgba(lk.color, lk.fill_alpha))
    for s in dl.shapes:
        lk = style.look(s.state)
        if lk.fill_alpha > 0 and s.geometry["kind"] in ("circle", "polygon"):
            batch.add(_fill_triangles(_shape_outline(s.geometry, lay)), _rgba(lk.color, lk.fill_alpha))
    labels = [_shape_label(s, lay) for s in dl.shapes if s.label] + [_plane_label(p, lay) for p in dl.planes]
    placed = [_text_box(t) for t in labels]
    for v, corners in outlines:
        lk = style.look(v.state)
        batch.add(_stroke(corners, lk.width * u, lk.dash, closed=True), _rgba(lk.color))
        # Partitions name their leaves only: inner cells share corners with them (k-d ones have split lines).
        if v.name and len(outlines) <= 64 and (v.leaf or not tiles):
            size = style.LEGEND_SIZE * u
            x, y = corners[0] + 0.35 * size
            y = _free_spot(placed, x, y, _text_width(v.name, size, True), 1.05 * size)
            texts.append(_Text(v.name, (x, y), size, style.TEXT, "la", True))
    for p in dl.planes:
        lk = style.look(p.state)
        color = lk.color if p.state is State.TESTING else style.PLANE_COLOR
        a, b = px(np.array([p.a[:2], p.b[:2]]))
        batch.add(_stroke(np.array([a, b]), max(lk.width, 2.5) * u, lk.dash), _rgba(color))
        f, t = px(np.array([p.arrow_from[:2], p.arrow_to[:2]]))
        batch.add(_arrow(f, t, 2.5 * u, 16 * u), _rgba(style.ARROW_COLOR))
    for s in dl.shapes:
        lk = style.look(s.state)
        g = s.geometry
        if g["kind"] == "segment":
            batch.add(_stroke(px(np.array([g["a"], g["b"]])), lk.width * u, lk.dash), _rgba(lk.color))
        else:
            batch.add(_stroke(_shape_outline(g, lay), lk.width * u, lk.dash, closed=True,
                              joints=g["kind"] != "circle"), _rgba(lk.color))
    texts += labels
    _ray_2d(dl, lay, batch)


def _free_spot(placed: list, x: float, y: float, w: float, h: float) -> float:
    """Move a label down until it overlaps no label placed before; remember it."""
    for _ in range(8):
        if not any(x < bx1 and bx0 < x + w and y < by1 and by0 < y + h for bx0, by0, bx1, by1 in placed):
            break
        y += h
    placed.append((x, y, x + w, y + h))
    return y


def _plane_label(p, lay: Layout) -> _Text:
    """A split line's number near its second end, on the side away from its arrow."""
    a, b, f, t = lay.to_pixels(np.array([p.a[:2], p.b[:2], p.arrow_from[:2], p.arrow_to[:2]]))
    along = (b - a) / max(float(np.hypot(*(b - a))), 1e-9)
    side = (t - f) / max(float(np.hypot(*(t - f))), 1e-9)
    size = style.LABEL_SIZE * lay.unit
    where = b - along * 0.9 * size - side * 0.75 * size
    return _Text(p.name, (float(where[0]), float(where[1])), size, style.PLANE_COLOR, "mm", True)


def _text_box(t: _Text) -> tuple[float, float, float, float]:
    """The pixel rectangle a text item covers."""
    x0, y0, x1, y1 = _font(round(t.size), t.bold).getbbox(t.text, anchor=t.anchor)
    return (x0 + t.xy[0], y0 + t.xy[1], x1 + t.xy[0], y1 + t.xy[1])


def _shape_outline(g: dict, lay: Layout) -> np.ndarray:
    if g["kind"] == "circle":
        return _circle_points(lay.to_pixels(np.array(g["center"][:2]))[0], g["radius"] * lay.scale)
    return lay.to_pixels(np.asarray(g["points"]))


def _shape_label(s, lay: Layout) -> _Text:
    """A shape's letter: inside big circles/polygons, beside segments and small shapes."""
    size = style.LABEL_SIZE * lay.unit
    g = s.geometry
    at = lay.to_pixels(np.asarray(s.label_at[:2] or g.get("center", g.get("a"))))[0]
    if g["kind"] == "segment":
        a, b = lay.to_pixels(np.array([g["a"], g["b"]]))
        d = (b - a) / max(float(np.hypot(*(b - a))), 1e-9)
        n = np.array([-d[1], d[0]])
        if n[1] > 0 or (abs(n[1]) < 1e-9 and n[0] < 0):
            n = -n   # above, or to the right of a vertical segment
        at = (a + b) / 2 + n * 0.85 * size
    elif g["kind"] == "circle":
        r = g["radius"] * lay.scale
        if r < 0.9 * size:
            at = at + (r + 0.6 * size) * np.array([0.75, -0.75])
    else:
        pts = lay.to_pixels(np.asarray(g["points"]))
        extent = pts.max(axis=0) - pts.min(axis=0)
        if min(extent) < 1.6 * size:
            at = np.array([pts[:, 0].max() + 0.6 * size, pts[:, 1].min()])
    return _Text(s.label, (float(at[0]), float(at[1])), size, style.TEXT, "mm", True)


def _ray_2d(dl: DrawList, lay: Layout, batch: _Batch) -> None:
    ray, u = dl.ray, lay.unit
    if ray is None:
        return
    if ray.point_query:
        p = lay.to_pixels(np.asarray(ray.origin[:2]))[0]
        color = style.HIT_COLOR if ray.hit is not None else style.RAY_COLOR
        _marker(batch, p, 9 * u, color, u)
        return
    o, e = lay.to_pixels(np.array([ray.origin[:2], ray.end[:2]]))
    batch.add(_arrow(o, e, 2.0 * u, 16 * u), _rgba(style.RAY_COLOR))
    if ray.part is not None:
        a, b = lay.to_pixels(np.array([ray.part[0][:2], ray.part[1][:2]]))
        batch.add(_stroke(np.array([a, b]), 6.0 * u), _rgba(style.RAY_PART_COLOR))
    batch.add(_discs(o, 5 * u), _rgba(style.RAY_COLOR))
    if ray.hit is not None:
        _marker(batch, lay.to_pixels(np.asarray(ray.hit[:2]))[0], 9 * u, style.HIT_COLOR, u)


def _marker(batch: _Batch, p: np.ndarray, radius: float, color: tuple, u: float) -> None:
    """A filled dot with a white ring and a thin dark edge: visible on any line."""
    batch.add(_discs(p, radius + 3.5 * u), _rgba(style.TEXT))
    batch.add(_discs(p, radius + 2.5 * u), _rgba(style.BACKGROUND))
    batch.add(_discs(p, radius), _rgba(color))


# ---------------------------------------------------------------- legend and captions

_COUNTER_NAMES = {"node_visits": "nodes visited", "box_tests": "box tests", "cell_visits": "cells visited",
                  "primitive_tests": "shape tests", "early_exits": "early exits"}


def _legend(dl: DrawList, lay: Layout, batch: _Batch, texts: list[_Text]) -> None:
    x0, y0, x1, _ = lay.legend
    u = lay.unit
    rows: list[tuple[str, object]] = [(label, state) for state, label in dl.legend]
    if dl.dim == 3:   # states painted alike on a mesh share one row ("untested, skipped")
        merged: dict[tuple, list] = {}
        for label, state in rows:
            merged.setdefault(_state_rgb(state), [[], state])[0].append(label)
        rows = [(", ".join(labels), state) for labels, state in merged.values()]
    if dl.ray is not None and not dl.ray.point_query:
        rows += [("ray", "ray"), ("part under test", "part")]
    if dl.ray is not None:
        rows.append(("query point" if dl.ray.point_query else "closest hit", "hit"))
    if dl.planes:
        rows.append(("split line", "plane"))
    size = style.LEGEND_SIZE * u
    swatch = 2.0 * size
    widest = max([_text_width(label, size) for label, _ in rows] + [1.0])
    size *= min(1.0, (x1 - x0 - swatch - 0.6 * size) / max(widest, 1.0))
    swatch, gap, row = 2.0 * size, 0.6 * size, 1.9 * size
    y = y0 + 0.3 * row
    for label, kind in rows:
        cy = y + row / 2
        sx0, sx1, sy0, sy1 = x0, x0 + swatch, cy - 0.45 * size, cy + 0.45 * size
        if isinstance(kind, State):
            lk = style.look(kind)
            rect = np.array([[sx0, sy0], [sx1, sy0], [sx1, sy1], [sx0, sy1]])
            if dl.dim == 3:   # the colour a triangle in this state is painted
                batch.add(_fill_triangles(rect), _rgba(_state_rgb(kind)))
                batch.add(_stroke(rect, 1.0 * u, closed=True), _rgba(style.GREY))
            else:
                if lk.fill_alpha > 0:
                    batch.add(_fill_triangles(rect), _rgba(lk.color, lk.fill_alpha))
                batch.add(_stroke(rect, lk.width * u, lk.dash, closed=True), _rgba(lk.color))
        elif kind == "ray":
            batch.add(_arrow(np.array([sx0, cy]), np.array([sx1, cy]), 2.0 * u, 0.6 * size), _rgba(style.RAY_COLOR))
        elif kind == "part":
            batch.add(_stroke(np.array([[sx0, cy], [sx1, cy]]), 6.0 * u), _rgba(style.RAY_PART_COLOR))
        elif kind == "hit":
            hit = dl.ray is not None and (dl.ray.hit is not None or not dl.ray.point_query)
            _marker(batch, np.array([(sx0 + sx1) / 2, cy]), 0.42 * size, style.HIT_COLOR if hit else style.RAY_COLOR,
                    min(u, size / style.LEGEND_SIZE))
        elif kind == "plane":
            batch.add(_stroke(np.array([[sx0, cy + 0.35 * size], [sx1, cy + 0.35 * size]]), 2.5 * u),
                      _rgba(style.PLANE_COLOR))
            batch.add(_arrow(np.array([(sx0 + sx1) / 2, cy + 0.35 * size]),
                             np.array([(sx0 + sx1) / 2, cy - 0.55 * size]), 2.0 * u, 0.5 * size),
                      _rgba(style.ARROW_COLOR))
        texts.append(_Text(label, (sx1 + gap, cy), size, style.TEXT, "lm", False, False))
        y += row
    counters = [(name, dl.counters.get(key, 0)) for key, name in _COUNTER_NAMES.items()
                if dl.counters.get(key, 0) or key == "primitive_tests"]
    y += 0.6 * row
    for name, value in counters:
        texts.append(_Text(name, (x0, y), size, style.GREY, "la", False, False))
        texts.append(_Text(str(value), (x1, y), size, style.TEXT, "ra", True, False))
        y += 1.4 * size


def _captions(dl: DrawList, lay: Layout, texts: list[_Text]) -> None:
    w, h, u = lay.width, lay.height, lay.unit
    margin = lay.title_at[0]
    counter = f"step {dl.step + 1} / {dl.steps}" if dl.steps else ""
    counter_size = style.CAPTION_SIZE * u
    counter_w = _text_width(counter, counter_size) if counter else 0.0
    title_size = style.TITLE_SIZE * u
    room = w - 2 * margin - counter_w - 2 * counter_size
    if dl.title:
        title_size *= min(1.0, room / max(_text_width(dl.title, title_size, True), 1.0))
        texts.append(_Text(dl.title, lay.title_at, title_size, style.TEXT, "la", True, False))
    if counter:
        cy = lay.title_at[1] + 0.55 * style.TITLE_SIZE * u
        texts.append(_Text(counter, (w - margin, cy), counter_size, style.GREY, "rm", False, False))
    # Narration then caption, wrapped, shrunk together until they fit above the bottom edge.
    top, bottom, width = lay.narration_at[1], h - 0.01 * h, w - 2 * margin
    for shrink in (1.0, 0.9, 0.8, 0.7, 0.6, 0.5):
        n_size, c_size = style.NARRATION_SIZE * u * shrink, style.CAPTION_SIZE * u * shrink
        n_lines = _wrap(dl.narration, n_size, width, True)
        c_lines = _wrap(dl.caption, c_size, width)
        c_top = max(lay.caption_at[1], top + len(n_lines) * 1.25 * n_size + 0.3 * c_size) if n_lines else top
        if c_top + len(c_lines) * 1.25 * c_size <= bottom:
            break
    for k, line in enumerate(n_lines):
        texts.append(_Text(line, (margin, top + k * 1.25 * n_size), n_size, style.TEXT, "la", True, False))
    for k, line in enumerate(c_lines):
        texts.append(_Text(line, (margin, c_top + k * 1.25 * c_size), c_size, style.TEXT, "la", False, False))


# ---------------------------------------------------------------- 3D scene

def _state_rgb(state: State) -> tuple[float, float, float]:
    return _UNTESTED_MESH if state is State.UNTESTED else style.look(state).color


_BOX_EDGES = np.array([[0, 1], [2, 3], [4, 5], [6, 7], [0, 2], [1, 3], [4, 6], [5, 7],
                       [0, 4], [1, 5], [2, 6], [3, 7]])


def _look_at(eye: np.ndarray, target: np.ndarray, up: np.ndarray) -> np.ndarray:
    f = target - eye
    f = f / (np.linalg.norm(f) or 1.0)
    if np.linalg.norm(np.cross(f, up)) < 1e-6:
        up = np.array([0.0, 0.0, 1.0]) if abs(f[2]) < 0.9 else np.array([0.0, 1.0, 0.0])
    s = np.cross(f, up)
    s /= np.linalg.norm(s)
    t = np.cross(s, f)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = s, t, -f
    m[:3, 3] = -m[:3, :3] @ eye
    return m


def _perspective(fov: float, aspect: float, near: float, far: float) -> np.ndarray:
    f = 1.0 / math.tan(math.radians(fov) / 2)
    m = np.zeros((4, 4))
    m[0, 0], m[1, 1] = f / aspect, f
    m[2, 2], m[2, 3] = (far + near) / (near - far), 2 * far * near / (near - far)
    m[3, 2] = -1.0
    return m


@dataclass
class _Camera3D:
    mvp: np.ndarray
    eye: np.ndarray
    forward: np.ndarray
    right: np.ndarray
    up: np.ndarray
    viewport: tuple[int, int, int, int]     # GL: x, y (from the bottom), width, height
    rect: tuple[float, float, float, float]  # pixels, y down
    fov: float

    def project(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World ``(n, 3)`` to pixel ``(n, 2)`` (y down) and a mask of points in front."""
        p = np.asarray(points, float).reshape(-1, 3)
        clip = np.hstack([p, np.ones((len(p), 1))]) @ self.mvp.T
        w = clip[:, 3]
        front = w > 1e-9
        ndc = clip[:, :2] / np.where(front, w, 1.0)[:, None]
        x0, y0, x1, y1 = self.rect
        return np.column_stack([x0 + (ndc[:, 0] + 1) / 2 * (x1 - x0), y0 + (1 - ndc[:, 1]) / 2 * (y1 - y0)]), front

    def pixels_per_unit(self, point: np.ndarray) -> float:
        """About how many pixels one world unit spans at ``point`` (for sizes given in pixels)."""
        depth = max(float(np.dot(np.asarray(point, float) - self.eye, self.forward)), 1e-9)
        return (self.rect[3] - self.rect[1]) / (2 * depth * math.tan(math.radians(self.fov) / 2))


def _camera_3d(dl: DrawList, lay: Layout) -> _Camera3D:
    cam = dl.camera or {}
    lo, hi = np.asarray(dl.view.lo, float), np.asarray(dl.view.hi, float)
    center = (lo + hi) / 2
    eye = np.asarray(cam.get("eye", center + np.array([0.0, 0.0, 3.0 * float(np.max(hi - lo)) + 1.0])), float)
    target = np.asarray(cam.get("target", center), float)
    up = np.asarray(cam.get("up", (0.0, 1.0, 0.0)), float)
    view = _look_at(eye, target, up)
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    points = corners if dl.triangles is None or not len(dl.triangles) else np.vstack(
        [corners, dl.triangles.reshape(-1, 3).min(axis=0), dl.triangles.reshape(-1, 3).max(axis=0)])
    depth = -(points @ view[:3, :3].T + view[:3, 3])[:, 2]
    far = max(float(depth.max()) * 1.5, 1e-3)
    near = max(float(depth.min()) * 0.5, far * 1e-4)
    x0, y0, x1, y1 = lay.draw
    vx0, vy0, vx1, vy1 = round(x0), round(y0), round(x1), round(y1)
    fov = float(cam.get("fov", 40.0))
    proj = _perspective(fov, (vx1 - vx0) / max(vy1 - vy0, 1), near, far)
    return _Camera3D(proj @ view, eye, -view[2, :3], view[0, :3], view[1, :3],
                     (vx0, lay.height - vy1, vx1 - vx0, vy1 - vy0), (vx0, vy0, vx1, vy1), fov)


def _sphere_triangles(center: np.ndarray, radius: float, rings: int = 24, sectors: int = 48) -> np.ndarray:
    """A UV sphere, ``(m, 3, 3)``."""
    theta = np.linspace(0, np.pi, rings + 1)
    phi = np.linspace(0, 2 * np.pi, sectors + 1)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    v = np.stack([np.sin(t) * np.cos(p), np.cos(t), np.sin(t) * np.sin(p)], axis=-1) * radius + center
    a, b, c, d = v[:-1, :-1], v[1:, :-1], v[1:, 1:], v[:-1, 1:]
    return np.concatenate([np.stack([a, b, c], -2).reshape(-1, 3, 3), np.stack([a, c, d], -2).reshape(-1, 3, 3)])


def _mesh_data(triangles: np.ndarray) -> np.ndarray:
    """Positions and face normals per corner: ``(3m, 6)`` float32."""
    tri = np.asarray(triangles, dtype=np.float64).reshape(-1, 3, 3)
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    length = np.linalg.norm(n, axis=1, keepdims=True)
    n = np.where(length > 0, n / np.where(length > 0, length, 1.0), np.array([0.0, 0.0, 1.0]))
    normals = np.repeat(n[:, None, :], 3, axis=1)
    return np.concatenate([tri, normals], axis=2).reshape(-1, 6).astype(np.float32)


def _lines_3d(dl: DrawList, cam: _Camera3D, lay: Layout, texts: list[_Text]) -> tuple[np.ndarray, np.ndarray]:
    """Wide-line vertices ``(2k, 9)``: position, rgba, width, dash; and the ray alone (for its hidden part)."""
    u = lay.unit
    rows = []

    def add(a: np.ndarray, b: np.ndarray, color: RGBA, width: float, dash: float) -> None:
        a, b = np.asarray(a, float).reshape(-1, 3), np.asarray(b, float).reshape(-1, 3)
        attrs = np.broadcast_to(np.array([*color, width, dash, 2e-4 + 2e-5 * len(rows)]), (len(a), 7))
        rows.append(np.stack([np.hstack([a, attrs]), np.hstack([b, attrs])], axis=1).reshape(-1, 10))

    if dl.triangles is not None and 0 < len(dl.triangles) <= _MAX_EDGE_TRIANGLES:
        tri = np.asarray(dl.triangles, float)
        add(tri.reshape(-1, 3), np.roll(tri, -1, axis=1).reshape(-1, 3), _rgba(style.GREY), 1.5 * u, 0.0)
    for v in sorted(dl.volumes, key=lambda v: v.depth):
        lk = style.look(v.state)
        lo, hi = np.asarray(v.lo, float), np.asarray(v.hi, float)
        corners = np.array([[(lo, hi)[i][0], (lo, hi)[j][1], (lo, hi)[k][2]]
                            for i in (0, 1) for j in (0, 1) for k in (0, 1)])
        add(corners[_BOX_EDGES[:, 0]], corners[_BOX_EDGES[:, 1]], _rgba(lk.color), lk.width * u, _DASH_CODES[lk.dash])
        if v.name and len(dl.volumes) <= 32:
            at, front = cam.project(np.array([[lo[0], hi[1], hi[2]]]))
            if front[0]:
                texts.append(_Text(v.name, (float(at[0, 0]), float(at[0, 1]) - 0.6 * style.LEGEND_SIZE * u),
                                   style.LEGEND_SIZE * u, style.TEXT, "lm", True))
    ray_rows_start = len(rows)
    ray = dl.ray
    if ray is not None and not ray.point_query:
        origin, end = np.asarray(ray.origin, float), np.asarray(ray.end, float)
        d = end - origin
        length = float(np.linalg.norm(d))
        pieces = [(0.0, 1.0)]
        if ray.part is not None and length > 0:   # the thin ray around the thick part, never under it
            s0, s1 = sorted(float(np.dot(np.asarray(q, float) - origin, d)) / length ** 2 for q in ray.part)
            pieces = [(a, b) for a, b in ((0.0, s0), (s1, 1.0)) if b > a]
        for a, b in pieces:
            add(origin + a * d, origin + b * d, _rgba(style.RAY_COLOR), 2.0 * u, 0.0)
        side = np.cross(d, cam.eye - end)
        if length > 0 and np.linalg.norm(side) > 0:   # an arrowhead in the plane facing the camera
            d, side = d / length, side / np.linalg.norm(side)
            head = min(16 * u / cam.pixels_per_unit(end), 0.3 * length)
            add(np.array([end, end]), np.array([end - head * (d - 0.55 * side), end - head * (d + 0.55 * side)]),
                _rgba(style.RAY_COLOR), 2.5 * u, 0.0)
        if ray.part is not None:
            add(ray.part[0], ray.part[1], _rgba(style.RAY_PART_COLOR), 6.0 * u, 0.0)
    data = np.concatenate(rows).astype(np.float32) if rows else np.zeros((0, 10), np.float32)
    ray_data = (np.concatenate(rows[ray_rows_start:]).astype(np.float32) if len(rows) > ray_rows_start
                else np.zeros((0, 10), np.float32))
    return data, ray_data


def _overlay_3d(dl: DrawList, cam: _Camera3D, lay: Layout, batch: _Batch, texts: list[_Text]) -> None:
    """Markers and labels drawn flat on top of the 3D view."""
    u = lay.unit
    ray = dl.ray
    if ray is not None:
        (o,), front = cam.project(np.array([ray.origin]))
        if front[0] and not ray.point_query:
            batch.add(_discs(o, 5 * u), _rgba(style.RAY_COLOR))
        if ray.hit is not None or ray.point_query:
            (p,), ok = cam.project(np.array([ray.hit if ray.hit is not None else ray.origin]))
            if ok[0]:
                color = style.HIT_COLOR if ray.hit is not None else style.RAY_COLOR
                _marker(batch, p, 8 * u, color, u)
    for s in dl.shapes:
        if s.label and s.label_at:
            (p,), ok = cam.project(np.array([s.label_at]))
            if ok[0]:
                texts.append(_Text(s.label, (float(p[0]), float(p[1])), style.LABEL_SIZE * lay.unit, style.TEXT,
                                   "mm", True))


# ---------------------------------------------------------------- the renderer

class FrameRenderer:
    """One headless GL context (EGL), reused for every frame it renders.

    Parameters
    ----------
    samples : int
        MSAA samples wanted; capped by what the driver offers (llvmpipe: 4).
    """

    def __init__(self, samples: int = 4) -> None:
        import moderngl

        self._gl = moderngl
        try:
            self.ctx = moderngl.create_standalone_context(backend="egl", require=330)
        except Exception as error:  # no EGL / no GL driver: say so in one line
            raise RuntimeError(f"cannot create an offscreen OpenGL context through EGL: {error}") from None
        self.samples = min(int(samples), int(self.ctx.max_samples))
        if self.samples < 2:
            self.samples = 0
        self._flat = self.ctx.program(vertex_shader=_VERTEX_2D, fragment_shader=_FRAGMENT_2D)
        self._mesh = self.ctx.program(vertex_shader=_VERTEX_MESH, fragment_shader=_FRAGMENT_MESH)
        self._line = self.ctx.program(vertex_shader=_VERTEX_LINE, geometry_shader=_GEOMETRY_LINE,
                                      fragment_shader=_FRAGMENT_LINE)
        self._targets: dict[tuple[int, int], tuple] = {}
        self._mesh_cache: tuple | None = None   # (triangles array, vbo of positions + normals)

    # -- resources

    def _framebuffers(self, size: tuple[int, int]) -> tuple:
        if size not in self._targets:
            for old in self._targets.values():   # keep one size: 4K MSAA buffers are large
                for obj in old:
                    obj.release()
            self._targets.clear()
            ctx = self.ctx
            color = ctx.renderbuffer(size, 4, samples=self.samples)
            depth = ctx.depth_renderbuffer(size, samples=self.samples)
            msaa_3d = ctx.framebuffer([color], depth)
            msaa_2d = ctx.framebuffer([color])   # no depth buffer to clear: 2D frames are painter's order
            plain_color = ctx.renderbuffer(size, 4)
            plain = ctx.framebuffer([plain_color])
            self._targets[size] = (msaa_2d, msaa_3d, plain, color, depth, plain_color)
        return self._targets[size]

    def _mesh_vbo(self, triangles: np.ndarray):
        if self._mesh_cache is None or self._mesh_cache[0] is not triangles:
            if self._mesh_cache is not None:
                self._mesh_cache[1].release()
            self._mesh_cache = (triangles, self.ctx.buffer(_mesh_data(triangles).tobytes()))
        return self._mesh_cache[1]

    def close(self) -> None:
        """Release the GL context and everything in it."""
        self._targets.clear()
        self._mesh_cache = None
        self.ctx.release()

    def __enter__(self) -> "FrameRenderer":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- drawing

    def render(self, drawlist: DrawList, size: tuple[int, int] = (1920, 1080),
               transparent: bool = False) -> Image.Image:
        """The frame of ``drawlist`` as an RGBA image of ``size`` (width, height).

        With ``transparent`` the background is clear (alpha 0) and colours are
        straight (un-premultiplied); otherwise alpha is 255 everywhere.
        """
        width, height = _check_size(size)
        lay = layout(drawlist, width, height)
        scene, batch, texts = _Batch(), _Batch(), []   # scene: clipped to the drawing area
        msaa_2d, msaa_3d, plain, *_ = self._framebuffers((width, height))
        msaa = msaa_3d if drawlist.dim == 3 else msaa_2d
        gl, ctx = self._gl, self.ctx
        msaa.use()
        bg = (0.0, 0.0, 0.0, 0.0) if transparent else _rgba(style.BACKGROUND)
        msaa.clear(*bg, depth=1.0)
        ctx.enable(gl.BLEND)
        ctx.blend_func = (gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA, gl.ONE, gl.ONE_MINUS_SRC_ALPHA)
        ctx.disable(gl.CULL_FACE)
        released = []
        if drawlist.dim == 3:
            cam = _camera_3d(drawlist, lay)
            released += self._draw_3d(drawlist, cam, lay, texts)
            _overlay_3d(drawlist, cam, lay, scene, texts)
        else:
            _scene_2d(drawlist, lay, scene, texts)
        x0, y0, x1, y1 = lay.draw
        pad = 8 * lay.unit   # strokes on the view's edge stay whole
        clip = (int(x0 - pad), int(height - y1 - pad), int(x1 - x0 + 2 * pad + 1), int(y1 - y0 + 2 * pad + 1))
        texts = [t for t in texts if x0 - pad <= t.xy[0] <= x1 + pad and y0 - pad <= t.xy[1] <= y1 + pad]
        _legend(drawlist, lay, batch, texts)
        _captions(drawlist, lay, texts)
        ctx.viewport = (0, 0, width, height)
        ctx.disable(gl.DEPTH_TEST)
        self._flat["u_size"].value = (float(width), float(height))
        for part, scissor in ((scene, clip), (batch, None)):
            data = part.data()
            if len(data):
                ctx.scissor = scissor
                vbo = ctx.buffer(data.tobytes())
                vao = ctx.vertex_array(self._flat, [(vbo, "2f 4f", "in_pos", "in_color")])
                vao.render(gl.TRIANGLES)
                released += [vao, vbo]
        ctx.scissor = None
        ctx.copy_framebuffer(plain, msaa)
        pixels = np.frombuffer(plain.read(components=4, alignment=1), dtype=np.uint8)
        for obj in released:
            obj.release()
        rgba = pixels.reshape(height, width, 4)[::-1].copy()
        if transparent:
            rgba = _unpremultiply(rgba)
        else:
            rgba[..., 3] = 255
        return _draw_texts(Image.fromarray(rgba, "RGBA"), texts)

    def _draw_3d(self, dl: DrawList, cam: _Camera3D, lay: Layout, texts: list[_Text]) -> list:
        """The shaded mesh, wireframe boxes and the ray, depth-tested inside the drawing area."""
        gl, ctx = self._gl, self.ctx
        ctx.viewport = cam.viewport
        ctx.scissor = cam.viewport
        ctx.enable(gl.DEPTH_TEST)
        ctx.depth_func = "<"
        mvp = cam.mvp.T.astype("f4").tobytes()   # GLSL wants column-major
        released = []
        key = cam.up * 0.35 - cam.right * 0.3 - cam.forward   # a headlight, a little up and left
        fill = cam.right * 0.6 - cam.forward * 0.3 - cam.up * 0.4
        self._mesh["u_mvp"].write(mvp)
        self._mesh["u_key"].value = tuple(key / np.linalg.norm(key))
        self._mesh["u_fill"].value = tuple(fill / np.linalg.norm(fill))
        parts = []
        if dl.triangles is not None and len(dl.triangles):
            states = (np.asarray(dl.triangle_states, dtype=np.int64) if dl.triangle_states is not None
                      else np.zeros(len(dl.triangles), dtype=np.int64))
            palette = np.array([_state_rgb(s) for s in STATE_CODES], dtype=np.float32)
            colors = np.repeat(palette[states], 3, axis=0)
            parts.append((self._mesh_vbo(dl.triangles), colors, False))
        for s in dl.shapes:
            if s.geometry.get("kind") == "sphere":
                tri = _sphere_triangles(np.asarray(s.geometry["center"], float), float(s.geometry["radius"]))
                colors = np.broadcast_to(np.array(_state_rgb(s.state), np.float32), (3 * len(tri), 3))
                vbo = ctx.buffer(_mesh_data(tri).tobytes())
                parts.append((vbo, np.ascontiguousarray(colors), True))
        for vbo, colors, own in parts:
            cbo = ctx.buffer(np.ascontiguousarray(colors, dtype=np.float32).tobytes())
            vao = ctx.vertex_array(self._mesh, [(vbo, "3f 3f", "in_pos", "in_normal"), (cbo, "3f", "in_color")])
            vao.render(gl.TRIANGLES)
            released += [vao, cbo] + ([vbo] if own else [])
        lines, ray = _lines_3d(dl, cam, lay, texts)
        self._line["u_mvp"].write(mvp)
        self._line["u_viewport"].value = (float(cam.viewport[2]), float(cam.viewport[3]))
        for data, bias, func, fade in ((lines, 0.0, "<=", None), (ray, 1e-3, ">", 0.35)):
            if not len(data):
                continue
            if fade is not None:   # the part of the ray hidden behind surfaces: faint and dashed
                data = data.copy()
                data[:, 6] *= fade
                data[:, 8] = 1.0
            ctx.depth_func = func
            self._line["u_bias"].value = bias
            vbo = ctx.buffer(data.tobytes())
            vao = ctx.vertex_array(self._line, [(vbo, "3f 4f 1f 1f 1f", "in_pos", "in_color", "in_width", "in_dash",
                                                 "in_bias")])
            vao.render(gl.LINES)
            released += [vao, vbo]
        ctx.depth_func = "<"
        ctx.scissor = None
        return released


def _unpremultiply(rgba: np.ndarray) -> np.ndarray:
    """Straight alpha from the resolved, coverage-premultiplied colour."""
    alpha = rgba[..., 3:4].astype(np.float32)
    rgb = rgba[..., :3].astype(np.float32)
    edge = (alpha > 0) & (alpha < 255)
    scaled = np.where(edge, rgb * 255.0 / np.maximum(alpha, 1.0), rgb)
    out = rgba.copy()
    out[..., :3] = np.clip(np.rint(scaled), 0, 255).astype(np.uint8)
    out[..., :3][rgba[..., 3] == 0] = 0
    return out


def render_png(drawlist: DrawList, path: str | Path, size: tuple[int, int] = (1920, 1080),
               transparent: bool = False, dpi: int = 144, renderer: FrameRenderer | None = None) -> Path:
    """Render ``drawlist`` and save it as a PNG with ``dpi`` metadata; returns the path.

    Pass a ``renderer`` to reuse its GL context across many frames.
    """
    _check_size(size)
    own = renderer is None
    renderer = renderer or FrameRenderer()
    try:
        image = renderer.render(drawlist, size, transparent)
    finally:
        if own:
            renderer.close()
    path = Path(path)
    image.save(path, format="PNG", dpi=(dpi, dpi))
    return path
