"""The viewer's canvas: the current step's draw list, rendered by the exporter's
:class:`~viz.gl.FrameRenderer` into a texture of the window's GL context.

A frame is rendered only when what it shows changes (step, trace, size,
selection); otherwise the texture of the last frame is drawn again.  The
selected node is outlined on top of the frame (2D), and pixels map back to
world points so a click on the canvas can pick a node or move the ray.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from PIL import Image, ImageDraw

from viz.app_state import AppState
from viz.layout import Layout, layout

#: Outline colour of the node picked in the tree or on the canvas.
HIGHLIGHT = (255, 0, 200, 255)


class Canvas:
    """A texture of the window's context holding the last rendered frame.

    Parameters
    ----------
    ctx : moderngl.Context
        The window's context (``moderngl.create_context()`` after the window
        exists); the frame renderer draws with it.
    """

    def __init__(self, ctx: Any) -> None:
        from viz.gl import FrameRenderer

        self.ctx = ctx
        self.renderer = FrameRenderer(ctx=ctx)
        self.texture: Any = None
        self.key: tuple | None = None
        self.layout: Layout | None = None
        self.image: Image.Image | None = None
        self.renders = 0

    def update(self, state: AppState, size: tuple[int, int]) -> Any:
        """The texture showing ``state`` at ``size`` (width, height), re-rendered if anything changed."""
        width, height = max(16, min(3840, int(size[0]))), max(16, min(2160, int(size[1])))
        key = (state.version, id(state.trace), state.player.step, width, height, state.selected)
        if key != self.key or self.texture is None:
            drawlist = state.drawlist()
            image = self.renderer.render(drawlist, (width, height))
            self.layout = layout(drawlist, width, height)
            if state.selected is not None and state.scene.dim == 2:
                outline_node(image, self.layout, state)
            self._upload(image)
            self.image, self.key = image, key
            self.renders += 1
        return self.texture

    def _upload(self, image: Image.Image) -> None:
        data = image.convert("RGBA").tobytes()
        if self.texture is None or self.texture.size != image.size:
            if self.texture is not None:
                self.texture.release()
            self.texture = self.ctx.texture(image.size, 4, data)
        else:
            self.texture.write(data)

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
        """Release the texture and the renderer's buffers (the context stays the window's)."""
        if self.texture is not None:
            self.texture.release()
            self.texture = None
        self.renderer.close()


def outline_node(image: Image.Image, lay: Layout, state: AppState) -> None:
    """Draw the selected node's box (or BSP region) outline over ``image``, in place."""
    nodes = state.structure.nodes()
    if state.selected is None or not 0 <= state.selected < len(nodes):
        return
    node = nodes[state.selected]
    draw = ImageDraw.Draw(image)
    width = max(2, round(4 * lay.unit))
    region = None
    if state.kind == "bsp" and hasattr(state.structure, "region"):
        region = [tuple(p) for p in state.structure.region(node.id)]  # type: ignore[attr-defined]
    if region and len(region) >= 3:
        pixels = [tuple(map(float, q)) for q in lay.to_pixels(np.array(region, dtype=float))]
        draw.line(pixels + [pixels[0]], fill=HIGHLIGHT, width=width, joint="curve")
    elif node.bounds is not None and not node.bounds.is_empty:
        (x0, y0), (x1, y1) = lay.to_pixels(np.array([node.bounds.lo[:2], node.bounds.hi[:2]], dtype=float))
        draw.rectangle([min(x0, x1), min(y0, y1), max(x0, x1), max(y0, y1)], outline=HIGHLIGHT, width=width)
