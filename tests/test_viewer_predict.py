"""Predict mode in the viewer, driven for real in a window (as ``tests/test_viewer.py``).

This file run as a script (``python tests/test_viewer_predict.py OUT``) opens the viewer on
``bvh-rejection`` under imgui's test engine, turns Predict on (key P) and answers: a number
key (right), a click on the wrong volume on the canvas (the answer is shown and picked),
the presenter's Right (revealed), a choice's button, a click on the right node in the
tree, then the rest with the key; it writes what the panels showed to ``OUT/results.json``
and screenshots to ``OUT``.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import pytest
from test_viewer import display_env, read_results, run_driver  # noqa: F401  (display_env: a fixture)
from test_viewer_compare import _only_one_worker

ROOT = Path(__file__).resolve().parent.parent
LESSON = "bvh-rejection"


@pytest.fixture(scope="module")
def session(display_env, tmp_path_factory) -> dict:  # noqa: F811
    """Run the driver once (once for all xdist workers); its observations, keyed by scenario."""
    root = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        root = root.parent   # the run's folder, shared by the workers
    out = root / "viewer-predict"
    with _only_one_worker(root / "viewer-predict.lock"):
        if not (out / "results.json").is_file():
            out.mkdir(exist_ok=True)
            run_driver(__file__, out, display_env, 240, "predict")
    return read_results(out)


def _reference():
    from lessons.loader import find_lesson
    from lessons.runner import run_lesson
    from viz.quiz.questions import questions_for

    run = run_lesson(find_lesson(LESSON))
    return run.queries[0].trace, questions_for(run.queries[0])


def test_p_turns_predict_on_and_the_step_stays_hidden_until_answered(session):
    trace, questions = _reference()
    asked = session["asked"]
    assert session["on"] is True
    assert asked["question"]["step"] == 2 and asked["question"] == questions[0].to_dict()
    assert asked["position"][0] == 1                      # still showing step 1
    assert asked["narration"] == trace.key_narration[0]   # step 1's words, not step 2's
    from raycaster.events import Counters

    so_far = Counters.of_events(trace.events[:trace.key_steps[1] + 1]).to_dict()
    assert {name: values[0] for name, values in asked["counters"].items()} == \
        {name: so_far[name] for name in asked["counters"]}   # step 1's counters, not step 2's
    assert asked["playing_held"] is False and asked["held_position"] == 1   # Space does not play past it


def test_a_right_number_key_plays_the_step(session):
    trace, _ = _reference()
    right = session["number_key"]
    assert right["feedback"] == {"right": True, "text": "right"}
    assert right["position"][0] == 2 and right["narration"] == trace.key_narration[1]


def test_a_wrong_click_shows_the_answer_and_picks_it(session):
    trace, questions = _reference()
    wrong = session["wrong_click"]
    question = questions[1]
    assert question.kind == "next" and question.answer == "volume 2"
    assert wrong["feedback"]["right"] is False
    assert "the answer is volume 2" in wrong["feedback"]["text"] and question.reason in wrong["feedback"]["text"]
    assert f"pseudocode line {question.line}" in wrong["feedback"]["text"]
    assert wrong["selected"] == 1                          # volume 2 (node 1) outlined on the canvas and in the tree
    assert wrong["position"][0] == 3 and wrong["narration"] == trace.key_narration[2]   # and the student goes on
    assert wrong["highlight_pixels"] > 50


def test_the_presenters_right_reveals_without_scoring(session):
    revealed = session["revealed"]
    assert revealed["feedback"]["right"] is None and "yes" in revealed["feedback"]["text"]
    assert revealed["position"][0] == 4
    assert revealed["score"] == "score: 1/2"   # the revealed question is not counted


def test_a_button_and_a_tree_click_answer(session):
    assert session["button"]["feedback"]["right"] is True and session["button"]["position"][0] == 5
    tree = session["tree_click"]
    assert tree["asked"]["kind"] == "next" and tree["asked"]["answer"] == "volume 3"
    assert tree["feedback"]["right"] is True and tree["position"][0] == 7


def test_a_click_on_the_shape_answers_which_is_closest(session):
    click = session["shape_click"]
    assert click["asked"]["kind"] == "closest" and click["asked"]["answer"] == "C" and click["kind"] == "circle"
    assert click["feedback"]["right"] is True


def test_the_score_at_the_end(session):
    _, questions = _reference()
    end = session["end"]
    assert end["finished"] is True
    assert end["position"][0] == end["position"][1]
    # right: the number key, the button, the tree and the rest; wrong: the click; not counted: the revealed one
    assert end["score"] == f"score: {len(questions) - 2}/{len(questions) - 1}"
    assert "order 1/2" in end["summary"]


def test_predict_off_steps_as_before(session):
    off = session["off"]
    assert off["on"] is False and off["position"] == [1, off["position"][1]]
    assert off["window"] is False


def test_in_presenter_mode_the_question_shows_and_the_clicker_reveals(session):
    shown = session["presenter"]
    assert shown["presenter"] is True
    assert shown["before"]["question"]["step"] == 2 and shown["before"]["position"][0] == 1
    assert shown["after"]["position"][0] == 2 and shown["after"]["feedback"]["right"] is None
    assert shown["restarted"] == {"score": "score: 0/0", "position": [0, 14]}   # "Start over"


def test_your_own_ray_is_the_quizs_seeded_exercise(session):
    from lessons.loader import find_lesson
    from viz.quiz.questions import questions_for
    from viz.quiz.seeds import seeded_run

    query = seeded_run(find_lesson(LESSON), 7).queries[0]
    shown = session["seeded"]
    assert shown["ray"] == [query.spec.ray.origin, query.spec.ray.direction]
    assert shown["questions"] == [q.to_dict() for q in questions_for(query)]
    assert shown["position"][0] == 0 and shown["question"] is None or shown["question"]["step"] >= 1


def drive(out: Path) -> None:
    """Open the viewer on ``LESSON``, answer through Predict mode, and record what it showed."""
    import numpy as np
    from imgui_bundle import imgui
    from imgui_bundle.immapp import testing

    from viz.viewer.app import runner_params
    from viz.viewer.sources import open_source

    state = open_source(LESSON)
    results: dict = {}

    def seen() -> dict:
        predict = state.window.shown.get("predict") or {}
        return {"position": list(state.query.player.position), "narration": state.window.shown.get("narration"),
                "feedback": predict.get("feedback"), "question": predict.get("question"),
                "score": predict.get("score"), "summary": predict.get("summary"),
                "finished": predict.get("finished"), "selected": state.view.selected}

    def press(ctx, key, frames: int = 3) -> None:
        ctx.key_press(key)
        ctx.yield_(frames)

    def click_world(ctx, point) -> None:
        x, y, _, _ = state.window.shown["canvas"]
        px, py = state.window.canvas.to_pixel(tuple(point))
        ctx.mouse_move_to_pos(imgui.ImVec2(x + px, y + py))
        ctx.mouse_click(0)
        ctx.yield_(3)

    def test(ctx) -> None:
        ctx.yield_(3)
        press(ctx, imgui.Key.p)
        results["on"] = state.window.predict.on
        press(ctx, imgui.Key.right_arrow)            # step 1 asks nothing: it plays
        asked = seen()
        press(ctx, imgui.Key.space)                  # play: held before the question
        ctx.yield_(40)
        asked.update(playing_held=state.query.player.playing, held_position=state.query.player.position[0],
                     counters={k: list(v) for k, v in state.window.shown["counters"].items()})
        testing.capture(ctx, str(out / "predict_question.png"))
        results["asked"] = asked
        press(ctx, imgui.Key._1)                      # yes: right
        results["number_key"] = seen()
        volume3 = state.query.structure.node_list[2].bounds
        click_world(ctx, (np.asarray(volume3.lo) + np.asarray(volume3.hi)) / 2)   # wrong: volume 3
        wrong = seen()
        image = np.asarray(state.window.canvas.image.convert("RGB"), dtype=int)
        wrong["highlight_pixels"] = int((np.abs(image - np.array([255, 0, 200])).sum(axis=2) < 30).sum())
        testing.capture(ctx, str(out / "predict_wrong.png"))
        results["wrong_click"] = wrong
        press(ctx, imgui.Key.right_arrow)            # the presenter reveals
        results["revealed"] = seen()
        ctx.item_click("//Predict/###choice1")       # yes: C is hit
        results["button"] = seen()
        press(ctx, imgui.Key.right_arrow)            # step 6 asks nothing
        asked_tree = seen()["question"]
        ctx.item_click("//Structure/**/###node2")     # volume 3: right
        results["tree_click"] = {**seen(), "asked": asked_tree}
        for _ in range(40):                          # the rest: with the key, by number
            question = (state.window.shown.get("predict") or {}).get("question")
            if question is None:
                if state.query.player.position[0] >= state.query.player.position[1]:
                    break
                press(ctx, imgui.Key.right_arrow)
                continue
            if question["kind"] == "closest" and "shape_click" not in results:   # click the shape itself
                scene = state.query.scene
                shape = scene[scene.index_of(question["answer"])]
                box = shape.bounds()
                click_world(ctx, (np.asarray(box.lo) + np.asarray(box.hi)) / 2)
                results["shape_click"] = {**seen(), "asked": question, "kind": shape.kind}
                continue
            number = question["choices"].index(question["answer"]) + 1
            press(ctx, getattr(imgui.Key, f"_{number}"))
        ctx.yield_(2)
        results["end"] = seen()
        testing.capture(ctx, str(out / "predict_done.png"))
        press(ctx, imgui.Key.p)
        press(ctx, imgui.Key.home)
        press(ctx, imgui.Key.right_arrow)
        results["off"] = {"on": state.window.predict.on, "position": list(state.query.player.position),
                          "window": "predict" in state.window.shown}
        # in class: presenter mode, Predict on, the clicker reveals
        press(ctx, imgui.Key.p)
        ctx.item_click("//Predict/Start over")
        ctx.yield_(2)
        restarted = {"score": state.window.predict.score.line(), "position": list(state.query.player.position)}
        press(ctx, imgui.Key.f, 6)
        ctx.item_input_value("//Predict/seed", 7)     # a ray of the student's own
        ctx.item_click("//Predict/Your own ray")
        ctx.yield_(3)
        results["seeded"] = {"ray": [list(state.query.ray[0]), list(state.query.ray[1])],
                             "questions": [q.to_dict() for q in state.window.predict.questions],
                             "position": list(state.query.player.position), "question": seen()["question"]}
        testing.capture(ctx, str(out / "predict_seeded.png"))
        press(ctx, imgui.Key.page_down)              # step 1 asks nothing
        before = seen()
        testing.capture(ctx, str(out / "predict_presenter.png"))
        press(ctx, imgui.Key.page_down)              # the clicker reveals step 2's question
        results["presenter"] = {"presenter": state.window.presenter, "before": before, "after": seen(),
                                "restarted": restarted}
        press(ctx, imgui.Key.f, 6)
        ctx.item_input_value("//Predict/seed", 7)     # a ray of the student's own
        ctx.item_click("//Predict/Your own ray")
        ctx.yield_(3)
        results["seeded"] = {"ray": [list(state.query.ray[0]), list(state.query.ray[1])],
                             "questions": [q.to_dict() for q in state.window.predict.questions],
                             "position": list(state.query.player.position), "question": seen()["question"]}
        testing.capture(ctx, str(out / "predict_seeded.png"))

    params = runner_params(state)
    testing.run(test_function=test, runner_params=params)
    (out / "results.json").write_text(json.dumps(results, indent=1))


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    drive(Path(sys.argv[1]))
