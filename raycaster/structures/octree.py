"""Space partition: the adaptive octree (a quadtree in 2D).

Think of a (power-of-two) voxel grid as a tree.  The root node is the entire
region; each node has ``2**dim`` children (eight in 3D, four in 2D) obtained
by subdividing the parent into ``2**dim`` equal regions.  The octree
subdivides adaptively: only cells containing more than ``max_prims`` shapes
are refined.

A ray visits the tree front to back.  At an interior node it tests the
children's boxes, sorts the hit ones by the distance at which the ray enters
them, and visits them near to far.  Before visiting a child it bails out if
the closest hit so far is nearer than that child's box (early exit): no
shape in the child, nor in any later one, can be hit nearer.

A primitive is listed in every cell its (slightly padded) region touches, so
a hit on a cell boundary is found from either side.  The boxes the ray is
tested against are padded the same way, which keeps the early exit exact:
the cell holding the nearest hit point is always entered strictly before
that hit.
"""

from __future__ import annotations

from functools import cached_property
from typing import Any

import numpy as np

from raycaster.events import NO_RECORDER, NullRecorder
from raycaster.geometry import AABB, Ray
from raycaster.hit import Hit, closer
from raycaster.narration import Script, Words, fmt, names
from raycaster.scene import Scene
from raycaster.structures.base import SHARED_WORDS, NodeView, Structure, register, thickness
from raycaster.structures.cell_overlap import OverlapTest, box_members, collector_paused
from raycaster.structures.params import Param, ParamError
from raycaster.structures.preorder import Preorder

LABELED_PSEUDOCODE = (
    "Intersection FindIntersection( Ray< 3 > ray , Octree< 3 > tree )",
    "{",
    "    { min_t , first_shape } = { ∞ , NULL }",
    ("root_test", "    if( intersect( ray , tree.root.box ) )                 // Test the root's box"),
    ("traverse_root", "        Traverse( ray , tree.root , min_t , first_shape )"),
    ("return", "    return { min_t , first_shape }"),
    "}",
    "",
    "void Traverse( Ray< 3 > ray , OctreeNode< 3 > node , float& min_t , Shape& first_shape )",
    "{",
    "    if( node is a leaf )                                    // Test the leaf's shapes",
    "    {",
    "        foreach shape in node",
    "        {",
    ("intersect", "            t = Intersect( ray , shape )"),
    ("closer", "            if( t < min_t ) { min_t , first_shape } = { t , shape }"),
    "        }",
    "        return",
    "    }",
    "    foreach child_cell of node                              // Find intersections with all child cells",
    ("child_test", "        cell_t[child_cell] = intersect( ray , child_cell.box )"),
    "    // Sort intersected child cells front to back by cell_t[]",
    "    for each intersected child_cell",
    "    {",
    ("break", "        if( min_t < cell_t[child_cell] ) break             // Bail out: the hit is nearer than the cell"),
    ("traverse_child", "        Traverse( ray , child_cell , min_t , first_shape )"),
    "    }",
    "}",
)


def enter_words(of: "Octree", node: int, **_: Any) -> str:
    """``"Enter leaf 5: test shapes A, B"``: what entering ``node`` leads to."""
    octree = of
    children, prims = octree._children[node], octree._prims[node]
    if children:
        return f"Enter cell {node + 1}: test its {len(children)} children's boxes"
    if not prims:
        return f"Enter leaf {node + 1}: it is empty"
    if len(prims) > 4:
        return f"Enter leaf {node + 1}: test its {len(prims)} shapes"
    return f"Enter leaf {node + 1}: test shape{'s' if len(prims) > 1 else ''} {names(octree.scene, prims)}"


#: The words of the octree's steps, by name.
WORDS: dict[str, Words] = {
    "box_hit": lambda node, t_range, **_: f"Test the box of cell {node + 1}: hit for t in "
                                          f"[{fmt(t_range[0])}, {fmt(t_range[1])}]",
    "box_missed": lambda node, **_: f"Test the box of cell {node + 1}: missed",
    "enter": enter_words,
    "prune": lambda node, reason, **_: f"Bail out: {reason}, skip cell {node + 1}",
    "prune_reason": "min_t = {min_t} < t_enter = {t_enter}",
}

SCRIPT = Script.of(LABELED_PSEUDOCODE, SHARED_WORDS, WORDS, added="all")   # the slides do not give this code
PSEUDOCODE = SCRIPT.pseudocode

#: The default ``max_depth`` by dimension: a 256 x 256 quadtree, a 32^3 octree
#: (each level of an octree multiplies the cells along a surface by four).
DEFAULT_DEPTH = {2: 8, 3: 5}

#: The deepest tree allowed: ``2**dim`` children a level grows fast, and deeper
#: cells than this are far below any feature a lesson can show.
MAX_DEPTH_LIMIT = 16

#: The most nodes a build may make: a lesson shows far fewer, and a 3D tree of
#: the default depth 5 stays below it on any scene (a full one has 37,449).
#: ``max_depth`` alone cannot bound the work (80 triangles at depth 10 make
#: about a million nodes), so the build checks this before each level.
MAX_NODES = 50_000

#: The most shapes a leaf may hold (more than any lesson's scene).
MAX_PRIMS = 1_000_000


def subdivide(box: AABB) -> list[AABB]:
    """The ``2**dim`` equal sub-boxes of ``box``, tiling it exactly.

    Child ``k`` takes the upper half along axis ``i`` when bit ``i`` of ``k``
    is set, so in 2D the order is (low x, low y), (high x, low y),
    (low x, high y), (high x, high y).

    Parameters
    ----------
    box : AABB
        The parent cell.

    Returns
    -------
    list of AABB
        The children, sharing the parent's midpoint planes exactly.
    """
    mid = (box.lo + box.hi) / 2
    children = []
    for k in range(2 ** box.dim):
        upper = np.array([(k >> axis) & 1 == 1 for axis in range(box.dim)])
        children.append(AABB(np.where(upper, mid, box.lo), np.where(upper, box.hi, mid)))
    return children


def subdivide_all(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`subdivide` for ``r`` boxes at once (``(r, dim)`` corners):
    the children's corners as ``(r, 2**dim, dim)`` arrays, child ``k`` as there."""
    dim = lo.shape[1]
    mid = (lo + hi) / 2
    upper = np.array([[(k >> axis) & 1 == 1 for axis in range(dim)] for k in range(2 ** dim)])[None]
    return np.where(upper, mid[:, None], lo[:, None]), np.where(upper, hi[:, None], mid[:, None])


def root_cell(scene: Scene, pad: float) -> AABB:
    """The root region: the scene's bounds made a cube (a square in 2D) around
    their centre and padded slightly, so even a flat scene gets a real cube."""
    half = scene.scale() / 2 + 4 * pad
    center = scene.bounds.center
    return AABB(center - half, center + half)


@register
class Octree(Structure):
    """Adaptive octree (quadtree in 2D), traversed front to back with early exit.

    Parameters
    ----------
    scene : Scene
    max_prims : int
        Refine a cell only if it holds more than ``max_prims`` shapes (>= 1).
    max_depth : int or None
        Never refine a cell at this depth (the root has depth 0); 0 to 16.
        ``None`` (the default) is 8 in 2D and 5 in 3D.
    adaptive : bool
        ``False`` refines every cell down to ``max_depth``: a power-of-two
        voxel grid, seen as a tree (the slide's first frames).

    Notes
    -----
    A cell is also left unrefined when refining it is useless (see
    :meth:`refinement_is_useless`), so identical primitives are not refined
    forever.  A build whose next level could pass :data:`MAX_NODES` nodes is
    refused before that level is made (a ``ParamError`` naming ``max_depth``).
    Nodes are numbered breadth first; the root is node 0, named "1".
    """

    kind = "octree"
    pseudocode = PSEUDOCODE
    added_lines = SCRIPT.added
    parameters = (
        Param("max_prims", "int", 1, "Refine a cell only if it holds more than max_prims shapes.",
              minimum=1, maximum=MAX_PRIMS),
        Param("max_depth", "int", None, "Never refine a cell at this depth; None: 8 in 2D, 5 in 3D.",
              minimum=0, maximum=MAX_DEPTH_LIMIT, auto=True),
        Param("adaptive", "bool", True, "Refine only cells with more than max_prims shapes; off, every "
              "cell down to max_depth: the power-of-two grid seen as a tree."),
    )
    variants = ({}, {"max_prims": 2}, {"max_prims": 4, "max_depth": 3}, {"max_depth": 1})

    def __init__(self, scene: Scene, **params: Any) -> None:
        super().__init__(scene, **params)
        self.max_prims = int(self.params["max_prims"])
        depth = self.params["max_depth"]
        self.max_depth = DEFAULT_DEPTH[scene.dim] if depth is None else int(depth)
        self.params["max_depth"] = self.max_depth     # the depth actually used
        # The slide's thickness, and a few ulps of the coordinates far from 0.
        magnitude = float(np.max(np.abs([scene.bounds.lo, scene.bounds.hi]))) if len(scene) else 1.0
        self.pad = max(thickness(scene), 16 * float(np.spacing(magnitude)))
        self._cells: list[AABB] = []            # the exact regions, tiling their parent
        self._boxes: list[AABB] = []            # the same, padded: what rays and shapes are tested against
        self._children: list[tuple[int, ...]] = []
        self._prims: list[tuple[int, ...]] = []
        self._parent: list[int | None] = []
        self._depth: list[int] = []
        self._steps: list[int] = []
        self._lo = np.zeros((0, scene.dim))     # (n, dim) bounding boxes of the primitives
        self._hi = np.zeros((0, scene.dim))
        self._centroids = np.zeros((0, scene.dim))
        self._slack = np.zeros((0, scene.dim))
        if len(scene):
            with collector_paused():
                self._build()

    # Build -------------------------------------------------------------------

    def _add(self, cell: AABB, prims: tuple[int, ...], parent: int | None, depth: int,
             box: AABB | None = None) -> int:
        """Append a node: the region ``cell``, its padded ``box`` (made here if not given)."""
        self._cells.append(cell)
        self._boxes.append(cell.padded(self.pad) if box is None else box)
        self._children.append(())
        self._prims.append(prims)
        self._parent.append(parent)
        self._depth.append(depth)
        return len(self._cells) - 1

    def _build(self) -> None:
        """Refine breadth first, a whole level at a time, so node ids come out in
        breadth-first order: a level's children are numbered parent by parent."""
        n = len(self.scene)
        self._lo, self._hi, self._centroids = self.scene.box_lo, self.scene.box_hi, self.scene.centroids
        self._slack = 4 * np.spacing(np.maximum(np.abs(self._lo), np.abs(self._hi)))
        test = OverlapTest(self.scene)
        self._add(root_cell(self.scene, self.pad), tuple(range(n)), None, 0)
        first = 0
        while first < len(self._cells):           # one level a pass: at most max_depth + 1 passes
            self._check_next_level(first)
            level = range(first, len(self._cells))
            first = len(self._cells)
            self._refine([node for node in level if self._wants_refining(node)], test)

    def _wants_refining(self, node: int) -> bool:
        """A crowded cell (or any cell of a non-adaptive tree) above ``max_depth``."""
        return ((len(self._prims[node]) > self.max_prims or not self.params["adaptive"])
                and self._depth[node] < self.max_depth)

    def _refine(self, nodes: list[int], test: OverlapTest) -> None:
        """Subdivide each of ``nodes`` (one level's, in id order) unless that is
        useless; the overlap tests (``test``) of all their children run at once."""
        if not nodes:
            return
        k = 2 ** self.scene.dim
        lo, hi = subdivide_all(np.array([self._cells[i].lo for i in nodes]),
                               np.array([self._cells[i].hi for i in nodes]))
        candidates = [self._prims[i] for i in nodes]
        # A shape is in a child if it overlaps the child's padded box, as ``overlaps_box`` says.
        # A bounding box computed in floating point (a circle's centre +- radius)
        # can end an ulp short of what the exact test finds; so "surely out" is
        # only said a few ulps (relative to the coordinates) beyond the box.
        padded_lo, padded_hi = lo - self.pad, hi + self.pad      # cell.padded(pad), for every child
        lists = box_members(test, self._lo - self._slack, self._hi + self._slack, self._centroids,
                            padded_lo, padded_hi, candidates)
        adaptive = self.params["adaptive"]
        for j, node in enumerate(nodes):
            prims, members = candidates[j], lists[j * k:(j + 1) * k]
            if adaptive and all(len(m) in (0, len(prims)) for m in members) \
                    and self.refinement_is_useless(prims, members):
                continue
            self._children[node] = tuple(self._add(AABB(lo[j, c], hi[j, c]), members[c], node, self._depth[node] + 1,
                                                   AABB(padded_lo[j, c], padded_hi[j, c])) for c in range(k))
            self._prims[node] = ()        # leaves only hold primitives
            self._steps.append(node)

    def _check_next_level(self, first: int) -> None:
        """Before refining the level that starts at node ``first`` (breadth first:
        the whole level exists by then), refuse a build whose next level could
        pass :data:`MAX_NODES`."""
        refine = sum(1 for i in range(first, len(self._cells))
                     if (len(self._prims[i]) > self.max_prims or not self.params["adaptive"])
                     and self._depth[i] < self.max_depth)
        if len(self._cells) + 2 ** self.scene.dim * refine > MAX_NODES:
            raise ParamError("octree", "max_depth", f"must keep the tree within {MAX_NODES} nodes: "
                             f"{self.max_depth} (with max_prims = {self.max_prims}) makes more on this scene")

    def refinement_is_useless(self, prims: tuple[int, ...], lists: list[tuple[int, ...]]) -> bool:
        """True if subdividing the cell holding ``prims`` into cells holding
        ``lists`` reduces the count for no child.

        That is: every child holds all of ``prims``; or the shapes are alike
        (one bounding box for all, e.g. identical primitives) and every child
        holds all of them or none, so no level will ever tell them apart.
        """
        if all(len(members) == len(prims) for members in lists):
            return True
        ids = list(prims)
        alike = bool(np.all(self._lo[ids] == self._lo[ids[0]]) and np.all(self._hi[ids] == self._hi[ids[0]]))
        return alike and all(len(members) in (0, len(prims)) for members in lists)

    def build_steps(self) -> list[int]:
        """The ids of the nodes refined, in the order the adaptive build refined
        them, so a lesson can show the build cell by cell."""
        return list(self._steps)

    def nodes(self) -> list[NodeView]:
        """Every node, breadth first (a new list of the views made once: a built tree does not change)."""
        return list(self._views)

    @cached_property
    def _views(self) -> tuple[NodeView, ...]:
        with collector_paused():              # many new objects, none in a cycle
            return tuple(NodeView(i, str(i + 1), self._depth[i], self._cells[i], self._children[i],
                                  self._prims[i], self._parent[i]) for i in range(len(self._cells)))

    def stats(self) -> dict[str, Any]:
        """:meth:`Structure.stats`, from the node lists."""
        leaves = [prims for prims, children in zip(self._prims, self._children) if not children]
        n = len(self.scene)
        return {"nodes": len(self._cells), "leaves": len(leaves), "depth": max(self._depth, default=0),
                "empty_leaves": sum(1 for prims in leaves if not prims),
                "references_per_primitive": sum(map(len, leaves)) / n if n else 0.0}

    @cached_property
    def node_boxes(self) -> dict[int, tuple[tuple[float, ...], tuple[float, ...], None]]:  # type: ignore[override]
        """:attr:`Structure.node_boxes`, every cell's at once: ``(lo, hi, None)`` of each non-empty cell."""
        dim = self.scene.dim
        lo = np.array([cell.lo for cell in self._cells], dtype=np.float64).reshape(-1, dim)
        hi = np.array([cell.hi for cell in self._cells], dtype=np.float64).reshape(-1, dim)
        keep = np.flatnonzero(~np.any(lo > hi, axis=1)).tolist()
        with collector_paused():
            return {i: (tuple(low), tuple(high), None) for i, low, high in zip(keep, lo[keep].tolist(),
                                                                               hi[keep].tolist())}

    @cached_property
    def preorder(self) -> Preorder:  # type: ignore[override]
        """:attr:`Structure.preorder`, the cycle collector paused (it would scan every node's objects)."""
        with collector_paused():
            return Preorder.of(self.node_list)

    # Traversal ---------------------------------------------------------------

    def _box_test(self, ray: Ray, node: int, rec: NullRecorder, line: str) -> tuple[float, float] | None:
        """``intersect( ray , cell.box )``: the t-interval the ray spends in the cell."""
        span = self._boxes[node].intersect(ray)
        rec.box_test("box_hit" if span else "box_missed", line=line, node=node, span=span)
        return span

    def intersect(self, ray: Ray, recorder: NullRecorder = NO_RECORDER) -> Hit | None:
        self.check_ray(ray)
        rec = recorder.follow(SCRIPT, self)
        best: Hit | None = None                                     # { min_t , first_shape } = { inf , NULL }
        if self._cells:
            span = self._box_test(ray, 0, rec, line="root_test")    # if( intersect( ray , tree.root.box ) )
            if span is not None:
                best = self._traverse(ray, 0, span, best, rec, line="traverse_root")
        return self.finish(best, rec, line="return")                # return { min_t , first_shape }

    def _traverse(self, ray: Ray, node: int, span: tuple[float, float], best: Hit | None,
                  rec: NullRecorder, line: str) -> Hit | None:
        """``Traverse( ray , node , min_t , first_shape )``: the node's box was
        hit for ``t`` in ``span``; returns the closest hit so far."""
        children, prims = self._children[node], self._prims[node]
        rec.node_enter("enter", line=line, node=node, t_range=span, depth=self._depth[node], leaf=not children)
        if not children:                                            # if( node is a leaf )
            for index in prims:                                     # foreach shape in node
                hit = self.test_primitive(ray, index, rec, line="intersect", node=node, t_range=span)
                if hit is not None and closer(hit.t, index, best):  # if( t < min_t )
                    best = hit
                    self.record_best(best, rec, line="closer", node=node)
            return best
        cell_t: list[tuple[float, int, int, tuple[float, float]]] = []
        for order, child in enumerate(children):                    # foreach child_cell of node
            child_span = self._box_test(ray, child, rec, line="child_test")  # cell_t[child_cell] = intersect(...)
            if child_span is not None:
                cell_t.append((child_span[0], order, child, child_span))
        cell_t.sort()                                               # sort front to back (ties: child order)
        rec.defer(*[child for _, _, child, _ in cell_t])
        for k, (t_enter, _, child, child_span) in enumerate(cell_t):  # for each intersected child_cell
            if best is not None and best.t < t_enter:              # if( min_t < cell_t[child_cell] ) break
                for t_skip, _, skipped, skipped_span in cell_t[k:]:
                    rec.prune("prune", {"min_t": best.t, "t_enter": t_skip}, line="break", node=skipped,
                              t_range=skipped_span, reason="prune_reason", t_enter=t_skip)
                break
            best = self._traverse(ray, child, child_span, best, rec, line="traverse_child")
        return best

    # What the batch path reads (raycaster.batch.octree) --------------------

    @property
    def padded_boxes(self) -> tuple[AABB, ...]:
        """Each node's padded box, by node id: what rays are tested against (``nodes()`` shows the exact cells)."""
        return tuple(self._boxes)
