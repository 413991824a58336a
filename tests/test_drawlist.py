"""The draw list at step k says what the trace says at step k."""

from __future__ import annotations

import numpy as np
import pytest

from lessons.loader import find_lesson
from lessons.runner import run_lesson
from viz.drawlist.items import State, draw_list


def _states(run, step):  # type: ignore[no-untyped-def]
    dl = draw_list(run.scene, run.structure, run.queries[0].trace, step)
    return dl, {s.label: s.state for s in dl.shapes}, {v.name: v.state for v in dl.volumes}


def test_bvh_ordering_states_follow_the_trace() -> None:
    run = run_lesson(find_lesson("bvh-ordering"))
    trace = run.queries[0].trace
    first, shapes, volumes = _states(run, 1)   # step 0 is the setup frame
    assert set(shapes.values()) == {State.UNTESTED}
    assert volumes["1"] is State.TESTING
    last, shapes, volumes = _states(run, len(trace.events) - 1)
    assert shapes["C"] is State.CLOSEST and shapes["A"] is State.SKIPPED and shapes["D"] is State.PRUNED
    # a box the ray entered is visited (the trail), never hit
    assert volumes["3"] is State.PRUNED and volumes["4"] is State.MISSED and volumes["2"] is State.VISITED
    assert [s.label for s in last.shapes if s.best] == ["C"]
    assert last.ray is not None and last.ray.hit == pytest.approx((2.0, 2.0))
    assert last.narration == trace.events[-1].narration
    assert last.counters == trace.counters.to_dict()


@pytest.mark.parametrize("lesson_id", ["bsp-example-3", "bvh-rejection", "naive-loop"])
def test_every_step_matches_its_event(lesson_id: str) -> None:
    run = run_lesson(find_lesson(lesson_id))
    trace = run.queries[0].trace
    labels = run.scene.labels
    for k, event in enumerate(trace.events):
        dl, shapes, _ = _states(run, k)
        assert dl.narration == event.narration and dl.step == k and dl.steps == len(trace.events)
        for i in event.tested:
            if event.primitive != i or event.kind.value != "prim_test":
                assert shapes[labels[i]] in (State.HIT, State.MISSED, State.CLOSEST)
                assert (shapes[labels[i]] is State.CLOSEST) == (event.best is not None and event.best[1] == i)
        untested = set(range(len(labels))) - set(event.tested)
        for i in untested:
            assert shapes[labels[i]] in (State.UNTESTED, State.SKIPPED, State.PRUNED, State.TESTING)
        if event.kind.value == "prim_test":
            assert shapes[labels[event.primitive]] is State.TESTING
        if event.t_range is not None:
            assert dl.ray is not None and dl.ray.part is not None


def test_bsp_planes_have_arrows_on_the_right_side() -> None:
    run = run_lesson(find_lesson("bsp-example-1"))
    dl = draw_list(run.scene, run.structure, run.queries[0].trace, 0)
    planes = {p.name: p for p in dl.planes}
    assert sorted(planes) == ["1", "2", "3", "4"]
    for plane in planes.values():
        node = run.structure.nodes()[plane.node]
        assert node.plane.phi(plane.arrow_to) > 0 > node.plane.phi(plane.arrow_from) - 1e-9
    assert dl.ray is not None and dl.ray.point_query


def test_3d_draw_list_carries_triangles_and_camera() -> None:
    run = run_lesson(find_lesson("ray-triangle"))
    dl = draw_list(run.scene, run.structure, run.queries[0].trace, 0,
                   camera=run.lesson.spec.camera.to_camera())
    assert dl.triangles is not None and dl.triangles.shape == (1, 3, 3)
    assert np.array_equal(dl.camera.eye, [1.6, 1.2, 4.2])   # ray-triangle.toml's [camera]


def test_step_counter_counts_the_slides_steps() -> None:
    run = run_lesson(find_lesson("bsp-example-3"))
    trace = run.queries[0].trace
    counters = [draw_list(run.scene, run.structure, trace, k).counter for k in range(len(trace.events))]
    keys = [c for c, e in zip(counters, trace.events) if e.key]
    assert keys == ["setup"] + [f"step {k} / 11" for k in range(1, 12)]   # step 0: the setup frame
    assert counters[1] == "step 0.1 / 11"          # "Enter node 1" comes before the first key step
    assert all(c.count(".") == 1 for c, e in zip(counters, trace.events) if not e.key)


def test_3d_quiet_boxes_are_faint_or_hidden() -> None:
    """bvh-3d: the boxes off the ray's way are drawn faint, or not at all; those on its way strongly."""
    import dataclasses

    from viz.drawlist import style
    from viz.gl.instanced import box_instances

    run = run_lesson(find_lesson("bvh-3d"))
    trace = run.queries[0].trace
    dl = draw_list(run.scene, run.structure, trace, 20)
    quiet = [v for v in dl.volumes if v.state in style.QUIET_STATES]
    loud = [v for v in dl.volumes if v.state not in style.QUIET_STATES]
    assert quiet and any(v.state is State.CURRENT for v in loud) and any(v.state is State.PATH for v in loud)
    faint, _ = box_instances(quiet, 1.0)
    assert np.allclose(faint[:, 10], style.FAINT_BOX.width) and np.allclose(faint[:, 6:9], style.FAINT_BOX.color)
    strong, _ = box_instances(loud, 1.0)
    assert sorted(strong[:, 10]) == pytest.approx(sorted(style.look(v.state).width for v in loud))
    hidden = dataclasses.replace(dl, quiet_boxes="hidden")
    assert {v.node for v in hidden.shown_volumes} == {v.node for v in loud} | {v.node for v in quiet if v.depth == 0}
