"""The k-d tree's reference build: a node, its plane, its shapes to each side, recursively.

:class:`KdBuild` holds the build of :class:`~raycaster.structures.kdtree.KdTree`
(which inherits it), one node at a time as the lecture describes it: a region
holding at most ``max_prims`` shapes, or at depth ``max_depth``, is a leaf; any
other is cut by a plane (the median of the shapes' centroids on alternating
axes, the cheapest plane by the surface area heuristic, or the next split given
by hand), and each shape goes to every side it touches.  Big meshes take the
compiled loop of :mod:`~raycaster.structures.kd_build` instead, which makes this
same tree node for node (:meth:`KdBuild._nodes_of` reads it back); this build
stays the oracle of its tests.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from raycaster.geometry import AABB
from raycaster.narration import AXES, fmt
from raycaster.structures import kd_build
from raycaster.structures.kd_planes import SAH_BINS

if TYPE_CHECKING:
    from raycaster.scene import Scene
    from raycaster.structures.kdtree_given import GivenSplit


#: A split: axis, position, and the shapes of the left and right sides.
Split = tuple[int, float, tuple[int, ...], tuple[int, ...]]


class BuildStep(NamedTuple):
    """One split of the build, in build order: node ``node`` cut at ``p[axis] = position``."""

    node: int
    axis: int
    position: float


@dataclass
class _Node:
    """A node under construction: its region, and either shapes (leaf) or a split."""

    region: AABB
    depth: int
    parent: int | None
    primitives: tuple[int, ...] = ()
    axis: int = -1
    position: float = 0.0
    left: int = -1
    right: int = -1

    @property
    def is_leaf(self) -> bool:
        return self.left < 0


def halves(region: AABB, axis: int, position: float) -> tuple[AABB, AABB]:
    """The left (``p[axis] <= position``) and right (``>= position``) halves of ``region``."""
    left_hi, right_lo = region.hi.copy(), region.lo.copy()
    left_hi[axis] = right_lo[axis] = position
    return AABB(region.lo.copy(), left_hi), AABB(right_lo, region.hi.copy())


def surface_areas(extents: np.ndarray) -> np.ndarray:
    """``(k, dim)`` box extents to ``(k,)`` surface areas (perimeters in 2D),
    as :meth:`AABB.surface_area` computes them one box at a time."""
    if extents.shape[1] == 2:
        return 2.0 * extents.sum(axis=1)
    e0, e1, e2 = extents.T
    return 2.0 * (e0 * e1 + e1 * e2 + e2 * e0)


class KdBuild:
    """The reference build, mixed into :class:`~raycaster.structures.kdtree.KdTree`:
    it fills ``self._nodes`` in preorder from the tree's parameters."""

    scene: "Scene"
    given: "list[GivenSplit] | None"
    max_prims: int
    max_depth: int
    split: str
    pad: float
    _lo: np.ndarray
    _hi: np.ndarray
    _centroids: np.ndarray
    _nodes: "list[_Node]"

    def _build(self, region: AABB, prims: tuple[int, ...], depth: int, parent: int | None,
               given: int | None = None) -> int:
        """Make the node of ``region`` holding ``prims`` and, unless it stops, its two children
        (split by the given split number ``given + 1``, when the splits are given by hand)."""
        node_id = len(self._nodes)  # preorder: a node's id comes before its children's
        node = _Node(region, depth, parent, prims)
        self._nodes.append(node)
        if self.given is not None:   # given by hand: a split where one is given, else a leaf
            found = None if given is None else self._given_split(region, prims, given)
        elif len(prims) <= self.max_prims or depth >= self.max_depth:
            return node_id
        else:
            found = self._median_split(region, prims, depth) if self.split == "median" \
                else self._sah_split(region, prims)
        if found is None:  # no plane reduces the count on both sides
            return node_id
        node.axis, node.position, left_prims, right_prims = found
        node.primitives = ()
        left_region, right_region = halves(region, node.axis, node.position)
        node.left = self._build(left_region, left_prims, depth + 1, node_id, self._given_child(given, "left"))
        node.right = self._build(right_region, right_prims, depth + 1, node_id, self._given_child(given, "right"))
        return node_id

    def _given_split(self, region: AABB, prims: tuple[int, ...], given: int) -> Split:
        """The given split number ``given + 1``; it must cut its region."""
        axis, position = self.given[given].axis, self.given[given].at  # type: ignore[index]
        lo, hi = float(region.lo[axis]), float(region.hi[axis])
        if not lo < position < hi:
            raise ValueError(f"kdtree: splits[{given}].at: must lie inside its region "
                             f"({AXES[axis]} from {fmt(lo)} to {fmt(hi)}), got {fmt(position)}")
        return (axis, position, *self._distribute(region, prims, axis, position))

    def _given_child(self, given: int | None, side: str) -> int | None:
        """The index of the given split on ``side`` of split ``given``, or None (a leaf there)."""
        if given is None:
            return None
        return next((k for k, s in enumerate(self.given or ()) if s.parent == given + 1 and s.side == side), None)

    @staticmethod
    def _nodes_of(tree: kd_build.KdArrays) -> list[_Node]:
        """The nodes of a tree built by :func:`~raycaster.structures.kd_build.build_arrays`."""
        prims, start = tree.prims.tolist(), tree.start.tolist()
        return [_Node(AABB(lo, hi), depth, None if parent < 0 else parent, tuple(prims[start[i]:start[i + 1]]),
                      axis, position, left, right)
                for i, (lo, hi, axis, position, left, right, parent, depth) in enumerate(zip(
                    tree.region_lo, tree.region_hi, tree.axis.tolist(), tree.position.tolist(), tree.left.tolist(),
                    tree.right.tolist(), tree.parent.tolist(), tree.depth.tolist()))]

    def _median_split(self, region: AABB, prims: tuple[int, ...], depth: int) -> Split | None:
        """Split along ``depth % dim`` (or the next axis that separates) at the median centroid."""
        for step in range(self.scene.dim):
            axis = (depth + step) % self.scene.dim
            lo, hi = float(region.lo[axis]), float(region.hi[axis])
            centroids = np.sort(np.clip(self._centroids[list(prims), axis], lo, hi))
            half = len(centroids) // 2  # the plane between the two middle centroids
            position = float((centroids[half - 1] + centroids[half]) / 2)
            if not lo < position < hi:  # keep the plane strictly inside the region
                position = (lo + hi) / 2
            if not lo < position < hi:
                continue
            left, right = self._distribute(region, prims, axis, position)
            if len(left) < len(prims) and len(right) < len(prims):
                return axis, position, left, right
        return None

    def _sah_split(self, region: AABB, prims: tuple[int, ...]) -> Split | None:
        """The cheapest plane by the surface area heuristic, or ``None`` if a leaf is cheaper."""
        count, index = len(prims), list(prims)
        best_cost, best_plane = float(count), None
        node_area = region.surface_area()
        for axis in range(self.scene.dim):
            los, his = np.sort(self._lo[index, axis]), np.sort(self._hi[index, axis])
            edges = np.unique(np.concatenate([los, his]))
            candidates = (edges[:-1] + edges[1:]) / 2  # between consecutive bound edges
            candidates = candidates[(candidates > region.lo[axis]) & (candidates < region.hi[axis])]
            if len(candidates) > SAH_BINS:
                candidates = candidates[np.linspace(0, len(candidates) - 1, SAH_BINS).astype(int)]
            # Shapes whose padded bounds reach each side (what _distribute lists, at most).
            n_left = np.searchsorted(los, candidates + self.pad, side="right")
            n_right = count - np.searchsorted(his, candidates - self.pad, side="left")
            left_ext = np.tile(region.extent, (len(candidates), 1))
            right_ext = left_ext.copy()
            left_ext[:, axis] = candidates - region.lo[axis]
            right_ext[:, axis] = region.hi[axis] - candidates
            costs = 1.0 + (surface_areas(left_ext) * n_left
                           + surface_areas(right_ext) * n_right) / node_area
            costs[(n_left >= count) | (n_right >= count)] = np.inf  # no progress on a side
            if len(costs) and costs.min() < best_cost:
                best_cost, best_plane = float(costs.min()), (axis, float(candidates[costs.argmin()]))
        if best_plane is None:
            return None
        axis, position = best_plane  # bound counts are upper bounds: both sides shrink
        return (axis, position, *self._distribute(region, prims, axis, position))

    def _distribute(self, region: AABB, prims: tuple[int, ...], axis: int,
                    position: float) -> tuple[tuple[int, ...], tuple[int, ...]]:
        """The shapes of each side, conservatively: every padded half a shape touches.

        A shape whose bounds lie clear of the plane goes to its side.  A shape
        whose bounds straddle it is connected, so it crosses the plane; if its
        bounds fit in the region along the other axes it crosses inside the
        region and belongs to both sides.  Only the others need ``overlaps_box``.
        """
        index = np.array(prims, dtype=np.int64)
        los, his = self._lo[index], self._hi[index]
        outer = region.padded(self.pad)
        within = (los >= outer.lo) & (his <= outer.hi)
        within[:, axis] = True
        only_left = his[:, axis] < position - self.pad
        only_right = los[:, axis] > position + self.pad
        both = ~only_left & ~only_right & within.all(axis=1)
        left_box, right_box = (half.padded(self.pad) for half in halves(region, axis, position))
        left: list[int] = []
        right: list[int] = []
        for i, shape_index in enumerate(prims):
            on_left, on_right = not only_right[i], not only_left[i]
            if on_left and on_right and not both[i]:
                # The shape touches the region, so it touches one half at least; a
                # half holding its centroid (a point of it) needs no test either.
                shape, centroid = self.scene[shape_index], self._centroids[shape_index]
                on_left = left_box.contains(centroid) or shape.overlaps_box(left_box)
                on_right = (not on_left or right_box.contains(centroid)
                            or shape.overlaps_box(right_box))
            if on_left:
                left.append(shape_index)
            if on_right:
                right.append(shape_index)
        return tuple(left), tuple(right)
