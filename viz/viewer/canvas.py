"""The viewer's canvas: the current step's frame, in a texture of the window's GL context.

A 2D frame, and a 3D frame whose camera rests, is the exporter's: the draw
list rendered by :class:`~viz.gl.FrameRenderer` (MSAA, text by Pillow) and
uploaded as a texture, only when what it shows changes (step, trace, size,
selection, camera, depth filter), so a still frame in the window is the
exported frame.  While the 3D camera moves (a drag, the wheel, "Reset view"),
each frame is drawn instead by the live painter (:class:`~viz.gl.live.LivePainter`)
straight into a texture, without the text; once the camera has rested for
``SETTLE_S`` seconds the exporter's frame replaces it.  Both draw the 3D view
through the same camera into the same rectangle (``camera3d.rect``), so a
click maps to the same ray either way.

The selected node is outlined on top of a 2D frame, and pixels map back to
world points so a click on the canvas can pick a node or move the ray.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Any

import numpy as np
from PIL import Image, ImageDraw

from raycaster.camera import Camera
from viz.viewer.state import AppState
from viz.drawlist.items import DrawList, node_views
from viz.drawlist.layout import Layout, layout

#: Outline colour of the node picked in the tree or on the canvas.
HIGHLIGHT = (255, 0, 200, 255)
#: Seconds the 3D camera rests before the exporter's frame replaces the live one.
SETTLE_S = 0.25
#: MSAA samples of the live 3D view (the still frame has the exporter's 4).
LIVE_SAMPLES = 0
#: The most triangles a live 3D frame draws on a software renderer; a bigger mesh is
#: drawn simplified to about this many while the camera moves (:mod:`viz.gl.live_mesh`).
LIVE_BUDGET = 10_000
#: Texture coordinates (top-left, bottom-right) of an uploaded image, and of a frame GL drew (rows bottom-up).
IMAGE_UV = ((0.0, 0.0), (1.0, 1.0))
GL_UV = ((0.0, 1.0), (1.0, 0.0))


def upload(ctx: Any, texture: Any, image: Image.Image) -> Any:
    """``image`` (RGBA) in a texture of ``ctx``: written into ``texture`` if it has
    the image's size, else a new texture (``texture`` is released)."""
    data = image.convert("RGBA").tobytes()
    if texture is not None and texture.size == image.size:
        texture.write(data)
        return texture
    if texture is not None:
        texture.release()
    return ctx.texture(image.size, 4, data)


class Canvas:
    """The textures of the window's context holding the frame shown.

    Parameters
    ----------
    ctx : moderngl.Context
        The window's context (``moderngl.create_context()`` after the window
        exists); the frame renderer and the live painter draw with it.
    live_samples : int
        MSAA samples of the live 3D view.
    direct : bool
        Whether live frames may be drawn straight into the window's framebuffer
        (``update(..., into_window=True)``); it needs a depth buffer (:func:`window_has_depth`).
    live_budget : int, None or "auto"
        The live painter's triangle budget (:class:`~viz.gl.live.LivePainter`):
        "auto" is :data:`LIVE_BUDGET` on a software renderer (llvmpipe) and
        None (every triangle, always) on a GPU.

    Attributes
    ----------
    mode : {"still", "live"}
        Which frame the last :meth:`update` returned.
    uv : ((float, float), (float, float))
        The texture coordinates to show that frame with (the live one is drawn bottom-up).
    camera3d : Projection or None
        The projection of the 3D frame shown (its ``rect``: where the view lies in the canvas).
    renders, live_frames, window_frames : int
        How many still and live frames were drawn, and how many of the live ones straight into the window.
    cast : (Trace, (3,) ndarray) or None
        The trace of the ray a click cast and its hit point (ringed while that trace is shown).
    pending : (DrawList, (int, int), (float, float) or None) or None
        A live frame left to draw straight into the window (:meth:`draw_into_window`):
        its draw list, size, and the window pixel of its top-left corner.
    """

    def __init__(self, ctx: Any, live_samples: int = LIVE_SAMPLES, direct: bool = False,
                 live_budget: int | None | str = "auto") -> None:
        from viz.gl import FrameRenderer
        from viz.gl.live import LivePainter
        from viz.gl.proxy import software_renderer

        self.ctx = ctx
        self.renderer = FrameRenderer(ctx=ctx)
        if live_budget == "auto":
            live_budget = LIVE_BUDGET if software_renderer(ctx) else None
        self.live = LivePainter(ctx, live_samples, budget=live_budget)
        self.texture: Any = None
        self.key: tuple | None = None
        self.layout: Layout | None = None
        self.image: Image.Image | None = None
        self.renders = 0
        self.live_frames = 0
        self.window_frames = 0
        self.mode = "still"
        self.uv = IMAGE_UV
        self.camera3d: Any = None
        self._live_key: tuple | None = None
        self._drawlist: tuple | None = None     # (scene key, draw list)
        self._camera_seen: Camera | None = None
        self._scene_seen: tuple | None = None
        self._moved_at = -math.inf
        self._drag_moved = False
        self.cast: tuple | None = None   # (trace, hit point) of the ray a click cast: ringed by viz.viewer.panels_view
        self.pending: tuple | None = None
        self.direct = direct

    def update(self, state: AppState, size: tuple[int, int], into_window: bool = False) -> Any:
        """The texture showing ``state`` at ``size`` (width, height), re-rendered if anything changed.

        With ``into_window`` a live 3D frame is not drawn into a texture: it is
        left :attr:`pending` and None is returned; the caller says where it goes
        (:meth:`place`) and has it drawn into the window's framebuffer before
        the panels (:meth:`draw_into_window`), which saves a software renderer
        the textured quad of a whole canvas each frame.
        """
        width, height = max(16, min(3840, int(size[0]))), max(16, min(2160, int(size[1])))
        self.pending = None
        if state.query.scene.dim == 3:
            return self._update_3d(state, width, height, into_window)
        self.mode, self.uv = "still", IMAGE_UV
        key = (state.version, id(state.query.trace), state.query.player.step, width, height, state.view.selected,
               state.view.max_depth, state.window.presenter, state.view.canvas_layout)
        if key != self.key or self.texture is None:
            drawlist = state.drawlist()
            image = self.renderer.render(drawlist, (width, height))
            self.layout = layout(drawlist, width, height)
            if state.view.selected is not None:
                outline_node(image, self.layout, state)
            self._upload(image)
            self.image, self.key = image, key
            self.renders += 1
        return self.texture

    def drawlist(self, state: AppState) -> DrawList:
        """``state.drawlist()`` with the current camera; made again only when the step or the scene changes."""
        scene = (state.version, id(state.query.trace), state.query.player.step, state.view.max_depth,
                 state.window.presenter, state.view.quiet_boxes, state.view.canvas_layout)
        if self._drawlist is None or self._drawlist[0] != scene:
            self._drawlist = (scene, state.drawlist())
        drawlist = self._drawlist[1]
        if state.view.camera is None or state.view.camera == drawlist.camera:
            return drawlist
        return dataclasses.replace(drawlist, camera=state.view.camera)

    def _update_3d(self, state: AppState, width: int, height: int, into_window: bool = False) -> Any:
        """The live frame while the camera moves, else the exporter's frame (see the module's notes)."""
        from viz.gl.camera import camera_3d

        now = time.monotonic()
        camera = state.view.camera   # a Camera is a value: hashable, compared by its fields
        scene = (state.version, id(state.query.trace), state.query.player.step, state.view.max_depth,
                 state.window.presenter, state.view.quiet_boxes, state.view.canvas_layout)
        dragging = state.view.dragging in ("orbit", "pan")
        if camera != self._camera_seen:
            if self._camera_seen is not None and scene == self._scene_seen:   # the view moved, nothing else
                self._moved_at = now
                self._drag_moved = self._drag_moved or dragging
            self._camera_seen = camera
        self._scene_seen = scene
        self._drag_moved = self._drag_moved and dragging
        drawlist = self.drawlist(state)
        if self._drag_moved or now - self._moved_at < SETTLE_S:
            self.mode = "live"
            if into_window:   # drawn every frame: the window is cleared every frame
                self.camera3d = self.live.camera(drawlist, (width, height))
                self.pending = (drawlist, (width, height), None)
                self._live_key = None
                return None
            key = (scene, camera, width, height)
            if key != self._live_key or self.mode != "live":
                _, self.camera3d = self.live.render(drawlist, (width, height))
                self._live_key = key
                self.live_frames += 1
            self.mode, self.uv = "live", GL_UV
            return self.live.texture
        key = (scene, camera, width, height)
        if key != self.key or self.texture is None:
            image = self.renderer.render(drawlist, (width, height))
            self.layout = layout(drawlist, width, height)
            self.camera3d = camera_3d(drawlist, self.layout)   # the live frame of this camera has the same one
            self._upload(image)
            self.image, self.key = image, key
            self.renders += 1
            if state.window.loading is None:   # (not while a mesh's loading thread needs the CPU)
                self.live.prepare(drawlist)   # a big mesh is simplified now, in the background, not when the first drag starts
        self.mode, self.uv = "still", IMAGE_UV
        return self.texture

    def place(self, top_left: tuple[float, float]) -> None:
        """Where the :attr:`pending` live frame goes: the window pixel (y down) of its top-left corner."""
        if self.pending is not None:
            self.pending = (*self.pending[:2], (float(top_left[0]), float(top_left[1])))

    def draw_into_window(self, window_height: int) -> bool:
        """Draw the :attr:`pending` live frame into the window's framebuffer (``window_height``
        pixels high), once it is placed; whether one was drawn.  Call it after the window is
        cleared and before imgui draws (hello_imgui's ``before_imgui_render``)."""
        pending, self.pending = self.pending, None
        if pending is None or pending[2] is None or self.ctx.screen is None:
            return False
        drawlist, (width, height), (left, top) = pending
        bottom = int(round(window_height - top - height))
        at = (int(round(left)), bottom)   # the camera of update(), which clicks this frame were mapped through
        self.camera3d = self.live.render(drawlist, (width, height), into=(self.ctx.screen, at), cam=self.camera3d)[1]
        self.live_frames += 1
        self.window_frames += 1
        return True

    def _upload(self, image: Image.Image) -> None:
        self.texture = upload(self.ctx, self.texture, image)

    def to_world(self, pixel: tuple[float, float]) -> tuple[float, float] | None:
        """The 2D world point under canvas ``pixel`` (relative to the image's top-left)."""
        if self.layout is None:
            return None
        lay = self.layout
        return ((pixel[0] - lay.offset[0]) / lay.scale, (lay.offset[1] - pixel[1]) / lay.scale)

    def to_pixel(self, point: tuple[float, ...]) -> tuple[float, float] | None:
        """Canvas pixel of a 2D world ``point``."""
        if self.layout is None:
            return None
        p = self.layout.to_pixels(np.array(point[:2], dtype=float))[0]
        return float(p[0]), float(p[1])

    def close(self) -> None:
        """Release the textures and the renderers' buffers (the context stays the window's)."""
        if self.texture is not None:
            self.texture.release()
            self.texture = None
        self.live.close()
        self.renderer.close()


def window_has_depth(ctx: Any) -> bool:
    """Whether the window's framebuffer of ``ctx`` has a depth buffer a live frame can be drawn with."""
    screen = getattr(ctx, "screen", None)
    bits = getattr(screen, "bits", None) or {}
    return int(bits.get("depth", 0)) >= 16


def outline_node(image: Image.Image, lay: Layout, state: AppState) -> None:
    """Draw the selected node's box (or BSP region) outline over ``image``, in place."""
    nodes = node_views(state.query.structure)
    if state.view.selected is None or not 0 <= state.view.selected < len(nodes):
        return
    node = nodes[state.view.selected]
    draw = ImageDraw.Draw(image)
    width = max(2, round(4 * lay.unit))
    region = None
    if state.kind == "bsp" and hasattr(state.query.structure, "region"):
        region = [tuple(p) for p in state.query.structure.region(node.id)]  # type: ignore[attr-defined]
    if region and len(region) >= 3:
        pixels = [tuple(map(float, q)) for q in lay.to_pixels(np.array(region, dtype=float))]
        draw.line(pixels + [pixels[0]], fill=HIGHLIGHT, width=width, joint="curve")
    elif node.bounds is not None and not node.bounds.is_empty:
        (x0, y0), (x1, y1) = lay.to_pixels(np.array([node.bounds.lo[:2], node.bounds.hi[:2]], dtype=float))
        draw.rectangle([min(x0, x1), min(y0, y1), max(x0, x1), max(y0, y1)], outline=HIGHLIGHT, width=width)
