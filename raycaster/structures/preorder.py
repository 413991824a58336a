"""A tree's nodes in depth-first preorder, so that each subtree is one run of positions
(the draw list marks a whole subtree at once with it)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from raycaster.structures.base import NodeView


@dataclass(frozen=True)
class Preorder:
    """A structure's nodes in depth-first preorder: each subtree is one run of positions.

    Attributes
    ----------
    position : (n,) int64 ndarray
        ``position[node]``: where the node comes in preorder.
    size : (n,) int64 ndarray
        How many nodes its subtree holds, itself included.
    prim_start : (n + 1,) int64 ndarray
        Over the primitives of the nodes in preorder, each node's own listed
        in turn: where the node at preorder position ``p`` starts its own (and
        its subtree's); ``prims[prim_start[p]:prim_start[p + size]]`` are all
        the primitives of that subtree.
    prims : (r,) int64 ndarray
        Those primitives.
    """

    position: np.ndarray
    size: np.ndarray
    prim_start: np.ndarray
    prims: np.ndarray

    @classmethod
    def of(cls, nodes: list[NodeView]) -> Preorder:
        """The preorder numbering of ``nodes`` (a forest: its roots in order)."""
        n = len(nodes)
        order: list[int] = []
        stack = [node.id for node in reversed(nodes) if node.parent is None]
        while stack:
            node_id = stack.pop()
            order.append(node_id)
            stack += reversed(nodes[node_id].children)
        size = np.ones(n, dtype=np.int64)
        for node_id in reversed(order):   # children come after their parent
            for child in nodes[node_id].children:
                size[node_id] += size[child]
        position = np.empty(n, dtype=np.int64)
        position[np.asarray(order, dtype=np.int64)] = np.arange(len(order))
        counts = np.array([len(nodes[i].primitives) for i in order], dtype=np.int64)
        prim_start = np.concatenate([[0], np.cumsum(counts)])
        prims = np.array([p for i in order for p in nodes[i].primitives], dtype=np.int64)
        return cls(position, size, prim_start, prims)

    def subtree_prims(self, node: int) -> np.ndarray:
        """The primitives stored in ``node`` and every node under it."""
        p = int(self.position[node])
        return self.prims[self.prim_start[p]:self.prim_start[p + int(self.size[node])]]
