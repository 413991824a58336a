"""Seeded exercises: the same seed the same exercise, another seed another ray, every one sound."""

from __future__ import annotations

import math
from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest

from lessons.loader import builtin_lessons, find_lesson, load_lesson
from lessons.runner import LessonRun
from raycaster import build
from raycaster.events import EventKind
from viz.quiz.grade import grade
from viz.quiz.questions import questions_for
from viz.quiz.seeds import MAX_SEED, check_seed, seeded_run

LESSONS = [lesson.id for lesson in builtin_lessons()]
SEEDS = (0, 1, 2)


@lru_cache(maxsize=None)
def exercise(lesson_id: str, seed: int) -> LessonRun:
    return seeded_run(find_lesson(lesson_id), seed)


def asked(run: LessonRun) -> list:
    return [(q.spec.ray, q.spec.point) for q in run.queries]


@pytest.mark.parametrize("lesson_id", LESSONS)
def test_every_seeded_exercise_meets_the_invariants(lesson_id: str) -> None:
    """Its trace ends in done; a ray's hit is the naive loop's; a point lies in the shape found (or in none)."""
    for seed in SEEDS:
        run = exercise(lesson_id, seed)
        for q in run.queries:
            trace = q.trace
            assert trace.events[-1].kind is EventKind.DONE, (lesson_id, seed, q.number)
            structure = q.structure_of(run)
            if q.spec.ray is not None:
                naive = build("naive", run.scene).intersect(trace.ray)
                assert (naive is None) == (trace.hit is None)
                if naive is not None:
                    assert naive.primitive == trace.hit.primitive and math.isclose(naive.t, trace.hit.t)
            if q.spec.point is not None:
                inside = [i for i, p in enumerate(run.scene.primitives) if p.contains_point(np.asarray(q.spec.point))]
                assert (trace.hit.primitive in inside) if trace.hit is not None else not inside
            questions = questions_for(q, structure)
            assert grade(questions, [x.answer for x in questions]).total == (len(questions), len(questions))


@pytest.mark.parametrize("lesson_id", LESSONS)
def test_the_same_seed_gives_the_same_exercise_and_another_seed_another(lesson_id: str) -> None:
    again = seeded_run(find_lesson(lesson_id), 1)
    first = exercise(lesson_id, 1)
    assert asked(again) == asked(first)
    assert [[x.to_dict() for x in questions_for(q)] for q in again.queries] == \
           [[x.to_dict() for x in questions_for(q)] for q in first.queries]
    rays = [q for q in first.queries if q.spec.ray is not None or q.spec.point is not None]
    if rays:
        assert asked(exercise(lesson_id, 2)) != asked(first)
        original = find_lesson(lesson_id).spec.queries
        assert [(q.ray, q.point) for q in original] != asked(first)


def test_seeded_rays_make_good_exercises() -> None:
    """They hit something, and in a tree they pass through several nodes; with one or two shapes
    (a ray-primitive lesson) some seeds miss, so hit or not is a question."""
    hits = rays = 0
    small: set[bool] = set()
    for lesson_id in LESSONS:
        for seed in SEEDS:
            run = exercise(lesson_id, seed)
            for q in run.queries:
                if q.spec.ray is None:
                    continue
                if len(run.scene) <= 2:
                    small.add(q.trace.hit is not None)
                    continue
                rays += 1
                hits += q.trace.hit is not None
                if q.structure_of(run).kind in ("bvh", "octree", "kdtree", "bsp"):
                    assert q.trace.counters.node_visits >= 2, (lesson_id, seed, q.number)
                if q.structure_of(run).kind == "grid":
                    assert q.trace.counters.cell_visits >= 2
    assert hits >= 0.9 * rays
    assert small == {True, False}


def test_seeded_points_differ_and_both_answers_come_up() -> None:
    points = [tuple(exercise("bsp-example-1", seed).queries[0].spec.point) for seed in range(6)]
    assert len(set(points)) == len(points)
    inside = {exercise("bsp-example-1", seed).queries[0].trace.hit is not None for seed in range(6)}
    assert inside == {True, False}


def test_a_generated_scene_gets_the_seed(tmp_path: Path) -> None:
    text = find_lesson("bvh-3d").path.read_text()
    path = tmp_path / "soup.toml"
    path.write_text(text.replace('kind = "icosphere"', 'kind = "soup"\ncount = 60\nsize = 0.3', 1))
    lesson = load_lesson(path)
    one, other = seeded_run(lesson, 5), seeded_run(lesson, 6)
    assert not np.array_equal(one.scene.box_lo, other.scene.box_lo)
    assert np.array_equal(one.scene.box_lo, seeded_run(lesson, 5).scene.box_lo)


def test_seed_range() -> None:
    check_seed(0)
    check_seed(MAX_SEED)
    for bad in (-1, MAX_SEED + 1):
        with pytest.raises(ValueError, match="--seed"):
            check_seed(bad)
