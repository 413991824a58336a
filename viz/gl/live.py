"""The viewer's live 3D view: a frame drawn on the GPU, for every frame the camera moves.

The exporter's :class:`~viz.gl.FrameRenderer` reads each frame back and
writes its text with Pillow: right for a still frame, too slow to follow the
mouse round a big mesh.  :class:`LivePainter` draws the same 3D scene with the
same painter (:class:`~viz.gl.solid.SolidPainter`), into the same rectangle of
the frame and through the same camera (:func:`~viz.gl.camera.camera_3d`), into
a texture attached to a framebuffer of the window's context, or straight into
the window's own framebuffer — nothing is read back — and leaves out the
text (labels, legend, title, narration).

What does not change while the camera moves stays on the GPU: the mesh is
uploaded once per scene (:mod:`viz.gl.live_mesh`; simplified to a triangle
budget if it has more), its per-triangle state colours are written again
only when the step changes, and the boxes' instance rows only when the boxes
(the step, the depth filter) or the frame height change.  Only the ray and the
markers, which face the camera, are made again each frame.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Any

import numpy as np

from viz.drawlist import style
from viz.drawlist.items import DrawList
from viz.gl.camera import Projection, camera_3d
from viz.gl.closed import outside
from viz.gl.instanced import BoxBatch, box_instances, shown_volumes
from viz.gl.lines3d import edge_lines, ray_lines
from viz.gl.live_mesh import LiveMesh, MeshPrepper
from viz.gl.shaders import FRAGMENT_2D, VERTEX_2D
from viz.gl.solid import SolidPainter, overlay
from viz.gl.tessellate import Batch, rgba
from viz.drawlist.layout import layout

if TYPE_CHECKING:
    import moderngl

class LivePainter:
    """Live 3D frames of draw lists, into a texture of ``ctx``.

    Parameters
    ----------
    ctx : moderngl.Context
        The window's context (or any other); the painter binds its own
        framebuffer while it draws and the caller's again after.
    samples : int
        MSAA samples (0: none); capped by what the driver offers.
    cull : bool
        Skip the back faces of a closed, consistently wound mesh seen from
        outside (:mod:`viz.gl.closed`): the same pixels, half the triangles filled.
    budget : int or None
        The most triangles of a mesh drawn per frame; a bigger mesh is drawn
        simplified to about that many (:mod:`viz.gl.live_mesh`). None: every triangle.
        May be changed between frames.

    Attributes
    ----------
    texture : moderngl.Texture or None
        The last frame, RGBA; its first row is the frame's bottom (GL's
        convention: show it with the v coordinate flipped).
    uploads : dict of str to int
        How many times the mesh, its colours and the boxes were uploaded (for tests).
    culled : bool
        Whether the last frame skipped the mesh's back faces.
    """

    def __init__(self, ctx: moderngl.Context, samples: int = 0, cull: bool = True,
                 budget: int | None = None) -> None:
        import moderngl

        self._gl, self.ctx = moderngl, ctx
        self.samples = min(int(samples), int(ctx.max_samples))
        if self.samples < 2:
            self.samples = 0
        self.cull = cull
        self.budget = budget
        self.culled = False
        self.solid = SolidPainter(ctx)
        self._flat = ctx.program(vertex_shader=VERTEX_2D, fragment_shader=FRAGMENT_2D)
        self.texture: Any = None
        self._targets: tuple | None = None   # (size, framebuffer to draw into, texture's framebuffer, objects)
        self._mesh: LiveMesh | None = None
        self._prepper = MeshPrepper()        # the mesh's winding and simplified version, made in the background
        self._boxes: tuple | None = None     # (volumes, (unit, first row), batch, line batches used)
        self.uploads = {"mesh": 0, "colors": 0, "boxes": 0}

    def _framebuffers(self, size: tuple[int, int]) -> tuple:
        if self._targets is None or self._targets[0] != size:
            self._release_targets()
            ctx = self.ctx
            texture = ctx.texture(size, 4)
            texture.filter = (self._gl.NEAREST, self._gl.NEAREST)
            if self.samples:
                color = ctx.renderbuffer(size, 4, samples=self.samples)
                depth = ctx.depth_renderbuffer(size, samples=self.samples)
                draw, shown = ctx.framebuffer([color], depth), ctx.framebuffer([texture])
                objects = (draw, shown, color, depth, texture)
            else:
                depth = ctx.depth_renderbuffer(size)
                draw = shown = ctx.framebuffer([texture], depth)
                objects = (draw, depth, texture)
            self.texture = texture
            self._targets = (size, draw, shown, objects)
        return self._targets

    def _live_mesh(self, dl: DrawList) -> LiveMesh | None:
        """The mesh on the GPU: uploaded once per scene (and budget), its colours written again when the states change."""
        triangles = dl.triangles
        if triangles is None or not len(triangles):
            return None
        if self._mesh is None or not self._mesh.matches(triangles, self.budget):
            self._release_mesh()
            prep = self._prepper.get(triangles, self.cull, self.budget)   # waits if still being made
            self._mesh = LiveMesh(self.solid, triangles, self.cull, self.budget, prep)
            self.uploads["mesh"] += 1
        if self._mesh.recolor(dl):
            self.uploads["colors"] += 1
        return self._mesh

    def prepare(self, dl: DrawList) -> None:
        """Start simplifying ``dl``'s mesh (and finding its winding) in the background now, so the
        first live frame does not wait for it, nor the frame that calls this; returns at once.
        The mesh goes to the GPU with the first live frame (:meth:`render`)."""
        triangles = dl.triangles
        if triangles is None or not len(triangles) or (self._mesh is not None
                                                        and self._mesh.matches(triangles, self.budget)):
            return
        self._prepper.start(triangles, self.cull, self.budget)

    @property
    def simplified(self) -> int | None:
        """How many triangles the mesh is drawn with when simplified (None: it is drawn whole)."""
        proxy = self._mesh.proxy if self._mesh is not None else None
        return None if proxy is None else len(proxy.triangles)

    def _box_batch(self, dl: DrawList, unit: float, first_row: int) -> tuple[BoxBatch, int]:
        """The boxes' instance rows in a GL buffer, made again only when the boxes or the unit change."""
        if self._boxes is None or self._boxes[0] is not dl.volumes or self._boxes[1] != (unit, first_row):
            if self._boxes is not None:
                self._boxes[2].release()
            instances, batches = box_instances(shown_volumes(dl), unit, first_row)
            self._boxes = (dl.volumes, (unit, first_row), self.solid.boxes.batch(instances), batches)
            self.uploads["boxes"] += 1
        return self._boxes[2], self._boxes[3]

    def render(self, dl: DrawList, size: tuple[int, int], into: tuple[Any, tuple[int, int]] | None = None,
               cam: Projection | None = None) -> tuple[Any, Projection]:
        """Draw the 3D scene of ``dl`` at ``size`` (width, height) into :attr:`texture`.

        With ``into = (framebuffer, (x, y))`` the frame goes instead straight
        into that framebuffer (which needs a depth buffer), its bottom-left
        corner at GL pixel ``(x, y)``, and nothing outside that rectangle
        changes: the window's own framebuffer, so the frame costs no texture
        and no textured quad.  Returns the texture (None when drawn ``into``)
        and the camera it was drawn with (its ``rect`` is where the view lies
        in the frame, as in the exported frame): ``cam``, if :meth:`camera`
        gave it already for this draw list and size.
        """
        gl, ctx = self._gl, self.ctx
        width, height = int(size[0]), int(size[1])
        caller = ctx.fbo or ctx.screen   # (after a resize released ours)
        if into is None:
            _, draw, shown, _ = self._framebuffers((width, height))
            at = (0, 0)
        else:
            (draw, at), shown = into, into[0]
        lay, mesh, cam = self._frame(dl, width, height, cam)
        draw.use()
        frame = (int(at[0]), int(at[1]), width, height)
        ctx.viewport = frame
        ctx.scissor = frame
        draw.clear(*rgba(style.BACKGROUND), depth=1.0, viewport=frame)
        ctx.enable(gl.BLEND)
        ctx.blend_func = (gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA, gl.ONE, gl.ONE_MINUS_SRC_ALPHA)
        ctx.disable(gl.CULL_FACE)
        spheres = self.solid.spheres(dl)
        edges = edge_lines(dl, lay.unit)
        boxes, batches = self._box_batch(dl, lay.unit, 1 if len(edges) else 0)
        ray = ray_lines(dl, cam, lay.unit, (1 if len(edges) else 0) + batches)
        meshes = [(vao, None, 0.0) for vao in spheres[0::3]]
        if mesh is not None:
            front = None
            if mesh.winding and outside(cam, mesh.extremes[0]):   # back faces are all hidden: skip them
                front = "ccw" if mesh.winding > 0 else "cw"
            meshes = mesh.draws(front) + meshes
        self.culled = bool(meshes and meshes[0][1] is not None)
        x, y, w, h = cam.viewport
        placed = dataclasses.replace(cam, viewport=(x + frame[0], y + frame[1], w, h))
        self.solid.draw_scene(placed, meshes, edges, boxes, ray)
        self._markers(dl, cam, lay, frame)
        if shown is not draw:
            ctx.copy_framebuffer(shown, draw)   # the MSAA resolve, on the GPU
        for obj in spheres:
            obj.release()
        ctx.disable(gl.DEPTH_TEST)
        ctx.scissor = None
        if caller is not None:   # a headless context has no screen
            caller.use()
        return (self.texture if into is None else None), cam

    def camera(self, dl: DrawList, size: tuple[int, int]) -> Projection:
        """The camera :meth:`render` draws ``dl`` at ``size`` with, without drawing (clicks map through it)."""
        return self._frame(dl, int(size[0]), int(size[1]))[2]

    def _frame(self, dl: DrawList, width: int, height: int,
               cam: Projection | None = None) -> tuple[Any, LiveMesh | None, Projection]:
        """The frame's layout, the mesh on the GPU, and the camera (``cam`` if given)."""
        lay = layout(dl, width, height)
        mesh = self._live_mesh(dl)
        if cam is not None:
            return lay, mesh, cam
        # The camera's near and far planes are fitted to the mesh's extreme corners, not to all 3m of them.
        return lay, mesh, camera_3d(dl if mesh is None else dataclasses.replace(dl, triangles=mesh.extremes), lay)

    def _markers(self, dl: DrawList, cam: Projection, lay: Any, frame: tuple[int, int, int, int]) -> None:
        """The ray's origin and the closest hit, flat on top (as the exporter draws them; no labels)."""
        batch = Batch()
        overlay(dl, cam, lay, batch, [])
        data = batch.data()
        if not len(data):
            return
        gl, ctx = self._gl, self.ctx
        ctx.disable(gl.DEPTH_TEST)
        ctx.viewport = frame
        x0, y0, x1, y1 = lay.draw
        pad = 8 * lay.unit
        left, bottom = max(0, int(x0 - pad)), max(0, int(lay.height - y1 - pad))   # inside the frame
        right, top = min(lay.width, int(x1 + pad) + 1), min(lay.height, int(lay.height - y0 + pad) + 1)
        ctx.scissor = (frame[0] + left, frame[1] + bottom, max(0, right - left), max(0, top - bottom))
        self._flat["u_size"].value = (float(lay.width), float(lay.height))
        vao, rows = self.solid.scratch.vertex_array("markers", self._flat, data, ("2f 4f", "in_pos", "in_color"))
        vao.render(gl.TRIANGLES, vertices=rows)
        ctx.scissor = frame

    def read(self) -> np.ndarray:
        """The last frame as ``(height, width, 4)`` uint8, top row first (tests and screenshots only)."""
        if self.texture is None:
            raise ValueError("no live frame drawn yet")
        width, height = self.texture.size
        pixels = np.frombuffer(self.texture.read(alignment=1), dtype=np.uint8)
        return pixels.reshape(height, width, 4)[::-1].copy()

    def _release_targets(self) -> None:
        if self._targets is not None:
            if any(self.ctx.fbo is fbo for fbo in self._targets[1:3]):   # never leave a released one bound
                if self.ctx.screen is not None:
                    self.ctx.screen.use()
                else:
                    self.ctx.fbo = None
            for obj in self._targets[3]:
                obj.release()
        self._targets, self.texture = None, None

    def _release_mesh(self) -> None:
        if self._mesh is not None:
            self._mesh.release()
        self._mesh = None

    def close(self) -> None:
        """Release the texture, the framebuffers and the buffers (the context stays the caller's)."""
        self._release_targets()
        self._release_mesh()
        if self._boxes is not None:
            self._boxes[2].release()
            self._boxes = None
        self.solid.release_mesh()
        self.solid.boxes.release()
        self.solid.scratch.release()
