"""The viewer, driven for real in a window by imgui's test engine (``imgui_bundle.immapp.testing``).

The window runs in a child process (this file run as a script: ``python
tests/test_viewer.py OUT``), under the display of the session or, when there
is none, under an Xvfb this module starts itself.  The child clicks and
presses through the test engine, writes what the app state and the panels
showed after each action into ``OUT/results.json`` and screenshots into
``OUT``; the tests below check them.  ``RAYVIZ_UPDATE_GOLDEN=1`` rewrites
``tests/golden/viewer.png`` instead of comparing with it.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

ROOT = Path(__file__).resolve().parent.parent
GOLDEN = ROOT / "tests" / "golden" / "viewer.png"
LESSON = "bsp-example-3"
STEPS = 4          # how many times "next" is pressed


# --- the display and the child process -------------------------------------------------------

def _free_display() -> int:
    for number in range(90, 200):
        if not Path(f"/tmp/.X11-unix/X{number}").exists() and not Path(f"/tmp/.X{number}-lock").exists():
            return number
    raise RuntimeError("no free X display number in :90..:199")


@pytest.fixture(scope="module")
def display_env():
    """The environment for the child: the session's display, or an Xvfb of our own."""
    env = dict(os.environ)
    if env.get("DISPLAY"):
        yield env
        return
    xvfb = shutil.which("Xvfb")
    assert xvfb, "the viewer tests need a display or Xvfb (apt-get install xvfb)"
    number = _free_display()
    server = subprocess.Popen([xvfb, f":{number}", "-screen", "0", "1920x1080x24", "-nolisten", "tcp"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 10
        while not Path(f"/tmp/.X11-unix/X{number}").exists():
            assert server.poll() is None, f"Xvfb :{number} exited with status {server.returncode}"
            assert time.monotonic() < deadline, f"Xvfb :{number} did not start in 10 s"
            time.sleep(0.05)
        env["DISPLAY"] = f":{number}"
        env.pop("WAYLAND_DISPLAY", None)
        yield env
    finally:
        server.terminate()
        try:
            server.wait(5)
        except subprocess.TimeoutExpired:
            server.kill()


def run_driver(script: str, out: Path, env: dict, timeout: float, what: str) -> None:
    """Run a viewer driver (``python script OUT``) in a child under ``env``; it must write ``OUT/results.json``."""
    done = subprocess.run([sys.executable, script, str(out)], env=env, cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout, check=False)
    assert done.returncode == 0 and (out / "results.json").is_file(), \
        f"the {what} driver failed (status {done.returncode}):\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}"


def read_results(out: Path) -> dict:
    """A driver's observations, keyed by scenario, with ``"out"``: the folder of its screenshots."""
    data = json.loads((out / "results.json").read_text())
    data["out"] = str(out)
    return data


@pytest.fixture(scope="module")
def session(display_env, tmp_path_factory) -> dict:
    """Run the driver once; its observations, keyed by scenario."""
    out = tmp_path_factory.mktemp("viewer")
    run_driver(__file__, out, display_env, 120, "viewer")
    data = read_results(out)
    return data


# --- the tests ---------------------------------------------------------------------------------

def test_opens_on_the_first_step(session):
    start = session["start"]
    assert start["position"] == [0, start["stops"]]   # step 0: the setup frame
    assert start["narration"] == "The scene and its BSP tree, before any test"


def test_next_shows_the_traces_step_n(session):
    after = session["next"]
    assert after["position"][0] == STEPS
    assert after["narration"] == session["start"]["key_narration"][STEPS - 1]


def test_back_returns_to_the_step_before(session):
    back = session["back"]
    assert back["position"][0] == STEPS - 1
    assert back["narration"] == session["start"]["key_narration"][STEPS - 2]


def test_end_shows_the_final_hit(session):
    end = session["end"]
    assert end["position"][0] == end["position"][1]
    assert end["narration"] == session["start"]["key_narration"][-1]
    assert end["hit"] == "D" and "D" in end["narration"]
    assert session["home"]["position"][0] == 0


def test_presenter_keys(session):
    keys = session["keys"]
    assert keys["space"] == [True, False]
    assert keys["blank"] == [True, False]
    assert keys["blank_mean"] < 1.0          # the screenshot while blanked is black
    assert keys["help"] == [True, False]
    assert keys["help_window"] is True
    assert keys["fullscreen"] == [True, False]
    assert keys["page_down_up"] == [1, 0]


def test_switching_structure_and_parameter_changes_counters(session):
    build = session["build"]
    assert build["kinds"] == ["bsp", "bvh", "bvh"]
    assert build["leaf_size"] == [1, 3]
    bsp, bvh, bvh3 = build["counters"]
    assert bsp != bvh and bvh != bvh3
    assert bvh["box_tests"][1] > 0 and bsp["box_tests"][1] == 0
    assert build["positions"][0] == 1 and build["positions"][1:] == [0, 0]   # each rebuild restarts
    assert all(c["primitive_tests"][2] == 5 for c in build["counters"])   # naive tests all five shapes


def test_changing_the_ray_retraces_and_restarts(session):
    ray = session["ray"]
    assert ray["angle_trace_changed"] and ray["angle_position"] == 0
    assert abs(ray["angle"] - 10.0) < 0.06
    assert ray["drag_origin_moved"] and ray["drag_position"] == 0
    assert ray["drag_trace_changed"]


def test_clicking_a_node_highlights_it(session):
    pick = session["pick"]
    assert pick["selected"] == 0
    assert pick["highlight_pixels"] > 100


def test_screenshot_matches_golden(session):
    shot = Path(session["out"]) / "viewer.png"
    image = np.asarray(Image.open(shot).convert("RGB"), dtype=np.float32)
    assert image.shape[:2] == (800, 1280)
    if os.environ.get("RAYVIZ_UPDATE_GOLDEN") == "1" or not GOLDEN.exists():
        GOLDEN.parent.mkdir(exist_ok=True)
        shutil.copyfile(shot, GOLDEN)
        if os.environ.get("RAYVIZ_UPDATE_GOLDEN") != "1":
            pytest.fail(f"no golden image yet: wrote {GOLDEN}; look at it and rerun")
        return
    golden = np.asarray(Image.open(GOLDEN).convert("RGB"), dtype=np.float32)
    assert golden.shape == image.shape
    difference = float(np.abs(golden - image).mean())
    assert difference < 8.0, f"viewer screenshot differs from {GOLDEN} by {difference:.2f} on average"


def test_show_without_display_prints_one_line():
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    done = subprocess.run([sys.executable, "-m", "viz.cli", "show"], env=env, cwd=ROOT,
                          capture_output=True, text=True, timeout=60)
    lines = (done.stdout + done.stderr).strip().splitlines()
    assert done.returncode == 1
    assert len(lines) == 1 and "no display" in lines[0] and "rayviz export" in lines[0]


def test_a_mesh_that_fails_to_load_is_reported(tmp_path):
    from viz.viewer.sources import open_source

    bad = tmp_path / "broken.obj"
    bad.write_text("this is not a mesh\n")
    state = open_source(str(bad))
    assert "broken.obj" in state.view.status and state.query.lesson is not None   # the first lesson, still running


def test_a_mesh_loads_into_a_bvh_with_a_camera_ray(tmp_path):
    import trimesh

    from viz.viewer.sources import open_source

    path = tmp_path / "ball.ply"
    trimesh.creation.icosphere(subdivisions=1).export(path)
    state = open_source(str(path))
    assert state.kind == "bvh" and state.query.scene.dim == 3 and state.query.trace.hit is not None
    assert state.query.naive is not None and state.query.naive.primitive_tests == len(state.query.scene)


# --- the driver (runs in the child, in the window) ---------------------------------------------

def drive(out: Path) -> None:
    """Open the viewer on ``LESSON``, click and press through it, and record what it showed."""
    from imgui_bundle import imgui
    from imgui_bundle.immapp import testing

    from viz.viewer.app import runner_params
    from viz.viewer.sources import open_source

    state = open_source(LESSON)
    results: dict = {}

    def seen() -> dict:
        return {"position": list(state.query.player.position), "narration": state.window.shown.get("narration"),
                "hit": state.query.trace.hit.label if state.query.trace.hit is not None else None}

    def press(ctx, key, frames: int = 2) -> None:
        ctx.key_press(key)
        ctx.yield_(frames)

    def counters() -> dict:
        return {k: list(v) for k, v in state.window.shown["counters"].items()}

    def test(ctx) -> None:
        ctx.yield_(3)
        results["start"] = {**seen(), "stops": state.query.player.position[1],
                            "key_narration": state.query.trace.key_narration}
        for k in range(STEPS):   # half clicks on the button, half the Right key
            if k % 2 == 0:
                ctx.item_click("//Timeline/Next >")
            else:
                press(ctx, imgui.Key.right_arrow)
        ctx.yield_(2)
        results["next"] = seen()
        testing.capture(ctx, str(out / "viewer.png"))
        ctx.item_click("//Timeline/< Back")
        ctx.yield_(2)
        results["back"] = seen()
        press(ctx, imgui.Key.end)
        results["end"] = seen()
        press(ctx, imgui.Key.home)
        results["home"] = seen()

        keys: dict = {}
        press(ctx, imgui.Key.space)
        playing = state.query.player.playing
        press(ctx, imgui.Key.space)
        keys["space"] = [playing, state.query.player.playing]
        state.query.player.first()
        press(ctx, imgui.Key.page_down)
        down = state.query.player.position[0]
        press(ctx, imgui.Key.page_up)
        keys["page_down_up"] = [down, state.query.player.position[0]]
        press(ctx, imgui.Key.b)
        blank = state.window.blank
        testing.capture(ctx, str(out / "blank.png"))
        keys["blank_mean"] = float(np.asarray(Image.open(out / "blank.png").convert("L"), dtype=float).mean())
        press(ctx, imgui.Key.b)
        keys["blank"] = [blank, state.window.blank]
        press(ctx, imgui.Key.h, 3)
        shown = state.window.show_help
        keys["help_window"] = bool(ctx.item_exists("//Keys/keys")) or "help" in state.window.shown
        testing.capture(ctx, str(out / "help.png"))
        press(ctx, imgui.Key.h)
        keys["help"] = [shown, state.window.show_help]
        press(ctx, imgui.Key.f, 4)
        full = state.window.fullscreen
        press(ctx, imgui.Key.f, 4)
        keys["fullscreen"] = [full, state.window.fullscreen]
        results["keys"] = keys

        build: dict = {"kinds": [], "counters": [], "leaf_size": [], "positions": []}

        def note() -> None:
            ctx.yield_(2)
            build["kinds"].append(state.kind)
            build["counters"].append(counters())
            build["positions"].append(state.query.player.position[0])

        press(ctx, imgui.Key.right_arrow)
        note()
        ctx.set_ref("//Build")
        ctx.combo_click("structure/bvh")   # a combo's ref is relative: "combo/item"
        ctx.set_ref("")
        note()
        build["leaf_size"].append(state.query.structure.params["leaf_size"])
        ctx.item_input_value("//Build/leaf_size", 3)
        note()
        build["leaf_size"].append(state.query.structure.params["leaf_size"])
        results["build"] = build

        ray: dict = {}
        before = state.query.trace
        press(ctx, imgui.Key.right_arrow)
        ctx.item_input_value("//Ray/direction", 10.0)
        ctx.yield_(2)
        ray.update(angle=float(np.degrees(np.arctan2(state.query.ray[1][1], state.query.ray[1][0]))),
                   angle_trace_changed=state.query.trace is not before, angle_position=state.query.player.position[0])
        before, origin = state.query.trace, list(state.query.ray[0])
        press(ctx, imgui.Key.right_arrow)
        x, y, _, _ = state.window.shown["canvas"]
        px, py = state.window.canvas.to_pixel(tuple(origin))
        ctx.mouse_move_to_pos(imgui.ImVec2(x + px, y + py))
        ctx.mouse_down(0)
        ctx.mouse_move_to_pos(imgui.ImVec2(x + px, y + py + 60))
        ctx.mouse_up(0)
        ctx.yield_(2)
        ray.update(drag_origin_moved=list(state.query.ray[0]) != origin, drag_trace_changed=state.query.trace is not before,
                   drag_position=state.query.player.position[0])
        results["ray"] = ray

        ctx.item_click("//Structure/**/###node0")
        ctx.yield_(3)
        image = np.asarray(state.window.canvas.image.convert("RGB"), dtype=int)
        magenta = (np.abs(image - np.array([255, 0, 200])).sum(axis=2) < 30).sum()
        results["pick"] = {"selected": state.view.selected, "highlight_pixels": int(magenta)}
        testing.capture(ctx, str(out / "final.png"))

    testing.run(test_function=test, runner_params=runner_params(state))
    (out / "results.json").write_text(json.dumps(results, indent=1))


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    drive(Path(sys.argv[1]))
