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

from raycaster.events import EventKind, Recorder
from raycaster.geometry import Plane, Ray, as_point
from raycaster.hit import Hit, closer
from raycaster.structures.base import NodeView, Structure, check_int, fmt, register, thickness
from raycaster.structures.bsp_build import (BSPNode, axis_plane, candidate_planes, parse_planes,
                                            point_side, region_polygon, shape_points, split_shape)
from raycaster.trace import Trace

RAY_PSEUDOCODE = (
    "Intersection RayTreeIntersect( Ray ray< 3 > , Node node )",
    "{",
    "    if ( Node is a leaf ) return intersection of closest primitive in cell, or NULL if none",
    "    else",
    "    {",
    "        // Find splitting plane and near and far children",
    "        near_child = child of node that contains the start ( r(-∞) )",
    "        far_child = other child of node",
    "",
    "        // Recurse down near child first",
    "        isect = RayTreeIntersect( ray , near_child )",
    "        if( isect ) return isect    // If there's a hit, we are done",
    "",
    "        // If there is no hit, test the far child",
    "        return RayTreeIntersect( ray , far_child )",
    "    }",
    "}",
)

POINT_PSEUDOCODE = (
    "Shape PointTreeIntersect( Point p , Node node )",
    "{",
    "    if( node is a leaf ) return the shape in the cell that contains p, or NULL if none",
    "    // Recursively test what side we are on",
    "    if( Φ_node( p ) > 0 ) return PointTreeIntersect( p , node.right )",
    "    else                 return PointTreeIntersect( p , node.left )",
    "}",
)

OTHER = {"left": "right", "right": "left"}


@register
class BSP(Structure):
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
    defaults = {"planes": None, "max_prims": 1, "max_depth": 12}
    variants = ({}, {"max_prims": 2}, {"max_depth": 2})

    def __init__(self, scene: Any, **params: Any) -> None:
        super().__init__(scene, **params)
        self.max_prims = check_int("bsp", "max_prims", self.params["max_prims"], 1)
        self.max_depth = check_int("bsp", "max_depth", self.params["max_depth"], 0)
        # The slide's thickness, and the rounding of Phi(p) = <p, n> - d far from the
        # origin (a few ulps of the coordinates): a shape that close to a plane is on both sides.
        magnitude = float(np.max(np.abs([scene.bounds.lo, scene.bounds.hi]))) if len(scene) else 1.0
        self._pad = max(thickness(scene), 16 * float(np.spacing(magnitude)))
        items = [(i, shape_points(scene[i])) for i in range(len(scene))]
        self._nodes: list[BSPNode] = [BSPNode(depth=0)]
        if self.params["planes"] is not None:
            self._build_given(parse_planes(self.params["planes"], scene.dim), items)
        else:
            self._build_auto(items)

    # Building ----------------------------------------------------------------

    def _add_child(self, parent: int, side: str) -> int:
        node = self._nodes[parent]
        sign = 1 if side == "right" else -1
        self._nodes.append(BSPNode(parent=parent, side=side, depth=node.depth + 1,
                                   region=node.region + [(node.plane, sign)]))  # type: ignore[list-item]
        child = len(self._nodes) - 1
        setattr(node, side, child)
        return child

    def _split_items(self, items: list, plane: Plane) -> tuple[list, list]:
        left, right = [], []
        for index, points in items:
            part_left, part_right = split_shape(self.scene[index], points, plane, self._pad)
            if part_left is not None:
                left.append((index, part_left))
            if part_right is not None:
                right.append((index, part_right))
        return left, right

    def _build_given(self, planes: list[tuple[Plane, int | None, str | None]], items: list) -> None:
        """Plane k hangs on the given side of its parent plane; empty slots are leaves."""
        node_of_number = {1: 0}
        self._nodes[0].plane, self._nodes[0].number = planes[0][0], 1
        for number, (plane, parent, side) in enumerate(planes[1:], start=2):
            child = self._add_child(node_of_number[parent], side)  # type: ignore[index,arg-type]
            self._nodes[child].plane, self._nodes[child].number = plane, number
            node_of_number[number] = child
        queue = [(0, items)]
        while queue:
            node_id, node_items = queue.pop(0)
            node = self._nodes[node_id]
            if node.plane is None:
                node.primitives = sorted(i for i, _ in node_items)
                continue
            left, right = self._split_items(node_items, node.plane)
            for side, part in (("left", left), ("right", right)):
                child = getattr(node, side)
                queue.append((child if child is not None else self._add_child(node_id, side), part))

    def _build_auto(self, items: list) -> None:
        """Autopartition: split by the supporting plane of one of the shapes
        that best balances the two sides and cuts the fewest shapes."""
        queue = [(0, items)]
        number = 0
        while queue:
            node_id, node_items = queue.pop(0)
            node = self._nodes[node_id]
            best = None
            if len(node_items) > self.max_prims and node.depth < self.max_depth:
                best = self._choose_plane(node_items, node.depth)
            if best is None:
                node.primitives = sorted(i for i, _ in node_items)
                continue
            number += 1
            node.plane, node.number = best[0], number
            for side, part in (("left", best[1]), ("right", best[2])):
                queue.append((self._add_child(node_id, side), part))

    def _choose_plane(self, items: list, depth: int) -> tuple[Plane, list, list] | None:
        """The candidate plane that cuts the fewest shapes and best balances the
        sides; candidates are scored on a sample of at most 64 shapes, and only
        the winner splits them all."""
        candidates: list[Plane] = []
        step = max(1, len(items) // 12)
        for index, _ in items[::step]:
            candidates += candidate_planes(self.scene[index])[:2]
        centroids = np.array([self.scene[i].centroid() for i, _ in items])
        axis = axis_plane(centroids, depth)
        if axis is not None:
            candidates.append(axis)
        sample = items[:: max(1, len(items) // 64)]
        scored = []
        for plane in candidates:
            left, right = self._split_items(sample, plane)
            if len(left) < len(sample) or len(right) < len(sample) or len(sample) < len(items):
                score = 4 * (len(left) + len(right) - len(sample)) + abs(len(left) - len(right))
                scored.append((score, len(scored), plane))
        n = len(items)
        for _, _, plane in sorted(scored, key=lambda s: (s[0], s[1])):
            left, right = self._split_items(items, plane)
            if len(left) < n and len(right) < n:  # progress on both sides
                return plane, left, right
        return None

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

    def intersect_many(self, origins: Any, directions: Any, t_min: Any = 0.0, t_max: Any = math.inf,
                       method: str = "auto") -> Any:
        """Trace many rays at once: ``(n, dim)`` arrays in, a :class:`~raycaster.batch.BatchResult`
        out, equal ray for ray to :meth:`intersect` with a ``CountingRecorder`` (see :mod:`raycaster.batch.bsp`)."""
        from raycaster.batch.bsp import intersect_many

        return intersect_many(self, origins, directions, t_min, t_max, method)

    def intersect(self, ray: Ray, recorder: Recorder | None = None) -> Hit | None:
        self.check_ray(ray)
        hit = self._ray_tree(ray, 0, ray.t_min, ray.t_max, recorder)
        return self.finish(hit, recorder, line=12 if hit else 15)

    def _ray_tree(self, ray: Ray, node_id: int, t0: float, t1: float, rec: Recorder | None) -> Hit | None:
        node = self._nodes[node_id]
        if rec:
            what = f"node {node.number}" if node.plane is not None else f"the cell {self.node_name(node_id)}"
            rec.emit(EventKind.NODE_ENTER, f"Enter {what}", line=1, node=node_id, t_range=(t0, t1), key=False)
        if node.plane is None:                                   # if ( Node is a leaf )
            return self._leaf(ray, node_id, t0, t1, rec)
        # near_child = child of node that contains the start r(-inf)
        denominator = float(np.dot(ray.direction, node.plane.normal))
        t_star = node.plane.intersect_t(ray)
        if t_star is None:  # parallel: the whole line lies on the origin's side
            near_side, t_star = point_side(node.plane, ray.origin), math.inf
        else:
            near_side = "left" if denominator > 0 else "right"
        far_side = OTHER[near_side]
        near, far = getattr(node, near_side), getattr(node, far_side)
        back = (t0, min(t1, t_star)) if t_star > t0 else None    # r(t), t in (-inf, t*)
        front = (max(t0, t_star), t1) if t_star < t1 else None   # r(t), t in (t*, inf)
        if back is not None:
            if rec:
                if front is not None:
                    rec.defer(far)
                rec.emit(EventKind.SPLIT, f"Test back ({near_side})", line=11, node=node_id,
                         t_range=back, part="back", side=near_side, t_split=t_star, child=near)
            isect = self._ray_tree(ray, near, back[0], back[1], rec)   # isect = RayTreeIntersect( ray , near_child )
            if isect is not None:                                       # if( isect ) return isect
                return isect
        elif rec:
            rec.emit(EventKind.SPLIT, f"No back ({near_side}). Recurse!", line=11, node=node_id,
                     t_range=(t0, t1), part="back", side=near_side, t_split=t_star, child=None)
        if front is None:
            if rec:
                rec.emit(EventKind.SPLIT, f"No front ({far_side}).", line=15, node=node_id,
                         t_range=(t0, t1), part="front", side=far_side, t_split=t_star, child=None)
            return None
        if rec:
            rec.emit(EventKind.SPLIT, f"Test front ({far_side})", line=15, node=node_id,
                     t_range=front, part="front", side=far_side, t_split=t_star, child=far)
        return self._ray_tree(ray, far, front[0], front[1], rec)       # return RayTreeIntersect( ray , far_child )

    def _leaf(self, ray: Ray, node_id: int, t0: float, t1: float, rec: Recorder | None) -> Hit | None:
        """Intersection of the closest primitive in the cell, or ``None`` if none."""
        shapes = self._nodes[node_id].primitives
        if not shapes:
            if rec:
                rec.emit(EventKind.SPLIT, "Empty cell. Recurse!", line=3, node=node_id, t_range=(t0, t1),
                         part="leaf", side=None, t_split=None, child=None)
            return None
        best: Hit | None = None
        outside: list[str] = []
        for k, index in enumerate(shapes):
            primitive = self.scene[index]
            found = primitive.intersect(ray)
            hit = Hit.of(found, index, primitive.label) if found is not None else None
            inside = hit is not None and t0 <= hit.t <= t1
            if hit is not None and not inside:
                outside.append(f"its hit at t = {fmt(hit.t)} is outside this cell" if len(shapes) == 1
                               else f"{primitive.name()}'s hit at t = {fmt(hit.t)} is outside this cell")
            if inside and closer(hit.t, index, best):  # type: ignore[union-attr]
                best = hit
            if rec:
                last_miss = k == len(shapes) - 1 and best is None
                if last_miss:
                    text = f"Missed {self._labels(node_id)}. Recurse!"
                    if outside:
                        text = f"Missed {self._labels(node_id)} in this cell ({'; '.join(outside)}). Recurse!"
                else:
                    text = (f"Test shape {primitive.name()}: " +
                            (f"hit at t = {fmt(hit.t)}" if inside else "missed" if hit is None  # type: ignore[union-attr]
                             else f"hit at t = {fmt(hit.t)}, outside this cell"))  # type: ignore[union-attr]
                rec.emit(EventKind.PRIM_TEST, text, line=3, node=node_id, primitive=index, t_range=(t0, t1),
                         key=last_miss, hit=hit is not None, t=hit.t if hit else None, inside=inside)
        if best is not None:
            self.record_best(best, rec, line=3, node=node_id, key=False,
                             narration=f"{best.label} is hit at t = {fmt(best.t)}, inside this cell")
        return best

    # Point query (Example 1) -----------------------------------------------

    def locate(self, point: ArrayLike, recorder: Recorder | None = None) -> Hit | None:
        """Example 1: the shape containing ``point``, found by recursively
        testing which side of each plane the point is on."""
        p = as_point(point, "query point")
        if len(self.scene) and p.shape[0] != self.scene.dim:
            raise ValueError(f"a {p.shape[0]}D point cannot be located in a {self.scene.dim}D scene")
        rec = recorder
        node_id = 0
        while self._nodes[node_id].plane is not None:
            node = self._nodes[node_id]
            if rec:
                rec.emit(EventKind.NODE_ENTER, f"Enter node {node.number}", line=1, node=node_id, key=False)
            side = point_side(node.plane, p)  # type: ignore[arg-type]
            child = getattr(node, side)
            target = self._nodes[child]
            goal = (str(target.number) if target.plane is not None
                    else f"Test {self._labels(child)}" if target.primitives else "empty cell")
            if rec:
                root = " (root)" if node_id == 0 else ""
                rec.emit(EventKind.SIDE_TEST, f"{side.capitalize()} of {node.number}{root} → {goal}",
                         line=5 if side == "right" else 6, node=node_id, side=side,
                         phi=node.plane.phi(p), child=child)  # type: ignore[union-attr]
            node_id = child
        if rec:
            rec.emit(EventKind.NODE_ENTER, f"Enter the cell {self.node_name(node_id)}", line=3,
                     node=node_id, key=False)
        found: Hit | None = None
        for index in self._nodes[node_id].primitives:
            inside = self.scene[index].contains_point(p, tolerance=self._pad)
            if rec:
                rec.emit(EventKind.PRIM_TEST, f"Test shape {self.scene[index].name()}: "
                         f"{'the point is on it' if inside else 'missed'}", line=3, node=node_id,
                         primitive=index, key=False, hit=inside, t=0.0 if inside else None)
            if inside and found is None:
                found = Hit(0.0, index, p, np.zeros_like(p), None, self.scene[index].label)
                self.record_best(found, rec, line=3, node=node_id, key=False)
        if found is None and self._nodes[node_id].primitives:
            text = f"Missed {self._labels(node_id)}. No intersection!"
        else:
            text = f"Intersection with {found.label}. Done!" if found else "Empty cell. No intersection!"
        return self.finish(found, rec, line=3, narration=text)

    def trace_point(self, point: ArrayLike) -> Trace:
        """Run :meth:`locate` with a recorder and return the whole trace."""
        recorder = Recorder()
        hit = self.locate(point, recorder)
        return Trace(self.kind, dict(self.params), recorder.events, hit, recorder.counters,
                     point=[float(x) for x in as_point(point)], pseudocode=POINT_PSEUDOCODE)
