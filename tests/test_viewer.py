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

# Steps are numbered as `rayviz trace` numbers them: from 1, and the setup frame (where the
# query opens with one) as step 0; ``base`` is the number of the first stop, ``stop_narration``
# the narration of each stop (the setup frame's, then the key steps').

def test_opens_on_the_first_step(session):
    start = session["start"]
    base = start["base"]
    assert start["position"] == [base, len(start["stop_narration"]) - 1 + base]
    assert start["narration"] == start["stop_narration"][0]
    assert start["stop_narration"][1 - base:] == start["key_narration"]


def test_next_shows_the_traces_step_n(session):
    after, start = session["next"], session["start"]
    assert after["position"][0] == start["base"] + STEPS
    assert after["narration"] == start["stop_narration"][STEPS]


def test_back_returns_to_the_step_before(session):
    back, start = session["back"], session["start"]
    assert back["position"][0] == start["base"] + STEPS - 1
    assert back["narration"] == start["stop_narration"][STEPS - 1]


def test_end_shows_the_final_hit(session):
    end = session["end"]
    assert end["position"][0] == end["position"][1]
    assert end["narration"] == session["start"]["key_narration"][-1]
    assert end["hit"] == "D" and "D" in end["narration"]
    assert session["home"]["position"][0] == session["start"]["base"]


def test_presenter_keys(session):
    keys = session["keys"]
    assert keys["space"] == [True, False]
    assert keys["blank"] == [True, False]
    assert keys["blank_mean"] < 1.0          # the screenshot while blanked is black
    assert keys["help"] == [True, False]
    assert keys["help_window"] is True
    assert keys["fullscreen"] == [True, False]
    assert keys["page_down_up"] == [session["start"]["base"] + 1, session["start"]["base"]]


def test_presenter_mode_shows_the_frame_alone_on_the_whole_window(session):
    presenter = session["presenter"]
    on, off, esc = presenter["on"], presenter["off"], presenter["esc"]
    assert on["presenter"] and not any(on["panels"].values()) and not on["status_bar"]
    x, y, w, h = on["canvas"]
    assert (x, y) == (0.0, 0.0) and [w, h] == on["display"]            # the canvas fills the window
    assert on["shot_size"] == on["display"] and on["shot_difference"] < 2.0   # the screenshot is the frame
    assert on["drawlist_layout"] in (None, "slide")                     # "slide" once DrawList has a layout
    base = session["start"]["base"]
    assert on["keys_position"] == [base + 1, base]                      # Right and Left still step
    assert on["origin_darkest"] < 60 and off["origin_darkest"] < 60     # the mouse maps onto the picture drawn
    for back in (off, esc):   # F again, and Esc: the panels and the status bar come back
        assert not back["presenter"] and all(back["panels"].values()) and back["status_bar"]
        assert back["canvas"][2] < back["display"][0] and back["canvas"][3] < back["display"][1]


def test_no_spoilers_before_the_hit(session):
    spoil = session["spoilers"]
    assert "D" not in spoil["first"]["hit_line"] and "9" not in spoil["first"]["hit_line"]
    assert all(v[1] is None for v in spoil["first"]["counters"].values())    # no totals at step 1
    assert spoil["first"]["title"] == spoil["title"] and "hit" not in spoil["title"]
    assert "D" not in spoil["before_hit"]["hit_line"] and spoil["before_hit"]["counters"]["node_visits"][1] is None
    assert spoil["at_hit"]["hit_line"] == "closest so far: D at t = 9"   # found: shown from this step on
    assert spoil["end"]["hit_line"] == "hit: D at t = 9"
    assert spoil["end"]["counters"]["primitive_tests"][1] == spoil["end"]["counters"]["primitive_tests"][0]
    assert spoil["answer"]["hit_line"] == "hit: D at t = 9" and spoil["answer"]["position"] == session["start"]["base"]
    assert spoil["answer"]["counters"]["primitive_tests"][1] == spoil["total_primitive_tests"]


def test_slides_and_summary_are_shown_with_the_title(session):
    lesson = session["lesson"]
    assert lesson["panel"]["title"] == lesson["spec"]["title"]
    assert lesson["panel"]["slides"] == lesson["spec"]["slides"] and lesson["spec"]["slides"]
    assert lesson["panel"]["summary"] == lesson["spec"]["summary"] and lesson["spec"]["summary"]
    assert lesson["help"] == lesson["panel"]


def test_the_step_display_is_the_draw_lists_step_counter(session):
    assert session["start"]["step_counter"] == session["start"]["expected_counter"]
    assert session["next"]["step_counter"] == session["next"]["expected_counter"]


def test_switching_structure_and_parameter_changes_counters(session):
    build = session["build"]
    assert build["kinds"] == ["bsp", "bvh", "bvh"]
    assert build["leaf_size"] == [1, 3]
    bsp, bvh, bvh3 = build["counters"]
    assert bsp != bvh and bvh != bvh3
    assert bvh["box_tests"][1] > 0 and bsp["box_tests"][1] == 0
    base = session["start"]["base"]
    assert build["positions"] == [base + 1, base, base]   # each rebuild restarts
    assert all(c["primitive_tests"][2] == 5 for c in build["counters"])   # naive tests all five shapes


def test_changing_the_ray_retraces_and_restarts(session):
    ray = session["ray"]
    base = session["start"]["base"]
    assert ray["angle_trace_changed"] and ray["angle_position"] == base
    assert abs(ray["angle"] - 10.0) < 0.06
    assert ray["drag_origin_moved"] and ray["drag_position"] == base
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
    from viz.viewer.actions.mesh import wait_for_load
    from viz.viewer.sources import open_source

    bad = tmp_path / "broken.obj"
    bad.write_text("this is not a mesh\n")
    state = open_source(str(bad))   # the window opens at once; the mesh loads in the background
    assert not wait_for_load(state, timeout=60)
    assert "broken.obj" in state.view.status and state.query.lesson is not None   # the first lesson, still running


def test_a_mesh_loads_into_a_bvh_with_a_camera_ray(tmp_path):
    import trimesh

    from viz.viewer.actions.mesh import wait_for_load
    from viz.viewer.sources import open_source

    path = tmp_path / "ball.ply"
    trimesh.creation.icosphere(subdivisions=1).export(path)
    state = open_source(str(path))
    assert wait_for_load(state, timeout=120)
    assert state.kind == "bvh" and state.query.scene.dim == 3 and state.query.trace.hit is not None
    assert state.query.naive is not None and state.query.naive.primitive_tests == len(state.query.scene)


# --- the driver (runs in the child, in the window) ---------------------------------------------

def drive(out: Path) -> None:
    """Open the viewer on ``LESSON``, click and press through it, and record what it showed."""
    from imgui_bundle import imgui
    from imgui_bundle.immapp import testing

    from raycaster.events import EventKind
    from viz.viewer.app import runner_params
    from viz.viewer.sources import open_source

    state = open_source(LESSON)
    results: dict = {}

    def seen() -> dict:
        from viz.drawlist.items import step_counter

        return {"position": list(state.query.player.position), "narration": state.window.shown.get("narration"),
                "hit": state.query.trace.hit.label if state.query.trace.hit is not None else None,
                "step_counter": state.window.shown.get("step_counter"),
                "expected_counter": step_counter(state.query.trace, state.query.player.step)}

    def press(ctx, key, frames: int = 2) -> None:
        ctx.key_press(key)
        ctx.yield_(frames)

    def counters() -> dict:
        return {k: list(v) for k, v in state.window.shown["counters"].items()}

    def test(ctx) -> None:
        ctx.yield_(3)
        results["start"] = {**seen(), "base": state.query.player.base,
                            "stop_narration": [e.narration for e in state.query.trace.events if e.key],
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
        results["spoilers"] = spoilers(ctx)
        results["presenter"] = presenter(ctx)
        results["lesson"] = lesson_shown()

        build: dict = {"kinds": [], "counters": [], "leaf_size": [], "positions": []}

        def note() -> None:
            ctx.yield_(2)
            build["kinds"].append(state.kind)
            build["counters"].append(counters())
            build["positions"].append(state.query.player.position[0])

        press(ctx, imgui.Key.right_arrow)
        ctx.item_click("//Counters/show answer")   # the totals compared below are the answer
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

    def spoilers(ctx) -> dict:
        """Step 1, the last step, and step 1 with "show answer": the counters and the hit line."""
        def shown() -> dict:
            return {"hit_line": state.window.shown.get("hit_line"), "counters": counters(),
                    "position": state.query.player.position[0], "title": params.app_window_params.window_title}

        found: dict = {"title": params.app_window_params.window_title,
                       "total_primitive_tests": state.query.trace.counters.primitive_tests}
        press(ctx, imgui.Key.home)
        found["first"] = shown()
        state.query.player.next_of(EventKind.HIT)   # the step that finds D (a bookkeeping step), and the one before
        ctx.yield_(2)
        found["at_hit"] = shown()
        state.query.player.step -= 1
        ctx.yield_(2)
        found["before_hit"] = shown()
        press(ctx, imgui.Key.end)
        found["end"] = shown()
        press(ctx, imgui.Key.home)
        ctx.item_click("//Counters/show answer")
        ctx.yield_(2)
        found["answer"] = shown()
        ctx.item_click("//Counters/show answer")
        ctx.yield_(2)
        found["answer_off"] = shown()
        return found

    def presenter(ctx) -> dict:
        """F, then F again, then F and Esc: what was on the screen each time."""
        from viz.viewer.presenter import WINDOW_NAME

        def panels() -> dict:
            return {name: bool(params.docking_params.dockable_window_of_name(name).is_visible)
                    for name in ("Canvas", "Timeline", "Build", "Ray", "Counters", "Narration", "Structure")}

        def shown(shot: str | None = None) -> dict:
            io = imgui.get_io()
            found = {"presenter": state.window.presenter, "panels": panels(), "canvas": state.window.shown["canvas"],
                     "display": [io.display_size.x, io.display_size.y],
                     "status_bar": params.imgui_window_params.show_status_bar,
                     "drawlist_layout": getattr(state.drawlist(), "layout", None)}
            if shot is not None:
                testing.capture(ctx, str(out / shot))
                picture = np.asarray(Image.open(out / shot).convert("RGB"), dtype=np.float32)
                frame = np.asarray(state.window.canvas.image.convert("RGB"), dtype=np.float32)
                found["shot_size"] = [picture.shape[1], picture.shape[0]]
                # clicks map through the picture as drawn: the ray's origin (a black dot) is where to_pixel says
                cx, cy = state.window.shown["canvas"][:2]
                ox, oy = state.window.canvas.to_pixel(tuple(state.query.ray[0]))
                px, py = int(round(cx + ox)), int(round(cy + oy))
                found["origin_darkest"] = float(picture[py - 2:py + 3, px - 2:px + 3].mean(axis=2).min())
                found["shot_difference"] = (float(np.abs(picture - frame).mean()) if picture.shape == frame.shape
                                            else 255.0)
            return found

        result: dict = {}
        press(ctx, imgui.Key.home)
        press(ctx, imgui.Key.f, 6)
        result["on"] = shown("presenter.png")
        result["on"]["window"] = bool(ctx.item_exists(f"//{WINDOW_NAME}"))
        press(ctx, imgui.Key.right_arrow)
        k = state.query.player.position[0]
        press(ctx, imgui.Key.left_arrow)
        result["on"]["keys_position"] = [k, state.query.player.position[0]]
        press(ctx, imgui.Key.f, 6)
        result["off"] = shown("presenter_off.png")
        press(ctx, imgui.Key.f, 6)
        press(ctx, imgui.Key.escape, 6)
        result["esc"] = shown()
        return result

    def lesson_shown() -> dict:
        """The lesson's title, slides and summary: as its file says, in the Build panel, in the help."""
        spec = state.query.lesson.spec
        return {"spec": {"title": spec.title, "slides": list(spec.slides), "summary": spec.summary},
                "panel": state.window.shown.get("lesson"), "help": state.window.shown.get("help_lesson")}

    params = runner_params(state)
    testing.run(test_function=test, runner_params=params)
    (out / "results.json").write_text(json.dumps(results, indent=1))


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    drive(Path(sys.argv[1]))
