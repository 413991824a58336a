"""The viewer's state: one dataclass, and the few operations that change it.

No imgui and no GL here: the panels (:mod:`viz.viewer.panels`) and the key handler
(:mod:`viz.viewer.app`) call these functions, and so can a test.  Every operation
that changes the model re-traces the query and puts the timeline back on its
first step; a user error (a zero direction, a bad parameter, a mesh that does
not load) becomes the status line and leaves the rest as it was.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from lessons.loader import Lesson
from lessons.runner import LessonRun, run_lesson
from raycaster.events import Counters, CountingRecorder, EventKind
from raycaster.geometry import Ray
from raycaster.scene import Scene
from raycaster.structures import Structure, build, structure_class
from raycaster.trace import Trace
from viz.viewer.compare import Compare, query_trace
from viz.drawlist.items import node_views, DrawList, default_camera, draw_list
from viz.export.frames import caption_for
from viz.viewer.heatmap_view import ImageView
from viz.viewer.mesh_dialog import MeshDialog
from viz.viewer.timeline import Player

#: Event kinds the timeline can jump to, with their button labels.
JUMP_KINDS = ((EventKind.BOX_TEST, "box test"), (EventKind.CELL_VISIT, "cell visit"),
              (EventKind.PRIM_TEST, "primitive test"), (EventKind.PRUNE, "early exit"),
              (EventKind.HIT, "hit"))


@dataclass
class AppState:
    """Everything the viewer shows and edits.

    Attributes
    ----------
    scene : Scene
    structure : Structure
        The structure being stepped through (rebuilt by :func:`rebuild`).
    trace : Trace
        The current query's trace; ``player`` is a cursor over it.
    player : Player
    title : str
    lesson : Lesson or None
        The lesson shown (``None`` for a mesh given on the command line).
    query : int
        1-based number of the lesson query shown.
    ray : (origin, direction) or None
        The ray of the current query (editable); ``None`` for build and point queries.
    point : list of float or None
        The point of a BSP point query.
    build_query : bool
        True when the current query is the build itself.
    naive : Counters or None
        What the naive loop costs for the same ray.
    camera : dict or None
        The 3D view (a lesson's camera, or a default one); the canvas orbits, pans and zooms it.
    home_camera : dict or None
        The camera before the view was first moved ("Reset view" restores it).
    selected : int or None
        The node picked in the tree or on the canvas; highlighted in both.
    max_depth : int
        Depth filter of the structure tree.
    blank, show_help, fullscreen : bool
        Presenter mode: a black screen, the key help, the window on a whole monitor.
    status : str
        One line shown under the canvas (errors, what was loaded).
    shown : dict
        What the panels drew in the last frame (``narration``, ``caption``,
        ``line``, ``counters``...), for tests and screen readers.
    version : int
        Incremented on every change of scene, structure or trace (the canvas re-renders).
    canvas : Canvas or None
        The window's canvas (GL texture and renderer), set by the app once the window exists.
    dragging : str or None
        ``"origin"`` or ``"aim"`` while the mouse drags the 2D ray; ``"orbit"`` or ``"pan"`` the 3D view.
    reveal : bool
        Open the tree down to ``selected`` on the next frame (after a pick on the canvas).
    compare : Compare
        Compare mode: two to four structures on the same query, stepping in lockstep (:mod:`viz.viewer.compare`).
    image : ImageView
        The Image window: a whole image of the structure, its cost heatmap, click-to-cast (:mod:`viz.viewer.heatmap_view`).
    mesh_dialog : MeshDialog
        The open-mesh dialog and path field (:mod:`viz.viewer.mesh_dialog`).
    """

    scene: Scene
    structure: Structure
    trace: Trace
    player: Player
    title: str = ""
    lesson: Lesson | None = None
    query: int = 1
    ray: tuple[list[float], list[float]] | None = None
    point: list[float] | None = None
    build_query: bool = False
    naive: Counters | None = None
    camera: dict | None = None
    home_camera: dict | None = None
    selected: int | None = None
    max_depth: int = 64
    blank: bool = False
    show_help: bool = False
    fullscreen: bool = False
    status: str = ""
    shown: dict[str, Any] = field(default_factory=dict)
    version: int = 0
    canvas: Any = None
    dragging: str | None = None
    reveal: bool = False
    compare: Compare = field(default_factory=Compare)
    image: ImageView = field(default_factory=ImageView)
    mesh_dialog: MeshDialog = field(default_factory=MeshDialog)
    _naive_structure: Structure | None = None

    @property
    def kind(self) -> str:
        """The structure's kind ("bvh", "grid"...)."""
        return self.structure.kind

    def drawlist(self) -> DrawList:
        """The frame of the current step, as the exporter would draw it, with the
        structure tree's depth filter applied to the boxes, cells and planes."""
        return draw_list(self.scene, self.structure, self.trace, self.player.step, title=self.title,
                         caption=self.caption(), camera=self.camera, max_depth=self.max_depth)

    def caption(self) -> str:
        """The lesson section's caption at the current step ("" without a lesson)."""
        if self.lesson is None:
            return ""
        return caption_for(self.lesson, self.query, self.player.position[0])


def from_lesson(lesson: Lesson, query: int = 1, run: LessonRun | None = None) -> AppState:
    """The viewer on ``lesson``, at the first step of query ``query`` (1-based)."""
    run = run or run_lesson(lesson)
    camera = lesson.spec.camera.model_dump() if lesson.spec.camera else None
    first = run.queries[0].trace if run.queries else run.structure.trace(fallback_ray(run.scene))
    state = AppState(run.scene, run.structure, first, Player(first), title=lesson.spec.title,
                     lesson=lesson, camera=camera)
    if run.queries:
        select_query(state, query)
    else:
        _set_query_from_trace(state)
    return state


def replace_with(state: AppState, other: AppState) -> None:
    """Show ``other`` (another lesson or mesh) in ``state``'s window, keeping the window's own fields."""
    keep = {"canvas", "blank", "show_help", "fullscreen", "compare", "image", "mesh_dialog"}
    for f in fields(AppState):
        if f.name not in keep:
            setattr(state, f.name, getattr(other, f.name))
    state.version += 1


def fallback_ray(scene: Scene) -> Ray:
    """A ray from the default camera's eye to the middle of the scene."""
    if scene.dim == 2:
        box = scene.bounds
        return Ray(box.lo - 0.1 * box.extent, box.extent + 1e-9)
    camera = default_camera(scene.bounds)
    eye, target = np.array(camera["eye"]), np.array(camera["target"])
    return Ray(eye, target - eye)


def select_query(state: AppState, number: int) -> None:
    """Show the lesson's query ``number`` (1-based), as recorded by the lesson, at its first step."""
    assert state.lesson is not None
    spec = state.lesson.spec.queries[number - 1]
    state.query = number
    state.build_query = bool(spec.build)
    state.point = list(spec.point) if spec.point is not None else None
    state.ray = (list(spec.ray.origin), list(spec.ray.direction)) if spec.ray is not None else None
    retrace(state)


def _set_query_from_trace(state: AppState) -> None:
    ray = state.trace.ray
    state.ray = (list(map(float, ray.origin)), list(map(float, ray.direction))) if ray is not None else None
    state.naive = naive_counters(state)


def retrace(state: AppState) -> bool:
    """Trace the current query again with the current structure; the timeline restarts.

    Returns False (and sets the status line, changing nothing) on a bad query.
    """
    try:
        trace = query_trace(state.structure, state.ray, state.point, state.build_query)
    except ValueError as error:
        state.status = f"rayviz: {error}"
        return False
    key_only = state.player.key_only
    state.trace = trace
    state.player = Player(trace, key_only=key_only)
    state.naive = naive_counters(state)
    state.version += 1
    return True


def structure_stats(structure: Structure) -> dict[str, Any]:
    """``structure.stats()``, computed once per structure (it does not change once built; a big tree's is slow)."""
    cached = getattr(structure, "_viewer_stats", None)
    if cached is None:
        cached = structure.stats()
        structure._viewer_stats = cached  # type: ignore[attr-defined]
    return cached


def naive_counters(state: AppState) -> Counters | None:
    """The naive loop's counters for the current ray (``None`` for build and point queries)."""
    if state.ray is None or state.build_query or state.point is not None:
        return None
    if state._naive_structure is None or state._naive_structure.scene is not state.scene:
        state._naive_structure = build("naive", state.scene)
    recorder = CountingRecorder()
    try:
        state._naive_structure.intersect(Ray(state.ray[0], state.ray[1]), recorder)
    except ValueError:
        return None
    return recorder.counters


def build_params(state: AppState, kind: str) -> dict[str, Any]:
    """The parameters ``kind`` is built with here: the lesson's own for its kind, else the defaults."""
    params = dict(structure_class(kind).defaults)
    if state.lesson is not None and state.lesson.spec.structure.kind == kind:
        params.update(state.lesson.spec.structure.params)
    return params


def rebuild(state: AppState, kind: str, params: dict[str, Any] | None = None) -> bool:
    """Build ``kind`` over the scene with ``params`` (default: :func:`build_params`) and re-trace.

    Returns False (status line set, nothing changed) when the build is refused.
    """
    params = build_params(state, kind) if params is None else dict(params)
    try:
        structure = build(kind, state.scene, **params)
    except (ValueError, TypeError, KeyError) as error:
        state.status = f"rayviz: {error}"
        return False
    old = state.structure
    state.structure = structure
    if not retrace(state):
        state.structure = old
        return False
    state.selected = None
    state.status = f"rebuilt: {kind} " + ", ".join(f"{k}={v}" for k, v in params.items()
                                                   if k not in ("planes", "groups"))
    return True


def set_ray(state: AppState, origin: list[float], direction: list[float]) -> bool:
    """Cast a new ray (2D or 3D) and re-trace; False with a status line when it is not a valid ray."""
    if state.ray is None:
        state.status = "rayviz: this query has no ray to change"
        return False
    if not all(math.isfinite(float(v)) for v in (*origin, *direction)) or not any(float(v) for v in direction):
        state.status = "rayviz: a ray needs a finite origin and a non-zero direction"
        return False
    old = state.ray
    state.ray = ([float(v) for v in origin], [float(v) for v in direction])
    if not retrace(state):
        state.ray = old
        return False
    state.status = ""
    return True


def ray_angle(state: AppState) -> float:
    """The 2D ray's direction as an angle in degrees (0 = +x, counter-clockwise)."""
    assert state.ray is not None
    dx, dy = state.ray[1][0], state.ray[1][1]
    return math.degrees(math.atan2(dy, dx))


def set_ray_angle(state: AppState, degrees: float) -> bool:
    """Turn the 2D ray to ``degrees`` (keeping its origin)."""
    assert state.ray is not None
    a = math.radians(degrees)
    return set_ray(state, state.ray[0], [math.cos(a), math.sin(a)])


def node_at(state: AppState, point: tuple[float, float]) -> int | None:
    """The deepest node whose box holds the 2D world ``point`` (``None`` if none)."""
    best: tuple[int, int] | None = None
    for node in state.structure.nodes():
        box = node.bounds
        if box is None or box.is_empty or node.depth > state.max_depth:
            continue
        if all(box.lo[i] <= point[i] <= box.hi[i] for i in range(2)):
            if best is None or node.depth > best[0]:
                best = (node.depth, node.id)
    return None if best is None else best[1]
