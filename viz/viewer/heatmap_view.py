"""The Image window's model: a whole image of the current structure from the current camera,
what each pixel cost, and the ray of a clicked pixel.  No imgui and no GL here
(the operations are :mod:`viz.viewer.actions.image`, the window :mod:`viz.viewer.panels_image`).

The image is :func:`viz.export.render.render` (the batch traversal where the
structure has one, else the slide's reference loop), run on a worker thread
when the Render button is pressed, so the window keeps drawing ("rendering…")
meanwhile; nothing is rendered per frame.  A click on pixel ``(i, j)`` casts
``construct_ray_through_pixel(camera, i, j, width, height)`` with the camera
and size the image was rendered with, as the current ray: the step-through
view then shows that pixel's ray from step 1.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from raycaster.camera import Camera, RenderResult
from raycaster.structures import Structure

#: Image sizes offered (small: the reference loop is pure Python).
SIZES: tuple[tuple[int, int], ...] = ((80, 60), (160, 120), (320, 240))
#: Counters the heatmap can show, with their labels.
METRICS: tuple[tuple[str, str], ...] = (("primitive_tests", "primitive tests"), ("box_tests", "box tests"),
                                        ("node_visits", "node visits"), ("cell_visits", "cell visits"))
#: The heatmap's colour map (perceptual, as ``rayviz render --heatmap``).
COLORMAP = "inferno"


class RenderJob:
    """One render on a worker thread (daemon: closing the window does not wait for it)."""

    def __init__(self, structure: Structure, camera: Camera, size: tuple[int, int]) -> None:
        self.structure, self.camera, self.size = structure, camera, size
        self.result: RenderResult | None = None
        self.error: str = ""
        self.started = time.perf_counter()
        self.seconds = 0.0
        self._thread = threading.Thread(target=self._run, daemon=True, name="rayviz-render")
        self._thread.start()

    def _run(self) -> None:
        from viz.export.render import render

        try:
            self.result = render(self.structure, self.camera, self.size[0], self.size[1], progress=False)
        except (ValueError, MemoryError) as error:
            self.error = str(error)
        self.seconds = time.perf_counter() - self.started

    @property
    def done(self) -> bool:
        """True once the render has finished (or failed)."""
        return not self._thread.is_alive()

    def wait(self, seconds: float | None = None) -> bool:
        """Block until done (or ``seconds`` passed); True if done."""
        self._thread.join(seconds)
        return self.done


@dataclass
class ImageView:
    """What the Image window shows and was rendered with.

    Attributes
    ----------
    on : bool
        Whether the window is shown.
    size : (int, int)
        The next render's width and height.
    metric : str
        The counter the heatmap shows (one of :data:`METRICS`).
    result : RenderResult or None
        The last finished render.
    camera, structure, rendered_size
        What ``result`` was rendered with (a click casts that camera's pixel ray).
    seconds : float
        How long it took.
    job : RenderJob or None
        The render in progress.
    textures : dict
        The window's GL textures and what they show (owned by :mod:`viz.viewer.panels_image`).
    version : int
        Incremented on each new result (the textures are uploaded again).
    """

    on: bool = False
    size: tuple[int, int] = SIZES[1]
    metric: str = "primitive_tests"
    result: RenderResult | None = None
    camera: Camera | None = None
    structure: Structure | None = None
    rendered_size: tuple[int, int] = (0, 0)
    seconds: float = 0.0
    job: RenderJob | None = None
    textures: dict[str, Any] = field(default_factory=dict)
    version: int = 0


def heat_colours(values: NDArray[np.integer], top: int | None = None) -> NDArray[np.uint8]:
    """``values`` (one count per pixel) as ``(h, w, 3)`` colours of :data:`COLORMAP`, 0 .. ``top`` (default: the max)."""
    from matplotlib import colormaps

    top = max(int(values.max()) if top is None else int(top), 1)
    rgba = colormaps[COLORMAP](np.clip(values / top, 0.0, 1.0))
    return (rgba[..., :3] * 255.0 + 0.5).astype(np.uint8)
