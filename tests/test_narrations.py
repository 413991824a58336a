"""Every step of every lesson (each query, and each compared structure's trace
of it) keeps its kind, narration and pseudocode line.

``tests/narrations.json`` was made from the traversals before they were
rewritten to call one recorder method per step (issue 12); regenerate it only
when a lesson's words change on purpose::

    .venv/bin/python -c "import json, sys; sys.path.insert(0, 'tests'); \\
        from test_narrations import lesson_steps; \\
        json.dump(lesson_steps(), open('tests/narrations.json', 'w'), indent=0, ensure_ascii=False, sort_keys=True)"
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from lessons.loader import builtin_lessons, find_lesson
from lessons.runner import run_lesson
from raycaster.trace import Trace

SAVED = Path(__file__).parent / "narrations.json"


def steps(trace: Trace) -> list[list]:
    """``[kind, line, narration]`` for every event of ``trace``."""
    return [[event.kind.value, event.line, event.narration] for event in trace.events]


def lesson_run_steps(lesson_id: str) -> dict[str, list[list]]:
    """Every trace of one lesson, by ``"query N"`` and ``"query N on KIND"``."""
    run = run_lesson(find_lesson(lesson_id))
    found = {f"query {q.number}": steps(q.trace) for q in run.queries}
    for kind, traces in run.comparisons.items():
        for n, trace in enumerate(traces, start=1):
            found[f"trace {n} on {kind}"] = steps(trace)
    return found


def lesson_steps() -> dict[str, dict[str, list[list]]]:
    """:func:`lesson_run_steps` of every built-in lesson, by lesson id."""
    return {lesson.id: lesson_run_steps(lesson.id) for lesson in builtin_lessons()}


@pytest.mark.parametrize("lesson_id", [lesson.id for lesson in builtin_lessons()])
def test_lesson_narrations_unchanged(lesson_id: str) -> None:
    saved = json.loads(SAVED.read_text(encoding="utf-8"))
    assert lesson_id in saved, f"{lesson_id} is not in {SAVED.name}: regenerate it (see the module docstring)"
    assert lesson_run_steps(lesson_id) == saved[lesson_id]
