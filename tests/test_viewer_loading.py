"""Opening a mesh in the background: the window opens at once, shows the mesh, keeps drawing
frames while the structure builds, then can be stepped (:mod:`viz.viewer.loading`).

The window test runs the viewer in a child process under Xvfb (as ``tests/test_viewer.py``
does) on a mesh of 102,400 triangles and counts the frames drawn in each stage.  Its
assertions hold whatever the machine's load: the load starts only after the window's first
frame, and the worker does not leave the building and tracing stages before the window has
drawn ``HELD_FRAMES`` frames in each (:func:`held`); a window blocked by the load would never
draw them, the worker would give up waiting after ``HOLD_S`` seconds, and the counts fail.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import pytest
import trimesh

from raycaster.structures import build
from test_viewer import display_env, read_results, run_driver  # noqa: F401  (display_env: a fixture)

ROOT = Path(__file__).resolve().parent.parent

#: Copies of a 20,480-triangle icosphere side by side: 102,400 triangles.
COPIES = 5
#: Frames the window must draw in the building stage, and in the tracing one, before the worker goes on.
HELD_FRAMES = 5
#: The longest the worker waits for them (a window blocked by the load never draws them).
HOLD_S = 120.0


def big_mesh(path: Path) -> int:
    """Write a mesh of about 100k triangles to ``path``; returns its triangle count."""
    ball = trimesh.creation.icosphere(subdivisions=5)
    parts = [ball.copy().apply_translation([2.5 * k, 0.0, 0.0]) for k in range(COPIES)]
    mesh = trimesh.util.concatenate(parts)
    mesh.export(path)
    return len(mesh.faces)


# --- without a window ----------------------------------------------------------------------------

def test_a_mesh_opens_at_once_and_loads_in_the_background(tmp_path):
    from viz.viewer.actions.mesh import wait_for_load
    from viz.viewer.sources import open_source

    path = tmp_path / "ball.ply"
    trimesh.creation.icosphere(subdivisions=2).export(path)
    state = open_source(str(path))
    assert state.window.loading is not None and state.query.title == "ball.ply"
    assert wait_for_load(state, timeout=120)
    assert state.window.loading is None
    assert state.kind == "bvh" and len(state.query.scene) == 320 and state.query.trace.hit is not None
    assert state.query.naive is not None and state.query.naive.primitive_tests == 320


def test_rayviz_show_starts_the_load_only_when_told(tmp_path):
    from viz.viewer.actions.mesh import poll_load, start_pending
    from viz.viewer.sources import open_source

    path = tmp_path / "ball.ply"
    trimesh.creation.icosphere(subdivisions=1).export(path)
    state = open_source(str(path))
    load = state.window.loading
    assert load.pending and not load.thread.is_alive() and load.stage == "reading"
    assert not poll_load(state) and load.pending   # polling does not start it: the app does, after a frame
    start_pending(state)
    assert not load.pending
    start_pending(state)   # a started load is left alone (a thread starts once)
    load.thread.join(120)
    assert load.stage == "done" and poll_load(state) and state.kind == "bvh"


def test_the_loading_thread_lays_out_the_first_frame_and_a_warm_up_thread_fails_quietly(tmp_path):
    from viz.viewer.actions.mesh import wait_for_load
    from viz.viewer.loading import warm_up
    from viz.viewer.sources import open_source

    path = tmp_path / "ball.ply"
    trimesh.creation.icosphere(subdivisions=2).export(path)
    state = open_source(str(path))
    assert wait_for_load(state, timeout=120)
    # what the first frame reads of the BVH (cached on it) was made by the load, not by the window's first frame:
    # its node views and boxes (made when read), preorder, names and the item of the one box it draws (the root)
    structure = state.query.structure
    assert {"node_list", "node_boxes", "preorder", "node_names", "drawn_items"} <= set(vars(structure))
    assert [int(have.sum()) for _, have in structure.drawn_items.values()] == [1]
    for kind in ("bvh", "no-such-structure"):   # a warm-up that fails leaves the failing to the load itself
        thread = warm_up(kind)
        thread.join(120)
        assert not thread.is_alive() and thread.daemon


def test_each_stage_wakes_the_window_and_is_timed_and_a_failing_wake_fails_nothing(tmp_path):
    from viz.viewer.sources import load_in_background

    path = tmp_path / "ball.ply"
    trimesh.creation.icosphere(subdivisions=1).export(path)
    woken: list[str] = []
    load = load_in_background(path, deferred=True)
    load.wake = lambda: woken.append(load.stage)   # (the app's: hello_imgui.request_refresh)
    load.start()
    load.thread.join(120)
    assert woken == ["building", "tracing", "done"] and load.result is not None
    assert list(load.times) == ["started", "building", "tracing", "done"]
    assert list(load.times.values()) == sorted(load.times.values())

    def broken() -> None:
        raise RuntimeError("no window")

    for target, stage in ((path, "done"), (tmp_path / "missing.obj", "failed")):
        load = load_in_background(target, deferred=True)
        load.wake = broken
        load.start()
        load.thread.join(120)
        assert load.stage == stage, load.error


def test_the_mesh_is_shown_before_its_structure_is_built(tmp_path):
    from viz.viewer.actions.mesh import poll_load
    from viz.viewer.loading import MeshLoad
    from viz.viewer.sources import mesh_state, open_source, scene_only

    path = tmp_path / "ball.ply"
    trimesh.creation.icosphere(subdivisions=1).export(path)
    state = open_source(str(path))
    state.window.loading.start()
    state.window.loading.thread.join(120)
    # Replay the load's stages by hand: read (the preview), then done (the result).
    from raycaster import meshes

    scene = meshes.load_scene(path)
    load = MeshLoad(path, stage="building", message="building the BVH over 80 triangles")
    load.preview = scene_only(scene, "ball.ply: 80 triangles; building the BVH…", "ball.ply")
    state.window.loading = load
    assert not poll_load(state)
    assert state.query.scene is scene and state.kind == "naive" and len(state.query.trace.events) == 1
    assert "building the BVH" in state.query.trace.events[0].narration
    state.view.selected = 3   # the user looks around meanwhile: the view is kept
    load.result, load.stage = mesh_state(scene, build("bvh", scene), "ball.ply"), "done"
    assert poll_load(state)
    assert state.kind == "bvh" and state.query.scene is scene and state.view.selected == 3
    assert state.window.loading is None and "80 triangles" in state.view.status


def test_a_mesh_that_fails_in_the_background_leaves_the_first_lesson(tmp_path):
    from viz.viewer.actions.mesh import wait_for_load
    from viz.viewer.sources import open_source

    bad = tmp_path / "broken.obj"
    bad.write_text("this is not a mesh\n")
    state = open_source(str(bad))
    assert not wait_for_load(state, timeout=60)
    assert state.query.lesson is not None and "broken.obj" in state.view.status
    assert "\n" not in state.view.status and state.window.loading is None


def test_a_typed_path_loads_in_the_background_and_keeps_the_scene_until_read(tmp_path):
    from lessons.loader import find_lesson
    from viz.viewer.actions.mesh import load_mesh_into, wait_for_load
    from viz.viewer.actions.query import from_lesson

    state = from_lesson(find_lesson("bsp-example-3"))
    scene = state.query.scene
    path = tmp_path / "ball.obj"
    trimesh.creation.icosphere(subdivisions=1).export(path)
    assert load_mesh_into(state, str(path), background=True)
    assert state.query.scene is scene and "ball.obj" in state.view.status   # nothing replaced yet
    assert wait_for_load(state, timeout=120)
    assert state.kind == "bvh" and len(state.query.scene) == 80 and state.query.lesson is None


# --- in a window ---------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def loading_session(display_env, tmp_path_factory) -> dict:  # noqa: F811
    out = tmp_path_factory.mktemp("loading")
    run_driver(__file__, out, display_env, 300, "loading")
    return read_results(out)


def test_the_window_keeps_drawing_while_a_100k_mesh_builds(loading_session):
    frames = loading_session["frames"]
    assert loading_session["triangles"] >= 100_000
    assert frames["before_read"] >= 1                     # the window was up before the mesh was read
    # Frames kept coming through every stage: the worker waited for them (``held``); a window
    # blocked by the load would draw none while the mesh builds and traces, and the worker
    # would have gone on after HOLD_S seconds without them.
    # (``longest_gap`` and ``during_work``, the frames drawn while the build and the trace
    # themselves ran, are recorded for a look, not asserted: they depend on the machine's load.)
    assert frames["building"] >= HELD_FRAMES and frames["tracing"] >= HELD_FRAMES, (frames, loading_session["held"])
    assert loading_session["held"] == {"building": "drawn", "tracing": "drawn"}
    assert loading_session["preview_triangles"] == loading_session["triangles"]   # the mesh shown meanwhile
    assert "loading" not in loading_session["final_shown"]   # the progress window is gone


def test_the_progress_window_says_what_it_does(loading_session):
    texts = loading_session["progress_texts"]
    assert any(text.startswith("building the BVH over 102,400 triangles") for text in texts), texts
    assert all(text.endswith(" s") for text in texts)
    fractions = loading_session["fractions"]
    assert fractions == sorted(fractions) and 0.0 <= fractions[0] < fractions[-1] <= 1.0


def test_once_built_the_mesh_can_be_stepped(loading_session):
    end = loading_session["end"]
    assert end["kind"] == "bvh" and end["hit"] is not None and end["steps"] > 2
    assert end["position_after_next"] > end["position_at_start"]


def drive(out: Path) -> None:
    """Open the viewer on a 100k-triangle mesh and record each frame's stage until it is built."""
    from imgui_bundle import imgui
    from imgui_bundle.immapp import testing

    from viz.viewer import loading, sources
    from viz.viewer.app import runner_params
    from viz.viewer.sources import open_source

    path = out / "balls.ply"
    triangles = big_mesh(path)
    results: dict = {"triangles": triangles, "progress_texts": [], "fractions": [],
                     "frames": {"before_read": 0, "building": 0, "tracing": 0}, "preview_triangles": None,
                     "held": {}, "during_work": {}}
    frames = results["frames"]

    def held(stage: str, work):
        """``work`` (the real build, or the real trace), then a wait until the window has drawn
        HELD_FRAMES frames in ``stage`` (at most HOLD_S seconds): the load is still in that stage meanwhile."""
        def run(*args, **kwargs):
            before = frames[stage]
            done = work(*args, **kwargs)
            results["during_work"][stage] = frames[stage] - before
            deadline = time.monotonic() + HOLD_S
            while frames[stage] < HELD_FRAMES and time.monotonic() < deadline:
                time.sleep(0.005)
            results["held"][stage] = "drawn" if frames[stage] >= HELD_FRAMES else f"{frames[stage]} frames in {HOLD_S} s"
            return done
        return run

    loading.build = held("building", loading.build)            # what run_load builds with
    sources.mesh_state = held("tracing", sources.mesh_state)   # what the load's finish traces with
    state = open_source(str(path))

    clock: list[float] = []

    def on_frame(_: object) -> None:
        load = state.window.loading
        if load is None:
            return
        clock.append(time.monotonic())
        if len(state.query.scene) and "first_mesh_frame" not in results:
            results["first_mesh_frame"] = len(clock) - 1   # this frame draws the 100k mesh for the first time
        results["load_seconds"] = clock[-1] - clock[0]
        skip = results.get("first_mesh_frame")
        gaps = [b - a for k, (a, b) in enumerate(zip(clock, clock[1:])) if k != skip]
        results["longest_gap"] = max(gaps, default=0.0)
        results["first_draw_seconds"] = clock[skip + 1] - clock[skip] if skip is not None and skip + 1 < len(clock) else None
        if load.stage == "reading":
            results["frames"]["before_read"] += 1
        elif load.stage in results["frames"]:
            results["frames"][load.stage] += 1
        if load.preview is not None and len(state.query.scene):
            results["preview_triangles"] = len(state.query.scene)
        shown = state.window.shown.get("loading")
        if shown:
            results["progress_texts"].append(shown["text"])
            results["fractions"].append(shown["fraction"])

    def test(ctx) -> None:
        watchdog = imgui.test_engine.get_io(ctx.engine)   # a loaded machine is slow: not 30 s, 60 s
        watchdog.config_watchdog_warning, watchdog.config_watchdog_kill_test = 240.0, 280.0
        ctx.yield_(2)
        captured = False
        for _ in range(20000):   # each yield is a frame; the load ends long before
            load = state.window.loading
            if load is None:
                break
            if not captured and load.stage == "building" and len(state.query.scene):
                ctx.yield_(1)
                testing.capture(ctx, str(out / "building.png"))   # the mesh, and the progress over it
                captured = True
            ctx.yield_(1)
        ctx.yield_(3)
        results["final_shown"] = sorted(state.window.shown)
        start = state.query.player.position[0]
        ctx.key_press(imgui.Key.right_arrow)
        ctx.yield_(2)
        results["end"] = {"kind": state.kind, "steps": len(state.query.trace.events),
                          "hit": state.query.trace.hit.label if state.query.trace.hit else None,
                          "position_at_start": start, "position_after_next": state.query.player.position[0]}
        testing.capture(ctx, str(out / "loaded.png"))

    testing.run(test_function=test, runner_params=runner_params(state, on_frame))
    (out / "results.json").write_text(json.dumps(results, indent=1))


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    drive(Path(sys.argv[1]))
