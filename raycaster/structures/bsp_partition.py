"""Building a BSP tree: the planes given by hand, or an autopartition.

:class:`BSPPartition` holds the build of :class:`~raycaster.structures.bsp.BSP`
(which inherits it).  Given planes hang where the lesson says, and each
node's shapes go to the sides they touch; an autopartition splits each node
by the supporting plane of one of its shapes (or an axis-aligned plane
through the median centroid) that cuts the fewest shapes and best balances
the sides, breadth first, until a node holds at most ``max_prims`` shapes or
lies ``max_depth`` deep.  The geometry (clipping a shape to a half-space, the
candidate planes) is in :mod:`~raycaster.structures.bsp_build`; sorting many
shapes to a plane's sides at once, in :mod:`~raycaster.structures.bsp_split`.
"""

from __future__ import annotations

from typing import Any, Iterator

import numpy as np

from raycaster.geometry import Plane
from raycaster.structures.bsp_build import BSPNode, axis_plane, candidate_planes, split_shape
from raycaster.structures.bsp_split import Packed


class BSPPartition:
    """The build, mixed into :class:`~raycaster.structures.bsp.BSP`: it fills
    ``self._nodes`` (breadth first) from the planes given or from the shapes."""

    scene: Any
    max_prims: int
    max_depth: int
    _pad: float
    _fast: bool
    _slabs: dict[bytes, tuple[float, float]]
    _is_ball: np.ndarray
    _candidates: dict[int, list[Plane]]
    _nodes: list[BSPNode]


    def _add_child(self, parent: int, side: str) -> int:
        node = self._nodes[parent]
        sign = 1 if side == "right" else -1
        self._nodes.append(BSPNode(parent=parent, side=side, depth=node.depth + 1,
                                   region=node.region + [(node.plane, sign)]))  # type: ignore[list-item]
        child = len(self._nodes) - 1
        setattr(node, side, child)
        return child

    def _split_items(self, items: list, plane: Plane) -> tuple[list, list]:
        if self._fast:
            return Packed(self.scene, items, self._is_ball, self._slabs).split(plane, self._pad)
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
            if index not in self._candidates:
                self._candidates[index] = candidate_planes(self.scene[index])[:2]
            candidates += self._candidates[index]
        centroids = self.scene.centroids[[i for i, _ in items]]
        axis = axis_plane(centroids, depth)
        if axis is not None:
            candidates.append(axis)
        sample = items[:: max(1, len(items) // 64)]
        whole = Packed(self.scene, items, self._is_ball, self._slabs) if self._fast else None
        if whole is not None:
            packed = whole if len(sample) == len(items) else Packed(self.scene, sample, self._is_ball, self._slabs)
            counts = packed.counts_many(candidates, self._pad)
        else:
            counts = [tuple(len(side) for side in self._split_items(sample, plane)) for plane in candidates]
        scores: list[int] = []
        planes: list[Plane] = []
        for plane, (n_left, n_right) in zip(candidates, counts):
            if n_left < len(sample) or n_right < len(sample) or len(sample) < len(items):
                scores.append(4 * (n_left + n_right - len(sample)) + abs(n_left - n_right))
                planes.append(plane)
        n = len(items)
        for k in _lowest_first(scores):                 # the lowest score first, the earlier on a tie
            plane = planes[k]
            left, right = whole.split(plane, self._pad) if whole is not None else self._split_items(items, plane)
            if len(left) < n and len(right) < n:  # progress on both sides
                return plane, left, right
        return None


def _lowest_first(scores: list[int]) -> Iterator[int]:
    """The indices of ``scores``, lowest score first, the earlier of equal ones first
    (``sorted(range(n), key=scores.__getitem__)``, the first without sorting: it is usually taken)."""
    if not scores:
        return
    first = min(range(len(scores)), key=scores.__getitem__)
    yield first
    yield from (k for k in sorted(range(len(scores)), key=scores.__getitem__) if k != first)
