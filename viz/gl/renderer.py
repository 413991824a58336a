"""The frame renderer: one headless GL context, a draw list in, an RGBA image or a PNG out.

A frame is a slide (:func:`viz.slide.compose.compose`): drawn into a 4x MSAA
framebuffer (3D first, depth-tested, then the flat scene clipped to the
picture, then the panels round it: tree, pseudocode, legend, words), resolved,
read back, and the text is drawn over it with Pillow.  The framebuffer holds
premultiplied colour (at an antialiased edge the resolved colour is scaled by
its coverage); transparent frames are un-premultiplied before they leave, so
PNGs carry straight alpha and no dark fringes.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
from PIL import Image

from viz.drawlist import style
from viz.drawlist.items import DrawList
from viz.drawlist.marks import mark_glyphs
from viz.gl.camera import camera_3d
from viz.gl.flat import paint_scene
from viz.gl.glyphs import draw_labels, paint_glyphs
from viz.gl.shaders import FRAGMENT_2D, VERTEX_2D
from viz.gl.solid import SolidPainter, overlay
from viz.gl.tessellate import Batch, rgba
from viz.gl.text import Text, draw_texts, pending_boxes
from viz.slide.compose import compose

MIN_SIZE = (16, 16)
MAX_SIZE = (3840, 2160)


def check_size(size: tuple[int, int]) -> tuple[int, int]:
    """``size`` as two ints, or a ValueError when it is not within ``MIN_SIZE`` .. ``MAX_SIZE``."""
    try:
        width, height = (int(v) for v in size)
    except (TypeError, ValueError):
        raise ValueError(f"size must be (width, height), got {size!r}") from None
    if not (MIN_SIZE[0] <= width <= MAX_SIZE[0] and MIN_SIZE[1] <= height <= MAX_SIZE[1]):
        raise ValueError(f"frame size {width}x{height} is outside {MIN_SIZE[0]}..{MAX_SIZE[0]} x "
                         f"{MIN_SIZE[1]}..{MAX_SIZE[1]}")
    return width, height


class FrameRenderer:
    """One GL context, reused for every frame it renders: its own headless one
    (EGL), or a window's.

    Parameters
    ----------
    samples : int
        MSAA samples wanted; capped by what the driver offers (llvmpipe: 4).
    ctx : moderngl.Context, optional
        A context to draw with instead of a new headless one, e.g. the
        viewer window's (``moderngl.create_context()``).  The renderer draws
        into its own framebuffers and leaves the caller's framebuffer bound
        again after each frame; :meth:`close` does not release a context it
        was given.
    """

    def __init__(self, samples: int = 4, ctx: object | None = None) -> None:
        import moderngl

        self._gl = moderngl
        self._own_ctx = ctx is None
        if ctx is not None:
            self.ctx = ctx
        else:
            try:
                self.ctx = moderngl.create_standalone_context(backend="egl", require=330)
            except Exception as error:  # no EGL / no GL driver: say so in one line
                raise RuntimeError(f"cannot create an offscreen OpenGL context through EGL: {error}") from None
        self.samples = min(int(samples), int(self.ctx.max_samples))
        if self.samples < 2:
            self.samples = 0
        self._flat = self.ctx.program(vertex_shader=VERTEX_2D, fragment_shader=FRAGMENT_2D)
        self._solid = SolidPainter(self.ctx)
        self._targets: dict[tuple[int, int], tuple] = {}

    def _framebuffers(self, size: tuple[int, int]) -> tuple:
        """``(msaa_2d, msaa_3d, plain, ...)`` of ``size``; buffers of another size are released first."""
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

    def close(self) -> None:
        """Release the GL context and everything in it."""
        mine = [obj for objects in self._targets.values() for obj in objects]
        if not self._own_ctx and any(self.ctx.fbo is obj for obj in mine):   # never leave a released one bound
            if self.ctx.screen is not None:
                self.ctx.screen.use()
            else:
                self.ctx.fbo = None
        for objects in self._targets.values():
            for obj in objects:
                obj.release()
        self._targets.clear()
        cached = getattr(self._solid, "_mesh_cache", None)   # a shared context outlives us: free the mesh
        if cached is not None and not self._own_ctx:
            cached[1].release()
        self._solid.forget()
        if self._own_ctx:
            self.ctx.release()
        else:
            self._solid.scratch.release()

    def __enter__(self) -> "FrameRenderer":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def render(self, drawlist: DrawList, size: tuple[int, int] = (1920, 1080),
               transparent: bool = False) -> Image.Image:
        """The frame of ``drawlist`` as an RGBA image of ``size`` (width, height).

        With ``transparent`` the background is clear (alpha 0) and colours are
        straight (un-premultiplied); otherwise alpha is 255 everywhere.
        """
        width, height = check_size(size)
        if self._own_ctx:
            # Several headless renderers may live in one thread: make ours current.
            with self.ctx:
                return self._render(drawlist, width, height, transparent)
        return self._render(drawlist, width, height, transparent)

    def _render(self, drawlist: DrawList, width: int, height: int, transparent: bool) -> Image.Image:
        """:meth:`render` with this renderer's context current."""
        caller_fbo = None if self._own_ctx else (self.ctx.fbo or self.ctx.screen)   # the window's, rebound after the frame
        slide = compose(drawlist, width, height)
        lay = slide.picture
        scene, batch = Batch(), Batch()   # scene: clipped to the drawing area
        texts: list[Text] = []
        msaa_2d, msaa_3d, plain, *_ = self._framebuffers((width, height))
        msaa = msaa_3d if drawlist.dim == 3 else msaa_2d
        gl, ctx = self._gl, self.ctx
        msaa.use()
        bg = (0.0, 0.0, 0.0, 0.0) if transparent else rgba(style.BACKGROUND)
        msaa.clear(*bg, depth=1.0)
        ctx.enable(gl.BLEND)
        ctx.blend_func = (gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA, gl.ONE, gl.ONE_MINUS_SRC_ALPHA)
        ctx.disable(gl.CULL_FACE)
        released = []
        project = None   # world to pixels, for the marks: the 3D frame's own projection
        if drawlist.dim == 3:
            cam = camera_3d(drawlist, lay)
            project = lambda points: cam.project(points)[0]  # noqa: E731
            released += self._solid.draw(drawlist, cam, lay, texts)
            overlay(drawlist, cam, lay, scene, texts)
        else:
            paint_scene(drawlist, lay, scene, texts)
        x0, y0, x1, y1 = lay.draw
        pad = 8 * lay.unit   # strokes on the view's edge stay whole
        clip = (int(x0 - pad), int(height - y1 - pad), int(x1 - x0 + 2 * pad + 1), int(y1 - y0 + 2 * pad + 1))
        texts = [t for t in texts if x0 - pad <= t.xy[0] <= x1 + pad and y0 - pad <= t.xy[1] <= y1 + pad]
        paint_glyphs(mark_glyphs(drawlist, lay, project), batch, texts)   # the picture's marks: n, d, t, α...
        pending_boxes(scene, texts, lay.unit)   # on top of the scene, under the names
        panel_texts: list[Text] = []
        paint_glyphs(slide.glyphs, batch, panel_texts)   # the panels round the picture (none when compact)
        if transparent or any(t.halo for t in panel_texts):   # drawn as the scene's labels, at the same whole pixels
            texts, panel_texts = texts + [replace(t, xy=(round(t.xy[0]), round(t.xy[1]))) for t in panel_texts], []
        ctx.viewport = (0, 0, width, height)
        ctx.disable(gl.DEPTH_TEST)
        self._flat["u_size"].value = (float(width), float(height))
        for use, part, scissor in (("scene", scene, clip), ("legend", batch, None)):
            data = part.data()
            if len(data):
                ctx.scissor = scissor
                vao, rows = self._solid.scratch.vertex_array(use, self._flat, data, ("2f 4f", "in_pos", "in_color"))
                vao.render(gl.TRIANGLES, vertices=rows)
        ctx.scissor = None
        ctx.copy_framebuffer(plain, msaa)
        pixels = np.frombuffer(plain.read(components=4, alignment=1), dtype=np.uint8)
        for obj in released:
            obj.release()
        if caller_fbo is not None:
            caller_fbo.use()
        rgba_pixels = pixels.reshape(height, width, 4)[::-1].copy()
        if transparent:
            rgba_pixels = unpremultiply(rgba_pixels)
        else:
            rgba_pixels[..., 3] = 255
        return draw_labels(draw_texts(Image.fromarray(rgba_pixels, "RGBA"), texts), panel_texts)


def unpremultiply(pixels: np.ndarray) -> np.ndarray:
    """Straight alpha from the resolved, coverage-premultiplied colour of ``pixels`` ``(h, w, 4)`` uint8."""
    alpha = pixels[..., 3:4].astype(np.float32)
    rgb = pixels[..., :3].astype(np.float32)
    edge = (alpha > 0) & (alpha < 255)
    scaled = np.where(edge, rgb * 255.0 / np.maximum(alpha, 1.0), rgb)
    out = pixels.copy()
    out[..., :3] = np.clip(np.rint(scaled), 0, 255).astype(np.uint8)
    out[..., :3][pixels[..., 3] == 0] = 0
    return out


def render_png(drawlist: DrawList, path: str | Path, size: tuple[int, int] = (1920, 1080),
               transparent: bool = False, dpi: int = 144, renderer: FrameRenderer | None = None) -> Path:
    """Render ``drawlist`` and save it as a PNG with ``dpi`` metadata; returns the path.

    Pass a ``renderer`` to reuse its GL context across many frames; without
    one a renderer is made for this frame and closed after it.
    """
    check_size(size)
    own = renderer is None
    renderer = renderer or FrameRenderer()
    try:
        image = renderer.render(drawlist, size, transparent)
    finally:
        if own:
            renderer.close()
    path = Path(path)
    image.save(path, format="PNG", dpi=(dpi, dpi), compress_level=4)   # as viz.export.frames.PNG_LEVEL
    return path
