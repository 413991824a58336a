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
    assert shapes["C"] is State.HIT and shapes["A"] is State.SKIPPED and shapes["D"] is State.PRUNED
    assert volumes["3"] is State.PRUNED and volumes["4"] is State.MISSED and volumes["2"] is State.HIT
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
                assert shapes[labels[i]] in (State.HIT, State.MISSED)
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
    assert np.array_equal(dl.camera.eye, [2.5, 1.5, 4.0])


def test_step_counter_counts_the_slides_steps() -> None:
    run = run_lesson(find_lesson("bsp-example-3"))
    trace = run.queries[0].trace
    counters = [draw_list(run.scene, run.structure, trace, k).counter for k in range(len(trace.events))]
    keys = [c for c, e in zip(counters, trace.events) if e.key]
    assert keys == ["setup"] + [f"step {k} / 11" for k in range(1, 12)]   # step 0: the setup frame
    assert counters[1] == "step 0.1 / 11"          # "Enter node 1" comes before the first key step
    assert all(c.count(".") == 1 for c, e in zip(counters, trace.events) if not e.key)
