"""The 3D painter: the shaded mesh, spheres, wireframe boxes and the ray, depth-tested.

:class:`SolidPainter` owns the mesh and wide-line programs of a GL context
and the uploaded mesh (kept while the same triangle array is drawn again).
Lines are widened to exact pixel widths by a geometry shader; the part of the
ray hidden behind surfaces is drawn again, faint and dashed.  Markers and
labels go on top, flat, through :func:`overlay`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from viz import style
from viz.drawlist import State, STATE_CODES, DrawList
from viz.gl.camera import Camera3D
from viz.gl.shaders import (DASH_CODES, FRAGMENT_LINE, FRAGMENT_MESH, GEOMETRY_LINE, VERTEX_LINE,
                            VERTEX_MESH)
from viz.gl.tessellate import RGBA, Batch, discs, marker, rgba
from viz.gl.text import Text
from viz.layout import Layout

if TYPE_CHECKING:
    import moderngl

MAX_EDGE_TRIANGLES = 200   # meshes up to this size get their edges drawn
HIT_RADIUS_3D = 8.0        # the closest hit's marker, pixels at 1080p (a little smaller than in 2D)
BOX_EDGES = np.array([[0, 1], [2, 3], [4, 5], [6, 7], [0, 2], [1, 3], [4, 6], [5, 7],
                      [0, 4], [1, 5], [2, 6], [3, 7]])   # corner k has x, y, z from bits 2, 1, 0 of k


def sphere_triangles(center: np.ndarray, radius: float, rings: int = 24, sectors: int = 48) -> np.ndarray:
    """A UV sphere, ``(m, 3, 3)``."""
    theta = np.linspace(0, np.pi, rings + 1)
    phi = np.linspace(0, 2 * np.pi, sectors + 1)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    v = np.stack([np.sin(t) * np.cos(p), np.cos(t), np.sin(t) * np.sin(p)], axis=-1) * radius + center
    a, b, c, d = v[:-1, :-1], v[1:, :-1], v[1:, 1:], v[:-1, 1:]
    return np.concatenate([np.stack([a, b, c], -2).reshape(-1, 3, 3), np.stack([a, c, d], -2).reshape(-1, 3, 3)])


def mesh_data(triangles: np.ndarray) -> np.ndarray:
    """Positions and face normals per corner of ``triangles`` ``(m, 3, 3)``: ``(3m, 6)`` float32."""
    tri = np.asarray(triangles, dtype=np.float64).reshape(-1, 3, 3)
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    length = np.linalg.norm(n, axis=1, keepdims=True)
    n = np.where(length > 0, n / np.where(length > 0, length, 1.0), np.array([0.0, 0.0, 1.0]))
    normals = np.repeat(n[:, None, :], 3, axis=1)
    return np.concatenate([tri, normals], axis=2).reshape(-1, 6).astype(np.float32)


def lines(dl: DrawList, cam: Camera3D, lay: Layout, texts: list[Text]) -> tuple[np.ndarray, np.ndarray]:
    """The wide lines of a 3D frame: small meshes' edges, boxes, the ray; box names go to ``texts``.

    Returns
    -------
    lines : (2k, 10) float32
        Both ends of every line: position, rgba, width (pixels), dash code, depth bias.
    ray : (2j, 10) float32
        The ray's lines alone (drawn again where surfaces hide them).
    """
    u = lay.unit
    rows = []

    def add(a: np.ndarray, b: np.ndarray, color: RGBA, width: float, dash: float) -> None:
        a, b = np.asarray(a, float).reshape(-1, 3), np.asarray(b, float).reshape(-1, 3)
        attrs = np.broadcast_to(np.array([*color, width, dash, 2e-4 + 2e-5 * len(rows)]), (len(a), 7))
        rows.append(np.stack([np.hstack([a, attrs]), np.hstack([b, attrs])], axis=1).reshape(-1, 10))

    if dl.triangles is not None and 0 < len(dl.triangles) <= MAX_EDGE_TRIANGLES:
        tri = np.asarray(dl.triangles, float)
        add(tri.reshape(-1, 3), np.roll(tri, -1, axis=1).reshape(-1, 3), rgba(style.GREY), 1.5 * u, 0.0)
    volumes = dl.volumes
    if len(volumes) > style.MAX_3D_QUIET_BOXES:   # a big tree: only the boxes the ray touched
        volumes = [v for v in volumes if v.state not in (State.UNTESTED, State.SKIPPED) or v.depth == 0]
    for state in State:   # one batch of boxes per look, all edges at once
        group = [v for v in volumes if v.state is state]
        if not group:
            continue
        lk = style.look(state)
        lo = np.array([v.lo for v in group], float)[:, None, :]
        hi = np.array([v.hi for v in group], float)[:, None, :]
        pick = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)], dtype=bool)
        corners = np.where(pick[None, :, :], hi, lo)                       # (n, 8, 3)
        add(corners[:, BOX_EDGES[:, 0]].reshape(-1, 3), corners[:, BOX_EDGES[:, 1]].reshape(-1, 3),
            rgba(lk.color), lk.width * u, DASH_CODES[lk.dash])
    if len(dl.volumes) <= 32:
        for v in dl.volumes:
            if not v.name:
                continue
            lo, hi = np.asarray(v.lo, float), np.asarray(v.hi, float)
            at, front = cam.project(np.array([[lo[0], hi[1], hi[2]]]))
            if front[0]:
                texts.append(Text(v.name, (float(at[0, 0]), float(at[0, 1]) - 0.6 * style.LEGEND_SIZE * u),
                                  style.LEGEND_SIZE * u, style.TEXT, "lm", True, pending=v.pending))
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
            add(origin + a * d, origin + b * d, rgba(style.RAY_COLOR), style.RAY_WIDTH * u, 0.0)
        side = np.cross(d, cam.eye - end)
        if length > 0 and np.linalg.norm(side) > 0:   # an arrowhead in the plane facing the camera
            d, side = d / length, side / np.linalg.norm(side)
            head = min(style.ARROW_HEAD * u / cam.pixels_per_unit(end), 0.3 * length)
            add(np.array([end, end]), np.array([end - head * (d - 0.55 * side), end - head * (d + 0.55 * side)]),
                rgba(style.RAY_COLOR), style.ARROW_WIDTH * u, 0.0)
        if ray.part is not None:
            add(ray.part[0], ray.part[1], rgba(style.RAY_PART_COLOR), style.RAY_PART_WIDTH * u, 0.0)
    data = np.concatenate(rows).astype(np.float32) if rows else np.zeros((0, 10), np.float32)
    ray_data = (np.concatenate(rows[ray_rows_start:]).astype(np.float32) if len(rows) > ray_rows_start
                else np.zeros((0, 10), np.float32))
    return data, ray_data


def overlay(dl: DrawList, cam: Camera3D, lay: Layout, batch: Batch, texts: list[Text]) -> None:
    """Markers (ray origin, closest hit or query point) and shape labels, drawn flat on top of the 3D view."""
    u = lay.unit
    ray = dl.ray
    if ray is not None:
        (o,), front = cam.project(np.array([ray.origin]))
        if front[0] and not ray.point_query:
            batch.add(discs(o, style.RAY_ORIGIN_RADIUS * u), rgba(style.RAY_COLOR))
        if ray.hit is not None or ray.point_query:
            (p,), ok = cam.project(np.array([ray.hit if ray.hit is not None else ray.origin]))
            if ok[0]:
                color = style.HIT_COLOR if ray.hit is not None else style.RAY_COLOR
                marker(batch, p, HIT_RADIUS_3D * u, color, u)
    for s in dl.shapes:
        if s.label and s.label_at:
            (p,), ok = cam.project(np.array([s.label_at]))
            if ok[0]:
                texts.append(Text(s.label, (float(p[0]), float(p[1])), style.LABEL_SIZE * lay.unit, style.TEXT,
                                  "mm", True))


class SolidPainter:
    """The 3D programs of one GL context (``moderngl.Context``), and the last mesh it uploaded."""

    def __init__(self, ctx: moderngl.Context) -> None:
        import moderngl

        self._gl, self.ctx = moderngl, ctx
        self._mesh = ctx.program(vertex_shader=VERTEX_MESH, fragment_shader=FRAGMENT_MESH)
        self._line = ctx.program(vertex_shader=VERTEX_LINE, geometry_shader=GEOMETRY_LINE,
                                 fragment_shader=FRAGMENT_LINE)
        self._mesh_cache: tuple | None = None   # (triangles array, vbo of positions + normals)

    def _mesh_vbo(self, triangles: np.ndarray) -> moderngl.Buffer:
        if self._mesh_cache is None or self._mesh_cache[0] is not triangles:
            if self._mesh_cache is not None:
                self._mesh_cache[1].release()
            self._mesh_cache = (triangles, self.ctx.buffer(mesh_data(triangles).tobytes()))
        return self._mesh_cache[1]

    def forget(self) -> None:
        """Drop the cached mesh (its buffer goes with the context)."""
        self._mesh_cache = None

    def draw(self, dl: DrawList, cam: Camera3D, lay: Layout, texts: list[Text]) -> list:
        """Draw the mesh, spheres, boxes and ray of ``dl`` inside ``cam.viewport``, into the bound framebuffer.

        Box names are appended to ``texts``.  Returns the GL objects to release
        once the frame is read back.
        """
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
            palette = np.array([style.mesh_color(s) for s in STATE_CODES], dtype=np.float32)
            colors = np.repeat(palette[states], 3, axis=0)
            parts.append((self._mesh_vbo(dl.triangles), colors, False))
        for s in dl.shapes:
            if s.geometry.get("kind") == "sphere":
                tri = sphere_triangles(np.asarray(s.geometry["center"], float), float(s.geometry["radius"]))
                colors = np.broadcast_to(np.array(style.mesh_color(s.state), np.float32), (3 * len(tri), 3))
                vbo = ctx.buffer(mesh_data(tri).tobytes())
                parts.append((vbo, np.ascontiguousarray(colors), True))
        for vbo, colors, own in parts:
            cbo = ctx.buffer(np.ascontiguousarray(colors, dtype=np.float32).tobytes())
            vao = ctx.vertex_array(self._mesh, [(vbo, "3f 3f", "in_pos", "in_normal"), (cbo, "3f", "in_color")])
            vao.render(gl.TRIANGLES)
            released += [vao, cbo] + ([vbo] if own else [])
        wide, ray = lines(dl, cam, lay, texts)
        self._line["u_mvp"].write(mvp)
        self._line["u_viewport"].value = (float(cam.viewport[2]), float(cam.viewport[3]))
        for data, bias, func, fade in ((wide, 0.0, "<=", None), (ray, 1e-3, ">", 0.35)):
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
