"""Predict mode's window and its hooks into the viewer's keys, canvas and tree
(the logic is :mod:`viz.viewer.predict`).

- the **Predict** switch (a checkbox in the Timeline window) and key P;
- the **Predict** window: the open question, its numbered choices (buttons),
  the feedback to the last answer, and the score;
- number keys 1-9 answer; a click on the canvas (a node's box, a cell, a shape)
  or on a node in the Structure tree answers a question whose choices they are;
- Right/PageDown (and the Timeline's Next) with a question open reveal its
  answer and play the step (:func:`next_or_reveal`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from imgui_bundle import imgui

from viz.quiz.choices import noun
from viz.viewer.predict import Predict
from viz.viewer.state import AppState

#: The Predict window's name (the test engine's reference is ``//Predict``).
WINDOW_NAME = "Predict"
RIGHT = imgui.ImVec4(0.0, 0.62, 0.45, 1.0)     # Okabe-Ito bluish green
WRONG = imgui.ImVec4(0.84, 0.37, 0.0, 1.0)     # Okabe-Ito vermillion
NUMBER_KEYS = [getattr(imgui.Key, f"_{k}") for k in range(1, 10)]


def predict_of(state: AppState) -> Predict:
    """The window's Predict state, its questions those of the trace shown (compare mode: none open)."""
    predict: Predict = state.window.predict
    query = state.query
    off: frozenset[str] = frozenset()
    if query.lesson is not None and 1 <= query.number <= len(query.lesson.spec.queries):
        quiz = query.lesson.spec.queries[query.number - 1].quiz
        off = frozenset(quiz.off) if quiz is not None else frozenset()
    predict.sync(query.structure, query.trace, off)
    return predict


def active(state: AppState) -> bool:
    return bool(state.window.predict.on) and not state.window.compare.on


def set_predict(state: AppState, on: bool) -> None:
    """Predict mode on (the player steps over key steps only, the numbering questions use) or off."""
    predict = predict_of(state)
    predict.on = on
    if on:
        player = state.query.player
        if not player.key_only:
            player.key_only = True
            player.seek(player.position[0])
        player.playing = False
    predict.feedback = None


def predict_keys(state: AppState) -> None:
    """P toggles Predict mode; while a question is open, 1-9 answer it.  (Called by the app's key handler.)"""
    pressed = imgui.is_key_pressed
    if pressed(imgui.Key.p, False):
        set_predict(state, not state.window.predict.on)
    if not active(state):
        return
    question = predict_of(state).question(state.query.player)
    if question is None:
        return
    for number, key in enumerate(NUMBER_KEYS, start=1):   # the number of a choice's button (a count's too)
        if number <= len(question.choices) and (pressed(key, False)
                                                or pressed(getattr(imgui.Key, f"keypad{number}"), False)):
            answer(state, question.choices[number - 1])
            return


def next_or_reveal(state: AppState, player: Any) -> None:
    """The presenter's Next: with a question open, reveal it and play the step; else the next step."""
    if active(state) and player is state.query.player and predict_of(state).reveal(player):
        return
    player.next()


def hold(state: AppState) -> None:
    """Playing stops before a step with an open question (called once a frame, before the player ticks)."""
    if active(state):
        predict_of(state).hold(state.query.player)


def answer(state: AppState, reply: str) -> bool:
    """Answer the open question with ``reply``; a wrong answer picks the right one on the canvas and in the tree."""
    predict = predict_of(state)
    question = predict.question(state.query.player)
    feedback = predict.answer(state.query.player, reply)
    if feedback is None or question is None:
        return False
    if feedback.right is False:
        node = _node_named(state, question.answer)
        if node is not None:
            state.view.selected, state.view.reveal = node, True
    return True


def _node_named(state: AppState, choice: str) -> int | None:
    structure = state.query.structure
    for view in structure.node_list:
        if noun(structure, view.id) == choice:
            return view.id
    return None


def predict_click(state: AppState, world: tuple[float, float], node: int | None) -> bool:
    """A click on the 2D canvas at ``world`` (``node``: the node under it): True if it answered."""
    if not active(state):
        return False
    predict = predict_of(state)
    question = predict.question(state.query.player)
    if question is None:
        return False
    structure = state.query.structure
    for index in _shapes_at(state, world):
        if structure.scene[index].name() in question.choices:
            return answer(state, structure.scene[index].name())
    return predict_pick(state, node)


def predict_pick(state: AppState, node: int | None) -> bool:
    """A node picked (on the canvas or in the tree): True if it answered the open question.
    The node or, on the canvas, the nearest of its ancestors that is a choice."""
    if not active(state) or node is None:
        return False
    question = predict_of(state).question(state.query.player)
    if question is None:
        return False
    structure = state.query.structure
    views = structure.node_list
    while node is not None:
        if noun(structure, node) in question.choices:
            return answer(state, noun(structure, node))
        node = views[node].parent
    return False


def _shapes_at(state: AppState, world: tuple[float, float]) -> list[int]:
    """The shapes within a few pixels of ``world``."""
    canvas = state.window.canvas
    near = 0.02 * state.query.scene.scale()
    if canvas is not None:
        a, b = canvas.to_world((0.0, 0.0)), canvas.to_world((8.0, 0.0))
        if a is not None and b is not None:
            near = abs(b[0] - a[0])
    point = np.asarray(world, dtype=float)
    return [i for i, shape in enumerate(state.query.scene.primitives) if shape.contains_point(point, tolerance=near)]


def _gui_seed(state: AppState, predict: Predict) -> None:
    """Your own ray: the exercise of a seed, the same ray ``rayviz quiz LESSON --query N --seed S`` asks."""
    if state.query.ray is None:
        return
    imgui.set_next_item_width(80)
    _, predict.seed = imgui.input_int("seed", predict.seed, 0)
    imgui.same_line()
    if imgui.small_button("Your own ray"):
        draw_seeded_ray(state, predict.seed)
    if predict.seeded_trace is state.query.trace:
        _quiet(f"seed {predict.seed}, as rayviz quiz ... --query {state.query.number} --seed {predict.seed}")


def _quiet(text: str) -> None:
    imgui.push_style_color(imgui.Col_.text, imgui.get_style().color_(imgui.Col_.text_disabled))
    imgui.text_wrapped(text)
    imgui.pop_style_color()


def draw_seeded_ray(state: AppState, seed: int) -> bool:
    """Cast the ray of exercise ``seed`` (its questions start over); False with a status line if it cannot."""
    from viz.quiz.seeds import seeded_ray
    from viz.viewer.actions.query import set_ray

    try:
        origin, direction = seeded_ray(state.query.structure, seed, state.query.number)
    except ValueError as error:
        state.view.status = f"rayviz: {error}"
        return False
    if not set_ray(state, origin, direction):
        return False
    predict = state.window.predict
    predict.seed, predict.seeded_trace = seed, state.query.trace
    state.query.player.first()
    return True


def gui_predict_switch(state: AppState) -> None:
    """The Predict checkbox (in the Timeline window)."""
    changed, on = imgui.checkbox("Predict (P)", state.window.predict.on)
    if changed:
        set_predict(state, on)
    imgui.set_item_tooltip("Predict each step before it is shown: answer with a click on the picture or the tree, "
                           "or a number key. Right/PageDown reveals the answer.")


def gui_predict(state: AppState) -> None:
    """The Predict window: the open question, its choices, the last feedback, the score."""
    if not active(state):
        state.window.shown.pop("predict", None)
        return
    predict = predict_of(state)
    player = state.query.player
    question = predict.question(player)
    viewport = imgui.get_main_viewport()
    moved = state.window.shown.get("predict_presenter") != state.window.presenter   # placed again on F
    state.window.shown["predict_presenter"] = state.window.presenter
    if state.window.presenter:   # the slide's bottom right, under the tree: clear of the picture and the words
        width = 0.3 * viewport.size.x
        imgui.set_next_window_pos(imgui.ImVec2(viewport.pos.x + viewport.size.x - 12, viewport.pos.y + viewport.size.y - 12),
                                  imgui.Cond_.always, imgui.ImVec2(1.0, 1.0))
    else:                        # over the Build window (not needed while predicting), clear of the picture
        width = 300
        imgui.set_next_window_pos(imgui.ImVec2(viewport.pos.x + 6, viewport.pos.y + 26),
                                  imgui.Cond_.always if moved else imgui.Cond_.first_use_ever)
    imgui.set_next_window_size_constraints(imgui.ImVec2(width, 0), imgui.ImVec2(width, viewport.size.y * 0.8))
    imgui.set_next_window_bg_alpha(1.0)
    title = imgui.get_style().color_(imgui.Col_.title_bg_active)
    imgui.push_style_color(imgui.Col_.title_bg, imgui.ImVec4(title.x, title.y, title.z, 1.0))   # opaque over the panels
    imgui.push_style_color(imgui.Col_.title_bg_active, imgui.ImVec4(title.x, title.y, title.z, 1.0))
    imgui.begin(WINDOW_NAME, None, imgui.WindowFlags_.always_auto_resize | imgui.WindowFlags_.no_saved_settings)
    imgui.pop_style_color(2)
    feedback = predict.feedback
    if feedback is not None:   # the last answer first: what the step now shown did
        colour = RIGHT if feedback.right else WRONG if feedback.right is False else imgui.ImVec4(0.34, 0.71, 0.91, 1.0)
        imgui.push_style_color(imgui.Col_.text, colour)
        words = feedback.text if feedback.right is not None else "revealed: " + feedback.text
        imgui.text_wrapped(f"Step {feedback.step}: {words}")
        imgui.pop_style_color()
        imgui.separator()
    if question is not None:
        imgui.text_colored(imgui.ImVec4(0.9, 0.62, 0.0, 1.0), f"Predict step {question.step}:")
        imgui.text_wrapped(question.prompt)
        for number, choice in enumerate(question.choices, start=1):
            if imgui.button(f"{number}  {choice}###choice{number}"):
                answer(state, choice)
        _quiet("a number key, or a click on the picture or the tree")
    elif predict.finished(player):
        imgui.text_colored(RIGHT, "Done: every question answered.")
    else:
        _quiet("No question before the next step: Next plays it.")
    imgui.separator()
    imgui.text_wrapped(predict.summary())
    if imgui.small_button("Start over"):   # every question again, from the setup frame
        predict.restart()
        player.first()
    _gui_seed(state, predict)
    imgui.end()
    state.window.shown["predict"] = {
        "question": question.to_dict() if question is not None else None,
        "feedback": None if feedback is None else {"right": feedback.right, "text": feedback.text},
        "score": predict.score.line(), "summary": predict.summary(), "finished": predict.finished(player)}
