"""Build it yourself in the viewer, driven for real under Xvfb by imgui's test engine.

A child process (this file run as a script) opens the kd-tree lesson's ray
query, presses Y, clicks on the canvas to split a region, places two more
splits through the mode's actions, undoes one with the window's button, saves
the tree as a lesson (and tries again over the saved file), then opens the
bvh-ordering lesson and drags a box around a shape; it writes what it saw to
``OUT/results.json`` and screenshots to ``OUT`` (the display fixture and the
child runner are the viewer tests').
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

from test_viewer import display_env, read_results, run_driver  # noqa: F401  (display_env: a fixture)

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def session(display_env, tmp_path_factory) -> dict:  # noqa: F811
    out = tmp_path_factory.mktemp("build_yourself")
    run_driver(__file__, out, display_env, 180, "build-yourself viewer")
    return read_results(out)


def test_y_starts_the_mode_on_an_empty_tree(session):
    start = session["start"]
    assert start["active"] and start["window"] and start["kind"] == "kdtree"
    assert start["splits"] == [] and start["nodes"] == 1


def test_a_real_click_splits_the_region_under_the_cursor(session):
    click = session["click"]
    assert len(click["steps"]) == 1 and click["steps"][0]["axis"] == "x"
    assert abs(click["steps"][0]["at"] - click["world"][0]) <= 2 * click["pixel"]   # through the clicked point
    assert abs(click["world"][0] - 3.5) < 0.05 and click["nodes"] == 3
    assert click["structure_splits"] == click["steps"]                   # the viewer shows the hand tree


def test_the_tree_grows_and_undo_drops_the_last_split(session):
    grown, undone = session["grown"], session["undone"]
    assert len(grown["steps"]) == 3 and grown["nodes"] == 7
    assert undone["steps"] == grown["steps"][:2] and undone["nodes"] == 5
    assert grown["canvas_changed"]


def test_the_cost_shows_beside_the_automatic_trees(session):
    rows = {row[0]: row[1:] for row in session["grown"]["rows"]}
    expected = session["grown"]["expected"]
    assert rows["SAH cost"] == [f"{expected['hand_sah']:.2f}", f"{expected['auto_sah']:.2f}"]
    assert rows["  primitive tests"][0] in (str(expected["hand_ray_tests"]), f"{expected['hand_random_tests']:.2f}")
    assert "the lesson's ray:" in rows and rows["  hit"] == [expected["hand_hit"], expected["auto_hit"]]


def test_saving_writes_a_lesson_that_loads_and_runs_and_never_clobbers(session):
    from lessons.loader import load_lesson
    from lessons.runner import run_lesson
    from raycaster.events import EventKind

    saved = session["saved"]
    path = Path(saved["path"])
    assert saved["written"] == str(path) and path.is_file()
    run = run_lesson(load_lesson(path))
    assert run.structure.params["splits"] == saved["steps"]
    assert all(q.trace.events[-1].kind is EventKind.DONE for q in run.queries)
    assert saved["second_confirm"] == str(path) and saved["unchanged"]


def test_leaving_gives_the_lesson_its_tree_back(session):
    assert session["left"] == {"active": False, "splits": None, "window": False}


def test_a_bvh_group_by_dragging_a_box(session):
    bvh = session["bvh"]
    assert bvh["kind"] == "bvh" and bvh["groups"] == ["A", "B", "D", "E", "F", ["C"]]
    assert bvh["structure_groups"] == bvh["groups"] and bvh["shown"] == "volumes: (A B D E F (C))"


# --- the driver (run in a child) --------------------------------------------------------------

def drive(out: Path) -> None:
    import numpy as np
    from imgui_bundle import imgui
    from imgui_bundle.immapp import testing

    from lessons.loader import find_lesson
    from raycaster.geometry import Ray
    from raycaster.handmade import tree_cost
    from viz.viewer.actions import build_yourself as by
    from viz.viewer.actions.query import from_lesson, replace_with, select_query
    from viz.viewer.app import runner_params
    from viz.viewer.sources import open_source

    state = open_source("kd-tree")
    select_query(state, 2)
    results: dict = {}
    mode = state.window.build_yourself

    def seen(ctx) -> dict:
        return {"active": mode.active, "window": bool(ctx.item_exists("//Build it yourself/Save lesson")),
                "kind": state.kind, "steps": [dict(s) for s in (mode.hand.steps if mode.hand else [])],
                "nodes": len(state.query.structure.nodes()),
                "splits": state.query.structure.params.get("splits")}

    def click_world(ctx, point, button_down_up=True) -> tuple[float, float]:
        x, y, _, _ = state.window.shown["canvas"]
        px, py = state.window.canvas.to_pixel(point)
        ctx.mouse_move_to_pos(imgui.ImVec2(x + px, y + py))
        ctx.yield_(1)
        return state.window.canvas.to_world((round(x + px) - x, round(y + py) - y))

    def test(ctx) -> None:
        ctx.yield_(3)
        ctx.key_press(imgui.Key.y)
        ctx.yield_(3)
        results["start"] = seen(ctx)
        testing.capture(ctx, str(out / "start.png"))

        world = click_world(ctx, (3.5, 3.0))
        ctx.mouse_click(0)
        ctx.yield_(3)
        results["click"] = {**seen(ctx), "world": list(world), "pixel": 1.0 / state.window.canvas.layout.scale,
                            "structure_splits": state.query.structure.params.get("splits")}
        before = np.asarray(state.window.canvas.image.convert("RGB"), dtype=int)
        by.place(state, (1.0, 2.6))
        by.place(state, (5.0, 3.0))
        ctx.yield_(3)
        after = np.asarray(state.window.canvas.image.convert("RGB"), dtype=int)
        hand, auto = tree_cost(state.query.structure, Ray(*state.query.ray)), mode.auto_cost
        results["grown"] = {**seen(ctx), "rows": state.window.shown["build_yourself"]["rows"],
                            "canvas_changed": before.shape != after.shape or bool(np.any(before != after)),
                            "expected": {"hand_sah": hand.sah, "auto_sah": auto.sah,
                                         "hand_ray_tests": hand.ray["primitive_tests"],
                                         "hand_random_tests": hand.random["primitive_tests"],
                                         "hand_hit": hand.ray["hit"] or "none", "auto_hit": auto.ray["hit"] or "none"}}
        testing.capture(ctx, str(out / "grown.png"))
        ctx.item_click("//Build it yourself/Undo (Ctrl+Z)")
        ctx.yield_(3)
        results["undone"] = seen(ctx)

        path = out / "saved.toml"
        mode.save_path = str(path)
        ctx.item_click("//Build it yourself/Save lesson")
        ctx.yield_(3)
        written = str(path) if path.is_file() else None
        text = path.read_text() if written else ""
        ctx.item_click("//Build it yourself/Save lesson")   # again: the file exists, so it asks
        ctx.yield_(3)
        confirm = mode.confirm
        testing.capture(ctx, str(out / "confirm.png"))
        ctx.item_click("//Build it yourself/Keep it")
        ctx.yield_(2)
        results["saved"] = {"path": str(path), "written": written, "steps": [dict(s) for s in mode.hand.steps],
                            "second_confirm": confirm, "unchanged": path.read_text() == text and mode.confirm is None}

        ctx.key_press(imgui.Key.y)
        ctx.yield_(3)
        results["left"] = {"active": mode.active, "splits": state.query.structure.params.get("splits"),
                           "window": bool(ctx.item_exists("//Build it yourself/Save lesson"))}

        replace_with(state, from_lesson(find_lesson("bvh-ordering")))
        ctx.yield_(3)
        ctx.key_press(imgui.Key.y)
        ctx.yield_(3)
        click_world(ctx, (1.9, 1.4))
        ctx.mouse_down(0)
        ctx.yield_(2)
        click_world(ctx, (3.1, 2.6))
        ctx.yield_(2)
        testing.capture(ctx, str(out / "bvh_drag.png"))
        ctx.mouse_up(0)
        ctx.yield_(3)
        results["bvh"] = {"kind": state.kind, "groups": mode.hand.groups() if mode.hand else None,
                          "structure_groups": state.query.structure.params.get("groups"),
                          "shown": state.window.shown["build_yourself"].get("groups")}
        testing.capture(ctx, str(out / "bvh.png"))

    params = runner_params(state)
    testing.run(test_function=test, runner_params=params)
    (out / "results.json").write_text(json.dumps(results, indent=1))


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    drive(Path(sys.argv[1]))
