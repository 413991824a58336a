"""The 3D view's camera math (viz.viewer.orbit) and the state operations on it (viz.viewer.view3d): no window, no GL."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from lessons.loader import find_lesson
from raycaster.camera import Camera, construct_ray_through_pixel
from viz.viewer import orbit
from viz.viewer.actions.query import from_lesson
from viz.gl.camera import camera_3d
from viz.drawlist.layout import layout
from viz.viewer.view3d import cast_through_pixel, orbit_view, pan_view, reset_view, view_camera, zoom_view

CAMERA = Camera((3.3, 2.2, 4.3), (0.5, -0.2, 0.1), (0.0, 1.0, 0.0), 40.0)


def _eye(camera: Camera) -> np.ndarray:
    return camera.eye


def _target(camera: Camera) -> np.ndarray:
    return camera.target


def _polar(camera: Camera) -> float:
    """Degrees between the eye's offset from the target and up."""
    offset = _eye(camera) - _target(camera)
    up = camera.up
    return math.degrees(math.acos(np.dot(offset, up) / np.linalg.norm(offset) / np.linalg.norm(up)))


# --- orbit -------------------------------------------------------------------------------------

def test_orbit_keeps_target_distance_up_and_fov():
    moved = orbit.orbit(CAMERA, 37.0, -12.0)
    assert not np.allclose(_eye(moved), _eye(CAMERA))
    assert np.allclose(_target(moved), _target(CAMERA))
    assert orbit.distance(moved) == pytest.approx(orbit.distance(CAMERA), rel=1e-12)
    assert isinstance(moved, Camera) and moved is not CAMERA
    assert np.array_equal(moved.up, CAMERA.up) and moved.fov == CAMERA.fov
    assert np.array_equal(CAMERA.eye, (3.3, 2.2, 4.3))   # the argument is left as it was


def test_orbit_by_nothing_and_all_the_way_round_changes_nothing():
    assert np.allclose(_eye(orbit.orbit(CAMERA, 0.0, 0.0)), _eye(CAMERA), atol=1e-12)
    round_trip = CAMERA
    for _ in range(8):
        round_trip = orbit.orbit(round_trip, 45.0, 0.0)
    assert np.allclose(_eye(round_trip), _eye(CAMERA), atol=1e-9)


def test_yaw_turns_about_up_and_pitch_towards_it():
    yawed = orbit.orbit(CAMERA, 30.0, 0.0)
    assert _polar(yawed) == pytest.approx(_polar(CAMERA), abs=1e-9)   # same height above the target
    assert (_eye(yawed) - _target(yawed))[1] == pytest.approx((_eye(CAMERA) - _target(CAMERA))[1])
    _, right, _ = orbit.frame(CAMERA)
    assert np.dot(_eye(yawed) - _eye(CAMERA), right) > 0   # a positive yaw goes to the view's right
    pitched = orbit.orbit(CAMERA, 0.0, 10.0)
    assert _polar(pitched) == pytest.approx(_polar(CAMERA) - 10.0, abs=1e-9)


def test_pitch_stops_short_of_the_poles():
    top = orbit.orbit(CAMERA, 0.0, 500.0)
    bottom = orbit.orbit(CAMERA, 0.0, -500.0)
    assert _polar(top) == pytest.approx(orbit.POLE_MARGIN, abs=1e-6)
    assert _polar(bottom) == pytest.approx(180.0 - orbit.POLE_MARGIN, abs=1e-6)
    for camera in (top, bottom):   # still a valid camera: up is not the view direction
        Camera(camera.eye, camera.target, camera.up, camera.fov)


def test_orbit_pixels_follows_the_mouse():
    right_drag = orbit.orbit_pixels(CAMERA, 50.0, 0.0)
    _, right, _ = orbit.frame(CAMERA)
    assert np.dot(_eye(right_drag) - _eye(CAMERA), right) < 0   # the scene turns right: the eye goes left
    down_drag = orbit.orbit_pixels(CAMERA, 0.0, 50.0)
    assert _polar(down_drag) == pytest.approx(_polar(CAMERA) - 50.0 * orbit.DEGREES_PER_PIXEL, abs=1e-9)


# --- pan and dolly -----------------------------------------------------------------------------

def test_pan_moves_eye_and_target_together_across_the_view():
    panned = orbit.pan(CAMERA, 40.0, -25.0, 500.0)
    shift = _eye(panned) - _eye(CAMERA)
    assert np.allclose(_target(panned) - _target(CAMERA), shift)
    forward, _, _ = orbit.frame(CAMERA)
    assert abs(np.dot(shift, forward)) < 1e-12 and np.linalg.norm(shift) > 0


def test_pan_keeps_the_target_depth_under_the_mouse():
    """A point at the target moves by exactly the drag, in pixels of the drawn projection."""
    state = from_lesson(find_lesson("bvh-3d"))
    dl = state.drawlist()
    lay = layout(dl, 900, 600)
    before = camera_3d(dl, lay)
    rect = before.rect
    dl.camera = orbit.pan(dl.camera, 30.0, 20.0, rect[3] - rect[1])
    after = camera_3d(dl, lay)
    target = state.view.camera.target[None]
    (p0,), _ = before.project(target)
    (p1,), _ = after.project(target)
    assert np.allclose(p1 - p0, (30.0, 20.0), atol=1e-6)


def test_dolly_moves_the_eye_along_the_view_towards_the_target():
    closer = orbit.dolly(CAMERA, 2.0)
    assert orbit.distance(closer) == pytest.approx(orbit.distance(CAMERA) * orbit.DOLLY_FACTOR ** 2)
    assert np.allclose(_target(closer), _target(CAMERA))
    assert np.allclose(orbit.frame(closer)[0], orbit.frame(CAMERA)[0])
    farther = orbit.dolly(CAMERA, -1.0)
    assert orbit.distance(farther) > orbit.distance(CAMERA)
    assert orbit.distance(orbit.dolly(CAMERA, 1e6)) > 0   # never onto the target


@pytest.mark.parametrize("call,message", [
    (lambda: orbit.orbit(dataclasses.replace(CAMERA, eye=CAMERA.target), 1, 1), "coincide"),
    (lambda: orbit.orbit(dataclasses.replace(CAMERA, eye=(1.0, math.nan, 0.0)), 1, 1), "finite"),
    (lambda: orbit.orbit(CAMERA, math.inf, 0), "finite"),
    (lambda: orbit.pan(CAMERA, 1, 1, 0), "view height"),
    (lambda: orbit.dolly(CAMERA, math.nan), "finite"),
    (lambda: orbit.dolly(dataclasses.replace(CAMERA, up=(0, 0, 0)), 1), "up"),
    (lambda: orbit.orbit(Camera((0.0, 0.0), (1.0, 1.0)), 1, 1), "3D camera"),
    (lambda: orbit.pixel_ray(CAMERA, (5000.0, 10.0), (0, 0, 100, 100)), "outside"),
])
def test_bad_input_is_one_line_value_error(call, message):
    with pytest.raises(ValueError, match=message) as info:
        call()
    assert "\n" not in str(info.value)


# --- the ray through a pixel -------------------------------------------------------------------

def test_pixel_ray_is_construct_ray_through_pixel_of_the_view_rectangle():
    rect = (20, 60, 620, 460)
    origin, direction = orbit.pixel_ray(CAMERA, (20 + 123.7, 60 + 45.2), rect)
    ray = construct_ray_through_pixel(CAMERA, 123, 45, 600, 400)
    assert np.array_equal(origin, ray.origin) and np.allclose(direction, ray.direction, atol=1e-15)


@pytest.mark.parametrize("size", [(900, 600), (1280, 800), (511, 733)])
def test_pixel_ray_lands_on_the_pixel_it_was_cast_through(size):
    """The ray matches what is drawn: a point along it projects back onto the pixel's centre."""
    dl = from_lesson(find_lesson("bvh-3d")).drawlist()
    cam = camera_3d(dl, layout(dl, *size))
    x0, y0, x1, y1 = cam.rect
    for pixel in ((x0 + 0.5, y0 + 0.5), ((x0 + x1) / 2 + 0.3, (y0 + y1) / 2 - 0.2), (x1 - 0.5, y1 - 0.5)):
        origin, direction = orbit.pixel_ray(dl.camera, pixel, cam.rect)
        (p,), front = cam.project((origin + 3.0 * direction)[None])
        assert front[0]
        assert np.allclose(p, np.floor(pixel) + 0.5, atol=1e-6)


# --- the state operations ------------------------------------------------------------------------

def test_moving_the_view_keeps_the_camera_it_opened_with_and_reset_restores_it():
    state = from_lesson(find_lesson("bvh-3d"))
    lesson_camera = state.view.camera
    assert lesson_camera == find_lesson("bvh-3d").spec.camera.to_camera()
    assert reset_view(state) is False   # nothing moved yet
    orbit_view(state, 80.0, 10.0)
    pan_view(state, 5.0, 5.0, 400.0)
    zoom_view(state, 1.0)
    assert state.view.camera != lesson_camera and state.view.home_camera == lesson_camera
    assert reset_view(state) is True
    assert state.view.camera == lesson_camera


def test_a_scene_without_a_camera_gets_the_one_it_is_drawn_with():
    state = from_lesson(find_lesson("bvh-3d"))
    state.view.camera = None
    drawn = state.drawlist().camera
    assert view_camera(state) == drawn and state.view.camera == drawn


def test_cast_through_pixel_retraces_from_the_first_step():
    state = from_lesson(find_lesson("bvh-3d"))
    state.query.player.seek(5)
    before = state.query.trace
    rect = (0, 0, 640, 400)
    assert cast_through_pixel(state, (320.5, 200.5), rect)
    assert state.query.trace is not before and state.query.player.step == 0
    assert state.query.trace.hit is not None and "hits" in state.view.status
    expected = construct_ray_through_pixel(state.view.camera, 320, 200, 640, 400)
    assert np.allclose(state.query.ray[1], expected.direction) and np.allclose(state.query.ray[0], expected.origin)


def test_cast_outside_the_view_or_without_a_ray_says_so():
    state = from_lesson(find_lesson("bvh-3d"))
    before = state.query.trace
    assert not cast_through_pixel(state, (-3.0, 10.0), (0, 0, 64, 64))
    assert state.query.trace is before and "outside the 3D view" in state.view.status
    state.query.ray = None
    assert not cast_through_pixel(state, (10.0, 10.0), (0, 0, 64, 64))
    assert state.query.trace is before and "no ray" in state.view.status
