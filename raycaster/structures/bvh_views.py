"""What the viewer and the exporters read of a BVH, made from its arrays at once.

:class:`~raycaster.structures.base.Structure` computes each of these from its
node views, one :class:`~raycaster.structures.base.NodeView` per node: for the
Stanford bunny's 139k nodes that is seconds before the first frame.  A BVH has
its nodes in flat arrays (:mod:`raycaster.structures.bvh_store`), so the same
values come from a few array operations here; the node views are made only for
the nodes someone reads (:attr:`BVHViews.node_list`).  The tests check every
value against :class:`Structure`'s own code.
"""

from __future__ import annotations

from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

from raycaster.structures.base import thickness
from raycaster.structures.cell_overlap import collector_paused
from raycaster.structures.bvh_store import KeptRows
from raycaster.structures.preorder import Preorder

if TYPE_CHECKING:
    from raycaster.structures.base import NodeView
    from raycaster.structures.bvh_store import BVHArrays


class BVHViews:
    """A mixin for :class:`~raycaster.structures.bvh.BVH`: its nodes' boxes, depths, roots,
    preorder and subtree sizes from ``self.arrays``."""

    arrays: "BVHArrays"

    @cached_property
    def node_list(self) -> KeptRows["NodeView"]:
        """:meth:`nodes`, each view made the first time it is read and kept."""
        views = self.nodes()  # type: ignore[attr-defined]
        return KeptRows(len(views), views.__getitem__)

    @cached_property
    def _has_box(self) -> np.ndarray:
        store = self.arrays
        return ~np.any(store.lo > store.hi, axis=1) if len(store) else np.zeros(0, dtype=bool)

    @cached_property
    def node_boxes(self) -> dict[int, tuple[tuple[float, ...], tuple[float, ...], None]]:
        """:attr:`Structure.node_boxes`: each node with a non-empty box, ``(lo, hi, None)`` (thickened
        as the traversal's boxes are, :attr:`BVH.boxes`)."""
        ids = np.flatnonzero(self._has_box)
        margin = thickness(self.scene) if self.params["thicken"] else 0.0  # type: ignore[attr-defined]
        with collector_paused():   # many new objects, none in a cycle: the collector would scan them again and again
            lo, hi = (self.arrays.lo[ids] - margin).tolist(), (self.arrays.hi[ids] + margin).tolist()
            return {i: (tuple(a), tuple(b), None) for i, a, b in zip(ids.tolist(), lo, hi)}

    @cached_property
    def node_has_box(self) -> np.ndarray:
        """A mask over node ids: the nodes in :attr:`node_boxes`."""
        return self._has_box.copy()

    @cached_property
    def node_depths(self) -> np.ndarray:
        """Every node's depth, by node id."""
        return self.arrays.depth.astype(np.int64, copy=True)

    @cached_property
    def node_names(self) -> list[str]:
        """Every node's name: its number from 1, as :meth:`nodes` names it."""
        with collector_paused():
            return [str(i + 1) for i in range(len(self.arrays))]

    @cached_property
    def node_leaves(self) -> np.ndarray:
        """A mask over node ids: the nodes without children."""
        return self.arrays.child_count == 0

    @cached_property
    def root_ids(self) -> list[int]:
        """The nodes without a parent (the root, 0)."""
        return np.flatnonzero(self.arrays.parent < 0).tolist()

    @cached_property
    def subtree_sizes(self) -> np.ndarray:
        """How many primitives each node's subtree stores (its own included)."""
        return self._summed_up(self.arrays.prim_count)

    def _summed_up(self, own: np.ndarray) -> np.ndarray:
        """Each node's ``own`` value plus those of every node under it."""
        store = self.arrays
        total = own.astype(np.int64, copy=True)
        for depth in range(int(store.depth.max(initial=0)), 0, -1):   # the deepest first: children before parents
            rows = np.flatnonzero(store.depth == depth)
            np.add.at(total, store.parent[rows], total[rows])
        return total

    @cached_property
    def preorder(self) -> Preorder:
        """:attr:`Structure.preorder`, walked over the arrays (no node views)."""
        store = self.arrays
        n = len(store)
        first, many = store.first_child.tolist(), store.child_count.tolist()
        order: list[int] = []
        stack = [int(r) for r in reversed(self.root_ids)]
        while stack:
            node = stack.pop()
            order.append(node)
            stack.extend(range(first[node] + many[node] - 1, first[node] - 1, -1))
        at = np.asarray(order, dtype=np.int64)
        size = self._summed_up(np.ones(n, dtype=np.int64))   # nodes in each subtree
        position = np.empty(n, dtype=np.int64)
        position[at] = np.arange(n)
        counts = store.prim_count[at]
        prim_start = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        starts = store.prim_start[at]
        prims = store.primitives[np.repeat(starts - prim_start[:-1], counts) + np.arange(int(counts.sum()))] \
            if len(counts) else np.zeros(0, dtype=np.int64)
        return Preorder(position, size, prim_start, prims.astype(np.int64))

    def shapes_below(self, node_id: int, most: int = 6) -> list[int] | int:
        """The primitives in ``node_id``'s subtree, sorted, or their count when more than ``most``."""
        total = int(self.subtree_sizes[node_id])
        if total > most:
            return total
        return sorted(int(p) for p in self.preorder.subtree_prims(node_id))
