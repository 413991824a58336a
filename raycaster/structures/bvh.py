"""Data partition: the bounding volume hierarchy, in the slide's two versions.

A node consists of a bounding box as well as a subset of (enclosed) shapes
and child nodes.

- ``ordering=False`` is **trivial rejection**: if the ray misses a node's
  box it cannot hit its contents; otherwise test its shapes and every child.
- ``ordering=True`` adds **ordering**: test the children's boxes, sort them
  front to back, and stop as soon as the closest hit so far is nearer than
  the next box (``if( min_t < bv_t[child] ) break``).

As on the slides, each call keeps its own ``min_t``.

The tree is built top down (:mod:`raycaster.structures.bvh_build`), one split
at a time as the slides show it.  With ``optimize`` on, the built tree is then
improved: small groups of nodes (treelets) are regrouped wherever that lowers
the SAH cost, the leaves staying as they are (:mod:`raycaster.structures.bvh_treelets`).
The default, ``optimize="auto"``, turns that on only for scenes of more than
:data:`SMALL_SCENE` (400) shapes: every lesson's scene is smaller (the biggest,
``bvh-3d``, has 320 triangles), so each lesson shows the tree its splits make,
while a real mesh gets the tighter tree (on the 81,920-triangle icosphere of
``rayviz bench``: SAH cost 82.78 before, 81.23 after).  Above
:data:`OPTIMIZE_UP_TO` shapes it is off again: the passes cost about three
times the build itself, and a mesh of millions of triangles is opened to be
seen, not to be traced a million times.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from raycaster.events import NO_RECORDER, NullRecorder
from raycaster.geometry import Ray
from raycaster.hit import Hit, closer
from raycaster.narration import AXES, Script, Words, fmt
from raycaster.structures.base import SHARED_WORDS, NodeView, Structure, register, thickness
from raycaster.structures.params import Param
from raycaster.structures.bvh_build import SWEEP_ABOVE, BuildNode, build_groups, build_tree
from raycaster.structures.bvh_treelets import PASSES, optimize_tree
from raycaster.structures.bvh_views import BVHViews
from raycaster.structures.bvh_store import RowView, box_table, flat_axes_table, node_table, store_of_nodes, store_of_tree
from raycaster.slab import slab_steps, textbook_intersect

#: The most primitives a leaf may hold, and the most SAH bins: far above what
#: a lesson or the benchmark uses (a leaf of 8, 16 bins).
MAX_LEAF_SIZE = 1_000_000
MAX_BINS = 256
#: Scenes of at most this many shapes (every lesson's) are built by the reference builder, one
#: node at a time; bigger ones by the same rules in flat arrays (:mod:`raycaster.structures.bvh_kernels`).
SMALL_SCENE = 400
#: ``optimize="auto"`` regroups the treelets of scenes up to this many shapes (the bunny, the bench's
#: icosphere); bigger ones keep the top-down tree (1.3M triangles: 4 s to build, 13 s more to optimise).
OPTIMIZE_UP_TO = 500_000

LABELED_REJECTION = (
    ("enter", "Intersection FindIntersection( Ray< 3 > ray , BVHNode< 3 > node )"),
    "{",
    "    { min_t , first_shape } = { ∞ , NULL }",
    "",
    ("box_test", "    if( !intersect( ray , node.bBox ) )                // Test Bounding box"),
    "        return { ∞ , NULL }",
    "",
    "    foreach shape in node                             // Test node's shape",
    "    {",
    ("shape_test", "        t = Intersect( ray , shape )"),
    ("shape_closer", "        if( t < min_t ) { min_t , first_shape } = { t , shape }"),
    "    }",
    "",
    "    for each child_node of node                        // Test node's children",
    "    {",
    "        { t , shape } = FindIntersection( ray , child_node )",
    ("child_closer", "        if( t < min_t ) { min_t , first_shape } = { t , shape }"),
    "    }",
    ("return", "    return { min_t , first_shape }"),
    "}",
)

LABELED_ORDERING = (
    ("enter", "Intersection FindIntersection( Ray< 3 > ray , BVHNode< 3 > node )"),
    "{",
    "    // Find intersections with the nearest shape stored in node",
    ("shapes", "    foreach shape in node: { min_t , min_shape } = nearest Intersect( ray , shape )"),
    "    // Find intersections with all child bounding volumes",
    ("box_test", "    foreach child_node of node: bv_t[child_node] = intersect( ray , child_node.bBox )"),
    "    // Sort child BVH node intersections front to back",
    "    // and store distances to child bounding boxes in bv_t[]",
    ("sort", "    sort intersected children by bv_t"),
    "",
    "    // Process intersections",
    "    for each intersected child bounding volume",
    "    {",
    ("break", "        if( min_t < bv_t[child_bVolume] ) break"),
    "        { t , shape } = FindIntersection( ray , child_bBox )",
    ("child_closer", "        if( t < min_t ) { min_t , min_shape } = { t , shape }"),
    "    }",
    ("return", "    return { min_t , min_shape }"),
    "}",
)


def _flat_axes(bvh: "BVH", node: int) -> list[int]:
    """The axes along which ``node``'s own (tight) box has zero extent."""
    box = bvh.tight_boxes[node]
    return [] if box.is_empty else [axis for axis in range(box.dim) if box.extent[axis] == 0]


def _flat(bvh: "BVH", node: int) -> str:
    """" (a flat box in x: thickened)" if ``node``'s box is flat, else ""."""
    flat = _flat_axes(bvh, node)
    done = "thickened" if bvh.params["thicken"] else "not thickened"
    return f" (a flat box in {', '.join(AXES[a] for a in flat)}: {done})" if flat else ""


def _sorted(of: "BVH", bv_t: list[tuple[int, float]], **_: Any) -> str:
    if not bv_t:
        return "No child volume is hit: nothing to sort"
    order = ", ".join(f"volume {child + 1} (bv_t = {fmt(t)})" for child, t in bv_t)
    return f"Sort the hit children front to back: {order}"


#: The words of the BVH's steps, by name.
WORDS: dict[str, Words] = {
    "enter": lambda node, **_: f"Enter volume {node + 1}",
    "volume_hit": lambda of, node, t_range, **_: f"Test volume {node + 1}: hit, t from {fmt(t_range[0])} to "
                                                 f"{fmt(t_range[1])}{_flat(of, node)}",
    "volume_missed": lambda of, node, **_: f"Missed volume {node + 1}: don't need to test "
                                           f"{of._shapes_below(node)}{_flat(of, node)}",
    "prune": lambda of, node, reason, **_: f"{reason}: skip volume {node + 1} ({of._shapes_below(node)})",
    "prune_reason": "min_t = {min_t} < bv_t = {bv_t}",
    "sort": _sorted,
    "slab": lambda of, node, text, **_: f"Slab test of volume {node + 1}, {text}",
}

REJECTION_SCRIPT = Script.of(LABELED_REJECTION, SHARED_WORDS, WORDS)
#: The ordering slide's three "..." lines, filled in, are added (lines 4, 6, 9).
ORDERING_SCRIPT = Script.of(LABELED_ORDERING, SHARED_WORDS, WORDS, added=(4, 6, 9))
REJECTION_PSEUDOCODE = REJECTION_SCRIPT.pseudocode
ORDERING_PSEUDOCODE = ORDERING_SCRIPT.pseudocode


@register
class BVH(BVHViews, Structure):
    """Bounding volume hierarchy.

    Parameters
    ----------
    scene : Scene
    split : {"sah", "median", "midpoint"}
        How the builder splits a group (see :mod:`raycaster.structures.bvh_build`).
    leaf_size : int
        Most primitives in a leaf.
    stop : {"size", "sah"}
        ``"size"``: every group of at most ``leaf_size`` primitives is a leaf;
        ``"sah"``: such a group is a leaf only where the SAH says a leaf is
        cheaper than splitting it (the usual builder's rule).
    ordering : bool
        Front-to-back ordering with early exit (the slide's second version).
    bins : int
        Candidate planes per axis for the binned SAH.
    groups : nested list of labels, optional
        The hierarchy given by hand (overrides ``split``).
    optimize : {"auto", "on", "off"}
        ``"on"``: after the build, restructure the tree's treelets for a lower
        SAH cost, the same leaves grouped differently
        (:mod:`raycaster.structures.bvh_treelets`).  ``"auto"`` (the default):
        on for scenes of more than :data:`SMALL_SCENE` shapes and at most
        :data:`OPTIMIZE_UP_TO`, off otherwise, so that every lesson's scene (at
        most 320 shapes) keeps the tree its top-down build makes, split by split
        as the slides show it, and a mesh of millions opens without the wait.
    thicken : bool
        Thicken every box by a small amount in each dimension (the slide's
        WARNING; the default).  ``False``: flat boxes keep zero width and the
        box test is the textbook slab test (:mod:`raycaster.slab`), which
        misses a flat box along its ray (0 x inf = NaN): a wrong answer, shown.
    """

    kind = "bvh"
    interior_primitives = True
    parameters = (
        Param("split", "choice", "sah", "How the builder splits a group.", choices=("sah", "median", "midpoint")),
        Param("leaf_size", "int", 1, "Most primitives in a leaf.", minimum=1, maximum=MAX_LEAF_SIZE),
        Param("ordering", "bool", True, "Front-to-back ordering with early exit (the slide's second version)."),
        Param("bins", "int", 16, "Candidate planes per axis for the binned SAH.", minimum=2, maximum=MAX_BINS),
        Param("groups", "groups", None, "The hierarchy given by hand: nested lists of shape labels."),
        Param("stop", "choice", "size", "Leaf by size alone, or where the SAH says a leaf is cheaper.",
              choices=("size", "sah")),
        Param("optimize", "choice", "auto", "Regroup the built tree's treelets for a lower SAH cost: on, off, or "
              f"auto (on for scenes of more than {SMALL_SCENE} shapes, bigger than any lesson's, "
              f"up to {OPTIMIZE_UP_TO:,}).",
              choices=("auto", "on", "off")),
        Param("thicken", "bool", True, "Thicken flat boxes a little (the slide's WARNING); off, they keep "
              "zero width and the box test is the textbook slab test, which misses a flat box along its ray."),
    )
    variants = tuple({"split": s, "ordering": o, "leaf_size": n}
                     for s in ("sah", "median", "midpoint") for o in (True, False) for n in (1, 3)) + tuple(
                     {"split": "sah", "ordering": o, "leaf_size": 4, "stop": "sah"} for o in (True, False)) + tuple(
                     {"split": s, "ordering": True, "leaf_size": n, "optimize": "on"}
                     for s, n in (("sah", 1), ("median", 3)))

    def __init__(self, scene: Any, **params: Any) -> None:
        super().__init__(scene, **params)
        leaf_size, bins = int(self.params["leaf_size"]), int(self.params["bins"])
        dim = scene.dim
        optimize = self.params["optimize"] == "on" or (self.params["optimize"] == "auto"
                                                        and SMALL_SCENE < len(scene) <= OPTIMIZE_UP_TO)
        if self.params["groups"] is not None:
            self.arrays = store_of_nodes(build_groups(self.params["groups"], scene.labels), scene.box_lo,
                                         scene.box_hi, dim)
        elif len(scene) == 0:
            self.arrays = store_of_nodes([BuildNode()], np.empty((0, dim)), np.empty((0, dim)), dim)
        elif len(scene) <= SMALL_SCENE:       # the reference builder: the same tree, no compiled code to load
            tree = build_tree(scene.box_lo, scene.box_hi, self.params["split"], leaf_size, bins, self.params["stop"])
            if optimize:
                tree = optimize_tree(tree, scene.box_lo, scene.box_hi)
            self.arrays = store_of_nodes(tree, scene.box_lo, scene.box_hi, dim)
        else:
            self.arrays = store_of_tree(scene.box_lo, scene.box_hi, self.params["split"], leaf_size, bins,
                                        self.params["stop"], SWEEP_ABOVE, PASSES if optimize else 0)
        lo, hi = self.arrays.lo, self.arrays.hi
        self._nodes = node_table(self.arrays)                 # node i: its primitives, children, parent, depth
        self.tight_boxes = box_table(lo, hi)                  # around its shapes and children
        self.boxes = box_table(lo, hi, thickness(scene) if self.params["thicken"] else 0.0)
        self.flat_axes = flat_axes_table(lo, hi)

    @property
    def pseudocode(self) -> tuple[str, ...]:  # type: ignore[override]
        return ORDERING_PSEUDOCODE if self.params["ordering"] else REJECTION_PSEUDOCODE

    @property
    def added_lines(self) -> frozenset[int]:  # type: ignore[override]
        return ORDERING_SCRIPT.added if self.params["ordering"] else REJECTION_SCRIPT.added

    def nodes(self) -> RowView[NodeView]:  # type: ignore[override]
        """The nodes as :class:`NodeView` s, each made from the arrays when read (a big tree has millions)."""
        store = self.arrays
        return RowView(len(store), lambda i: NodeView(i, str(i + 1), int(store.depth[i]), self.boxes[i],
                                                      store.children_of(i), store.primitives_of(i),
                                                      store.parent_of(i)))

    def stats(self) -> dict[str, Any]:
        """:meth:`Structure.stats`, from the arrays."""
        store, n = self.arrays, len(self.scene)
        leaves = store.child_count == 0
        return {"nodes": len(store), "leaves": int(leaves.sum()), "depth": int(store.depth.max(initial=0)),
                "empty_leaves": int((leaves & (store.prim_count == 0)).sum()),
                "references_per_primitive": int(store.prim_count.sum()) / n if n else 0.0}

    def sah_cost(self) -> float:
        """SAH cost with traversal and intersection cost 1, over SA(root):
        (sum of SA(interior) + sum of SA(leaf) x primitives(leaf)) / SA(root)."""
        store = self.arrays
        extent = np.maximum(store.hi - store.lo, 0.0)       # an empty box: area 0
        if extent.shape[1] == 2:
            areas = 2.0 * (extent[:, 0] + extent[:, 1])
        else:
            areas = 2.0 * (extent[:, 0] * extent[:, 1] + extent[:, 1] * extent[:, 2] + extent[:, 2] * extent[:, 0])
        if not areas[0]:
            return 0.0
        weight = np.where(store.child_count > 0, 1, store.prim_count)
        return float(np.dot(areas, weight) / areas[0])

    # Traversal -------------------------------------------------------------

    def _shapes_below(self, node_id: int) -> str:
        """The shapes inside a volume, as narration says them ("A, B" or "94 shapes")."""
        found = self.shapes_below(node_id)   # counted over the arrays (a big tree's root has 70k below it)
        if isinstance(found, int):
            return f"{found} shapes"
        if not found:
            return "no shapes"
        return "shape" + ("s " if len(found) > 1 else " ") + ", ".join(self.scene[i].name() for i in found)

    def _box_test(self, ray: Ray, node_id: int, rec: NullRecorder, line: str) -> tuple[float, float] | None:
        """``intersect( ray , node.bBox )``: the t-interval the ray spends in the box, or ``None``
        (the robust slab test; without thickening the textbook one, see :mod:`raycaster.slab`).
        The test of a flat box whose flat side the ray runs along is recorded axis by axis first."""
        box, textbook = self.boxes[node_id], not self.params["thicken"]
        if any(ray.direction[axis] == 0 for axis in self.flat_axes[node_id]):   # along a flat side
            for step in slab_steps(box, ray):
                rec.slab("slab", {"text": step.words(textbook)}, line=line, node=node_id,
                         t_range=None if step.nan else (step.t0, step.t1), **step.to_data())
        span = textbook_intersect(box, ray) if textbook else box.intersect(ray)
        rec.box_test("volume_hit" if span else "volume_missed", line=line, node=node_id, span=span)
        return span

    def intersect(self, ray: Ray, recorder: NullRecorder = NO_RECORDER) -> Hit | None:
        self.check_ray(ray)
        if not self.params["ordering"]:
            rec = recorder.follow(REJECTION_SCRIPT, self)
            return self.finish(self._find_rejection(ray, 0, rec), rec, line="return")
        rec = recorder.follow(ORDERING_SCRIPT, self)
        if self._box_test(ray, 0, rec, line="box_test") is None:
            return self.finish(None, rec, line="return")
        return self.finish(self._find_ordered(ray, 0, rec), rec, line="return")

    def _find_rejection(self, ray: Ray, node_id: int, rec: NullRecorder) -> Hit | None:
        """Trivial rejection: the slide's first FindIntersection."""
        node = self._nodes[node_id]
        rec.node_enter("enter", line="enter", node=node_id)
        min_hit: Hit | None = None                                      # { min_t , first_shape } = { inf , NULL }
        if self._box_test(ray, node_id, rec, line="box_test") is None:  # if( !intersect( ray , node.bBox ) )
            return None                                                 #     return { inf , NULL }
        for shape in node.primitives:                                   # foreach shape in node
            hit = self.test_primitive(ray, shape, rec, line="shape_test", node=node_id)
            if hit is not None and closer(hit.t, hit.primitive, min_hit):
                min_hit = hit
                self.record_best(hit, rec, line="shape_closer", node=node_id)
        for child in node.children:                                     # for each child_node of node
            hit = self._find_rejection(ray, child, rec)
            if hit is not None and closer(hit.t, hit.primitive, min_hit):
                min_hit = hit
                self.record_best(hit, rec, line="child_closer", node=node_id)
        return min_hit                                                  # return { min_t , first_shape }

    def _find_ordered(self, ray: Ray, node_id: int, rec: NullRecorder) -> Hit | None:
        """Ordering: the slide's second FindIntersection (the node's box was hit)."""
        node = self._nodes[node_id]
        rec.node_enter("enter", line="enter", node=node_id)
        min_hit: Hit | None = None
        for shape in node.primitives:                  # the nearest shape stored in node
            hit = self.test_primitive(ray, shape, rec, line="shapes", node=node_id)
            if hit is not None and closer(hit.t, hit.primitive, min_hit):
                min_hit = hit
                self.record_best(hit, rec, line="shapes", node=node_id)
        bv_t: list[tuple[float, int]] = []             # intersections with all child bounding volumes
        for child in node.children:
            span = self._box_test(ray, child, rec, line="box_test")
            if span is not None:
                bv_t.append((span[0], child))
        bv_t.sort()                                    # sort front to back
        if node.children:
            rec.sort("sort", line="sort", node=node_id, bv_t=[(child, t) for t, child in bv_t],
                     key=len(bv_t) > 1)   # a key step where there is something to sort
        rec.defer(*[child for _, child in bv_t])
        for k, (t_box, child) in enumerate(bv_t):      # for each intersected child bounding volume
            if min_hit is not None and min_hit.t < t_box:   # if( min_t < bv_t[child] ) break
                for t_skip, skipped in bv_t[k:]:
                    rec.prune("prune", {"min_t": min_hit.t, "bv_t": t_skip}, line="break", node=skipped,
                              reason="prune_reason")
                break
            hit = self._find_ordered(ray, child, rec)  # FindIntersection( ray , child_bBox )
            if hit is not None and closer(hit.t, hit.primitive, min_hit):
                min_hit = hit
                self.record_best(hit, rec, line="child_closer", node=node_id)
        return min_hit
