"""One self-contained HTML file per lesson: the browser player (``rayviz export --format html``).

- :mod:`~viz.html.steps`: every step of every query, its frame (2D SVG, 3D PNG) and its words
- :mod:`~viz.html.page`: the page, with the player's script and style (``player.js``,
  ``player.css``, ``page.html``: package data) and the lesson's data inlined
- :func:`write_html` / :func:`lesson_page`: a lesson's page, to a file or as text
  (:class:`viz.notebook.Player` shows it in a notebook)
"""

from __future__ import annotations

import importlib
import importlib.util
from pathlib import Path

from lessons.loader import Lesson
from lessons.runner import LessonRun
from viz.export.options import ExportError

__all__ = ["export_html", "lesson_page", "write_html", "questions_of"]


def questions_of(run: LessonRun, number: int) -> list[dict]:
    """Query ``number``'s predict-mode questions (:func:`viz.quiz.questions.questions_for`) as JSON-ready
    dicts; none where the quiz module is not there, or the query has none, or the lesson compares
    structures (its steps are the small multiples' shared steps, not one trace's)."""
    if run.comparisons:
        return []
    if importlib.util.find_spec("viz.quiz") is None or importlib.util.find_spec("viz.quiz.questions") is None:
        return []
    module = importlib.import_module("viz.quiz.questions")
    query = next(q for q in run.queries if q.number == number)
    return [question.to_dict() for question in module.questions_for(query, query.structure_of(run))]


def lesson_page(run: LessonRun, size: tuple[int, int] = (1920, 1080), query: int | None = None,
                renderer: object | None = None, progress: bool = False, start: str = "", layout: str = "slide",
                frame_ms: int = 1200) -> str:
    """The player page of ``run`` (every query, or query ``query``, 1-based) as HTML text;
    ``start`` (``"q=2&step=7"``, ``"predict"``) is where it opens when its address names no step;
    frames in slide layout ``layout``; play shows a step each ``frame_ms`` milliseconds (at 1x)."""
    from viz.export.frames import _progress
    from viz.html.page import build_page
    from viz.html.steps import query_steps, render_steps

    numbers = [q.number for q in run.queries]
    if query is not None and query not in numbers:
        raise ExportError(f"--query: lesson {run.lesson.id} has queries 1 to {len(numbers)}")
    queries = query_steps(run, query, layout)
    if not queries:
        raise ExportError(f"{run.lesson.id}: nothing to export (the lesson has no queries)")
    total = sum(len(q.steps) for q in queries)
    with _progress(total, progress and total > 3) as tick:
        render_steps(queries, run.scene.dim, size, renderer, tick)
    for q in queries:
        q.questions = questions_of(run, q.number)
    return build_page(run.lesson.id, run.lesson.spec.title, run.scene.dim, queries, start, size, frame_ms)


def write_html(run: LessonRun, out: Path, size: tuple[int, int] = (1920, 1080), query: int | None = None,
               force: bool = False, progress: bool = True, renderer: object | None = None, layout: str = "slide",
               frame_ms: int = 1200, steps: str | None = None, transparent: bool = False) -> list[Path]:
    """Write ``LESSON.html`` (``LESSON-qN.html`` with ``query``) into folder ``out``; return ``[path]``.

    The page holds every step on an opaque background: ``steps`` and ``transparent`` (``rayviz
    export``'s ``--steps``, ``--transparent``) are refused with a one-line :class:`ExportError`."""
    if steps is not None or transparent:
        raise ExportError(f"--{'steps' if steps is not None else 'transparent'}: html holds every step "
                          "on an opaque page (link to a step with LESSON.html#step=N)")
    from viz.export.atomic import commit
    from viz.export.frames import _check_out

    name = f"{run.lesson.id}.html" if query is None else f"{run.lesson.id}-q{query}.html"
    target = out / name
    if target.is_symlink() or (target.exists() and not target.is_file()):
        raise ExportError(f"--out: {target} exists and is not a regular file")
    if target.exists() and not force:
        raise ExportError(f"--out: {target} already exists (use --force to overwrite)")
    page = lesson_page(run, size, query, renderer, progress, layout=layout, frame_ms=frame_ms)
    _check_out(out)
    staging = out / f".{name}.tmp"
    try:
        staging.write_text(page, encoding="utf-8")
        commit([(staging, target)])
    finally:
        staging.unlink(missing_ok=True)
    return [target]


def export_html(lesson: Lesson, out: Path, **options: object) -> list[Path]:
    """Run ``lesson`` and write its page (``rayviz export LESSON --format html``; see :func:`write_html`)."""
    from lessons.runner import run_lesson

    return write_html(run_lesson(lesson), out, **options)  # type: ignore[arg-type]
