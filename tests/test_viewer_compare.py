"""Compare mode, the open-mesh controls and the Image window, driven for real in a window.

As in ``tests/test_viewer.py``: this file run as a script (``python
tests/test_viewer_compare.py OUT``) opens the viewer under the test engine,
clicks and presses through it, and writes what it saw to ``OUT/results.json``
(and screenshots to ``OUT``); the tests below check it against traces made
here, outside the window.
"""

from __future__ import annotations

import json
import os
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from test_viewer import display_env, read_results, run_driver  # noqa: F401  (display_env: a fixture)

from raycaster import meshes

ROOT = Path(__file__).resolve().parent.parent
LESSON = "all-structures"
KINDS = ["bvh", "grid", "kdtree"]
PRESSES = 9        # "next", pressed in compare mode (the grid's trace is 7 key steps long)
BIG_SECTIONS = 104   # a torus of 104 x 52 x 2 = 10,816 triangles: more than the live view's budget
BIG_TRIANGLES = BIG_SECTIONS * (BIG_SECTIONS // 2) * 2
CUBE_OBJ = """v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1
f 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 4 8 7\nf 4 7 3\nf 1 5 8\nf 1 8 4\nf 2 3 7\nf 2 7 6
"""


@contextmanager
def _only_one_worker(lock: Path) -> Iterator[None]:
    """Hold ``lock`` (a file) while the driver runs, so that pytest-xdist's workers run it once between them."""
    try:
        import fcntl
    except ImportError:   # not POSIX: each worker runs its own driver
        yield
        return
    with open(lock, "w") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


@pytest.fixture(scope="module")
def session(display_env, tmp_path_factory) -> dict:  # noqa: F811
    """Run the driver once (once for all xdist workers); its observations, keyed by scenario."""
    root = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        root = root.parent   # the run's folder, shared by the workers (a new one every run)
    out = root / "viewer-compare"
    results = out / "results.json"
    with _only_one_worker(root / "viewer-compare.lock"):
        if not results.is_file():
            out.mkdir(exist_ok=True)
            (out / "cube.obj").write_text(CUBE_OBJ)
            (out / "broken.obj").write_text("v 0 0 0\nf 1 2 oops\nthis is not a mesh\n")
            meshes.torus(1.0, BIG_SECTIONS).export(out / "big.ply")
            run_driver(__file__, out, display_env, 300, "viewer")
    return read_results(out)


def _reference(kind: str, ray: list) -> object:
    """``kind``'s trace of ``ray`` on the lesson's scene, built as compare mode builds it."""
    from lessons.loader import find_lesson
    from lessons.runner import run_lesson
    from raycaster.geometry import Ray
    from raycaster.structures import build, structure_class

    lesson = find_lesson(LESSON)
    run = run_lesson(lesson)
    params = lesson.spec.structure.params if kind == lesson.spec.structure.kind else structure_class(kind).defaults
    return build(kind, run.scene, **params).trace(Ray(*ray))


def _base(kind: str, ray) -> int:
    """The number of a trace's first step: 0 where it opens with a setup frame (step 0), else 1."""
    return 0 if _reference(kind, ray).events[0].kind.value == "setup" else 1


# --- compare mode ------------------------------------------------------------------------------

def test_c_opens_compare_mode_with_a_pane_per_structure(session):
    start = session["start"]
    assert start["on"] is True and [p["kind"] for p in start["shown"]] == KINDS
    assert all(p["position"][0] == _base(p["kind"], start["ray"]) for p in start["shown"])
    assert session["picked"] == KINDS + ["octree"] and session["unpicked"] == KINDS


def test_next_steps_every_pane_by_one_of_its_own_steps(session):
    ray = session["start"]["ray"]
    after = session["next"]
    for pane in after:
        trace = _reference(pane["kind"], ray)
        stops = [k for k, e in enumerate(trace.events) if e.key]
        base = _base(pane["kind"], ray)   # 0: the trace opens with a setup frame, step 0
        expected = min(base + PRESSES, len(stops) - 1 + base)
        assert pane["position"] == [expected, len(stops) - 1 + base]
        assert pane["step"] == stops[expected - base]
        assert pane["narration"] == trace.events[stops[expected - base]].narration
        assert pane["done"] == (expected == len(stops) - 1 + base)
    grid = next(p for p in after if p["kind"] == "grid")
    final = _reference("grid", ray)
    assert grid["done"] and grid["narration"] == final.key_narration[-1]   # finished: stays on its final hit
    assert final.hit.label == "C"
    assert not next(p for p in after if p["kind"] == "bvh")["done"]


def test_each_pane_counts_as_its_own_trace(session):
    from raycaster.events import Counters

    ray = session["start"]["ray"]
    totals = {}
    for pane, answered in zip(session["next"], session["next_answer"]):
        trace = _reference(pane["kind"], ray)
        assert pane["so_far"] == Counters.of_events(trace.events[: pane["step"] + 1]).to_dict()
        # no spoilers: a pane's total only on its last step, or with "show answer"
        assert pane["total"] == (trace.counters.to_dict() if pane["done"] else None)
        assert answered["total"] == trace.counters.to_dict() and answered["step"] == pane["step"]
        totals[pane["kind"]] = tuple(answered["total"].values())
    assert len(set(totals.values())) == len(KINDS)   # the structures differ in what they cost


def test_a_pane_tells_its_hit_only_once_found(session):
    ray = session["start"]["ray"]
    for pane, answered, end in zip(session["next"], session["next_answer"], session["end"]):
        trace = _reference(pane["kind"], ray)
        final = f"hit: {trace.hit.label} at t = {trace.hit.t:.4g}"
        assert answered["hit_line"] == end["hit_line"] == final
        best = trace.events[pane["step"]].best
        if pane["done"]:
            assert pane["hit_line"] == final
        elif best is None:
            assert pane["hit_line"] == "hit: none yet"
        else:
            assert pane["hit_line"].startswith("closest so far: ")


def test_end_back_and_home_keep_the_panes_aligned(session):
    end, back, home = session["end"], session["back"], session["home"]
    assert [p["kind"] for p in end] == [p["kind"] for p in back] == [p["kind"] for p in home] == KINDS
    longest = max(p["position"][1] for p in end)
    assert all(p["position"][0] == p["position"][1] and p["done"] for p in end)
    assert all(p["position"][0] == min(longest - 1, p["position"][1]) for p in back)
    assert all(p["position"][0] == _base(p["kind"], session["start"]["ray"]) for p in home)


def test_changing_the_ray_retraces_every_pane_at_step_one(session):
    from raycaster.events import Counters

    for case in ("ray_panel", "drag"):
        changed = session[case]
        assert changed["ray"] != session["start"]["ray"]
        for pane in changed["shown"]:
            trace = _reference(pane["kind"], changed["ray"])
            base = _base(pane["kind"], changed["ray"])
            assert pane["position"] == [base, sum(e.key for e in trace.events) - 1 + base]
            assert pane["so_far"] == Counters.of_events(trace.events[: pane["step"] + 1]).to_dict()
            # not the answer at step one, unless step one is the pane's last
            assert pane["total"] == (trace.counters.to_dict() if pane["done"] else None)
        assert changed["main_position"] == _base(changed["shown"][0]["kind"], changed["ray"])
    assert session["drag"]["ray"] != session["ray_panel"]["ray"]


def test_the_compare_window_shows_every_pane(session):
    shot = np.asarray(Image.open(Path(session["out"]) / "compare.png").convert("RGB"), dtype=int)
    for pane in session["next"]:
        x, y, w, h = (int(v) for v in pane["frame"])
        frame = shot[y:y + h, x:x + w]
        assert frame.shape[0] > 100 and frame.shape[1] > 100
        assert frame.std() > 20   # a rendered frame, not an empty rectangle
    assert session["off"] is False


# --- opening a mesh ----------------------------------------------------------------------------

def test_a_good_obj_loads_into_a_bvh(session):
    mesh = session["mesh"]
    assert mesh["good"]["loaded"] and mesh["good"]["size"] == 12 and mesh["good"]["kind"] == "bvh"
    assert mesh["good"]["size"] != mesh["before"] and mesh["good"]["dim"] == 3
    assert "cube.obj" in mesh["good"]["status"]


@pytest.mark.parametrize("case, name", [("broken", "broken.obj"), ("missing", "missing.obj")])
def test_a_file_that_fails_is_one_status_line_and_the_scene_stays(session, case, name):
    mesh = session["mesh"]
    result = mesh[case]
    assert result["loaded"] is False and result["same_scene"] and result["size"] == 12
    assert name in result["status"] and "\n" not in result["status"] and result["status"].startswith("rayviz:")


def test_a_big_mesh_is_simplified_while_moving_until_switched_off(session):
    from viz.viewer.canvas import LIVE_BUDGET

    big = session["big"]
    assert big["load"]["loaded"] and big["load"]["size"] == BIG_TRIANGLES > LIVE_BUDGET
    if not big["software"]:   # on a GPU every triangle is drawn, always (the switch starts off)
        assert big["budget"] is None and big["moving"]["simplified"] is None
        return
    assert big["switch_shown"] is True and big["budget"] == LIVE_BUDGET
    assert big["moving"]["mode"] == "live" and 0.9 * LIVE_BUDGET <= big["moving"]["simplified"] <= LIVE_BUDGET
    off = big["switched_off"]
    assert off["shown"] is False and off["budget"] is None
    assert off["moving"]["mode"] == "live" and off["moving"]["simplified"] is None


def test_open_mesh_says_when_there_is_no_file_dialog(session):
    dialog = session["mesh"]["dialog"]
    if dialog["available"]:
        assert dialog["pending"]
    else:
        assert dialog["status"].startswith("rayviz: no file dialog") and "\n" not in dialog["status"]


# --- the Image window --------------------------------------------------------------------------

def test_render_shows_the_image_and_its_heatmap(session):
    image = session["image"]
    assert image["status"] == "ready" and image["size"] == [160, 120]
    shot = np.asarray(Image.open(Path(session["out"]) / "image.png").convert("RGB"), dtype=int)
    x, y = (int(v) for v in image["heat"])
    side = int(image["scale"] * 160)
    assert shot[y:y + int(image["scale"] * 120), x:x + side].std() > 10


@pytest.mark.parametrize("picture", ["shaded", "heat"])
def test_clicking_a_pixel_casts_its_ray(session, picture):
    click = session["clicks"][picture]
    assert click["primitive"] >= 0                      # a pixel whose ray hits
    assert np.allclose(click["ray"][0], click["expected"][0], atol=1e-12)
    assert np.allclose(click["ray"][1], click["expected"][1], atol=1e-12)
    assert click["position"] == click["base"]            # the new trace from its first step (the setup frame: 0)
    assert click["hit"] == click["primitive"]           # the trace hits what the image shows there


# --- the same functions without a window -------------------------------------------------------

def test_load_mesh_into_reports_in_one_line_and_keeps_the_scene(tmp_path):
    from lessons.loader import find_lesson
    from viz.viewer.actions.query import from_lesson
    from viz.viewer.actions.mesh import load_mesh_into

    state = from_lesson(find_lesson(LESSON))
    scene = state.query.scene
    (tmp_path / "empty.obj").write_text("# no faces\nv 0 0 0\n")
    for path, name in ((tmp_path / "empty.obj", "empty.obj"), (tmp_path, tmp_path.name), ("  ", "path")):
        assert not load_mesh_into(state, path)
        assert state.query.scene is scene and name in state.view.status and "\n" not in state.view.status
    (tmp_path / "cube.obj").write_text(CUBE_OBJ)
    assert load_mesh_into(state, f" {tmp_path / 'cube.obj'} ")   # stray spaces from a paste
    assert len(state.query.scene) == 12 and state.query.lesson is None and state.query.trace.hit is not None


def test_a_pixel_ray_replaces_a_build_query():
    from lessons.loader import find_lesson
    from raycaster.structures import build
    from raycaster.camera import construct_ray_through_pixel
    from viz.viewer.actions import image as image_actions
    from viz.viewer.actions.query import from_lesson, select_query

    state = from_lesson(find_lesson("bvh-3d"))
    view = state.window.image
    assert image_actions.start_render(state) and view.job.wait(120) and image_actions.poll(state)
    assert view.result.image.shape == (120, 160, 3) and not image_actions.out_of_date(state)
    state.query.build_query, state.query.ray = True, None       # as if the build were shown
    j, i = np.argwhere(view.result.primitive >= 0)[0]
    assert image_actions.cast_pixel(state, int(i), int(j))
    assert not state.query.build_query and state.query.trace.hit.primitive == view.result.primitive[j, i]
    ray = construct_ray_through_pixel(view.camera, int(i), int(j), *view.rendered_size)
    naive = build("naive", state.query.scene).intersect(ray)
    assert naive.primitive == view.result.primitive[j, i]
    assert not image_actions.cast_pixel(state, 160, 0) and "outside" in state.view.status
    select_query(state, 1)
    assert image_actions.out_of_date(state) is False and state.query.structure is view.structure


def test_the_image_needs_a_3d_scene():
    from lessons.loader import find_lesson
    from viz.viewer.actions import image as image_actions
    from viz.viewer.actions.query import from_lesson

    state = from_lesson(find_lesson(LESSON))
    assert not image_actions.start_render(state) and "3D" in state.view.status and state.window.image.job is None


def test_heat_colours_run_from_dark_to_bright():
    from viz.viewer.heatmap_view import heat_colours

    colours = heat_colours(np.array([[0, 5, 10]]))
    assert colours.shape == (1, 3, 3) and colours.dtype == np.uint8
    brightness = colours.astype(int).sum(axis=2)[0]
    assert brightness[0] < brightness[1] < brightness[2]
    assert (heat_colours(np.zeros((2, 2), dtype=int)) == colours[0, 0]).all()   # all zero: no division by 0


# --- the driver (runs in the child, in the window) ---------------------------------------------

def drive(out: Path) -> None:
    """Open the viewer on ``LESSON``, use compare mode, open meshes, render an image; record what it showed."""
    from imgui_bundle import imgui
    from imgui_bundle.immapp import testing

    from raycaster.camera import construct_ray_through_pixel
    from viz.viewer.app import runner_params
    from viz.gl.proxy import software_renderer
    from viz.viewer.mesh_dialog import dialog_available
    from viz.viewer.sources import open_source

    state = open_source(LESSON)
    results: dict = {}

    def press(ctx, key, frames: int = 2) -> None:
        ctx.key_press(key)
        ctx.yield_(frames)

    def panes() -> list:
        return [dict(p) for p in state.window.shown.get("compare", [])]

    def ray() -> list:
        return [list(state.query.ray[0]), list(state.query.ray[1])]

    def test(ctx) -> None:
        watchdog = imgui.test_engine.get_io(ctx.engine)   # a loaded machine (two test workers) is slow:
        watchdog.config_watchdog_warning, watchdog.config_watchdog_kill_test = 240.0, 280.0   # not 30 s, 60 s
        ctx.yield_(3)
        press(ctx, imgui.Key.c, 3)
        results["start"] = {"on": state.window.compare.on, "shown": panes(), "ray": ray()}
        ctx.item_click("//Compare/octree##compare")
        ctx.yield_(2)
        results["picked"] = [p.kind for p in state.window.compare.panes]
        ctx.item_click("//Compare/octree##compare")
        ctx.yield_(2)
        results["unpicked"] = [p.kind for p in state.window.compare.panes]
        for k in range(PRESSES):   # the Right key, and the window's own button
            if k % 3 == 2:
                ctx.item_click("//Compare/Next >")
                ctx.yield_(2)
            else:
                press(ctx, imgui.Key.right_arrow)
        ctx.yield_(2)
        results["next"] = panes()
        testing.capture(ctx, str(out / "compare.png"))
        ctx.item_click("//Compare/show answer##compare")
        ctx.yield_(2)
        results["next_answer"] = panes()
        ctx.item_click("//Compare/show answer##compare")
        ctx.yield_(2)
        press(ctx, imgui.Key.end)
        results["end"] = panes()
        press(ctx, imgui.Key.left_arrow)
        results["back"] = panes()
        press(ctx, imgui.Key.home)
        results["home"] = panes()

        press(ctx, imgui.Key.right_arrow)
        ctx.item_input_value("//Ray/direction", 20.0)
        ctx.yield_(3)
        results["ray_panel"] = {"ray": ray(), "shown": panes(), "main_position": state.query.player.position[0]}
        press(ctx, imgui.Key.right_arrow)
        x, y, _, _ = state.window.shown["compare"][0]["frame"]
        lay = state.window.compare.views["panes"][0]["layout"]
        px, py = lay.to_pixels(np.array(state.query.ray[0][:2]))[0]
        ctx.mouse_move_to_pos(imgui.ImVec2(x + px, y + py))
        ctx.mouse_down(0)
        ctx.mouse_move_to_pos(imgui.ImVec2(x + px, y + py - 40))
        ctx.mouse_up(0)
        ctx.yield_(3)
        results["drag"] = {"ray": ray(), "shown": panes(), "main_position": state.query.player.position[0]}
        press(ctx, imgui.Key.c, 2)
        results["off"] = state.window.compare.on

        mesh: dict = {"before": len(state.query.scene)}

        def load(path: str) -> dict:
            scene = state.query.scene
            def wait() -> None:   # the mesh loads in the background (viz.viewer.loading)
                deadline = time.monotonic() + 120
                while state.window.loading is not None and time.monotonic() < deadline:
                    ctx.yield_(1)
                ctx.yield_(2)

            ctx.item_input_value("//Build/##mesh path", path)   # Enter loads it
            wait()
            ctx.item_click("//Build/Load")                       # and so does the button
            ctx.yield_(3)
            wait()
            return {"loaded": state.query.scene is not scene, "same_scene": state.query.scene is scene, "size": len(state.query.scene),
                    "dim": state.query.scene.dim, "kind": state.kind, "status": state.view.status}

        mesh["good"] = load(str(out / "cube.obj"))
        mesh["broken"] = load(str(out / "broken.obj"))
        mesh["missing"] = load(str(out / "missing.obj"))
        ctx.item_click("//Build/Open mesh...")
        ctx.yield_(2)
        mesh["dialog"] = {"available": dialog_available(), "status": state.view.status,
                          "pending": state.window.mesh_dialog.pending is not None}
        if state.window.mesh_dialog.pending is not None:
            state.window.mesh_dialog.pending.kill()
            state.window.mesh_dialog.pending = None
        results["mesh"] = mesh

        def drag_canvas() -> dict:   # orbit a little, and see what the live frame drew
            x, y, w, h = state.window.shown["canvas"]
            middle = imgui.ImVec2(x + w / 2, y + h / 2)
            ctx.mouse_move_to_pos(middle)
            ctx.mouse_down(0)
            ctx.mouse_move_to_pos(imgui.ImVec2(middle.x + 60, middle.y + 10))
            ctx.yield_(2)
            seen = {"mode": state.window.canvas.mode, "simplified": state.window.canvas.live.simplified,
                    "exact": state.window.canvas.live._mesh.exact if state.window.canvas.live._mesh is not None else None}
            ctx.mouse_up(0)
            ctx.yield_(2)
            return seen

        big = {"load": load(str(out / "big.ply"))}
        big["switch_shown"] = state.window.shown.get("simpler_while_moving")
        big["software"] = software_renderer(state.window.canvas.ctx)
        big["budget"] = state.window.canvas.live.budget
        big["moving"] = drag_canvas()
        testing.capture(ctx, str(out / "big_moving.png"))
        ctx.item_click("//Ray/simpler mesh while moving")
        ctx.yield_(2)
        big["switched_off"] = {"shown": state.window.shown.get("simpler_while_moving"), "budget": state.window.canvas.live.budget,
                               "moving": drag_canvas()}
        results["big"] = big

        ctx.set_ref("//Build")
        ctx.combo_click("lesson/bvh-3d###bvh-3d")
        ctx.set_ref("")
        ctx.yield_(3)
        ctx.item_click("//Build/Image...")
        ctx.yield_(3)
        ctx.item_click("//Image/Render")
        deadline = time.monotonic() + 120   # a render in the background: by the clock (a loaded machine is slow)
        while time.monotonic() < deadline:
            ctx.yield_(1)
            if state.window.image.result is not None and state.window.image.job is None:
                break
        ctx.yield_(3)
        places = state.window.shown["image"]
        results["image"] = {**places, "status": state.window.shown.get("image_status")}
        testing.capture(ctx, str(out / "image.png"))
        view = state.window.image
        hits = np.argwhere(view.result.primitive >= 0)
        clicks: dict = {}
        for picture, (j, i) in (("shaded", hits[len(hits) // 2]), ("heat", hits[len(hits) // 3])):
            press(ctx, imgui.Key.right_arrow)
            x0, y0 = state.window.shown["image"][picture]
            scale = state.window.shown["image"]["scale"]
            ctx.mouse_move_to_pos(imgui.ImVec2(x0 + (i + 0.5) * scale, y0 + (j + 0.5) * scale))
            ctx.mouse_click(0)
            ctx.yield_(3)
            expected = construct_ray_through_pixel(view.camera, int(i), int(j), *view.rendered_size)
            clicks[picture] = {"ray": ray(), "expected": [expected.origin.tolist(), expected.direction.tolist()],
                               "position": state.query.player.position[0], "primitive": int(view.result.primitive[j, i]),
                               "base": state.query.player.base,
                               "hit": state.query.trace.hit.primitive if state.query.trace.hit is not None else -1}
        results["clicks"] = clicks
        testing.capture(ctx, str(out / "final.png"))

    testing.run(test_function=test, runner_params=runner_params(state))
    (out / "results.json").write_text(json.dumps(results, indent=1))


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    drive(Path(sys.argv[1]))
