"""The viewer's live 3D view in a window: orbit, pan, zoom, reset, and a click that casts a ray.

These run as tests/test_viewer.py does: this file, run as a script
(``python tests/test_viewer_3d.py OUT``), drives the viewer on ``bvh-3d``
through imgui's test engine in a child process under Xvfb and writes what it
saw to ``OUT/results.json`` and screenshots to ``OUT``.  The instanced boxes,
the live painter and the canvas's live/still switch are checked offscreen in
tests/test_live_view.py.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from test_viewer import display_env, read_results, run_driver  # noqa: F401  (display_env: a fixture)

ROOT = Path(__file__).resolve().parent.parent
LESSON = "bvh-3d"
DRAG = (120.0, 0.0)     # the orbit drag, pixels
PAN = (40.0, -30.0)     # the right-drag, pixels
HIT_RGB = np.array([213, 94, 0])   # style.HIT_COLOR


@pytest.fixture(scope="module")
def session(display_env, tmp_path_factory) -> dict:  # noqa: F811
    """Run the driver once; its observations, keyed by scenario."""
    out = tmp_path_factory.mktemp("viewer3d")
    run_driver(__file__, out, display_env, 180, "3D viewer")
    return read_results(out)


def _distance(camera: dict) -> float:
    return float(np.linalg.norm(np.subtract(camera["eye"], camera["target"])))


# --- the window --------------------------------------------------------------------------------

def test_drag_orbits_the_camera_around_its_target(session):
    start, after = session["start"]["camera"], session["orbit"]["camera"]
    assert not np.allclose(after["eye"], start["eye"])
    assert np.allclose(after["target"], start["target"])
    assert _distance(after) == pytest.approx(_distance(start), rel=1e-9)
    assert session["orbit"]["dragging_during"] == "orbit" and session["orbit"]["dragging_after"] is None


def test_the_view_is_live_while_moving_and_the_exporters_frame_once_it_rests(session):
    orbit = session["orbit"]
    assert orbit["mode_during"] == "live" and orbit["live_frames"] > 0
    # the window has a depth buffer here: the live frames went straight into it, not through a texture
    assert orbit["direct"] and orbit["window_frames"] == orbit["live_frames"]
    assert orbit["mode_after"] == "still" and orbit["renders_after"] > orbit["renders_before"]
    assert orbit["mesh_uploads"] == 1   # the mesh went up once, however many frames were drawn


def test_the_live_screenshot_is_the_still_frame_without_its_text(session):
    """The window shows the live frame the right way up, where the exporter's frame then comes."""
    def view(name: str) -> np.ndarray:
        shot = np.asarray(Image.open(Path(session["out"]) / name).convert("RGB"), dtype=int)
        x, y, _, _ = (int(v) for v in session["start"]["canvas"])
        x0, y0, x1, y1 = session["start"]["rect"]
        return shot[y + y0:y + y1, x + x0:x + x1]

    live, still = view("orbit_live.png"), view("orbit_still.png")
    assert 0.05 < (~(live >= 250).all(axis=2)).mean() < 0.9   # the mesh and its boxes, on the white background
    assert np.abs(live - still).mean() < 6.0                  # the same view (no MSAA while it moves)
    assert np.abs(live[::-1] - still).mean() > 4 * np.abs(live - still).mean()   # and not upside down


def test_wheel_dollies_towards_the_target(session):
    zoom = session["zoom"]
    assert np.allclose(zoom["camera"]["target"], zoom["before"]["target"])
    assert _distance(zoom["camera"]) < _distance(zoom["before"])


def test_right_drag_pans_eye_and_target_together(session):
    pan = session["pan"]
    before, after = pan["before"], pan["camera"]
    shift = np.subtract(after["target"], before["target"])
    assert np.linalg.norm(shift) > 0
    assert np.allclose(np.subtract(after["eye"], before["eye"]), shift)


def test_reset_view_restores_the_lessons_camera(session):
    lesson, reset = session["start"]["camera"], session["reset"]["camera"]
    for key in ("eye", "target", "up", "fov"):
        assert np.allclose(reset[key], lesson[key])


def test_a_click_casts_the_camera_ray_through_that_pixel(session):
    from raycaster.camera import Camera, construct_ray_through_pixel

    click = session["click"]
    assert click["trace_changed"] and click["step"] == 0 and click["position"][0] == 0   # the setup frame
    assert click["hit"] is not None
    camera = click["camera"]
    x0, y0, x1, y1 = click["rect"]
    i, j = int(np.floor(click["local"][0] - x0)), int(np.floor(click["local"][1] - y0))
    expected = construct_ray_through_pixel(Camera(camera["eye"], camera["target"], camera["up"], camera["fov"]),
                                           i, j, x1 - x0, y1 - y0)
    assert np.allclose(click["ray"][0], expected.origin)
    assert np.allclose(click["ray"][1], expected.direction / np.linalg.norm(expected.direction))
    # what is drawn agrees: the hit projects back onto the pixel clicked
    assert np.allclose(click["hit_pixel"], np.floor(click["local"]) + 0.5, atol=0.01)


def test_the_hit_of_a_click_is_ringed_on_the_canvas_and_follows_the_view(session):
    click = session["click"]
    assert np.allclose(click["ring"], click["hit_pixel"], atol=0.01)
    x, y, _, _ = session["start"]["canvas"]

    def ring_pixels(name: str, at: list[float]) -> int:
        image = np.asarray(Image.open(Path(session["out"]) / name).convert("RGB"), dtype=int)
        px, py = int(x + at[0]), int(y + at[1])
        around = image[py - 16:py + 17, px - 16:px + 17]
        return int((np.abs(around - HIT_RGB).sum(axis=2) < 60).sum())

    assert ring_pixels("click.png", click["ring"]) > 40
    moved = session["click_orbit"]
    assert not np.allclose(moved["ring"], click["ring"])       # the hit seen from elsewhere
    assert np.allclose(moved["ring"], moved["hit_pixel"], atol=0.01)
    assert ring_pixels("click_orbit.png", moved["ring"]) > 40


# --- the driver (runs in the child, in the window) ---------------------------------------------

def drive(out: Path) -> None:
    """Open the viewer on ``LESSON``; orbit, zoom, pan, reset and click on the canvas; record what happened."""
    from imgui_bundle import imgui
    from imgui_bundle.immapp import testing

    from viz.viewer.app import runner_params
    from viz.gl.camera import camera_3d
    from viz.drawlist.layout import layout
    from viz.viewer.sources import open_source

    state = open_source(LESSON)
    results: dict = {}

    def camera() -> dict:
        cam = state.view.camera
        return {"eye": cam.eye.tolist(), "target": cam.target.tolist(), "up": cam.up.tolist(), "fov": cam.fov}

    def settle(ctx) -> None:   # until the exporter's frame is back (the camera rested SETTLE_S)
        for _ in range(3000):
            ctx.yield_()
            if state.window.canvas.mode == "still":
                break
        ctx.yield_(2)

    def test(ctx) -> None:
        ctx.yield_(3)
        canvas = state.window.canvas
        x, y, w, h = state.window.shown["canvas"]
        x0, y0, x1, y1 = canvas.camera3d.rect
        middle = imgui.ImVec2(x + (x0 + x1) / 2 + 0.5, y + (y0 + y1) / 2 + 0.5)
        results["start"] = {"camera": camera(), "canvas": [x, y, w, h], "rect": list(canvas.camera3d.rect)}

        renders = canvas.renders
        ctx.mouse_move_to_pos(middle)
        ctx.mouse_down(0)
        ctx.mouse_move_to_pos(imgui.ImVec2(middle.x + DRAG[0], middle.y + DRAG[1]))
        ctx.yield_(2)
        during = {"mode_during": canvas.mode, "dragging_during": state.view.dragging}
        testing.capture(ctx, str(out / "orbit_live.png"))
        ctx.mouse_up(0)
        settle(ctx)
        results["orbit"] = {**during, "camera": camera(), "mode_after": canvas.mode, "renders_before": renders,
                            "renders_after": canvas.renders, "live_frames": canvas.live_frames,
                            "window_frames": canvas.window_frames, "direct": canvas.direct,
                            "mesh_uploads": canvas.live.uploads["mesh"], "dragging_after": state.view.dragging}
        testing.capture(ctx, str(out / "orbit_still.png"))

        before = camera()
        ctx.mouse_move_to_pos(middle)
        ctx.mouse_wheel_y(2.0)
        ctx.yield_(3)
        results["zoom"] = {"before": before, "camera": camera()}

        before = camera()
        ctx.mouse_move_to_pos(middle)
        ctx.mouse_down(1)
        ctx.mouse_move_to_pos(imgui.ImVec2(middle.x + PAN[0], middle.y + PAN[1]))
        ctx.mouse_up(1)
        ctx.yield_(3)
        results["pan"] = {"before": before, "camera": camera()}

        ctx.item_click("//Ray/Reset view")
        settle(ctx)
        results["reset"] = {"camera": camera()}

        state.query.player.seek(6)
        ctx.yield_(2)
        trace = state.query.trace
        ctx.mouse_move_to_pos(middle)
        ctx.mouse_click(0)
        ctx.yield_(3)
        settle(ctx)
        local = (middle.x - x, middle.y - y)
        dl = state.drawlist()
        cam = camera_3d(dl, layout(dl, int(w), int(h)))
        hit = state.query.trace.hit
        hit_pixel = None
        if hit is not None:
            point = np.asarray(state.query.ray[0]) + hit.t * np.asarray(state.query.ray[1])
            hit_pixel = [float(v) for v in cam.project(point[None])[0][0]]
        results["click"] = {"trace_changed": state.query.trace is not trace, "step": state.query.player.step,
                            "position": list(state.query.player.position), "camera": camera(),
                            "rect": list(canvas.camera3d.rect), "local": list(local),
                            "ray": [list(map(float, v)) for v in state.query.ray],
                            "hit": hit.label if hit is not None else None, "hit_pixel": hit_pixel,
                            "ring": state.window.shown.get("cast_hit"), "status": state.view.status}
        testing.capture(ctx, str(out / "click.png"))

        ctx.mouse_move_to_pos(middle)   # orbit: the ray cast from the old eye now shows, and its hit
        ctx.mouse_down(0)
        ctx.mouse_move_to_pos(imgui.ImVec2(middle.x - 100, middle.y + 40))
        ctx.mouse_up(0)
        settle(ctx)
        dl = state.drawlist()
        cam = camera_3d(dl, layout(dl, int(w), int(h)))
        hit_pixel = [float(v) for v in cam.project(point[None])[0][0]] if hit is not None else None
        results["click_orbit"] = {"ring": state.window.shown.get("cast_hit"), "hit_pixel": hit_pixel}
        testing.capture(ctx, str(out / "click_orbit.png"))

    testing.run(test_function=test, runner_params=runner_params(state))
    (out / "results.json").write_text(json.dumps(results, indent=1))


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    sys.path.insert(0, str(ROOT / "tests"))
    drive(Path(sys.argv[1]))
