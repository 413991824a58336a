"""The Image window's operations: render on a worker thread, take the result, cast a clicked pixel's ray.

The model is :mod:`viz.viewer.heatmap_view`; the window is :mod:`viz.viewer.panels_image`.
"""

from __future__ import annotations

from raycaster.camera import Camera, construct_ray_through_pixel
from viz.drawlist.items import default_camera
from viz.viewer.actions.query import retrace, set_ray
from viz.viewer.heatmap_view import RenderJob
from viz.viewer.state import AppState


def camera_of(state: AppState) -> Camera:
    """The viewer's 3D camera (``state.view.camera``; a default view when there is none) as a :class:`Camera`."""
    return state.view.camera or default_camera(state.query.scene.bounds)


def start_render(state: AppState) -> bool:
    """Render the current structure from the current camera at ``state.window.image.size`` on a worker thread.

    False with a status line when it cannot start (a 2D scene, a bad camera, a render running).
    """
    view = state.window.image
    if state.query.scene.dim != 3:
        state.view.status = "rayviz: the image needs a 3D scene (a 2D lesson has no camera image)"
        return False
    if view.job is not None:
        state.view.status = "rayviz: a render is already running"
        return False
    try:
        camera = camera_of(state)
    except (ValueError, KeyError, TypeError) as error:
        state.view.status = f"rayviz: cannot render from this camera: {error}"
        return False
    view.job = RenderJob(state.query.structure, camera, tuple(view.size))  # type: ignore[arg-type]
    return True


def poll(state: AppState) -> bool:
    """Take the finished render, if any (call once a frame); True when a new image arrived."""
    view = state.window.image
    job = view.job
    if job is None or not job.done:
        return False
    view.job = None
    if job.result is None:
        state.view.status = f"rayviz: the render failed: {job.error}"
        return False
    view.result, view.camera, view.structure = job.result, job.camera, job.structure
    view.rendered_size, view.seconds = job.size, job.seconds
    view.version += 1
    return True


def forget_if_stale(state: AppState) -> None:
    """Drop the image when the scene it shows is no longer the viewer's (another lesson or mesh)."""
    view = state.window.image
    if view.structure is not None and view.structure.scene is not state.query.scene:
        view.result, view.camera, view.structure = None, None, None
        view.version += 1


def out_of_date(state: AppState) -> bool:
    """True when the image was rendered with another structure or camera than the current ones."""
    view = state.window.image
    if view.result is None or view.camera is None:
        return False
    try:
        now = camera_of(state)
    except (ValueError, KeyError, TypeError):
        return True
    return view.structure is not state.query.structure or now != view.camera


def cast_pixel(state: AppState, i: int, j: int) -> bool:
    """Make pixel ``(i, j)``'s ray the current ray (re-traced, timeline at step 1); False with a status line."""
    view = state.window.image
    if view.result is None or view.camera is None:
        state.view.status = "rayviz: render the image first"
        return False
    try:
        ray = construct_ray_through_pixel(view.camera, i, j, *view.rendered_size)
    except ValueError as error:
        state.view.status = f"rayviz: {error}"
        return False
    origin, direction = [float(v) for v in ray.origin], [float(v) for v in ray.direction]
    if state.query.ray is None:   # the build or a point query was shown: this becomes a ray query
        old = (state.query.build_query, state.query.point)
        state.query.build_query, state.query.point, state.query.ray = False, None, (origin, direction)
        if not retrace(state):
            state.query.build_query, state.query.point = old
            state.query.ray = None
            return False
    elif not set_ray(state, origin, direction):
        return False
    primitive = int(view.result.primitive[j, i])
    label = state.query.scene[primitive].label if primitive >= 0 else "nothing"
    state.view.status = f"pixel ({i}, {j}): its ray hits {label or primitive}; step through it on the canvas"
    return True
