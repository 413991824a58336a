"""The 3D painter: the shaded mesh, spheres, wireframe boxes and the ray, depth-tested.

:class:`SolidPainter` owns the mesh and wide-line programs of a GL context,
the instanced-box painter (:mod:`viz.gl.instanced`) and the uploaded mesh
(kept while the same triangle array is drawn again).  Lines are widened to
exact pixel widths by a geometry shader; the part of the ray hidden behind
surfaces is drawn again, faint and dashed.  Markers and labels go on top,
flat, through :func:`overlay`.

A frame's lines (:mod:`viz.gl.lines3d`) come in batches: a small mesh's
edges, the boxes (all of them in one instanced draw call), the ray.  The
exporter (:meth:`SolidPainter.draw`) and the viewer's live view
(:mod:`viz.gl.live`) draw a frame through the same :meth:`SolidPainter.draw_scene`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from viz.drawlist import style
from viz.drawlist.items import STATE_CODES, DrawList
from viz.gl.camera import Projection
from viz.gl.instanced import BoxBatch, BoxPainter
from viz.gl.lines3d import box_names, lines
from viz.gl.scratch import Scratch
from viz.gl.shaders import FRAGMENT_LINE, FRAGMENT_MESH, GEOMETRY_LINE, VERTEX_LINE, VERTEX_MESH
from viz.gl.tessellate import Batch, discs, marker, rgba
from viz.gl.text import Text
from viz.drawlist.layout import Layout

if TYPE_CHECKING:
    import moderngl

HIT_RADIUS_3D = 8.0        # the closest hit's marker, pixels at 1080p (a little smaller than in 2D)
LINE_FORMAT = ("3f 4f 1f 1f 1f", "in_pos", "in_color", "in_width", "in_dash", "in_bias")
HIDDEN_RAY_FADE = 0.35     # the hidden part of the ray: this opaque, dashed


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


def triangle_colors(dl: DrawList) -> np.ndarray:
    """The colour of each of ``dl.triangles`` by its state: ``(m, 3)`` float32."""
    count = 0 if dl.triangles is None else len(dl.triangles)
    states = (np.asarray(dl.triangle_states, dtype=np.int64) if dl.triangle_states is not None
              else np.zeros(count, dtype=np.int64))
    palette = np.array([style.mesh_color(s) for s in STATE_CODES], dtype=np.float32)
    return palette[states]


def state_colors(dl: DrawList) -> np.ndarray:
    """The colour of each corner of ``dl.triangles`` by its triangle's state: ``(3m, 3)`` float32."""
    return np.repeat(triangle_colors(dl), 3, axis=0)


def overlay(dl: DrawList, cam: Projection, lay: Layout, batch: Batch, texts: list[Text]) -> None:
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
        self.boxes = BoxPainter(ctx)
        self.scratch = Scratch(ctx)   # the lines' buffers, written again each frame
        self._mesh_cache: tuple | None = None   # (triangles array, vbo of positions + normals)

    def mesh_vbo(self, triangles: np.ndarray) -> moderngl.Buffer:
        """The positions and normals of ``triangles`` in a GL buffer, uploaded once while the array stays."""
        if self._mesh_cache is None or self._mesh_cache[0] is not triangles:
            if self._mesh_cache is not None:
                self._mesh_cache[1].release()
            self._mesh_cache = (triangles, self.ctx.buffer(mesh_data(triangles).tobytes()))
        return self._mesh_cache[1]

    def mesh_vao(self, vbo: moderngl.Buffer, colors: moderngl.Buffer) -> moderngl.VertexArray:
        """A vertex array of mesh corners ``vbo`` (positions, normals) and their ``colors`` (rgb)."""
        return self.ctx.vertex_array(self._mesh, [(vbo, "3f 3f", "in_pos", "in_normal"), (colors, "3f", "in_color")])

    def forget(self) -> None:
        """Drop the cached mesh (its buffer goes with the context)."""
        self._mesh_cache = None

    def release_mesh(self) -> None:
        """Free the cached mesh's buffer now (a context that outlives the painter keeps nothing)."""
        if self._mesh_cache is not None:
            self._mesh_cache[1].release()
        self.forget()

    def spheres(self, dl: DrawList) -> list:
        """Vertex arrays of ``dl``'s sphere shapes and the buffers behind them (release all of them after)."""
        made = []
        for s in dl.shapes:
            if s.geometry.get("kind") == "sphere":
                tri = sphere_triangles(np.asarray(s.geometry["center"], float), float(s.geometry["radius"]))
                colors = np.broadcast_to(np.array(style.mesh_color(s.state), np.float32), (3 * len(tri), 3))
                vbo = self.ctx.buffer(mesh_data(tri).tobytes())
                cbo = self.ctx.buffer(np.ascontiguousarray(colors).tobytes())
                made += [self.mesh_vao(vbo, cbo), vbo, cbo]
        return made

    def draw(self, dl: DrawList, cam: Projection, lay: Layout, texts: list[Text]) -> list:
        """Draw the mesh, spheres, boxes and ray of ``dl`` inside ``cam.viewport``, into the bound framebuffer.

        Box names are appended to ``texts``.  Returns the GL objects to release
        once the frame is read back.
        """
        released: list = []
        meshes = []
        if dl.triangles is not None and len(dl.triangles):
            cbo = self.ctx.buffer(state_colors(dl).tobytes())
            meshes.append(self.mesh_vao(self.mesh_vbo(dl.triangles), cbo))
            released += [meshes[-1], cbo]
        made = self.spheres(dl)
        meshes += made[0::3]
        released += made
        meshes = [(vao, None, 0.0) for vao in meshes]
        frame_lines = lines(dl, cam, lay)
        box_names(dl, cam, lay, texts)
        boxes = self.boxes.batch(frame_lines.boxes)
        self.draw_scene(cam, meshes, frame_lines.edges, boxes, frame_lines.ray)
        boxes.release()
        return released

    def draw_scene(self, cam: Projection, meshes: list[tuple[Any, str | None, float]], edges: np.ndarray,
                   boxes: BoxBatch, ray: np.ndarray) -> None:
        """The GL passes of a 3D frame, into the bound framebuffer inside ``cam.viewport``.

        ``meshes`` are, in drawing order, triples of a vertex array of
        :meth:`mesh_vao`; ``None`` (draw both sides) or the winding of its front
        faces, ``"ccw"`` or ``"cw"`` (cull its back faces: see
        :mod:`viz.gl.closed`); and a depth bias towards the camera (0: none; clip
        space z per w, as the lines' ``u_bias``).  ``edges`` and
        ``ray`` rows of :class:`FrameLines`; ``boxes`` the frame's boxes.
        The lines go through :attr:`scratch`'s buffers: nothing to release after.
        """
        gl, ctx = self._gl, self.ctx
        ctx.viewport = cam.viewport
        ctx.scissor = cam.viewport
        ctx.enable(gl.DEPTH_TEST)
        ctx.depth_func = "<"
        mvp = cam.mvp.T.astype("f4").tobytes()   # GLSL wants column-major
        key = cam.up * 0.35 - cam.right * 0.3 - cam.forward   # a headlight, a little up and left
        fill = cam.right * 0.6 - cam.forward * 0.3 - cam.up * 0.4
        self._mesh["u_mvp"].write(mvp)
        self._mesh["u_key"].value = tuple(key / np.linalg.norm(key))
        self._mesh["u_fill"].value = tuple(fill / np.linalg.norm(fill))
        for vao, front, bias in meshes:
            self._mesh["u_bias"].value = float(bias)
            if front is not None:
                ctx.front_face = front
                ctx.enable(gl.CULL_FACE)
            vao.render(gl.TRIANGLES)
            ctx.disable(gl.CULL_FACE)   # never for lines: they are widened into triangles
        self._line["u_mvp"].write(mvp)
        self._line["u_viewport"].value = (float(cam.viewport[2]), float(cam.viewport[3]))
        self._line["u_bias"].value = 0.0
        ctx.depth_func = "<="
        self._wide("edges", edges)
        self.boxes.draw(boxes, mvp, cam.viewport)
        self._wide("ray", ray)
        if len(ray):   # the part of the ray hidden behind surfaces: faint and dashed
            hidden = ray.copy()
            hidden[:, 6] *= HIDDEN_RAY_FADE
            hidden[:, 8] = 1.0
            ctx.depth_func = ">"
            self._line["u_bias"].value = 1e-3
            self._wide("hidden ray", hidden)
        ctx.depth_func = "<"
        ctx.scissor = None

    def _wide(self, use: str, data: np.ndarray) -> None:
        """Draw wide-line rows ``data`` with the line program as it is set up, through the ``use`` buffer."""
        if not len(data):
            return
        vao, rows = self.scratch.vertex_array(use, self._line, data, LINE_FORMAT)
        vao.render(self._gl.LINES, vertices=rows)
