"""The Image window's model: a whole image of the current structure from the current camera,
what each pixel cost, and the ray of a clicked pixel.  No imgui and no GL here
(the window is :mod:`viz.viewer.panels_image`).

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
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from raycaster.camera import Camera, RenderResult, construct_ray_through_pixel
from raycaster.geometry import Ray
from raycaster.structures import Structure
from viz.drawlist.items import default_camera

if TYPE_CHECKING:
    from viz.viewer.state import AppState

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


def camera_of(state: AppState) -> Camera:
    """The viewer's 3D camera (``state.camera``; a default view when there is none) as a :class:`Camera`."""
    spec = state.camera or default_camera(state.scene.bounds)
    return Camera(spec["eye"], spec["target"], spec.get("up", (0.0, 1.0, 0.0)), float(spec.get("fov", 40.0)))


def start_render(state: AppState) -> bool:
    """Render the current structure from the current camera at ``state.image.size`` on a worker thread.

    False with a status line when it cannot start (a 2D scene, a bad camera, a render running).
    """
    view = state.image
    if state.scene.dim != 3:
        state.status = "rayviz: the image needs a 3D scene (a 2D lesson has no camera image)"
        return False
    if view.job is not None:
        state.status = "rayviz: a render is already running"
        return False
    try:
        camera = camera_of(state)
    except (ValueError, KeyError, TypeError) as error:
        state.status = f"rayviz: cannot render from this camera: {error}"
        return False
    view.job = RenderJob(state.structure, camera, tuple(view.size))  # type: ignore[arg-type]
    return True


def poll(state: AppState) -> bool:
    """Take the finished render, if any (call once a frame); True when a new image arrived."""
    view = state.image
    job = view.job
    if job is None or not job.done:
        return False
    view.job = None
    if job.result is None:
        state.status = f"rayviz: the render failed: {job.error}"
        return False
    view.result, view.camera, view.structure = job.result, job.camera, job.structure
    view.rendered_size, view.seconds = job.size, job.seconds
    view.version += 1
    return True


def forget_if_stale(state: AppState) -> None:
    """Drop the image when the scene it shows is no longer the viewer's (another lesson or mesh)."""
    view = state.image
    if view.structure is not None and view.structure.scene is not state.scene:
        view.result, view.camera, view.structure = None, None, None
        view.version += 1


def out_of_date(state: AppState) -> bool:
    """True when the image was rendered with another structure or camera than the current ones."""
    view = state.image
    if view.result is None or view.camera is None:
        return False
    try:
        now = camera_of(state)
    except (ValueError, KeyError, TypeError):
        return True
    same_camera = all(np.array_equal(getattr(now, a), getattr(view.camera, a)) for a in ("eye", "target", "up")) \
        and now.fov == view.camera.fov
    return view.structure is not state.structure or not same_camera


def heat_colours(values: NDArray[np.integer], top: int | None = None) -> NDArray[np.uint8]:
    """``values`` (one count per pixel) as ``(h, w, 3)`` colours of :data:`COLORMAP`, 0 .. ``top`` (default: the max)."""
    from matplotlib import colormaps

    top = max(int(values.max()) if top is None else int(top), 1)
    rgba = colormaps[COLORMAP](np.clip(values / top, 0.0, 1.0))
    return (rgba[..., :3] * 255.0 + 0.5).astype(np.uint8)


def pixel_ray(view: ImageView, i: int, j: int) -> Ray:
    """The ray through pixel ``(i, j)`` of the rendered image (its camera and size)."""
    assert view.camera is not None
    width, height = view.rendered_size
    return construct_ray_through_pixel(view.camera, i, j, width, height)


def cast_pixel(state: AppState, i: int, j: int) -> bool:
    """Make pixel ``(i, j)``'s ray the current ray (re-traced, timeline at step 1); False with a status line."""
    from viz.viewer.state import retrace, set_ray  # (app_state holds an ImageView: imported here)

    view = state.image
    if view.result is None or view.camera is None:
        state.status = "rayviz: render the image first"
        return False
    try:
        ray = pixel_ray(view, i, j)
    except ValueError as error:
        state.status = f"rayviz: {error}"
        return False
    origin, direction = [float(v) for v in ray.origin], [float(v) for v in ray.direction]
    if state.ray is None:   # the build or a point query was shown: this becomes a ray query
        old = (state.build_query, state.point)
        state.build_query, state.point, state.ray = False, None, (origin, direction)
        if not retrace(state):
            state.build_query, state.point = old
            state.ray = None
            return False
    elif not set_ray(state, origin, direction):
        return False
    primitive = int(view.result.primitive[j, i])
    label = state.scene[primitive].label if primitive >= 0 else "nothing"
    state.status = f"pixel ({i}, {j}): its ray hits {label or primitive}; step through it on the canvas"
    return True
