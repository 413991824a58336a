"""The 3D view's camera moves: orbit, pan and dolly, and the ray through a pixel.

A camera is a :class:`raycaster.camera.Camera` (the one in
``AppState.view.camera``, a lesson's ``[camera]``); every function here takes one
and returns a new one (a camera is frozen).  No imgui and no GL:
the canvas turns mouse motion into calls of these functions.

- :func:`orbit` turns the eye around the target like a turntable: ``yaw``
  about the camera's ``up`` axis, ``pitch`` towards or away from it (never
  past it, so the view never flips).  The target and the distance stay.
- :func:`pan` slides eye and target together across the view, so that what
  lies at the target's depth follows the mouse pixel for pixel.
- :func:`dolly` moves the eye along the view direction towards the target.
- :func:`pixel_ray` is ``ConstructRayThroughPixel`` of
  :mod:`raycaster.camera` for a pixel of the drawn view.
"""

from __future__ import annotations

import math

import numpy as np

import dataclasses

from raycaster.camera import Camera, construct_ray_through_pixel
from raycaster.primitives.base import cross3

#: Degrees the view turns per pixel of mouse drag.
DEGREES_PER_PIXEL = 0.4
#: The eye stays at least this many degrees away from the ``up`` axis.
POLE_MARGIN = 1.0
#: Distance factor per wheel notch (towards the target when the wheel turns up / away from you).
DOLLY_FACTOR = 0.85
#: The closest the eye may come to the target, relative to the distance it starts from.
MIN_DISTANCE = 1e-6


def parts(camera: Camera) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """``(eye, target, unit up, fov)`` of the 3D ``camera``; a one-line ValueError for a 2D one."""
    if not isinstance(camera, Camera) or camera.dim != 3:
        raise ValueError(f"the 3D view needs a 3D camera, got {camera!r}")
    return camera.eye, camera.target, camera.up / np.linalg.norm(camera.up), camera.fov


def distance(camera: Camera) -> float:
    """How far the eye is from the target."""
    eye, target, _, _ = parts(camera)
    return float(np.linalg.norm(eye - target))


def frame(camera: Camera) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The unit ``(forward, right, up)`` of the image plane (as :meth:`raycaster.camera.Camera.frame`)."""
    eye, target, up, _ = parts(camera)
    forward = (target - eye) / np.linalg.norm(target - eye)
    right = cross3(forward, up)
    if np.linalg.norm(right) < 1e-12:   # looking along up: any right will do, as the renderer picks
        right = cross3(forward, [0.0, 0.0, 1.0] if abs(forward[2]) < 0.9 else [0.0, 1.0, 0.0])
    right /= np.linalg.norm(right)
    return forward, right, cross3(right, forward)


def orbit(camera: Camera, yaw: float, pitch: float) -> Camera:
    """The camera turned around its target by ``yaw`` degrees about ``up`` and ``pitch`` degrees towards it.

    The eye moves on the sphere around the target: the target, the distance,
    ``up`` and ``fov`` stay.  The polar angle from ``up`` is kept within
    ``POLE_MARGIN`` .. ``180 - POLE_MARGIN`` degrees.  A positive yaw moves
    the eye to the view's right, a positive pitch moves it up.
    """
    eye, target, up, fov = parts(camera)
    if not (math.isfinite(yaw) and math.isfinite(pitch)):
        raise ValueError(f"orbit angles must be finite, got yaw={yaw}, pitch={pitch}")
    offset = eye - target
    radius = float(np.linalg.norm(offset))
    a = cross3(up, [1.0, 0.0, 0.0] if abs(up[0]) < 0.9 else [0.0, 1.0, 0.0])   # a, b, up: right-handed
    a /= np.linalg.norm(a)
    b = cross3(up, a)
    polar = math.acos(max(-1.0, min(1.0, float(np.dot(offset, up)) / radius)))
    azimuth = math.atan2(float(np.dot(offset, b)), float(np.dot(offset, a)))
    margin = math.radians(POLE_MARGIN)
    polar = min(max(polar - math.radians(pitch), margin), math.pi - margin)
    azimuth += math.radians(yaw)
    around = math.cos(azimuth) * a + math.sin(azimuth) * b
    new_eye = target + radius * (math.sin(polar) * around + math.cos(polar) * up)
    return dataclasses.replace(camera, eye=new_eye)


def orbit_pixels(camera: Camera, dx: float, dy: float, degrees_per_pixel: float = DEGREES_PER_PIXEL) -> Camera:
    """:func:`orbit` for a mouse drag of ``(dx, dy)`` pixels (y down): the scene follows the mouse.

    Dragging right turns the front of the scene to the right (the eye goes
    left); dragging down tilts its top towards you (the eye goes up).
    """
    return orbit(camera, -dx * degrees_per_pixel, dy * degrees_per_pixel)


def pan(camera: Camera, dx: float, dy: float, view_height: float) -> Camera:
    """Eye and target moved across the view, so that the target's depth follows a drag of ``(dx, dy)`` pixels.

    ``view_height`` is the height in pixels of the drawn view (its vertical
    field of view spans it).
    """
    eye, target, _, fov = parts(camera)
    if not (math.isfinite(dx) and math.isfinite(dy)) or not view_height > 0:
        raise ValueError(f"pan needs a finite drag and a positive view height, got {dx}, {dy}, {view_height}")
    _, right, up = frame(camera)
    per_pixel = 2.0 * float(np.linalg.norm(eye - target)) * math.tan(math.radians(fov) / 2) / view_height
    shift = (-dx * right + dy * up) * per_pixel
    return dataclasses.replace(camera, eye=eye + shift, target=target + shift)


def dolly(camera: Camera, steps: float, factor: float = DOLLY_FACTOR) -> Camera:
    """The eye moved towards the target (``steps > 0``, wheel up) or away from it, by ``factor ** steps``.

    The eye never reaches the target: the distance stays at least
    ``MIN_DISTANCE`` times what it was.
    """
    eye, target, _, fov = parts(camera)
    if not math.isfinite(steps) or not 0.0 < factor < 1.0:
        raise ValueError(f"dolly needs finite steps and a factor in (0, 1), got {steps}, {factor}")
    scale = max(factor ** steps, MIN_DISTANCE)
    return dataclasses.replace(camera, eye=target + (eye - target) * scale)


def pixel_ray(camera: Camera, pixel: tuple[float, float],
              rect: tuple[float, float, float, float]) -> tuple[np.ndarray, np.ndarray]:
    """The camera ray through the pixel under ``pixel`` of a view drawn into ``rect``.

    Parameters
    ----------
    camera : Camera
        A 3D camera.
    pixel : (x, y) float
        A point of the canvas, in pixels from its top-left (y down).
    rect : (x0, y0, x1, y1) float
        The pixel rectangle the 3D view is drawn into (``Projection.rect``):
        its vertical field of view is ``fov`` and its aspect is the rectangle's.

    Returns
    -------
    origin, direction : (3,) ndarray
        :func:`raycaster.camera.construct_ray_through_pixel` of the pixel
        ``(i, j)`` holding ``pixel``: from the eye through that pixel's centre.

    Raises
    ------
    ValueError
        When ``pixel`` is outside ``rect``, or the camera is not one.
    """
    parts(camera)
    x0, y0, x1, y1 = (int(round(v)) for v in rect)
    i, j = math.floor(pixel[0] - x0), math.floor(pixel[1] - y0)
    width, height = x1 - x0, y1 - y0
    if not (0 <= i < width and 0 <= j < height):
        raise ValueError(f"pixel ({pixel[0]:.0f}, {pixel[1]:.0f}) is outside the 3D view")
    ray = construct_ray_through_pixel(camera, i, j, width, height)
    return np.asarray(ray.origin, float), np.asarray(ray.direction, float)
