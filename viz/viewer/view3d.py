"""The viewer's 3D view: the operations that move its camera or cast a ray from it.

No imgui and no GL here: the canvas's mouse handling
(:mod:`viz.viewer.panels_view`) calls these, and so can a test.  The camera lives in
``state.view.camera`` (the :class:`~raycaster.camera.Camera` the draw list, the exporter and every other window
read), so whatever moves it moves every view of it.  Before the first move,
the camera the scene opened with is kept in ``state.view.home_camera``:
:func:`reset_view` puts it back.
"""

from __future__ import annotations

from raycaster.camera import Camera
from viz.viewer import orbit
from viz.viewer.state import AppState
from viz.viewer.actions.query import set_ray


def view_camera(state: AppState) -> Camera:
    """``state.view.camera``; a scene without one gets the default camera it is drawn with, from now on."""
    if state.view.camera is None:
        state.view.camera = state.drawlist().camera
    if state.view.camera is None:
        raise ValueError("a 2D view has no camera")
    return state.view.camera


def _move(state: AppState, camera: Camera) -> None:
    if state.view.home_camera is None:
        state.view.home_camera = view_camera(state)
    state.view.camera = camera


def orbit_view(state: AppState, dx: float, dy: float) -> None:
    """Turn the view around its target for a drag of ``(dx, dy)`` pixels (see :func:`viz.viewer.orbit.orbit_pixels`)."""
    _move(state, orbit.orbit_pixels(view_camera(state), dx, dy))


def pan_view(state: AppState, dx: float, dy: float, view_height: float) -> None:
    """Slide the view for a drag of ``(dx, dy)`` pixels over a view ``view_height`` pixels high."""
    _move(state, orbit.pan(view_camera(state), dx, dy, view_height))


def zoom_view(state: AppState, steps: float) -> None:
    """Dolly the eye towards the target by ``steps`` wheel notches (negative: away)."""
    _move(state, orbit.dolly(view_camera(state), steps))


def reset_view(state: AppState) -> bool:
    """Put back the camera the scene opened with; False when the view was never moved."""
    if state.view.home_camera is None:
        return False
    state.view.camera = state.view.home_camera
    return True


def cast_through_pixel(state: AppState, pixel: tuple[float, float], rect: tuple[float, float, float, float]) -> bool:
    """Cast the camera ray through ``pixel`` of the view drawn into ``rect`` as the query's ray.

    The query is traced again and the timeline restarts at its first step
    (:func:`viz.viewer.actions.query.set_ray`).  Returns False, with the status line
    saying why, when the pixel is outside the view or the query has no ray.
    """
    try:
        origin, direction = orbit.pixel_ray(view_camera(state), pixel, rect)
    except ValueError as error:
        state.view.status = f"rayviz: {error}"
        return False
    if not set_ray(state, list(origin), list(direction)):
        return False
    hit = state.query.trace.hit
    state.view.status = (f"cast through pixel ({pixel[0]:.0f}, {pixel[1]:.0f}): "
                    + (f"hits {hit.label} at t = {hit.t:.4g}" if hit is not None else "misses"))
    return True
