"""Predict mode's questions: made from every lesson's trace, answered by its steps, graded."""

from __future__ import annotations

import re
from functools import lru_cache
from pathlib import Path

import pytest

from lessons.loader import LessonError, builtin_lessons, find_lesson, load_lesson
from lessons.runner import LessonRun, run_lesson
from raycaster.events import EventKind
from viz.quiz.choices import noun
from viz.quiz.grade import KIND_NAMES, Score, grade
from viz.quiz.questions import QUESTION_KINDS, Question, QuizError, questions_for

LESSONS = [lesson.id for lesson in builtin_lessons()]


@lru_cache(maxsize=None)
def lesson_run(lesson_id: str) -> LessonRun:
    return run_lesson(find_lesson(lesson_id))


def every_query() -> list[tuple[str, int]]:
    return [(lesson_id, q.number) for lesson_id in LESSONS for q in lesson_run(lesson_id).queries]


@pytest.mark.parametrize("lesson_id,number", every_query())
def test_the_key_gives_full_marks_and_a_wrong_answer_shows_the_right_one(lesson_id: str, number: int) -> None:
    run = lesson_run(lesson_id)
    query = run.queries[number - 1]
    questions = questions_for(query)
    trace = query.trace
    last = len(trace.key_steps) - 1
    for q in questions:
        assert q.kind in QUESTION_KINDS
        assert len(q.choices) >= 2 and len(set(q.choices)) == len(q.choices)
        assert q.answer in q.choices
        assert 1 <= q.step <= last
        answering = trace.events[trace.key_steps[q.step]]
        assert q.reason.endswith(answering.narration) and q.line == answering.line
        assert q.event <= trace.key_steps[q.step] and q.event > trace.key_steps[q.step - 1]
        assert set(q.targets) <= set(q.choices) and set(q.tree) <= set(q.choices)
    steps = [q.step for q in questions]
    assert steps == sorted(steps)   # asked in the order the steps come
    score = grade(questions, [q.answer for q in questions])
    assert score.total == (len(questions), len(questions))
    assert score.line() == f"score: {len(questions)}/{len(questions)}"
    numbers = grade(questions, [q.answer if q.numeric else str(q.choices.index(q.answer) + 1) for q in questions])
    assert numbers.total == (len(questions), len(questions))
    wrong = Score()
    for q in questions:
        other = next(c for c in q.choices if c != q.answer)
        assert wrong.record(q, other) is False
    assert wrong.total == (0, len(questions))
    # the quiz itself, every answer wrong: each shows the right answer and its reason, and goes on
    from viz.quiz.terminal import run_quiz

    replies = iter([next(c for c in q.choices if c != q.answer) for q in questions])
    lines: list[str] = []
    score = run_quiz(run, [query], lambda prompt: next(replies, None), lines.append)
    text = "\n".join(lines)
    for q in questions:
        assert f"=> wrong: the answer is {q.answer!r}. Why: {q.reason}" in text
    assert score.total == (0, len(questions)) and lines[-1] == f"score: 0/{len(questions)}"
    assert text.count("=> wrong") == len(questions)


def test_most_ray_queries_are_quizzes() -> None:
    """A ray or point query asks at least two things; a build asks what its rule does with its nodes."""
    builds = 0
    for lesson_id, number in every_query():
        query = lesson_run(lesson_id).queries[number - 1]
        asked = questions_for(query)
        if query.spec.build:
            builds += 1
            assert asked and {q.kind for q in asked} <= {"split-or-leaf", "axis", "stores"}, (lesson_id, number)
        else:
            assert len(asked) >= 2, (lesson_id, number)
    assert builds >= 4


def test_build_questions_follow_the_builder() -> None:
    """A build's questions: each case of the octree's rule asked once; the shapes a prompt names are
    those the builder's own narration lists when it splits that node."""
    from viz.quiz.build_asks import region_shapes, rule_case

    kinds: set[str] = set()
    for lesson_id, number in every_query():
        run = lesson_run(lesson_id)
        query = run.queries[number - 1]
        if not query.spec.build:
            continue
        structure = query.structure_of(run)
        cases = [rule_case(structure, query.trace.events[q.event].node)
                 for q in questions_for(query) if q.kind == "split-or-leaf"]
        assert len(cases) == len(set(cases)), (lesson_id, number)
        for event in query.trace.events:
            listed = re.search(r"\(([A-Z, ]+|nothing)\)", event.narration)
            if event.kind is EventKind.SPLIT and listed and structure.kind in ("kdtree", "octree"):
                names = [] if listed.group(1) == "nothing" else listed.group(1).split(", ")
                assert [structure.scene[i].name() for i in region_shapes(structure, event.node)] == names
        kinds |= {q.kind for q in questions_for(query)}
    assert kinds == {"split-or-leaf", "axis", "stores"}


@pytest.mark.parametrize("lesson_id,number", every_query())
def test_the_answers_agree_with_the_trace(lesson_id: str, number: int) -> None:
    run = lesson_run(lesson_id)
    query = run.queries[number - 1]
    structure = query.structure_of(run)
    trace = query.trace
    for q in questions_for(query):
        event = trace.events[q.event]
        if q.kind == "box-hit":
            assert event.kind is EventKind.BOX_TEST
            assert q.answer == ("yes" if event.data["hit"] else "no")
        elif q.kind == "shape-hit":
            assert event.kind is EventKind.PRIM_TEST
            assert q.answer == ("yes" if event.data["t"] is not None else "no")
        elif q.kind == "next":
            if event.kind is EventKind.SORT:
                assert q.answer == noun(structure, event.data["bv_t"][0][0])
            elif event.kind is EventKind.SIDE_TEST:
                assert q.answer == noun(structure, event.data["child"])
            else:
                assert event.kind in (EventKind.NODE_ENTER, EventKind.CELL_VISIT)
                assert q.answer == noun(structure, event.node)
                # the node entered is the next one the trace enters
                later = [e.node for e in trace.events[q.event:] if e.kind in (EventKind.NODE_ENTER, EventKind.CELL_VISIT)]
                assert later[0] == event.node
        elif q.kind == "pruned":
            pruned = event.kind is EventKind.PRUNE
            assert q.answer == ("pruned" if pruned else "tested")
            if not pruned:
                assert event.kind is EventKind.NODE_ENTER
        elif q.kind == "side-first":
            assert event.kind is EventKind.SPLIT
            entered = next(e.node for e in trace.events[q.event + 1:] if e.kind is EventKind.NODE_ENTER)
            children = structure.node_list[event.node].children
            assert entered in children
            assert q.answer == ("left" if entered == children[0] else "right")
        elif q.kind == "back-part":
            assert event.kind is EventKind.SPLIT
            if structure.kind == "bsp":
                assert q.answer == ("yes" if event.data["child"] is not None else "no")
            else:
                assert q.answer == ("yes" if event.data["near"] in event.data["visit"] else "no")
        elif q.kind == "closest":
            if event.kind is EventKind.DONE:
                hit = trace.hit
                assert q.answer == (structure.scene[hit.primitive].name() if hit else "none")
            elif event.kind is EventKind.PIXEL:
                hit = event.data["hit"]
                assert q.answer == (structure.scene[hit["primitive"]].name() if hit else "nothing")
            else:
                best = trace.events[trace.key_steps[q.step]].best
                assert best is not None and q.answer == structure.scene[best[1]].name()
        elif q.kind == "count":
            assert q.answer == str(len(structure.scene) - trace.counters.primitive_tests)
        elif q.kind == "split-or-leaf":
            assert event.kind in (EventKind.SPLIT, EventKind.NODE_ENTER)
            split = event.kind is EventKind.SPLIT
            assert split == bool(structure.node_list[event.node].children)
            assert q.answer == ("refined" if split else "leaf")
        elif q.kind == "axis":
            assert event.kind is EventKind.SPLIT
            assert f"along {q.answer} " in event.narration   # "Split region 1 along x at x = 1.75"
        elif q.kind == "stores":
            assert event.kind is EventKind.NODE_ENTER and not structure.node_list[event.node].children
            assert q.answer == str(len(structure.node_list[event.node].primitives))
            names = ", ".join(structure.scene[i].name() for i in structure.node_list[event.node].primitives)
            assert f"stores {names or 'nothing'}" in event.narration


@pytest.mark.parametrize("lesson_id,number", every_query())
def test_nothing_gives_the_answer_away(lesson_id: str, number: int) -> None:
    """The prompt says nothing only the answering step shows: not its narration, nor its numbers."""
    query = lesson_run(lesson_id).queries[number - 1]
    trace = query.trace
    for q in questions_for(query):
        shown = trace.events[trace.key_steps[q.step - 1]].narration if q.step > 1 else ""
        for k in range(trace.key_steps[q.step - 1] + 1, trace.key_steps[q.step] + 1):
            hidden = trace.events[k].narration
            assert hidden not in q.prompt
            for number_text in re.findall(r"\d+\.\d+", hidden):
                seen_before = any(number_text in e.narration for e in trace.events[:trace.key_steps[q.step - 1] + 1])
                assert number_text not in q.prompt or seen_before, (q.prompt, hidden, shown)


def test_a_reply_is_a_number_a_text_or_an_element() -> None:
    q = Question(3, "next", "Which volume?", ("volume 2", "volume 3"), "volume 3",
                 {"volume 2": "volume-2", "volume 3": "volume-3"}, "Enter volume 3", 1, {"volume 3": "node-2"})
    assert q.choice_for("2") == "volume 3"
    assert q.choice_for("  VOLUME 2 ") == "volume 2"
    assert q.choice_for("volume-3") == "volume 3" and q.choice_for("node-2") == "volume 3"
    assert q.choice_for("3") is None and q.choice_for("0") is None and q.choice_for("blue") is None
    grid = Question(2, "next", "Which cell?", ("cell (0, 1)", "cell (1, 0)"), "cell (1, 0)")
    assert grid.choice_for("(1,0)") == "cell (1, 0)" and grid.choice_for("Cell(0, 1)") == "cell (0, 1)"
    assert grid.choice_for("(1,") is None
    with pytest.raises(ValueError):
        Question(1, "box-hit", "?", ("yes", "no"), "maybe")
    assert q.to_dict()["choices"] == ["volume 2", "volume 3"] and q.to_dict()["answer"] == "volume 3"


def test_score_per_kind() -> None:
    box = [Question(k, "box-hit", f"box {k}?", ("yes", "no"), "yes") for k in range(1, 7)]
    order = [Question(k, "next", f"next {k}?", ("a", "b"), "a") for k in range(7, 11)]
    score = grade(box + order, ["yes"] * 5 + ["no"] + ["a", "a", "a", "b"])
    assert score.by_kind() == "order 3/4, box tests 5/6"
    assert score.line() == "score: 8/10"
    assert set(KIND_NAMES) >= set(QUESTION_KINDS)
    assert grade(box, ["yes"]).line() == "score: 1/6"   # unanswered counts as wrong


def test_targets_are_ids_of_the_svg_frame(tmp_path: Path) -> None:
    from viz.cli import main

    for lesson_id, query in (("bvh-ordering", 1), ("uniform-grid", 2), ("bsp-example-1", 1), ("quadtree", 3)):
        out = tmp_path / lesson_id
        assert main(["export", lesson_id, "--out", str(out), "--format", "svg", "--steps", "0",
                     "--query", str(query)]) == 0
        svg = next(out.glob("*.svg")).read_text()
        ids = set(re.findall(r'id="([^"]+)"', svg))
        targets = [t for q in questions_for(lesson_run(lesson_id).queries[query - 1])
                   for t in [*q.targets.values(), *q.tree.values()]]
        assert targets, lesson_id
        missing = sorted(set(targets) - ids)
        assert not missing, (lesson_id, missing)


LESSON_QUIZ = '''
[queries.quiz]
off = ["box-hit", "count"]
[[queries.quiz.questions]]
step = 6
prompt = "Which volume would the slide's first version (no ordering) enter next?"
choices = ["volume 2", "volume 3"]
answer = "volume 2"
'''


def _with_quiz(tmp_path: Path, text: str) -> Path:
    source = find_lesson("bvh-ordering").path.read_text()
    head, sep, tail = source.partition("[[sections]]")
    path = tmp_path / "bvh-quiz.toml"
    path.write_text(head + text + "\n" + sep + tail)
    return path


def test_a_lesson_switches_kinds_off_and_adds_its_own(tmp_path: Path) -> None:
    run = run_lesson(load_lesson(_with_quiz(tmp_path, LESSON_QUIZ)))
    questions = questions_for(run.queries[0])
    kinds = {q.kind for q in questions}
    assert "box-hit" not in kinds and "count" not in kinds and "lesson" in kinds
    own = next(q for q in questions if q.kind == "lesson")
    assert own.step == 6 and own.answer == "volume 2"
    assert own.reason == run.queries[0].trace.events[run.queries[0].trace.key_steps[6]].narration
    before = [q for q in questions if q.step == 6]
    assert before[0] is own   # the lesson's own question first among its step's
    assert grade(questions, [q.answer for q in questions]).total == (len(questions), len(questions))


def test_a_bad_own_question_is_one_line_naming_the_field(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    with pytest.raises(LessonError, match=r"quiz\.questions\[0\]\.answer|quiz\.questions\[0\]"):
        load_lesson(_with_quiz(tmp_path, LESSON_QUIZ.replace('answer = "volume 2"', 'answer = "volume 9"')))
    with pytest.raises(LessonError, match=r"quiz\.off"):
        load_lesson(_with_quiz(tmp_path, LESSON_QUIZ.replace('"count"', '"colour"')))
    run = run_lesson(load_lesson(_with_quiz(tmp_path, LESSON_QUIZ.replace("step = 6", "step = 60"))))
    with pytest.raises(QuizError, match=r"queries\[0\]\.quiz\.questions\[0\]\.step: query 1 has only 11 steps"):
        questions_for(run.queries[0])
    from viz.cli import main

    path = _with_quiz(tmp_path, LESSON_QUIZ.replace("step = 6", "step = 60"))
    assert main(["quiz", str(path), "--key"]) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(path) in err and "quiz.questions[0].step" in err
