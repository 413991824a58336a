"""The viewer's state: plain data, no imgui and no GL.

:class:`AppState` has three parts: the :class:`Query` (what is asked of which
structure, and its trace), the :class:`View` of that query (camera, selection,
status line), both replaced when another lesson or mesh is opened, and the
:class:`Window` (presenter toggles, the compare, image and open-mesh panels,
the canvas), which stays.  The operations that change the state are in
:mod:`viz.viewer.actions`; this module imports none of them (nor anything else
of the viewer but its parts' data).
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
from functools import cached_property
from typing import TYPE_CHECKING, Any

from raycaster.camera import Camera
from raycaster.events import Counters, EventKind
from raycaster.scene import Scene
from raycaster.structures import Structure, build
from raycaster.trace import Trace
from viz.viewer.build_yourself import BuildYourself
from viz.viewer.compare import Compare
from viz.drawlist.items import DrawList, draw_list
from viz.viewer.heatmap_view import ImageView
from viz.viewer.mesh_dialog import MeshDialog
from viz.viewer.predict import Predict
from viz.viewer.timeline import Player

if TYPE_CHECKING:   # (the lessons, and pydantic with them, load when a lesson is opened: not for a mesh)
    from lessons.loader import Lesson

#: The layouts the canvas can show beside the panels (``viz.drawlist.layout.LAYOUTS``, once it has them).
CANVAS_LAYOUTS = ("picture", "picture+tree", "picture+code", "slide")
#: The layout of presenter mode and of the viewer's exports: the whole slide.
SLIDE_LAYOUT = "slide"

#: Event kinds the timeline can jump to, with their button labels.
JUMP_KINDS = ((EventKind.BOX_TEST, "box test"), (EventKind.CELL_VISIT, "cell visit"),
              (EventKind.PRIM_TEST, "primitive test"), (EventKind.PRUNE, "early exit"),
              (EventKind.HIT, "hit"))


def with_fields(drawlist: DrawList, **values: Any) -> DrawList:
    """``drawlist`` with those of ``values`` that are fields of :class:`DrawList` replaced
    (the others ignored: ``layout`` and ``quiet_boxes`` are newer than some draw lists)."""
    names = {f.name for f in fields(drawlist)}
    known = {name: value for name, value in values.items() if name in names and getattr(drawlist, name) != value}
    return replace(drawlist, **known) if known else drawlist


@dataclass
class Query:
    """What the viewer asks, of which structure, and the answer.

    Attributes
    ----------
    scene : Scene
        Never changes for one query object (another scene is another :class:`AppState`).
    structure : Structure
        The structure being stepped through (rebuilt by :func:`~viz.viewer.actions.query.rebuild`).
    trace : Trace
        The current query's trace; ``player`` is a cursor over it.
    player : Player
    title : str
    lesson : Lesson or None
        The lesson shown (``None`` for a mesh given on the command line).
    number : int
        1-based number of the lesson query shown.
    ray : (origin, direction) or None
        The ray of the current query (editable); ``None`` for build and point queries.
    point : list of float or None
        The point of a BSP point query.
    build_query : bool
        True when the current query is the build itself.
    naive : Counters or None
        What the naive loop costs for the same ray.
    """

    scene: Scene
    structure: Structure
    trace: Trace
    player: Player
    title: str = ""
    lesson: Lesson | None = None
    number: int = 1
    ray: tuple[list[float], list[float]] | None = None
    point: list[float] | None = None
    build_query: bool = False
    naive: Counters | None = None

    @cached_property
    def naive_structure(self) -> Structure:
        """The naive loop over the scene (what ``naive`` is counted with), built once."""
        return build("naive", self.scene)


@dataclass
class View:
    """How the query is shown: replaced with it when another lesson or mesh opens.

    Attributes
    ----------
    camera : Camera or None
        The 3D view (a lesson's camera, or a default one); the canvas orbits, pans and zooms it.
    home_camera : Camera or None
        The camera before the view was first moved ("Reset view" restores it).
    selected : int or None
        The node picked in the tree or on the canvas; highlighted in both.
    max_depth : int
        Depth filter of the structure tree.
    status : str
        One line shown under the canvas (errors, what was loaded).
    dragging : str or None
        ``"origin"`` or ``"aim"`` while the mouse drags the 2D ray; ``"orbit"`` or ``"pan"`` the 3D view.
    reveal : bool
        Open the tree down to ``selected`` on the next frame (after a pick on the canvas).
    quiet_boxes : {"faint", "hidden"}
        3D: how the boxes the ray has not touched are drawn ("hide untouched boxes" in the view panel).
    canvas_layout : str
        The slide layout of the canvas beside the panels (one of :data:`CANVAS_LAYOUTS`; the
        "canvas" chooser of the Timeline window): by default the picture alone, since the
        panels show the narration, the pseudocode, the tree and the counters.  Presenter
        mode and the exports use the whole slide.
    """

    camera: Camera | None = None
    home_camera: Camera | None = None
    selected: int | None = None
    max_depth: int = 64
    status: str = ""
    dragging: str | None = None
    reveal: bool = False
    quiet_boxes: str = "faint"
    canvas_layout: str = "picture"


@dataclass
class Window:
    """What belongs to the window, whatever it shows: kept when another lesson or mesh opens.

    Attributes
    ----------
    blank, show_help, fullscreen : bool
        A black screen, the key help, the window on a whole monitor.
    presenter : bool
        Presenter mode (F): the slide composition fills the window, no panels (:mod:`viz.viewer.presenter`).
    show_answer : bool
        Show the final hit and the total counts from the first step (off: no spoilers, :mod:`viz.viewer.outcome`).
    compare : Compare
        Compare mode: two to four structures on the same query, stepping in lockstep (:mod:`viz.viewer.compare`).
    image : ImageView
        The Image window: a whole image of the structure, its cost heatmap, click-to-cast
        (:mod:`viz.viewer.heatmap_view`).
    mesh_dialog : MeshDialog
        The open-mesh dialog and path field (:mod:`viz.viewer.mesh_dialog`).
    build_yourself : BuildYourself
        Build it yourself: the student's tree and its cost (:mod:`viz.viewer.build_yourself`).
    canvas : Canvas or None
        The window's canvas (GL texture and renderer), set by the app once the window exists.
    loading : MeshLoad or None
        A mesh being read and built in the background (:mod:`viz.viewer.loading`), until it is shown.
    predict : Predict
        Predict mode (P): the questions of the trace shown, the answers, the score (:mod:`viz.viewer.predict`).
    shown : dict
        What the panels drew in the last frame (``narration``, ``caption``,
        ``line``, ``counters``...), for tests and screen readers.
    """

    blank: bool = False
    show_help: bool = False
    fullscreen: bool = False
    presenter: bool = False
    show_answer: bool = False
    compare: Compare = field(default_factory=Compare)
    image: ImageView = field(default_factory=ImageView)
    mesh_dialog: MeshDialog = field(default_factory=MeshDialog)
    build_yourself: BuildYourself = field(default_factory=BuildYourself)
    predict: Predict = field(default_factory=Predict)
    canvas: Any = None
    loading: Any = None
    shown: dict[str, Any] = field(default_factory=dict)


@dataclass
class AppState:
    """Everything the viewer shows and edits: the query, its view, and the window.

    Attributes
    ----------
    query : Query
    view : View
    window : Window
    version : int
        Incremented on every change of scene, structure or trace (the canvas re-renders).
    """

    query: Query
    view: View = field(default_factory=View)
    window: Window = field(default_factory=Window)
    version: int = 0

    @property
    def kind(self) -> str:
        """The structure's kind ("bvh", "grid"...)."""
        return self.query.structure.kind

    def drawlist(self, layout: str | None = None) -> DrawList:
        """The frame of the current step, as the exporter would draw it, with the
        structure tree's depth filter applied to the boxes, cells and planes, and in 3D
        the untouched boxes faint or hidden as the view panel says.

        Parameters
        ----------
        layout : str, optional
            The slide layout (``DrawList.layout``); by default the canvas's: the whole
            slide in presenter mode, else ``view.canvas_layout``.
        """
        query = self.query
        drawlist = draw_list(query.scene, query.structure, query.trace, query.player.step, title=query.title,
                             caption=self.caption(), camera=self.view.camera, max_depth=self.view.max_depth)
        if layout is None:
            layout = SLIDE_LAYOUT if self.window.presenter else self.view.canvas_layout
        return with_fields(drawlist, quiet_boxes=self.view.quiet_boxes, layout=layout)

    def caption(self) -> str:
        """The lesson section's caption at the current step ("" without a lesson)."""
        if self.query.lesson is None:
            return ""
        from viz.export.frames import caption_for

        return caption_for(self.query.lesson, self.query.number, self.query.player.position[0])
