"""The operations that change the viewer's query: lesson, query, ray, structure.

No imgui and no GL here: the panels (:mod:`viz.viewer.panels`) and the key handler
(:mod:`viz.viewer.app`) call these functions, and so can a test.  Every operation
that changes the model re-traces the query and puts the timeline back on its
first step; a user error (a zero direction, a bad parameter, a mesh that does
not load) becomes the status line and leaves the rest as it was.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from raycaster.build_trace import build_trace
from raycaster.events import Counters, CountingRecorder
from raycaster.geometry import Ray
from raycaster.scene import Scene
from raycaster.structures import Structure, build, structure_class
from raycaster.trace import Trace
from viz.drawlist.items import default_camera
from viz.viewer.state import AppState, Query, View
from viz.viewer.timeline import Player

if TYPE_CHECKING:   # (the lessons, and pydantic with them, load when a lesson is opened: not for a mesh)
    from lessons.loader import Lesson
    from lessons.runner import LessonRun


def from_lesson(lesson: Lesson, query: int = 1, run: LessonRun | None = None) -> AppState:
    """The viewer on ``lesson``, at the first step of query ``query`` (1-based)."""
    from lessons.runner import run_lesson

    run = run or run_lesson(lesson)
    camera = lesson.spec.camera.to_camera() if lesson.spec.camera else None
    first = run.queries[0].trace if run.queries else run.structure.trace(fallback_ray(run.scene))
    state = AppState(Query(run.scene, run.structure, first, Player(first), title=lesson.spec.title, lesson=lesson),
                     View(camera=camera))
    if run.queries:
        select_query(state, query)
    else:
        _set_query_from_trace(state)
    return state


def replace_with(state: AppState, other: AppState) -> None:
    """Show ``other`` (another lesson or mesh) in ``state``'s window: its query and view; the window stays."""
    state.query, state.view = other.query, other.view
    state.version += 1


def fallback_ray(scene: Scene) -> Ray:
    """A ray from the default camera's eye to the middle of the scene."""
    if scene.dim == 2:
        box = scene.bounds
        return Ray(box.lo - 0.1 * box.extent, box.extent + 1e-9)
    camera = default_camera(scene.bounds)
    return Ray(camera.eye, camera.target - camera.eye)


def select_query(state: AppState, number: int) -> None:
    """Show the lesson's query ``number`` (1-based), as recorded by the lesson, at its first step."""
    assert state.query.lesson is not None
    spec = state.query.lesson.spec.queries[number - 1]
    state.query.number = number
    state.query.build_query = bool(spec.build)
    state.query.point = list(spec.point) if spec.point is not None else None
    state.query.ray = (list(spec.ray.origin), list(spec.ray.direction)) if spec.ray is not None else None
    if spec.image is not None:   # RayCast over a small image: the lesson's own trace, pixel by pixel
        from lessons.runner import run_query

        state.query.trace = run_query(state.query.lesson, state.query.structure, spec, number)
        state.query.player = Player(state.query.trace, key_only=state.query.player.key_only)
        state.query.naive = None
        state.version += 1
        return
    retrace(state)


def _set_query_from_trace(state: AppState) -> None:
    ray = state.query.trace.ray
    state.query.ray = (list(map(float, ray.origin)), list(map(float, ray.direction))) if ray is not None else None
    state.query.naive = naive_counters(state)


def retrace(state: AppState) -> bool:
    """Trace the current query again with the current structure; the timeline restarts.

    Returns False (and sets the status line, changing nothing) on a bad query.
    """
    try:
        trace = query_trace(state.query.structure, state.query.ray, state.query.point, state.query.build_query)
    except ValueError as error:
        state.view.status = f"rayviz: {error}"
        return False
    key_only = state.query.player.key_only
    state.query.trace = trace
    state.query.player = Player(trace, key_only=key_only)
    state.query.naive = naive_counters(state)
    state.version += 1
    return True


def structure_stats(structure: Structure) -> dict[str, Any]:
    """``structure.stats()``, computed once per structure (it does not change once built; a big tree's is slow)."""
    return structure.summary


#: Scenes up to this many primitives count the naive loop with the reference itself.
NAIVE_BY_HAND = 256


def naive_counters(state: AppState) -> Counters | None:
    """The naive loop's counters for the current ray (``None`` for build and point queries)."""
    if state.query.ray is None or state.query.build_query or state.query.point is not None:
        return None
    try:
        ray = Ray(state.query.ray[0], state.query.ray[1])
        if len(state.query.scene) <= NAIVE_BY_HAND:
            recorder = CountingRecorder()
            state.query.naive_structure.intersect(ray, recorder)
            return recorder.counters
        return state.query.naive_structure.counters_for(ray)   # a mesh: the same counts, without the loop
    except ValueError:
        return None


def build_params(state: AppState, kind: str) -> dict[str, Any]:
    """The parameters ``kind`` is built with here: the lesson's own for its kind, else the defaults."""
    params = dict(structure_class(kind).defaults)
    if state.query.lesson is not None and state.query.lesson.spec.structure.kind == kind:
        params.update(state.query.lesson.spec.structure.params)
    return params


def rebuild(state: AppState, kind: str, params: dict[str, Any] | None = None) -> bool:
    """Build ``kind`` over the scene with ``params`` (default: :func:`build_params`) and re-trace.

    Returns False (status line set, nothing changed) when the build is refused.
    """
    params = build_params(state, kind) if params is None else dict(params)
    try:
        structure = build(kind, state.query.scene, **params)
    except (ValueError, TypeError, KeyError) as error:
        state.view.status = f"rayviz: {error}"
        return False
    old = state.query.structure
    state.query.structure = structure
    if not retrace(state):
        state.query.structure = old
        return False
    state.view.selected = None
    state.view.status = f"rebuilt: {kind} " + ", ".join(f"{k}={v}" for k, v in params.items()
                                                   if k not in ("planes", "groups", "splits"))
    return True


def set_ray(state: AppState, origin: list[float], direction: list[float]) -> bool:
    """Cast a new ray (2D or 3D) and re-trace; False with a status line when it is not a valid ray."""
    if state.query.ray is None:
        state.view.status = "rayviz: this query has no ray to change"
        return False
    if not all(math.isfinite(float(v)) for v in (*origin, *direction)) or not any(float(v) for v in direction):
        state.view.status = "rayviz: a ray needs a finite origin and a non-zero direction"
        return False
    old = state.query.ray
    state.query.ray = ([float(v) for v in origin], [float(v) for v in direction])
    if not retrace(state):
        state.query.ray = old
        return False
    state.view.status = ""
    return True


def ray_angle(state: AppState) -> float:
    """The 2D ray's direction as an angle in degrees (0 = +x, counter-clockwise)."""
    assert state.query.ray is not None
    dx, dy = state.query.ray[1][0], state.query.ray[1][1]
    return math.degrees(math.atan2(dy, dx))


def set_ray_angle(state: AppState, degrees: float) -> bool:
    """Turn the 2D ray to ``degrees`` (keeping its origin)."""
    assert state.query.ray is not None
    a = math.radians(degrees)
    return set_ray(state, state.query.ray[0], [math.cos(a), math.sin(a)])


def node_at(state: AppState, point: tuple[float, float]) -> int | None:
    """The deepest node whose box holds the 2D world ``point`` (``None`` if none)."""
    best: tuple[int, int] | None = None
    for node in state.query.structure.nodes():
        box = node.bounds
        if box is None or box.is_empty or node.depth > state.view.max_depth:
            continue
        if all(box.lo[i] <= point[i] <= box.hi[i] for i in range(2)):
            if best is None or node.depth > best[0]:
                best = (node.depth, node.id)
    return None if best is None else best[1]


def query_trace(structure: Structure, ray: tuple[list[float], list[float]] | None, point: list[float] | None,
                build_query: bool) -> Trace:
    """``structure``'s trace of a query: the build itself, a BSP point query, or a ray.

    Raises ``ValueError`` (one line) when the structure cannot answer the query.
    """
    if build_query:
        return build_trace(structure)
    if point is not None:
        if not hasattr(structure, "trace_point"):
            raise ValueError(f"a point query needs the bsp structure, not {structure.kind}")
        return structure.trace_point(point)  # type: ignore[attr-defined]
    if ray is None:
        raise ValueError("this query has no ray")
    query = Ray(ray[0], ray[1])
    structure.check_ray(query)
    return structure.trace(query)
