"""Compare mode's logic without a window (:mod:`viz.viewer.compare`): which step each pane shows."""

from __future__ import annotations

import pytest

from lessons.loader import find_lesson
from raycaster.geometry import Ray
from raycaster.structures import build, structure_class
from viz.viewer.actions import compare as cmp
from viz.viewer.state import AppState
from viz.viewer.actions.query import from_lesson, rebuild, replace_with, select_query, set_ray

KINDS = ["bvh", "grid", "kdtree"]


def _state(lesson: str = "all-structures", kinds: list[str] | None = None) -> AppState:
    state = from_lesson(find_lesson(lesson))
    cmp.toggle(state)
    if kinds is not None:
        assert cmp.set_kinds(state, kinds), state.view.status
    return state


def _reference(state: AppState, kind: str):
    """The trace a fresh ``kind`` (the current structure's parameters for the current kind) gives."""
    params = state.query.structure.params if kind == state.kind else structure_class(kind).defaults
    structure = build(kind, state.query.scene, **params)
    return structure.trace(Ray(state.query.ray[0], state.query.ray[1]))


def _stops(trace) -> list[int]:
    return [k for k, e in enumerate(trace.events) if e.key]


def test_opening_traces_every_pane_at_step_one():
    state = _state(kinds=KINDS)
    assert state.window.compare.on and [p.kind for p in state.window.compare.panes] == KINDS
    for pane in state.window.compare.panes:
        reference = _reference(state, pane.kind)
        assert pane.trace.narration == reference.narration
        assert pane.trace.counters == reference.counters
        assert pane.player.position[0] == 0 and not pane.done   # the setup frame, step 0
    assert state.window.compare.panes[0].structure is state.query.structure   # bvh is the lesson's structure


def test_default_kinds_start_with_the_current_structure():
    state = _state()
    assert state.window.compare.kinds[0] == state.kind and len(state.window.compare.kinds) == 3


def test_next_moves_every_pane_one_of_its_own_steps_and_short_ones_stay_done():
    state = _state(kinds=KINDS)
    lockstep = cmp.Lockstep(state)
    lengths = {p.kind: p.length for p in state.window.compare.panes}
    assert lengths["grid"] < lengths["bvh"]           # traces of different lengths
    for presses in range(1, max(lengths.values()) + 3):
        lockstep.next()
        for pane in state.window.compare.panes:
            expected = min(presses, lengths[pane.kind])   # from the setup frame, step 0
            assert pane.player.position[0] == expected
            assert pane.player.step == _stops(pane.trace)[expected]
            assert pane.player.event.narration == pane.trace.key_narration[expected - 1]
            assert pane.done == (expected == lengths[pane.kind])
    assert all(p.done for p in state.window.compare.panes)
    assert state.window.compare.panes[1].player.event.kind.value == "done"   # grid stays on its final step


def test_back_keeps_the_panes_aligned_on_one_step_number():
    state = _state(kinds=KINDS)
    lockstep = cmp.Lockstep(state)
    lockstep.last()
    longest = cmp.length(state)
    assert state.window.compare.number == longest
    lockstep.back()
    grid = state.window.compare.panes[1]
    assert grid.player.position[0] == grid.length and grid.done    # still past its end
    for _ in range(longest - grid.length):
        lockstep.back()
    assert state.window.compare.number == grid.length - 1
    assert all(p.player.position[0] == grid.length - 1 for p in state.window.compare.panes)
    lockstep.first()
    assert all(p.player.position[0] == 0 for p in state.window.compare.panes)   # the setup frame
    assert not lockstep.back()


def test_the_main_view_steps_with_the_panes_and_leads_them_from_the_timeline():
    state = _state(kinds=["grid", "kdtree"])   # the main structure (bvh) is not among the panes
    lockstep = cmp.timeline(state)
    assert isinstance(lockstep, cmp.Lockstep)
    for _ in range(4):
        lockstep.next()
    assert state.query.player.position[0] == 4
    state.query.player.seek(2)      # the Timeline window's slider
    cmp.sync(state)
    assert state.window.compare.number == 2 and all(p.player.position[0] == 2 for p in state.window.compare.panes)


def test_changing_the_ray_retraces_every_pane_and_restarts():
    state = _state(kinds=KINDS)
    cmp.Lockstep(state).last()
    before = [p.trace for p in state.window.compare.panes]
    assert set_ray(state, [-5.0, -3.0], [1.0, 0.05])
    cmp.sync(state)
    assert state.window.compare.number == 0
    for pane, old in zip(state.window.compare.panes, before):
        assert pane.trace is not old and pane.player.position[0] == 0
        assert pane.trace.narration == _reference(state, pane.kind).narration


def test_rebuilding_the_current_structure_reaches_its_pane():
    state = _state(kinds=KINDS)
    assert rebuild(state, "bvh", {**state.query.structure.params, "leaf_size": 3})
    cmp.sync(state)
    bvh = state.window.compare.panes[0]
    assert bvh.structure is state.query.structure and bvh.structure.params["leaf_size"] == 3
    assert bvh.trace is state.query.trace


@pytest.mark.parametrize("kinds", [["bvh"], ["bvh", "grid", "kdtree", "octree", "bsp"], ["bvh", "kd"]])
def test_two_to_four_known_kinds(kinds):
    state = _state(kinds=KINDS)
    assert not cmp.set_kinds(state, kinds)
    assert state.view.status.startswith("rayviz: ") and "\n" not in state.view.status
    assert state.window.compare.kinds == KINDS


def test_choose_adds_and_removes_within_the_limits():
    state = _state(kinds=KINDS)
    assert cmp.choose(state, "octree", True)
    assert [p.kind for p in state.window.compare.panes] == KINDS + ["octree"]
    assert not cmp.choose(state, "bsp", True)          # a fifth
    assert cmp.choose(state, "bvh", False) and cmp.choose(state, "grid", False)
    assert not cmp.choose(state, "kdtree", False)      # only one would be left
    assert state.window.compare.kinds == ["kdtree", "octree"]


def test_play_advances_until_every_pane_is_done():
    state = _state(kinds=KINDS)
    lockstep = cmp.Lockstep(state)
    lockstep.toggle()
    assert state.window.compare.playing and not state.query.player.playing
    assert lockstep.tick(1.0 / state.query.player.speed + 1e-9)
    assert state.window.compare.number == 1
    lockstep.tick(1000.0)
    assert not state.window.compare.playing and all(p.done for p in state.window.compare.panes)
    lockstep.toggle()                                   # from the end, play starts over
    assert state.window.compare.number == 0 and state.window.compare.playing


def test_play_from_the_timeline_window_plays_the_panes():
    state = _state(kinds=KINDS)
    state.query.player.toggle()
    cmp.sync(state)
    assert state.window.compare.playing and not state.query.player.playing


def test_key_steps_only_applies_to_every_pane():
    state = _state("bsp-example-3", kinds=["bsp", "bvh"])
    bsp = state.window.compare.panes[0]
    key_length = bsp.length
    state.query.player.key_only = False
    state.query.player.seek(1)
    cmp.sync(state)
    assert all(not p.player.key_only for p in state.window.compare.panes)
    assert bsp.length == len(bsp.trace.events) - 1 > key_length   # steps 0 (the setup frame) .. n


def test_a_point_query_is_refused_by_the_panes_that_cannot_answer_it():
    state = _state("bsp-example-1", kinds=["bsp", "grid"])
    bsp, grid = state.window.compare.panes
    assert bsp.trace is not None and bsp.trace.point is not None
    assert grid.trace is None and "point query" in grid.error


def test_a_build_query_is_compared_build_by_build():
    state = _state("quadtree", kinds=["octree", "kdtree"])
    select_query(state, 1)
    cmp.sync(state)
    assert all(p.trace is not None and p.trace.ray is None for p in state.window.compare.panes)


def test_another_lesson_keeps_compare_mode_on_its_scene():
    state = _state(kinds=KINDS)
    replace_with(state, from_lesson(find_lesson("uniform-grid")))
    cmp.sync(state)
    assert state.window.compare.on
    assert all(p.structure.scene is state.query.scene for p in state.window.compare.panes)


def test_toggle_off_and_on_keeps_the_kinds():
    state = _state(kinds=["grid", "octree"])
    cmp.toggle(state)
    assert not state.window.compare.on and cmp.timeline(state) is state.query.player
    cmp.toggle(state)
    assert [p.kind for p in state.window.compare.panes] == ["grid", "octree"]
