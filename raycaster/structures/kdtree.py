"""The k-d tree of the lecture: alternate between splitting along the coordinate
axes until (at most) one shape per region.

Shapes are not split: a shape that straddles a plane belongs to both sides
(listed conservatively, by ``overlaps_box`` on the padded child regions).
The splitting planes are axis-aligned; the "right" child is the side
``p[axis] >= position``, the side the plane's normal (the slide's arrow) points to.

A ray walks the tree near to far, as in the lecture's ``RayTreeIntersect``:
split the ray's interval ``[t0, t1]`` at the plane, recurse down the near
child first (the ray's *back* part, before the plane), and test the far child
(its *front*) only if no hit lies before the plane.  A split event's ``side``
is the side visited first, ``near`` the near side, ``visit`` the sides visited.
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np

from raycaster.events import NO_RECORDER, NullRecorder
from raycaster.geometry import Plane, Ray
from raycaster.hit import Hit, closer
from raycaster.narration import AXES, Script, Words, fmt, names
from raycaster.scene import Scene
from raycaster.structures import kd_build
from raycaster.structures.base import SHARED_WORDS, NodeView, Structure, register, thickness
from raycaster.structures.kdtree_build import BuildStep, KdBuild, _Node
from raycaster.structures.kdtree_given import parse_splits
from raycaster.structures.params import Param

OTHER = {"left": "right", "right": "left"}
#: The largest ``max_depth`` accepted (a tree has at most ``2 ** (max_depth + 1)`` nodes).
MAX_DEPTH_LIMIT = 32
#: The most shapes a leaf may hold (more than any lesson's scene).
MAX_PRIMS = 1_000_000

#: The planes' normals, by dimension and axis.
AXIS_NORMALS = {2: np.eye(2), 3: np.eye(3)}


def axis_plane(dim: int, axis: int, position: float) -> Plane:
    """The plane ``p[axis] = position``, as ``Plane(AXIS_NORMALS[dim][axis], position)`` makes it.

    Its normal is a unit axis, so the checks of ``Plane.__post_init__`` (a finite,
    non-zero normal: a few microseconds each) are skipped; a big mesh's tree has
    a hundred thousand of these planes."""
    plane = object.__new__(Plane)
    object.__setattr__(plane, "normal", AXIS_NORMALS[dim][axis].copy())
    object.__setattr__(plane, "d", float(position))
    return plane

LABELED_PSEUDOCODE = (
    "Intersection FindIntersection( Ray< 3 > ray , KdTree tree )",
    "{",
    "    { min_t , first_shape } = { ∞ , NULL }",
    ("root_test", "    { t0 , t1 } = intersect( ray , tree.root.region )     // Test the root region"),
    ("missed", "    if( no intersection ) return { ∞ , NULL }"),
    "    RayTreeIntersect( ray , tree.root , t0 , t1 )",
    ("return", "    return { min_t , first_shape }"),
    "}",
    "",
    ("enter", "void RayTreeIntersect( Ray< 3 > ray , KdNode node , float t0 , float t1 )"),
    "{",
    "    if( node is a leaf )",
    "    {",
    "        foreach shape in node                              // Test the leaf's shapes",
    "        {",
    ("intersect", "            t = Intersect( ray , shape )"),
    ("closer", "            if( t < min_t ) { min_t , first_shape } = { t , shape }"),
    "        }",
    "        return",
    "    }",
    "    if( ray.v[ node.axis ] == 0 )                           // Parallel: never crosses",
    ("parallel", "        return RayTreeIntersect( ray , child containing ray.p0 , t0 , t1 )"),
    "    t_split = ( node.position - ray.p0[ node.axis ] ) / ray.v[ node.axis ]",
    "    near_child = child of node that contains the start ( r(-∞) )",
    "    far_child = other child of node",
    ("near_only", "    if( t_split >= t1 ) return RayTreeIntersect( ray , near_child , t0 , t1 )"),
    ("far_only", "    if( t_split <= t0 ) return RayTreeIntersect( ray , far_child , t0 , t1 )"),
    ("near_first", "    RayTreeIntersect( ray , near_child , t0 , t_split )     // Recurse down near child first"),
    ("before_plane", "    if( min_t <= t_split ) return                          // A hit before the plane: done"),
    "    RayTreeIntersect( ray , far_child , t_split , t1 )      // Otherwise test the far child",
    "}",
)


def enter_words(of: "KdTree", node: int, t_range: tuple[float, float], **_: Any) -> str:
    """``"Enter leaf 4 (B, C), t from 1 to 2"``."""
    kd_node = of._nodes[node]
    what = (f"leaf {node + 1} ({names(of.scene, kd_node.primitives, 'no shapes')})" if kd_node.is_leaf
            else f"node {node + 1}")
    return f"Enter {what}, t from {fmt(t_range[0])} to {fmt(t_range[1])}"


def split_words(how: str) -> Callable[..., str]:
    """The words of a split step: ``"Split at x = 2: "`` and ``how``, formatted with the
    split's values (``t_split``, ``t0``, ``t1``, the ``near`` and ``far`` sides).

    As in the BSP lessons, the part of the ray before the plane is its *back*,
    in the near child; the part after it its *front*, in the far child."""
    def words(of: "KdTree", node: int, t_range: tuple[float, float], t_split: float | None, side: str,
              near: str | None = None, **_: Any) -> str:
        kd_node = of._nodes[node]
        near = near if t_split is not None else None
        values = {"t_split": t_split, "t0": t_range[0], "t1": t_range[1], "side": side, "near": near,
                  "far": None if near is None else OTHER[near]}
        text = how.format(**{k: fmt(v) if isinstance(v, float) else v for k, v in values.items()})
        return f"Split at {AXES[kd_node.axis]} = {fmt(kd_node.position)}: {text}"
    return words


#: The words of the k-d tree's steps, by name.
WORDS: dict[str, Words] = {
    "root_hit": lambda t_range, **_: f"Test the root region: t from {fmt(t_range[0])} to {fmt(t_range[1])}",
    "root_missed": "Test the root region: missed",
    "missed_root": "Missed the root region. No intersection!",
    "enter": enter_words,
    "parallel": split_words("the ray is parallel to it, test only the {side}"),
    "near_only": split_words("the ray crosses it at t = {t_split}, after t1 = {t1}: only back ({near})"),
    "far_only": split_words("the ray crosses it at t = {t_split}, before t0 = {t0}: only front ({far})"),
    "near_first": split_words("test back ({near}) first, then front ({far})"),
    "before_plane": "Intersection with {label} at t = {t} is before the plane: skip front ({far})",
    "before_plane_reason": "min_t = {t} <= t_split = {t_split}",
}

SCRIPT = Script.of(LABELED_PSEUDOCODE, SHARED_WORDS, WORDS, added="all")   # the slides do not give this code
PSEUDOCODE = SCRIPT.pseudocode


@register
class KdTree(KdBuild, Structure):
    """The lecture's k-d tree: axis-aligned splits, shapes in every region they touch.

    Parameters
    ----------
    scene : Scene
    max_prims : int
        A region with at most this many shapes is a leaf (the slide's "one shape per region").
    max_depth : int
        No split below this depth (0 to 32).
    split : {"median", "sah"}
        ``"median"``: the axis alternates with depth (``axis = depth % dim``, the
        next axis if that one separates nothing), the plane at the median of the
        shapes' centroids (halfway between the two middle ones, so with an odd
        count the middle shape is not cut).  ``"sah"``: every axis, candidate
        planes between the shapes' bound edges, priced by the surface area heuristic
        ``1 + (SA_left N_left + SA_right N_right) / SA_node`` against ``N`` for a leaf.
    splits : list of dict or None
        The splits given by hand (a lesson's, or one a student built in the viewer),
        numbered from 1 as in the BSP lessons: ``{axis = "x", at = 2.0}`` cuts the
        root; each later one cuts the ``side`` (``"left"`` or ``"right"``) of an
        earlier split ``parent``; an empty side is a leaf.  ``[]``: the root alone.
        Given, ``max_prims``, ``max_depth`` and ``split`` are not used.

    Raises
    ------
    ValueError
        On a bad parameter value; the message names the parameter.
    """

    kind = "kdtree"
    pseudocode = PSEUDOCODE
    added_lines = SCRIPT.added
    parameters = (
        Param("max_prims", "int", 1, "A region with at most this many shapes is a leaf.",
              minimum=1, maximum=MAX_PRIMS),
        Param("max_depth", "int", 16, "No split below this depth.", minimum=0, maximum=MAX_DEPTH_LIMIT),
        Param("split", "choice", "median", "Median of the centroids on alternating axes, or the SAH.",
              choices=("median", "sah")),
        Param("splits", "splits", None, "The splits given by hand; None: chosen by the build."),
    )
    variants = ({}, {"max_prims": 2}, {"max_depth": 2}, {"split": "sah"},
                {"split": "sah", "max_prims": 2})
    #: Build 3D triangle and sphere scenes of at least ``fast_build_from`` shapes with the
    #: compiled loop of :mod:`~raycaster.structures.kd_build` (the same tree; smaller scenes,
    #: the lessons', build quickly by :meth:`_build` and never wait for numba to compile);
    #: ``False``: always :meth:`_build`.
    fast_build = True
    fast_build_from = 256

    def __init__(self, scene: Scene, **params: Any) -> None:
        super().__init__(scene, **params)
        self.max_prims, self.max_depth = int(self.params["max_prims"]), int(self.params["max_depth"])
        self.split: str = self.params["split"]
        self.pad = thickness(scene)
        count = len(scene)
        self._lo, self._hi, self._centroids = scene.box_lo, scene.box_hi, scene.centroids
        self._nodes: list[_Node] = []
        given = self.params["splits"]
        self.given = None if given is None else parse_splits(given, scene.dim)
        root = scene.bounds.padded(self.pad)
        if (self.given is None and self.fast_build and count >= self.fast_build_from and kd_build.HAVE_NUMBA
                and kd_build.supported(scene)):
            self._nodes = self._nodes_of(kd_build.build_arrays(scene, root.lo, root.hi, self.pad, self.max_prims,
                                                               self.max_depth, self.split))
        else:
            self._build(root, tuple(range(count)), 0, None, 0 if self.given else None)
        self._views = [self._view(i) for i in range(len(self._nodes))]


    # Build ---------------------------------------------------------------

    # What a viewer or lesson reads ---------------------------------------

    def _view(self, node_id: int) -> NodeView:
        node = self._nodes[node_id]
        plane = None
        if not node.is_leaf:
            plane = axis_plane(self.scene.dim, node.axis, node.position)
        return NodeView(id=node_id, name=str(node_id + 1), depth=node.depth, bounds=node.region,
                        children=() if node.is_leaf else (node.left, node.right),
                        primitives=node.primitives, parent=node.parent, plane=plane)

    def nodes(self) -> list[NodeView]:
        """Every node in build (preorder) order; ``children`` is ``(left, right)``."""
        return list(self._views)

    def build_steps(self) -> list[BuildStep]:
        """The splits in the order the build made them: ``(node id, axis, position)``."""
        return [BuildStep(i, n.axis, n.position) for i, n in enumerate(self._nodes) if not n.is_leaf]

    def regions_of(self, primitive: int) -> list[int]:
        """The ids of the leaves listing ``primitive`` (more than one if it straddles a plane)."""
        return [i for i, n in enumerate(self._nodes) if n.is_leaf and primitive in n.primitives]

    # Traversal -----------------------------------------------------------

    def intersect(self, ray: Ray, recorder: NullRecorder = NO_RECORDER) -> Hit | None:
        self.check_ray(ray)
        rec = recorder.follow(SCRIPT, self)
        root = self._nodes[0]
        interval = None if root.region.is_empty else root.region.intersect(ray)  # { t0 , t1 } = intersect(...)
        rec.box_test("root_hit" if interval else "root_missed", line="root_test", node=0, span=interval)
        if interval is None:                                     # if( no intersection )
            return self.finish(None, rec, line="missed", words="missed_root")
        best = self._visit(ray, 0, interval[0], interval[1], None, rec)  # min_t = inf at first
        return self.finish(best, rec, line="return")             # return { min_t , first_shape }

    def _visit(self, ray: Ray, node_id: int, t0: float, t1: float, best: Hit | None,
               rec: NullRecorder) -> Hit | None:
        """``RayTreeIntersect( ray , node , t0 , t1 )``: returns the new best hit."""
        node = self._nodes[node_id]
        rec.node_enter("enter", line="enter", node=node_id, t_range=(t0, t1))
        if node.is_leaf:                                         # if( node is a leaf )
            for index in node.primitives:                        # foreach shape in node
                hit = self.test_primitive(ray, index, rec, line="intersect", node=node_id, t_range=(t0, t1))
                if hit is not None and closer(hit.t, index, best):
                    best = hit
                    self.record_best(best, rec, line="closer", node=node_id)
            return best
        axis, position = node.axis, node.position
        o, v = float(ray.origin[axis]), float(ray.direction[axis])
        if v == 0.0:                                             # parallel: never crosses
            side = "right" if o >= position else "left"
            rec.split("parallel", line="parallel", node=node_id, t_range=(t0, t1), side=side, t_split=None,
                      visit=[side])
            return self._visit(ray, node.right if side == "right" else node.left, t0, t1, best, rec)
        t_split = (position - o) / v
        near, far = (node.left, node.right) if v > 0 else (node.right, node.left)
        near_side, far_side = ("left", "right") if v > 0 else ("right", "left")
        if t_split >= t1:                                        # crosses after t1: near only
            rec.split("near_only", line="near_only", node=node_id, t_range=(t0, t1), side=near_side,
                      near=near_side, t_split=t_split, visit=[near_side])
            return self._visit(ray, near, t0, t1, best, rec)
        if t_split <= t0:                                        # crossed before t0: far only
            rec.split("far_only", line="far_only", node=node_id, t_range=(t0, t1), side=far_side,
                      near=near_side, t_split=t_split, visit=[far_side])
            return self._visit(ray, far, t0, t1, best, rec)
        rec.split("near_first", line="near_first", node=node_id, t_range=(t0, t1), side=near_side,
                  near=near_side, t_split=t_split, visit=[near_side, far_side])
        rec.defer(far)
        best = self._visit(ray, near, t0, t_split, best, rec)   # recurse down near child first
        if best is not None and best.t <= t_split:               # a hit before the plane: done
            rec.prune("before_plane", {"label": best.label, "t": best.t, "t_split": t_split, "far": far_side},
                      line="before_plane", node=far, t_range=(t_split, t1), reason="before_plane_reason")
            return best
        return self._visit(ray, far, t_split, t1, best, rec)    # otherwise test the far child
