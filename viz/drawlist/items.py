"""The draw list: what one step of a trace looks like, as plain data.

``draw_list(scene, structure, trace, step)`` turns the model into shapes to
draw — primitives with their labels, boxes, cells and split planes numbered as
on the slides, the ray and the part of it under test, the best hit so far —
each with a :class:`State`.  The PNG renderer, the SVG/PDF renderer and the
viewer all draw this same list, so a frame on a slide is the frame in the
viewer.  No OpenGL here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from raycaster.camera import Camera
from raycaster.events import EventKind
from raycaster.geometry import AABB, Ray
from raycaster.scene import Scene
from raycaster.structures import Structure
from raycaster.trace import Trace
from viz.drawlist import style
from viz.drawlist.marks.build import marks_for
from viz.drawlist.marks.kinds import Mark
from viz.drawlist.states import CODE, STATE_CODES, State, as_ids, node_views, shape_codes, tree_order, volume_codes
from viz.drawlist.volume_rows import VolumeRows, volume_items
from viz.drawlist.tree import TreeModel, tree_model

__all__ = ["State", "STATE_CODES", "LEGEND", "ShapeItem", "VolumeItem", "PlaneItem", "RayItem", "DrawList",
           "draw_list", "node_views", "default_camera", "step_counter"]


#: A label for every state, in :class:`State` order; a lesson's legend lists those it uses
#: (:func:`viz.drawlist.states.states_used`).
LEGEND = [(State.UNTESTED, "untested"), (State.TESTING, "being tested"), (State.CURRENT, "current node"),
          (State.PATH, "path to it"), (State.VISITED, "visited (trail)"), (State.PENDING, "pending (deferred)"),
          (State.PRUNED, "pruned (early exit)"), (State.SKIPPED, "skipped"), (State.MISSED, "tested, missed"),
          (State.HIT, "hit"), (State.CLOSEST, "closest shape so far")]


@dataclass
class ShapeItem:
    """A primitive: its geometry (``Primitive.to_dict()``), label and state."""

    index: int
    label: str
    geometry: dict
    state: State
    best: bool = False
    label_at: tuple[float, ...] = ()


@dataclass(frozen=True)
class VolumeItem:
    """A box (BVH, octree, k-d region), a grid cell, or a BSP region.

    Frozen: a node's item in one state is made once and shared by every step
    that shows it so (:func:`viz.drawlist.states.volume_items`); make a changed
    copy with ``dataclasses.replace``.
    """

    node: int
    name: str
    lo: tuple[float, ...]
    hi: tuple[float, ...]
    depth: int
    state: State
    leaf: bool
    pending: bool = False
    polygon: list[tuple[float, float]] | None = None   # a BSP region's corners (2D)


@dataclass
class PlaneItem:
    """A split line (2D) with the arrow on its "right" side, clipped to the view."""

    node: int
    name: str
    a: tuple[float, ...]
    b: tuple[float, ...]
    arrow_from: tuple[float, ...]
    arrow_to: tuple[float, ...]
    state: State


@dataclass
class RayItem:
    """The ray (clipped to the view), the part under test, and the best hit."""

    origin: tuple[float, ...]
    end: tuple[float, ...]
    part: tuple[tuple[float, ...], tuple[float, ...]] | None
    hit: tuple[float, ...] | None
    point_query: bool = False


@dataclass
class DrawList:
    """Everything one frame shows."""

    dim: int
    view: AABB
    shapes: list[ShapeItem]
    #: The boxes, cells and regions, in node order; a big 3D tree's as :class:`VolumeRows` (made when read).
    volumes: list[VolumeItem] | VolumeRows
    planes: list[PlaneItem]
    ray: RayItem | None
    title: str
    narration: str
    caption: str
    step: int
    steps: int
    #: "step k / n" in the slide's steps, as ``rayviz trace`` numbers them; a
    #: bookkeeping step after key step k reads "step k.1 / n", "k.2" ...
    counter: str = ""
    legend: list[tuple[State, str]] = field(default_factory=lambda: list(LEGEND))
    counters: dict[str, int] = field(default_factory=dict)
    #: True when the volumes partition space (grid, octree, k-d, BSP cells)
    #: rather than bound groups of shapes (BVH boxes).
    tiles_space: bool = False
    #: 3D only: every triangle's corners, ``(m, 3, 3)``, and its state code
    #: (index into ``STATE_CODES``); triangles are not listed in ``shapes``.
    triangles: np.ndarray | None = None
    triangle_states: np.ndarray | None = None
    #: 3D only: the view's camera (a lesson's camera, or a default view).
    camera: Camera | None = None
    #: No title, legend, narration or caption: the drawing fills the frame
    #: (the viewer's compare panes, which show those as text beside it).
    compact: bool = False
    #: 3D: how the boxes off the ray's way (untested, skipped) are drawn: ``"faint"`` or ``"hidden"``.
    quiet_boxes: str = "faint"
    #: The structure's tree at this step (:mod:`viz.drawlist.tree`); ``None`` for the naive loop.
    tree: "TreeModel | None" = None
    #: The picture's annotations in world space (n, d, p0, v, t; v1..v3 and α, β, γ; bv_t; ε; the image):
    #: :func:`viz.drawlist.marks.marks_for`, placed in pixels by :func:`viz.drawlist.marks.mark_glyphs`.
    marks: list[Mark] = field(default_factory=list)
    #: Labels and strokes this much larger than at 1080p (0: the layout's default; small multiples set it).
    zoom: float = 0.0
    #: The slide's layout (:data:`viz.drawlist.layout.LAYOUTS`); the frame's aspect comes from its size.
    layout: str = "slide"
    #: The traversal's pseudocode, the line this step stands on (1-based, or None) and the
    #: lines that are not the slide's own (added to make the code complete).
    code: tuple[str, ...] = ()
    code_line: int | None = None
    code_added: frozenset[int] = frozenset()

    # A draw list is not changed once made: what every 3D frame of it asks is computed once.

    @cached_property
    def triangle_extremes(self) -> np.ndarray | None:
        """3D: the least and greatest corner coordinates of ``triangles``, ``(2, 3)`` (None without any)."""
        if self.triangles is None or not len(self.triangles):
            return None
        corners = np.asarray(self.triangles, dtype=np.float64).reshape(-1, 3)
        return np.stack([corners.min(axis=0), corners.max(axis=0)])

    @property
    def fills(self) -> frozenset[int]:
        """2D: the nodes whose fill is painted, no two overlapping (:func:`viz.drawlist.fills.filled_nodes`).

        Computed on each call (a painter asks once per frame): a copy of the draw
        list with other volumes gets its own.
        """
        from viz.drawlist.fills import filled_nodes

        return filled_nodes(self.volumes) if self.dim == 2 else frozenset()

    @cached_property
    def shown_volumes(self) -> list[VolumeItem]:
        """3D: the boxes a frame draws: all of ``volumes`` (the quiet ones faint), or, when
        ``quiet_boxes`` is ``"hidden"`` or the tree is big, those the ray touched and the root.

        ``volumes`` already holds only the boxes within the structure tree's depth
        filter (``AppState.drawlist``).  A big tree's ``volumes`` are :class:`VolumeRows`:
        only the boxes drawn are made.
        """
        if len(self.volumes) <= style.MAX_3D_QUIET_BOXES and self.quiet_boxes != "hidden":
            return self.volumes
        if isinstance(self.volumes, VolumeRows):
            rows = self.volumes
            quiet = (rows.codes == CODE[State.UNTESTED]) | (rows.codes == CODE[State.SKIPPED])
            return rows.picked((rows.depths == 0) | ~quiet)
        untested, skipped = State.UNTESTED, State.SKIPPED   # (identity: an enum's == is slow over 200k boxes)
        return [v for v in self.volumes if v.depth == 0 or (v.state is not untested and v.state is not skipped)]


def default_camera(view: AABB) -> Camera:
    """A camera looking at the middle of ``view`` from the front, above and right."""
    center = view.center
    radius = float(np.linalg.norm(view.extent)) / 2 or 1.0
    eye = center + radius * np.array([1.2, 0.9, 2.2])
    return Camera(_t(eye), _t(center), (0.0, 1.0, 0.0), 40.0)


def _t(values: object) -> tuple[float, ...]:
    """A point as a tuple of Python floats."""
    return tuple(float(x) for x in values)  # type: ignore[union-attr]


def _view_box(scene: Scene, trace: Trace) -> AABB:
    box = scene.bounds if len(scene) else AABB(np.zeros(scene.dim), np.ones(scene.dim))
    points = [box.lo, box.hi]
    if trace.ray is not None:
        points.append(trace.ray.origin)
    if trace.point is not None:
        points.append(np.asarray(trace.point, dtype=float))
    box = AABB.of_points(points)
    margin = 0.08 * max(float(np.max(box.extent)), 1e-9)
    return box.padded(margin)


def _clip_line(point: np.ndarray, direction: np.ndarray, box: AABB) -> tuple[float, float] | None:
    """The parameter range of ``point + s * direction`` inside ``box`` (2D)."""
    s0, s1 = -math.inf, math.inf
    for axis in range(2):
        if direction[axis] == 0:
            if not box.lo[axis] <= point[axis] <= box.hi[axis]:
                return None
            continue
        a = (box.lo[axis] - point[axis]) / direction[axis]
        b = (box.hi[axis] - point[axis]) / direction[axis]
        s0, s1 = max(s0, min(a, b)), min(s1, max(a, b))
    return (s0, s1) if s0 <= s1 else None


def _planes(structure: Structure, view: AABB, codes: np.ndarray) -> list[PlaneItem]:
    items = []
    if structure.scene.dim != 2:
        return items
    for node in node_views(structure):
        if node.plane is None:
            continue
        n = node.plane.normal / float(np.linalg.norm(node.plane.normal))
        foot = n * (node.plane.d / float(np.linalg.norm(node.plane.normal)))
        along = np.array([-n[1], n[0]])
        region = node.bounds if node.bounds is not None else view
        clip = _clip_line(foot, along, region) or _clip_line(foot, along, view)
        if clip is None:
            continue
        a, b = foot + clip[0] * along, foot + clip[1] * along
        middle = (a + b) / 2
        arrow = 0.06 * float(np.max(view.extent))
        items.append(PlaneItem(node.id, node.name, _t(a), _t(b), _t(middle),
                               _t(middle + arrow * n), STATE_CODES[int(codes[node.id])]))
    return items


def draw_list(scene: Scene, structure: Structure, trace: Trace, step: int, title: str = "",
              caption: str = "", camera: Camera | None = None, max_depth: int | None = None) -> DrawList:
    """The frame of ``trace`` at event ``step`` (0-based; clamped to the trace).

    ``max_depth`` leaves out the boxes, cells and planes deeper than that (the
    viewer's depth filter).
    """
    step = max(0, min(step, len(trace.events) - 1))
    event = trace.events[step]
    view = _view_box(scene, trace)
    nodes = node_views(structure)
    volume_states = volume_codes(structure, event)
    shape_states = shape_codes(structure, event)
    keep = structure.node_has_box.copy()
    built: set[int] | None = None
    if trace.ray is None and trace.point is None:  # a build, node by node: show what exists so far
        built = {e.node for e in trace.events[: step + 1] if e.node is not None}
        shown = np.zeros(len(nodes), dtype=bool)
        shown[as_ids(built)] = True
        keep &= shown
        volume_states[:] = CODE[State.UNTESTED]
        shape_states[:] = CODE[State.UNTESTED]   # nothing is tested by a build, nor skipped at its end
        if event.node is not None:
            volume_states[event.node] = CODE[State.TESTING]
            shape_states[tree_order(structure).subtree_prims(event.node)] = CODE[State.TESTING]
    if max_depth is not None:
        keep &= structure.node_depths <= max_depth
    best = event.best[1] if event.best is not None else None
    triangles = triangle_states = None
    if scene.dim == 3:
        is_triangle = scene.is_triangle
        triangles = scene.triangles
        triangle_states = shape_states[is_triangle].astype(np.int8)
        listed = [int(i) for i in np.flatnonzero(~is_triangle)]
    else:
        listed = list(range(len(scene)))
    shapes = [ShapeItem(i, scene[i].label or "", scene[i].to_dict(), STATE_CODES[int(shape_states[i])], best == i,
                        _t(scene[i].centroid())) for i in listed]
    boxes, names, depths, leaves = structure.node_boxes, structure.node_names, structure.node_depths, \
        structure.node_leaves   # by node id (a big tree's node views are not made for this)

    def item(node_id: int, state: State, pending: bool) -> VolumeItem:
        lo, hi, polygon = boxes[node_id]
        return VolumeItem(node_id, names[node_id], lo, hi, int(depths[node_id]), state, bool(leaves[node_id]),
                          pending, polygon)

    done = event.kind is EventKind.DONE   # what still waited was not needed: no pending mark at "Done"
    lazy = scene.dim == 3 and int(np.count_nonzero(keep)) > style.MAX_3D_QUIET_BOXES   # a frame draws few of them
    volumes = volume_items(structure, volume_states, keep, set() if done else set(event.pending), item, lazy)
    ray_item = None
    if trace.ray is not None and event.data.get("ray", trace.ray) is not None:   # an image: no ray before the first
        ray = Ray.from_dict(event.data["ray"]) if event.data.get("ray") else trace.ray   # ...then each pixel's own
        far = view.intersect(ray)
        t_end = far[1] if far is not None and math.isfinite(far[1]) else ray.t_min + float(np.max(view.extent))
        t_end = min(t_end, ray.t_max)
        if done and event.best is not None:   # the answer: the ray ends at its closest hit
            t_end = min(t_end, max(event.best[0], ray.t_min))
        part = None
        if event.t_range is not None and event.kind != "setup":
            t0, t1 = event.t_range
            t1 = min(t1, t_end)
            if t1 >= t0:
                part = (_t(ray.at(max(t0, ray.t_min))), _t(ray.at(t1)))
        hit = _t(ray.at(event.best[0])) if event.best is not None and event.kind != "setup" else None
        ray_item = RayItem(_t(ray.at(ray.t_min)), _t(ray.at(t_end)), part, hit)
    elif trace.point is not None:
        p = tuple(float(x) for x in trace.point)
        ray_item = RayItem(p, p, None, p if event.best is not None else None, point_query=True)
    planes = [p for p in _planes(structure, view, volume_states) if (built is None or p.node in built)
              and (max_depth is None or nodes[p.node].depth <= max_depth)]
    return DrawList(scene.dim, view, shapes, volumes, planes, ray_item,
                    title, event.narration, caption, step, len(trace.events), step_counter(trace, step),
                    counters=_counters_at(trace, step), tiles_space=structure.kind in ("grid", "octree", "kdtree", "bsp"),
                    triangles=triangles, triangle_states=triangle_states,
                    camera=(camera or default_camera(view)) if scene.dim == 3 else None,
                    tree=tree_model(structure, event, volume_states, built),
                    marks=marks_for(scene, structure, trace, step),
                    code=tuple(trace.pseudocode), code_line=event.line if trace.pseudocode else None,
                    code_added=frozenset(trace.added_lines))


def step_counter(trace: Trace, step: int) -> str:
    """``"setup"`` for the setup frame (step 0), ``"step k / n"`` over the key steps
    after it, ``"step k.j / n"`` for the j-th bookkeeping step after key step k."""
    from raycaster.events import EventKind

    if trace.events[step].kind is EventKind.SETUP:
        return "setup"
    keys = [k for k, e in enumerate(trace.events) if e.key and e.kind is not EventKind.SETUP]
    if not keys:
        return f"step {step} / {len(trace.events) - 1}"
    done = [k for k in keys if k <= step]
    if trace.events[step].key:
        return f"step {len(done)} / {len(keys)}"
    since = step - (done[-1] if done else 0)
    return f"step {len(done)}.{since} / {len(keys)}"


def _counters_at(trace: Trace, step: int) -> dict[str, int]:
    from raycaster.events import Counters

    return Counters.of_events(trace.events[: step + 1]).to_dict()
