"""The question set of a query, made from its recorded trace.

Every traversal step that decides something (a box test, a shape test, which
node comes next, which side of a plane first, an early exit, the closest hit)
becomes a question asked *before* the step that answers it is shown, with the
step's narration and pseudocode line as the reason.  Nothing is written by
hand: a lesson may add its own questions or switch kinds off
(``[queries.quiz]``, :mod:`lessons.quiz_spec`).

Steps are numbered as ``rayviz trace`` and the viewer number them (the key
steps from 1); a question about a bookkeeping step between two key steps is
answered by the key step after it.  What a question may say is what the
student has seen: the key step before the answering one.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from lessons.quiz_spec import QUESTION_KINDS
from raycaster.structures import Structure
from raycaster.trace import Trace
from viz.quiz.asks import asks_for
from viz.quiz.model import Question, QuizError, Seen

if TYPE_CHECKING:
    from lessons.runner import QueryRun

__all__ = ["QUESTION_KINDS", "Question", "QuizError", "Seen", "questions_for", "trace_questions"]


def questions_for(run: "QueryRun", structure: Structure | None = None) -> list[Question]:
    """The question set of one lesson query, in the order they are asked.

    Parameters
    ----------
    run : QueryRun
        A query of :func:`lessons.runner.run_lesson` (its trace and, through it, its structure).
    structure : Structure, optional
        The structure the query was traced in, where ``run`` does not carry it.

    Raises
    ------
    QuizError
        A lesson's own question asked at a step the query does not have.
    """
    structure = structure or run.structure or run.lesson_structure
    if structure is None:
        raise TypeError("questions_for: the query's structure is unknown (pass structure=)")
    spec = run.spec.quiz
    off = set(spec.off) if spec is not None else set()
    found = [q for q in trace_questions(structure, run.trace, asks_for) if q.kind not in off]
    if spec is not None and spec.questions:
        found = _with_own(found, run, spec.questions)
    return found


def trace_questions(structure: Structure, trace: Trace, asks: Any = None) -> list[Question]:
    """Every generated question of ``trace`` (traced in ``structure``), in the order asked."""
    if asks is None:
        asks = asks_for
    keys = trace.key_steps
    if len(keys) < 2:
        return []
    out: list[Question] = []
    k = 1
    for index in range(len(trace.events)):
        while k < len(keys) and keys[k] < index:
            k += 1
        if k >= len(keys) or index <= (keys[0] if keys[0] is not None else -1):
            continue
        before = keys[k - 1]
        shown = trace.events[before] if before is not None else None
        for question in asks(Seen(structure, trace, index, k, shown), out):
            if not _repeats(question, out):
                out.append(question)
    return out


def _repeats(question: Question, asked: list[Question]) -> bool:
    """The same question at the same step (a bookkeeping step and its key step asking alike)."""
    return any(q.step == question.step and q.kind == question.kind and q.prompt == question.prompt
               for q in asked)


def _with_own(found: list[Question], run: "QueryRun", own: list[Any]) -> list[Question]:
    """The generated questions with the lesson's own ones, each first among its step's."""
    trace = run.trace
    keys = trace.key_steps
    last = len(keys) - 1
    where = f"queries[{run.number - 1}].quiz.questions"
    out = list(found)
    for j, spec in enumerate(own):
        if spec.step > last:
            raise QuizError(f"{where}[{j}].step", f"query {run.number} has only {last} steps, got {spec.step}")
        event = trace.events[keys[spec.step]]
        question = Question(spec.step, "lesson", spec.prompt, tuple(spec.choices), spec.answer,
                            reason=spec.reason or event.narration, line=event.line)
        at = next((i for i, q in enumerate(out) if q.step >= spec.step), len(out))
        out.insert(at, question)
    return out
