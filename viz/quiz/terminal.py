"""``rayviz quiz``: a lesson as an exercise on the terminal.

Step by step, as ``rayviz trace`` prints them: before a step that answers a
question, the question is asked (numbered choices; the student types a
choice's number or its text).  Right: "right", and the step plays.  Wrong:
the right answer, with the step's narration and its pseudocode line as the
reason.  A reply that names no choice is asked again; the end of input ends
the quiz with the score so far.  The last line is always ``score: R/N``.
"""

from __future__ import annotations

import json
from typing import Callable, TextIO

from lessons.runner import LessonRun, QueryRun
from viz.quiz.grade import Score
from viz.quiz.questions import Question, QuizError, questions_for

Say = Callable[[str], None]


def quiz_queries(run: LessonRun, number: int | None) -> list[QueryRun]:
    """The queries asked: ``number`` (1-based) alone, or every query that has questions."""
    queries = run.queries
    if number is not None:
        if not 1 <= number <= len(queries):
            raise ValueError(f"--query: lesson {run.lesson.id} has queries 1 to {len(queries)}")
        return [queries[number - 1]]
    return [q for q in queries if questions_for(q)]


def key_json(run: LessonRun, queries: list[QueryRun], seed: int | None) -> str:
    """The teacher's key: one JSON object per question (``query`` and ``seed`` added)."""
    rows = [{"query": q.number, **({"seed": seed} if seed is not None else {}), **question.to_dict()}
            for q in queries for question in questions_for(q)]
    return json.dumps(rows, indent=1, ensure_ascii=False, allow_nan=False)


def key_text(queries: list[QueryRun], say: Say) -> None:
    """The teacher's key, readable: per question its step, prompt and answer."""
    for q in queries:
        say(f"# query {q.number}: {q.title}")
        for question in questions_for(q):
            say(f"step {question.step} ({question.kind}): {question.prompt} -> {question.answer}")


def run_quiz(run: LessonRun, queries: list[QueryRun], ask: Callable[[str], str | None], say: Say,
             seed: int | None = None, query: int | None = None) -> Score:
    """Ask every question of ``queries`` in step order; ``ask(prompt)`` returns the student's
    line, or ``None`` at the end of input (the quiz stops there)."""
    score = Score()
    say(f"# {run.lesson.spec.title}")
    if seed is not None:
        again = f"rayviz quiz {run.lesson.id}" + (f" --query {query}" if query is not None else "") + f" --seed {seed}"
        say(f"seed: {seed} ({again} gives this exercise again)")
    if not queries:
        say("Nothing to predict here: no query of this lesson asks anything (a build shows how the structure "
            "is made). Try a lesson with a ray, e.g. `rayviz quiz kd-tree`.")
    for query in queries:
        if not _one_query(query, ask, say, score):
            break
    say_score(score, say)
    return score


def say_score(score: Score, say: Say) -> None:
    if score.by_kind():
        say(score.by_kind())
    say(score.line())


def _one_query(query: QueryRun, ask: Callable[[str], str | None], say: Say, score: Score) -> bool:
    """One query's steps and questions; False when the input ended."""
    trace = query.trace
    questions = questions_for(query)
    where = _where(query)
    say(f"\n## query {query.number}: {query.title}" + (f" ({where})" if where else ""))
    keys = trace.key_steps
    if keys[0] is not None:
        say(f" 0. {trace.events[keys[0]].narration}")
    pending = {k: [q for q in questions if q.step == k] for k in range(1, len(keys))}
    for k in range(1, len(keys)):
        for question in pending[k]:
            if not _ask_one(question, trace.pseudocode, ask, say, score):
                return False
        say(f"{k:2d}. {trace.events[keys[k]].narration}")
    return True


def _where(query: QueryRun) -> str:
    ray = query.spec.ray
    if ray is not None:
        return f"ray from {_point(ray.origin)} in direction {_point(ray.direction)}"
    if query.spec.point is not None:
        return f"point {_point(query.spec.point)}"
    return ""


def _point(values: list[float]) -> str:
    return "(" + ", ".join(f"{x:g}" for x in values) + ")"


def _ask_one(question: Question, pseudocode: tuple[str, ...], ask: Callable[[str], str | None], say: Say,
             score: Score) -> bool:
    """Ask until a reply names a choice; say right or wrong and why. False at the end of input."""
    say(f"\n? {question.prompt}")
    for k, choice in enumerate(question.choices, start=1):
        say(f"   {k}) {choice}")
    hint = "type the number itself" if question.numeric else \
        f"type a number from 1 to {len(question.choices)}, or the choice's text"
    while True:
        reply = ask("> ")
        if reply is None:
            say("")
            return False
        choice = question.choice_for(reply)
        if choice is not None:
            break
        say(f"  '{reply.strip()[:40]}' is not one of the choices: {hint}.")
    if score.record(question, choice):
        say("  => right")
        return True
    code = ""
    if question.line is not None and 1 <= question.line <= len(pseudocode):
        code = f" (pseudocode line {question.line}: {pseudocode[question.line - 1].strip()})"
    say(f"  => wrong: the answer is {question.answer!r}. Why: {question.reason}{code}")
    return True


def stdin_asker(stream: TextIO, echo: Say) -> Callable[[str], str | None]:
    """Ask on a terminal or a pipe: the prompt shown, a line read (``None`` at the end); from a
    pipe the reply is echoed, so the transcript reads as a session."""
    piped = not (hasattr(stream, "isatty") and stream.isatty())

    def ask(prompt: str) -> str | None:
        echo(prompt)
        try:
            line = stream.readline()
        except UnicodeDecodeError:
            line = "\ufffd\n"   # not text: asked again, like any reply that names no choice
        if line == "":
            return None
        if piped:
            echo(line if line.endswith("\n") else line + "\n")
        return line.rstrip("\n")
    return ask


def main(args: object, mesh_dirs: tuple, printable: Callable[[object], str]) -> int:
    """``rayviz quiz``'s work once its arguments are parsed (``args``: lesson, query, seed, key, json)."""
    import sys

    from lessons.loader import find_lesson
    from lessons.runner import run_lesson
    from viz.quiz.seeds import check_seed, seeded_run

    seed = getattr(args, "seed")
    if getattr(args, "json") and not getattr(args, "key"):
        raise ValueError("--json: prints the key, so it goes with --key")
    if seed is not None:
        check_seed(seed)
    lesson = find_lesson(getattr(args, "lesson"), mesh_dirs)
    run = seeded_run(lesson, seed) if seed is not None else run_lesson(lesson)
    try:
        queries = quiz_queries(run, getattr(args, "query"))
    except QuizError as error:   # a lesson's own question: the file, its line and the field
        raise lesson.error(error.field, error.rule) from None

    def say(text: str) -> None:
        print(printable(text))

    picture = getattr(args, "picture", None)
    if picture is not None:   # the setup frame of each query asked: what the student predicts from
        from pathlib import Path

        from viz.export.frames import export

        for q in queries:
            for path in export(run, Path(picture), "png", steps="0", query=q.number, progress=False):
                say(f"the picture of query {q.number}: {path}")
    if getattr(args, "key"):
        if getattr(args, "json"):
            print(key_json(run, queries, seed))
        else:
            key_text(queries, say)
        return 0

    def echo(prompt: str) -> None:
        sys.stdout.write(prompt)
        sys.stdout.flush()

    run_quiz(run, queries, stdin_asker(sys.stdin, echo), say, seed, getattr(args, "query"))
    return 0
