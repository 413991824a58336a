"""Space partition: the binary space partition (BSP) tree.

We recursively partition space by arbitrarily aligned planes (lines in 2D);
the leaves store shapes.  The planes are either given, numbered 1, 2, 3 ...
as on the slides (the "right" side is where the normal points), or chosen
from the shapes' own supporting lines/planes.

Two queries, as in the lecture:

- Example 1, a point query: recursively test what side we are on.
- Examples 2 and 3, a ray query (``RayTreeIntersect``): recursively split
  the ray and test both halves, testing the back part first.  Stop once you
  hit something inside the cell.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from raycaster.events import NO_RECORDER, NullRecorder, Recorder
from raycaster.geometry import Plane, Ray, as_point
from raycaster.primitives import Circle, Sphere
from raycaster.hit import Hit, closer
from raycaster.narration import Script, Words, fmt
from raycaster.structures.base import SHARED_WORDS, NodeView, Structure, register, thickness
from raycaster.structures.bsp_build import BSPNode, parse_planes, point_side, region_polygon, shape_points
from raycaster.structures.bsp_partition import BSPPartition
from raycaster.structures.params import Param
from raycaster.trace import Trace

LABELED_RAY_PSEUDOCODE = (
    ("enter", "Intersection RayTreeIntersect( Ray ray< 3 > , Node node )"),
    "{",
    ("leaf", "    if ( Node is a leaf ) return intersection of closest primitive in cell, or NULL if none"),
    "    else",
    "    {",
    "        // Find splitting plane and near and far children",
    "        near_child = child of node that contains the start ( r(-∞) )",
    "        far_child = other child of node",
    "",
    "        // Recurse down near child first",
    ("near", "        isect = RayTreeIntersect( ray , near_child )"),
    ("found", "        if( isect ) return isect    // If there's a hit, we are done"),
    "",
    "        // If there is no hit, test the far child",
    ("far", "        return RayTreeIntersect( ray , far_child )"),
    "    }",
    "}",
)

LABELED_POINT_PSEUDOCODE = (
    ("enter", "Shape PointTreeIntersect( Point p , Node node )"),
    "{",
    ("leaf", "    if( node is a leaf ) return the shape in the cell that contains p, or NULL if none"),
    "    // Recursively test what side we are on",
    ("right", "    if( Φ_node( p ) > 0 ) return PointTreeIntersect( p , node.right )"),
    ("left", "    else                 return PointTreeIntersect( p , node.left )"),
    "}",
)

OTHER = {"left": "right", "right": "left"}

#: The deepest automatic build (each level may cut shapes in two), and the most
#: shapes a leaf may hold.
MAX_DEPTH = 32
MAX_PRIMS = 1_000_000


def _missed_words(of: "BSP", node: int, outside: list[tuple[str, float]], **_: object) -> str:
    """``"Missed A and B. Recurse!"``, saying which hits lay outside the cell."""
    bsp = of
    if not outside:
        return f"Missed {bsp._labels(node)}. Recurse!"
    if len(bsp._nodes[node].primitives) == 1:
        why = [f"its hit at t = {fmt(t)} is outside this cell" for _, t in outside]
    else:
        why = [f"{name}'s hit at t = {fmt(t)} is outside this cell" for name, t in outside]
    return f"Missed {bsp._labels(node)} in this cell ({'; '.join(why)}). Recurse!"


def _side_words(of: "BSP", node: int, side: str, child: int, **_: object) -> str:
    """``"Left of 1 (root) → 2"``: the side the point is on, and where that leads."""
    bsp = of
    target = bsp._nodes[child]
    goal = (str(target.number) if target.plane is not None
            else f"Test {bsp._labels(child)}" if target.primitives else "empty cell")
    return f"{side.capitalize()} of {bsp._nodes[node].number}{' (root)' if node == 0 else ''} → {goal}"


#: The words of the BSP tree's steps (ray and point queries), by name.
WORDS: dict[str, Words] = {
    "enter": lambda of, node, **_: (f"Enter node {of._nodes[node].number}" if of._nodes[node].plane is not None
                                    else f"Enter the cell {of.node_name(node)}"),
    "back": "Test back ({side})",
    "no_back": "No back ({side}). Recurse!",
    "front": "Test front ({side})",
    "no_front": "No front ({side}).",
    "empty": "Empty cell. Recurse!",
    "shape_outside": "Test shape {name}: hit at t = {t}, outside this cell",
    "missed_all": _missed_words,
    "inside_cell": "{label} is hit at t = {t}, inside this cell",
    "side": _side_words,
    "point_on": "Test shape {name}: the point is on it",
    "point_missed_all": lambda of, node, **_: f"Missed {of._labels(node)}. No intersection!",
    "empty_cell": "Empty cell. No intersection!",
}

RAY_SCRIPT = Script.of(LABELED_RAY_PSEUDOCODE, SHARED_WORDS, WORDS)
#: The slides give the point query only as "Recursively test what side we are on" (line 4): the rest is added.
POINT_SCRIPT = Script.of(LABELED_POINT_PSEUDOCODE, SHARED_WORDS, WORDS, added=(1, 2, 3, 5, 6, 7))
RAY_PSEUDOCODE = RAY_SCRIPT.pseudocode
POINT_PSEUDOCODE = POINT_SCRIPT.pseudocode


@register
class BSP(BSPPartition, Structure):
    """Binary space partition tree.

    Parameters
    ----------
    scene : Scene
    planes : list of dict, optional
        The numbered planes (see :func:`~raycaster.structures.bsp_build.parse_planes`);
        when omitted, planes are chosen from the shapes' supporting lines/planes.
    max_prims : int
        A region with more shapes is split further (automatic build only).
    max_depth : int
        Deepest split (automatic build only).
    """

    kind = "bsp"
    pseudocode = RAY_PSEUDOCODE
    parameters = (
        Param("planes", "planes", None, "The numbered planes given by hand; None: chosen from the shapes."),
        Param("max_prims", "int", 1, "A region with more shapes is split further (automatic build only).",
              minimum=1, maximum=MAX_PRIMS),
        Param("max_depth", "int", 12, "Deepest split (automatic build only).", minimum=0, maximum=MAX_DEPTH),
    )
    variants = ({}, {"max_prims": 2}, {"max_depth": 2})
    #: Sort a node's shapes to a plane's sides all at once (:class:`~raycaster.structures.bsp_split.Packed`,
    #: the same lists) in scenes of at least ``fast_build_from`` shapes (the lessons' smaller
    #: ones never wait for numba to compile); ``False``: shape by shape, as :meth:`_split_items` reads.
    fast_build = True
    fast_build_from = 256

    def __init__(self, scene: Any, **params: Any) -> None:
        super().__init__(scene, **params)
        self.max_prims, self.max_depth = int(self.params["max_prims"]), int(self.params["max_depth"])
        # The slide's thickness, and the rounding of Phi(p) = <p, n> - d far from the
        # origin (a few ulps of the coordinates): a shape that close to a plane is on both sides.
        magnitude = float(np.max(np.abs([scene.bounds.lo, scene.bounds.hi]))) if len(scene) else 1.0
        self._pad = max(thickness(scene), 16 * float(np.spacing(magnitude)))
        items = [(i, shape_points(scene[i])) for i in range(len(scene))]
        self._candidates: dict[int, list[Plane]] = {}
        self._fast = self.fast_build and len(scene) >= self.fast_build_from
        self._slabs: dict[bytes, tuple[float, float]] = {}
        self._is_ball = np.array([isinstance(shape, (Circle, Sphere)) for shape in scene], dtype=bool)
        self._nodes: list[BSPNode] = [BSPNode(depth=0)]
        if self.params["planes"] is not None:
            self._build_given(parse_planes(self.params["planes"], scene.dim), items)
        else:
            self._build_auto(items)

    # What a viewer or lesson reads -------------------------------------------

    def nodes(self) -> list[NodeView]:
        views = []
        box = self.scene.bounds.padded(0.1 * self.scene.scale()) if len(self.scene) else None
        for i, node in enumerate(self._nodes):
            bounds = None
            if self.scene.dim == 2 and box is not None:
                polygon = region_polygon(node.region, box)
                if len(polygon):
                    bounds = type(box).of_points(polygon)
            children = tuple(c for c in (node.left, node.right) if c is not None)
            views.append(NodeView(i, self.node_name(i), node.depth, bounds, children,
                                  tuple(node.primitives), node.parent, node.plane))
        return views

    def node_name(self, node_id: int) -> str:
        """Plane nodes by number ("2"); leaves by place ("right of 4")."""
        node = self._nodes[node_id]
        if node.plane is not None:
            return str(node.number)
        if node.parent is None:
            return "root cell"
        return f"{node.side} of {self._nodes[node.parent].number}"

    def region(self, node_id: int, box: Any = None) -> np.ndarray:
        """A 2D node's region as polygon corners, clipped to ``box`` (default:
        the scene bounds with a margin) — what a viewer fills."""
        box = box or self.scene.bounds.padded(0.1 * self.scene.scale())
        return region_polygon(self._nodes[node_id].region, box)

    def _labels(self, node_id: int) -> str:
        labels = [self.scene[i].name() for i in self._nodes[node_id].primitives]
        return labels[0] if len(labels) == 1 else ", ".join(labels[:-1]) + " and " + labels[-1] if labels else ""

    # Ray query: RayTreeIntersect -------------------------------------------

    def intersect(self, ray: Ray, recorder: NullRecorder = NO_RECORDER) -> Hit | None:
        self.check_ray(ray)
        rec = recorder.follow(RAY_SCRIPT, self)
        hit = self._ray_tree(ray, 0, ray.t_min, ray.t_max, rec)
        return self.finish(hit, rec, line="found" if hit else "far")

    def _ray_tree(self, ray: Ray, node_id: int, t0: float, t1: float, rec: NullRecorder) -> Hit | None:
        node = self._nodes[node_id]
        rec.node_enter("enter", line="enter", node=node_id, t_range=(t0, t1), key=False)
        if node.plane is None:                                   # if ( Node is a leaf )
            return self._leaf(ray, node_id, t0, t1, rec)
        # near_child = child of node that contains the start r(-inf)
        denominator = float(np.dot(ray.direction, node.plane.normal))
        t_star = node.plane.intersect_t(ray)
        if t_star is None:  # parallel: the whole line lies on the origin's side
            near_side, t_star = point_side(node.plane, ray.origin), math.inf
        else:
            near_side = "left" if denominator > 0 else "right"
        far_side = OTHER[near_side]                              # far_child = other child of node
        near, far = getattr(node, near_side), getattr(node, far_side)
        back = (t0, min(t1, t_star)) if t_star > t0 else None    # r(t), t in (-inf, t*)
        front = (max(t0, t_star), t1) if t_star < t1 else None   # r(t), t in (t*, inf)
        if back is not None and front is not None:
            rec.defer(far)
        rec.split("back" if back else "no_back", line="near", node=node_id,
                  t_range=back or (t0, t1), part="back", side=near_side, t_split=t_star,
                  child=near if back else None)
        if back is not None:
            isect = self._ray_tree(ray, near, back[0], back[1], rec)   # isect = RayTreeIntersect( ray , near_child )
            if isect is not None:                                       # if( isect ) return isect
                return isect
        rec.split("front" if front else "no_front", line="far", node=node_id,
                  t_range=front or (t0, t1), part="front", side=far_side, t_split=t_star,
                  child=far if front else None)
        if front is None:
            return None
        return self._ray_tree(ray, far, front[0], front[1], rec)       # return RayTreeIntersect( ray , far_child )

    def _leaf(self, ray: Ray, node_id: int, t0: float, t1: float, rec: NullRecorder) -> Hit | None:
        """Intersection of the closest primitive in the cell, or ``None`` if none."""
        shapes = self._nodes[node_id].primitives
        if not shapes:
            rec.split("empty", None, line="leaf", node=node_id, t_range=(t0, t1), part="leaf", side=None,
                      t_split=None, child=None)
            return None
        best: Hit | None = None
        outside: list[tuple[str, float]] = []                   # (shape, t) of the hits beyond the cell
        for k, index in enumerate(shapes):
            primitive = self.scene[index]
            found = primitive.intersect(ray)
            hit = Hit.of(found, index, primitive.label) if found is not None else None
            t = hit.t if hit is not None else None
            inside = t is not None and t0 <= t <= t1
            if t is not None and not inside:
                outside.append((primitive.name(), t))
            if inside and closer(t, index, best):  # type: ignore[arg-type]
                best = hit
            last_miss = k == len(shapes) - 1 and best is None
            words = ("missed_all" if last_miss else "shape_hit" if inside
                     else "shape_missed" if t is None else "shape_outside")
            rec.prim_test(words, {"outside": outside} if last_miss else None, line="leaf", node=node_id,
                          primitive=index, t_range=(t0, t1), key=last_miss, t=t, inside=inside)
        if best is not None:
            self.record_best(best, rec, line="leaf", node=node_id, key=False, words="inside_cell")
        return best

    # Point query (Example 1) -----------------------------------------------

    def locate(self, point: ArrayLike, recorder: NullRecorder = NO_RECORDER) -> Hit | None:
        """Example 1: the shape containing ``point``, found by recursively
        testing which side of each plane the point is on."""
        p = as_point(point, "query point")
        if len(self.scene) and p.shape[0] != self.scene.dim:
            raise ValueError(f"a {p.shape[0]}D point cannot be located in a {self.scene.dim}D scene")
        rec = recorder.follow(POINT_SCRIPT, self)
        node_id = 0
        while self._nodes[node_id].plane is not None:
            node = self._nodes[node_id]
            rec.node_enter("enter", line="enter", node=node_id, key=False)
            side = point_side(node.plane, p)  # type: ignore[arg-type]
            child = getattr(node, side)                          # if( Φ_node( p ) > 0 ) ... else ...
            rec.side_test("side", line=side, node=node_id, side=side, phi=node.plane.phi(p),  # type: ignore[union-attr]
                          child=child)
            node_id = child
        rec.node_enter("enter", line="leaf", node=node_id, key=False)
        found: Hit | None = None
        shapes = self._nodes[node_id].primitives
        for index in shapes:                                     # the shape in the cell that contains p
            inside = self.scene[index].contains_point(p, tolerance=self._pad)
            rec.prim_test("point_on" if inside else "shape_missed", line="leaf", node=node_id, primitive=index,
                          key=False, t=0.0 if inside else None)
            if inside and found is None:
                found = Hit(0.0, index, p, np.zeros_like(p), None, self.scene[index].label)
                self.record_best(found, rec, line="leaf", node=node_id, key=False)
        words = None if found else "point_missed_all" if shapes else "empty_cell"
        return self.finish(found, rec, line="leaf", words=words, say={"node": node_id})

    def trace_point(self, point: ArrayLike) -> Trace:
        """Run :meth:`locate` with a recorder and return the whole trace."""
        recorder = Recorder()
        recorder.setup(self.setup_narration())
        hit = self.locate(point, recorder)
        return Trace(self.kind, dict(self.params), recorder.events, hit, recorder.counters,
                     point=[float(x) for x in as_point(point)], pseudocode=POINT_PSEUDOCODE,
                     added_lines=POINT_SCRIPT.added)
