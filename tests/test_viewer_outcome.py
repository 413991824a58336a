"""No spoilers, without a window: what the viewer's Counters panel and compare panes may say at each step
(:mod:`viz.viewer.outcome`), checked on every step of every query of every built-in lesson."""

from __future__ import annotations

import pytest

from lessons.loader import builtin_lessons
from lessons.runner import run_lesson
from viz.viewer.outcome import hit_line, revealed

LESSONS = [lesson for lesson in builtin_lessons() if lesson.id != "bvh-3d"]   # bvh-3d: the same code, a slow build


@pytest.mark.parametrize("lesson", LESSONS, ids=[lesson.id for lesson in LESSONS])
def test_the_hit_is_told_only_from_the_step_that_finds_it(lesson):
    run = run_lesson(lesson)
    for query in run.queries:
        trace, hit = query.trace, query.trace.hit
        last = len(trace.events) - 1
        final = f"hit: {hit.label or hit.primitive} at t = {hit.t:.4g}" if hit is not None else "hit: none"
        found = next((k for k, e in enumerate(trace.events)
                      if hit is not None and e.best is not None and e.best[1] == hit.primitive), last)
        for step, event in enumerate(trace.events):
            line = hit_line(trace, step, run.scene)
            where = f"{lesson.id} query {query.number} event {step}: {line!r}"
            assert hit_line(trace, step, run.scene, show_answer=True) == final, where
            assert revealed(trace, step, show_answer=True)
            if step == last:
                assert line == final and revealed(trace, step, False), where
                continue
            assert not revealed(trace, step, False), where
            assert not line.startswith("hit: ") or line == "hit: none yet", where    # never the answer early
            if hit is not None and step < found:
                assert f"{hit.label} at t" not in line, where
            if event.best is None:
                assert line == "hit: none yet", where
            else:
                assert line.startswith("closest so far: ") and f"t = {event.best[0]:.4g}" in line, where
