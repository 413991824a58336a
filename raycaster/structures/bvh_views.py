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

import operator
from collections.abc import Mapping
from functools import cached_property
from typing import TYPE_CHECKING, Iterator

import numpy as np

from raycaster.structures.base import thickness
from raycaster.structures.cell_overlap import collector_paused
from raycaster.structures.bvh_store import KeptRows
from raycaster.structures.preorder import Preorder

if TYPE_CHECKING:
    from raycaster.structures.base import NodeView
    from raycaster.structures.bvh_store import BVHArrays


#: A node's box as the viewer reads it: ``(lo, hi, None)`` in plain floats.
Box = tuple[tuple[float, ...], tuple[float, ...], None]


class BoxRows(Mapping[int, Box]):
    """``bvh.node_boxes``: node ``i``'s box ``(lo[i] - margin, hi[i] + margin, None)`` in plain
    floats, for each node ``has_box`` marks, made when read (a frame reads a few of 139k)."""

    def __init__(self, lo: np.ndarray, hi: np.ndarray, has_box: np.ndarray, margin: float) -> None:
        self._lo, self._hi, self._has, self._margin = lo, hi, has_box, margin

    def __getitem__(self, node: int) -> Box:
        try:
            k = operator.index(node)
        except TypeError:
            raise KeyError(node) from None
        if not 0 <= k < len(self._has) or not self._has[k]:
            raise KeyError(node)
        return tuple((self._lo[k] - self._margin).tolist()), tuple((self._hi[k] + self._margin).tolist()), None

    def __iter__(self) -> Iterator[int]:
        return iter(np.flatnonzero(self._has).tolist())

    def __len__(self) -> int:
        return int(np.count_nonzero(self._has))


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
    def node_boxes(self) -> BoxRows:
        """:attr:`Structure.node_boxes`: each node with a non-empty box, ``(lo, hi, None)`` (thickened
        as the traversal's boxes are, :attr:`BVH.boxes`), made when read."""
        margin = thickness(self.scene) if self.params["thicken"] else 0.0  # type: ignore[attr-defined]
        return BoxRows(self.arrays.lo, self.arrays.hi, self._has_box, margin)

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
            return list(map(str, range(1, len(self.arrays) + 1)))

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
        """:attr:`Structure.preorder`, from the arrays (no node views, no walk).

        In depth-first preorder a node comes right after its parent and the
        subtrees of its earlier siblings; siblings are side by side in the arrays
        (``first_child`` on), so those subtrees' sizes are one difference of a
        running sum.  The roots come one after another.  Parents before
        children: one array step per depth.
        """
        store = self.arrays
        n = len(store)
        size = self._summed_up(np.ones(n, dtype=np.int64))   # nodes in each subtree
        before = np.concatenate([[0], np.cumsum(size)])     # before[i]: the nodes of the subtrees of 0 .. i - 1
        position = np.empty(n, dtype=np.int64)
        roots = np.asarray(self.root_ids, dtype=np.int64)
        position[roots] = np.cumsum(size[roots]) - size[roots]
        for depth in range(1, int(store.depth.max(initial=0)) + 1):
            rows = np.flatnonzero((store.depth == depth) & (store.parent >= 0))
            parent = store.parent[rows]
            position[rows] = position[parent] + 1 + before[rows] - before[store.first_child[parent]]
        at = np.empty(n, dtype=np.int64)
        at[position] = np.arange(n)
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
