"""Seeded exercises: every student their own ray (and, for a generated scene, their own scene).

``seeded_run(lesson, seed)`` draws, for each ray query of the lesson, a new
ray from ``seed`` and the query's number; for each point query a new point;
a generated scene with a seed of its own (``soup``, ``displaced-icosphere``)
gets the seed too.  The same seed gives the same exercise on every machine
(numpy's PCG64 generator, seeded with ``[seed, query]``).

Of a few candidate rays the one that makes the best exercise is kept: it hits
something (its hit equal to the naive loop's) and passes through several
nodes.  The lesson's sections, expectations and own questions are about its
own ray, so a seeded exercise has none of them.
"""

from __future__ import annotations

import math

import numpy as np

from lessons.loader import Lesson
from lessons.runner import LessonRun, run_lesson
from raycaster import Ray, build
from raycaster.events import EventKind
from raycaster.structures import Structure
from raycaster.trace import Trace

#: The largest seed (numpy takes any non-negative integer; this keeps it easy to read out).
MAX_SEED = 2**32 - 1
#: Candidate rays (or points) drawn per query; the best exercise is kept.
CANDIDATES = 24
#: Generators whose scene has a seed of its own.
SEEDED_GENERATORS = ("soup", "displaced-icosphere")


def check_seed(seed: int) -> None:
    """A ``ValueError`` naming ``--seed`` unless ``0 <= seed <= MAX_SEED``."""
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= MAX_SEED:
        raise ValueError(f"--seed: must be a whole number from 0 to {MAX_SEED:,}, got {seed}")


def seeded_run(lesson: Lesson, seed: int) -> LessonRun:
    """The lesson as the exercise of ``seed``: its own rays and points replaced by drawn ones."""
    check_seed(seed)
    spec = lesson.spec
    scene = spec.scene
    if scene.generator is not None and scene.generator.kind in SEEDED_GENERATORS:
        scene = scene.model_copy(update={"generator": scene.generator.model_copy(update={"seed": seed})})
    queries = []
    for q in spec.queries:
        quiz = q.quiz.model_copy(update={"questions": []}) if q.quiz is not None else None
        queries.append(q.model_copy(update={"expect": None, "expect_after_moves": None, "quiz": quiz}))
    bare = spec.model_copy(update={"scene": scene, "queries": queries, "sections": [], "moves": [], "compare": []})
    run = run_lesson(Lesson(bare, lesson.path, lesson.text, lesson.mesh_dirs))
    drawn = []
    for q in run.queries:
        structure = q.structure_of(run)
        update: dict = {"name": f"seed {seed}: your own {'point' if q.spec.point is not None else 'ray'}"}
        if q.spec.ray is not None:
            origin, direction = seeded_ray(structure, seed, q.number)
            update["ray"] = q.spec.ray.model_copy(update={"origin": origin, "direction": direction,
                                                          "t_min": 0.0, "t_max": math.inf})
        elif q.spec.point is not None:
            update["point"] = best_point(structure, np.random.default_rng([seed, q.number]))
        else:
            update = {}
        drawn.append(q.spec.model_copy(update=update))
    final = bare.model_copy(update={"queries": drawn})
    return run_lesson(Lesson(final, lesson.path, lesson.text, lesson.mesh_dirs))


def seeded_ray(structure: Structure, seed: int, query: int = 1) -> tuple[list[float], list[float]]:
    """The ray (origin, direction) of exercise ``seed`` for query ``query`` (1-based) of ``structure``:
    what ``rayviz quiz --seed`` asks, and the viewer's "your own ray"."""
    check_seed(seed)
    ray = best_ray(structure, np.random.default_rng([seed, query]))
    return _round(ray.origin), _round(ray.direction)


def _round(values: np.ndarray) -> list[float]:
    """Coordinates a student can read (two decimals), never ``-0.0``."""
    return [float(round(x, 2)) + 0.0 for x in values]


def candidate_rays(structure: Structure, rng: np.random.Generator, count: int = CANDIDATES) -> list[Ray]:
    """Rays from outside the scene's box, each aimed at a point of a shape's box (so most hit)."""
    scene = structure.scene
    lo, hi = np.asarray(scene.bounds.lo, float), np.asarray(scene.bounds.hi, float)
    centre, radius = (lo + hi) / 2, max(float(np.linalg.norm(hi - lo)) / 2, 1e-6)
    out = []
    while len(out) < count:
        shape = int(rng.integers(len(scene)))
        box = scene.primitive_bounds(shape)
        target = np.asarray(box.lo) + rng.random(scene.dim) * (np.asarray(box.hi) - np.asarray(box.lo))
        away = rng.normal(size=scene.dim)
        if np.linalg.norm(away) < 1e-6:
            continue
        origin = np.asarray(_round(centre + away / np.linalg.norm(away) * radius * rng.uniform(1.1, 1.5)))
        direction = np.asarray(_round((target - origin) / np.linalg.norm(target - origin)))
        if np.linalg.norm(direction) < 0.5:
            continue
        out.append(Ray(origin, direction))
    return out


def exercise_score(trace: Trace, want_hit: bool = True) -> float:
    """How good an exercise a trace makes: a hit (or, where ``want_hit`` is False, a miss),
    several nodes or cells, an early exit or two, and not too long to answer."""
    c = trace.counters
    steps = len(trace.key_steps) - 1
    score = (10.0 if (trace.hit is not None) == want_hit else 0.0) + min(c.node_visits + c.cell_visits, 8) \
        + min(c.primitive_tests, 4) + 2.0 * min(c.early_exits, 2)
    return score - max(0, steps - 40) * 0.5


def meets_invariants(structure: Structure, trace: Trace) -> bool:
    """The trace ends in done, and (a ray) its hit is the naive loop's."""
    if not trace.events or trace.events[-1].kind is not EventKind.DONE:
        return False
    if trace.ray is None:
        return True
    naive = build("naive", structure.scene).intersect(trace.ray)
    mine = trace.hit
    if (naive is None) != (mine is None):
        return False
    return naive is None or (naive.primitive == mine.primitive and math.isclose(naive.t, mine.t, rel_tol=1e-9))


def best_ray(structure: Structure, rng: np.random.Generator) -> Ray:
    """The best exercise of :func:`candidate_rays` that meets the invariants.  In a scene of one
    or two shapes (a ray-primitive lesson) half the seeds ask for a miss: hit or not is the question."""
    want_hit = len(structure.scene) > 2 or bool(rng.random() < 0.5)
    best: tuple[float, int, Ray] | None = None
    for k, ray in enumerate(candidate_rays(structure, rng)):
        trace = structure.trace(ray)
        if meets_invariants(structure, trace):
            score = exercise_score(trace, want_hit)
            if best is None or score > best[0]:
                best = (score, -k, ray)
    if best is None:
        raise ValueError("--seed: no ray of this seed makes an exercise of this lesson; try another seed")
    return best[2]


def best_point(structure: Structure, rng: np.random.Generator) -> list[float]:
    """A point for a BSP point query: inside a shape or not (the seed decides, inside more often),
    a walk of several nodes, chosen among the good ones by the seed."""
    scene = structure.scene
    lo, hi = np.asarray(scene.bounds.lo, float), np.asarray(scene.bounds.hi, float)
    want_inside = bool(rng.random() < 0.6)
    good: list[tuple[float, list[float]]] = []
    for k in range(CANDIDATES):
        if k % 2 == 0:
            box = scene.primitive_bounds(int(rng.integers(len(scene))))
            point = np.asarray(box.lo) + rng.random(scene.dim) * (np.asarray(box.hi) - np.asarray(box.lo))
        else:
            point = lo + rng.random(scene.dim) * (hi - lo)
        where = _round(point)
        trace = structure.trace_point(where)  # type: ignore[attr-defined]
        if not meets_invariants(structure, trace) or not _located(structure, trace, where):
            continue
        good.append((min(trace.counters.node_visits, 3) + (3.0 if (trace.hit is not None) == want_inside else 0.0),
                     where))
    if not good:
        raise ValueError("--seed: no point of this seed makes an exercise of this lesson; try another seed")
    top = max(score for score, _ in good)
    chosen = [where for score, where in good if score == top]
    return chosen[int(rng.integers(len(chosen)))]


def _located(structure: Structure, trace: Trace, point: list[float]) -> bool:
    """A point query's answer agrees with testing every shape (the naive way)."""
    inside = [i for i, p in enumerate(structure.scene.primitives) if p.contains_point(np.asarray(point))]
    return (trace.hit is None and not inside) or (trace.hit is not None and trace.hit.primitive in inside)
