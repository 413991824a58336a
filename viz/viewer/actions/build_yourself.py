"""The operations of the viewer's "Build it yourself" mode (its data: :mod:`viz.viewer.build_yourself`).

Start and stop the mode, place a split (k-d click, BSP line, BVH box), undo,
save the tree as a lesson file, and count the hand tree's cost again when the
ray moves; each shows the hand tree as the viewer shows any structure.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from raycaster.geometry import Ray
from raycaster.handmade import HAND_KINDS, HandError, HandTree, tree_cost
from raycaster.handmade.cost import ray_costs
from raycaster.structures import build
from viz.viewer.actions.query import retrace
from viz.viewer.build_yourself import HOW, BuildYourself
from viz.viewer.state import AppState

__all__ = ["HOW", "BuildYourself", "available", "cost_ray", "start", "stop", "toggle", "forget_if_stale",
           "place", "undo", "save", "recount_ray"]


def available(state: AppState) -> str | None:
    """Why the mode cannot start on what the viewer shows, or None if it can."""
    kind = state.query.structure.kind if state.window.build_yourself.lesson_structure is None \
        else state.window.build_yourself.lesson_structure.kind
    if state.query.lesson is None or state.query.scene.dim != 2:
        return "Build it yourself works on the 2D lessons"
    if kind not in HAND_KINDS:
        return f"Build it yourself needs a k-d tree, BSP tree or BVH lesson (this is a {kind})"
    return None


def cost_ray(state: AppState) -> Ray | None:
    """The ray the costs count: the query's, else the lesson's first ray."""
    if state.query.ray is not None:
        return Ray(*state.query.ray)
    for query in state.query.lesson.spec.queries if state.query.lesson is not None else ():
        if query.ray is not None:
            return Ray(query.ray.origin, query.ray.direction)
    return None


def start(state: AppState) -> bool:
    """Enter the mode: an empty hand tree of the lesson's kind; False (status set) where it cannot."""
    mode = state.window.build_yourself
    why = available(state)
    if why is not None:
        state.view.status = why
        return False
    lesson = state.query.structure
    try:
        mode.hand = HandTree(lesson.kind, state.query.scene, dict(lesson.params))
        given = {"kdtree": "splits", "bsp": "planes", "bvh": "groups"}[lesson.kind]
        mode.auto = build(lesson.kind, state.query.scene, **{**lesson.params, given: None})
    except (HandError, ValueError) as error:
        state.view.status = f"rayviz: {error}"
        return False
    mode.active, mode.lesson_structure, mode.scene_id = True, lesson, id(state.query.scene)
    mode.auto_cost = tree_cost(mode.auto, cost_ray(state))
    mode.counted_ray = state.query.ray
    mode.message = ""
    mode.save_path = f"{state.query.lesson.id}-by-hand.toml"
    return _show(state)


def stop(state: AppState) -> None:
    """Leave the mode: the lesson's own tree again."""

    mode = state.window.build_yourself
    if mode.active and mode.lesson_structure is not None and id(state.query.scene) == mode.scene_id:
        state.query.structure = mode.lesson_structure
        state.view.max_depth = type(state.view)().max_depth
        retrace(state)
    mode.active, mode.hand, mode.lesson_structure = False, None, None
    mode.drag_from = mode.drag_to = mode.confirm = None


def toggle(state: AppState) -> None:
    """Key Y: enter or leave the mode."""
    if state.window.build_yourself.active:
        stop(state)
    else:
        start(state)


def forget_if_stale(state: AppState) -> None:
    """Another lesson or mesh was opened: the mode ends (its lesson is gone)."""
    mode = state.window.build_yourself
    if mode.active and id(state.query.scene) != mode.scene_id:
        mode.lesson_structure = None
        stop(state)


def place(state: AppState, at: tuple[float, float], to: tuple[float, float] | None = None) -> bool:
    """One placement: a k-d click ``at``, or a BSP line / BVH box from ``at`` to ``to``; False if refused."""
    mode = state.window.build_yourself
    hand = mode.hand
    if not mode.active or hand is None:
        return False
    try:
        if hand.kind == "kdtree":
            step = hand.split_at(at)
            mode.message = f"split {len(hand.steps)}: {step['axis']} = {step['at']:g}"
        elif to is None:
            raise HandError("drag (press, move, release) to place it")
        elif hand.kind == "bsp":
            hand.plane_through(at, to)
            mode.message = f"plane {len(hand.steps)} placed"
        else:
            labels = hand.group_box(at, to)
            mode.message = f"grouped {', '.join(labels)}"
    except HandError as error:
        mode.message = str(error)
        return False
    return _show(state)


def undo(state: AppState) -> bool:
    """Drop the last split (or group); False when there is none."""
    mode = state.window.build_yourself
    if not mode.active or mode.hand is None or mode.hand.undo() is None:
        mode.message = "nothing to undo"
        return False
    mode.message = f"undone: {len(mode.hand.steps)} left"
    return _show(state)


def save(state: AppState, overwrite: bool = False) -> Path | None:
    """Save the hand tree as a lesson file at ``save_path``; an existing file only with ``overwrite``
    (else ``confirm`` is set, for the window to ask).  The path written, or None."""
    from lessons.loader import LessonError
    from lessons.save_tree import save_tree_lesson

    mode = state.window.build_yourself
    if not mode.active or mode.hand is None or state.query.lesson is None:
        return None
    path = Path(mode.save_path.strip() or "by-hand.toml").expanduser()
    if path.suffix != ".toml":
        path = path.with_name(path.name + ".toml")
    if mode.hand.kind == "bsp" and not mode.hand.steps:
        mode.message = "place a plane first: a BSP lesson needs one"
        return None
    try:
        save_tree_lesson(state.query.lesson, mode.hand.kind, mode.hand.params(), path, overwrite)
    except FileExistsError:
        mode.confirm = str(path)
        mode.message = f"{path} exists: replace it?"
        return None
    except (OSError, LessonError, ValueError) as error:
        mode.message = f"not saved: {error}"
        return None
    mode.confirm = None
    mode.message = f"saved {path} (rayviz trace {path})"
    return path


def recount_ray(state: AppState) -> None:
    """The ray was moved (Ray window): count both trees' figures for the new ray (the random rays' stay)."""
    mode = state.window.build_yourself
    if not mode.active or mode.hand_cost is None or mode.auto_cost is None or state.query.ray == mode.counted_ray:
        return
    mode.counted_ray = state.query.ray
    ray = cost_ray(state)
    no_rays = (np.zeros((0, 2)), np.zeros((0, 2)))
    for name, structure in (("hand_cost", state.query.structure), ("auto_cost", mode.auto)):
        one, _ = ray_costs(structure, ray, no_rays)
        setattr(mode, name, replace(getattr(mode, name), ray=one))


def _show(state: AppState) -> bool:
    """Show the hand tree: the query re-traced in it, at its last step; its cost counted."""

    mode = state.window.build_yourself
    old = state.query.structure
    state.query.structure = mode.hand.structure()
    if not retrace(state):
        state.query.structure = old
        return False
    state.query.player.last()
    state.view.selected = None
    state.view.max_depth = type(state.view)().max_depth   # the tree's depth filter: the whole tree, as it grows
    mode.hand_cost = tree_cost(state.query.structure, cost_ray(state))
    mode.counted_ray = state.query.ray
    return True
