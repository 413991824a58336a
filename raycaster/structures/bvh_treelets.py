"""Lowering a built BVH's SAH cost by restructuring its treelets (Karras and Aila 2013).

A top-down builder decides each split once, looking down only.  Afterwards the
tree can be improved without changing what it contains: take a small *treelet*
(a node, its children, and repeatedly the biggest of the treelet's leaves opened
up, until it has :data:`TREELET_LEAVES` leaves), and find the binary tree over
those leaves whose inner nodes have the smallest total surface area, by dynamic
programming over the subsets of the leaves::

    cost(S) = SA(S) + min over splits S = P + (S - P) of  cost(P) + cost(S - P)
    cost({leaf}) = 0

(``SA(S)``: the surface area of the box around the leaves in ``S``).  If the best
tree is cheaper than the treelet as it is, the treelet's inner nodes are rewired
into it.  The treelet's leaves, being whole subtrees, stay as they are, and so do
every leaf's primitives: only how the inner nodes group them changes, so the SAH
cost (:meth:`~raycaster.structures.bvh.BVH.sah_cost`) can only go down.

Each pass visits every inner node once, bottom up (the BFS numbering backwards:
children before their parent), as a treelet's root; after each pass the tree is
numbered breadth first again.

What it buys, on the 81,920-triangle displaced icosphere of ``rayviz bench``
(one primitive a leaf; SAH cost as :meth:`~raycaster.structures.bvh.BVH.sah_cost`
counts it): 82.78 as built, 81.59 after one pass, 81.31 after two and 81.23
after three (:data:`PASSES`) with treelets of 8 leaves.  Treelets of 7 leaves
(a third of the work) end about 0.15 higher, 9 leaves (three times the work)
about 0.15 lower.  As Karras and Aila found, most of the gain comes in the first
pass and little after the third.

This module is the reference, on node objects;
:mod:`raycaster.structures.bvh_treelet_kernels` does the same on flat arrays.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
from numpy.typing import NDArray

from raycaster.structures.bvh_build import BuildNode

#: A treelet has at most this many leaves (Karras and Aila use 7; 8 is 255 subsets and about 3,000
#: splits to try, three times the work of 7, and finds more: see the module docstring).
TREELET_LEAVES = 8
#: Passes over the whole tree.
PASSES = 3
#: A treelet is rewired only if that saves more than this fraction of its inner nodes' area.
MIN_GAIN = 1e-9

Box = tuple[list[float], list[float]]


def area(lo: Sequence[float], hi: Sequence[float]) -> float:
    """Surface area (perimeter in 2D) of the box ``[lo, hi]``, as the kernels' ``box_area``."""
    if len(lo) == 2:
        return 2.0 * (max(hi[0] - lo[0], 0.0) + max(hi[1] - lo[1], 0.0))
    ex, ey, ez = max(hi[0] - lo[0], 0.0), max(hi[1] - lo[1], 0.0), max(hi[2] - lo[2], 0.0)
    return 2.0 * (ex * ey + ey * ez + ez * ex)


def union(a: Box, b: Box) -> Box:
    """The box around two boxes."""
    return [min(x, y) for x, y in zip(a[0], b[0])], [max(x, y) for x, y in zip(a[1], b[1])]


def node_boxes(nodes: list[BuildNode], lo: NDArray[np.float64], hi: NDArray[np.float64]) -> list[Box]:
    """Each node's box around its primitives and its children's boxes (children come after their parent)."""
    boxes: list[Box] = [([np.inf] * lo.shape[1], [-np.inf] * lo.shape[1]) for _ in nodes]
    for i in range(len(nodes) - 1, -1, -1):
        for p in nodes[i].primitives:
            boxes[i] = union(boxes[i], (lo[p].tolist(), hi[p].tolist()))
        for c in nodes[i].children:
            boxes[i] = union(boxes[i], boxes[c])
    return boxes


def form_treelet(nodes: list[BuildNode], boxes: list[Box], root: int) -> tuple[list[int], list[int]]:
    """The treelet under ``root``: its leaves and its inner nodes (``root`` first).  Starting from
    ``root``'s children, the treelet leaf with the biggest area that has children (the first, on a tie)
    is replaced by its two children, until there are :data:`TREELET_LEAVES` leaves or none can open."""
    leaves, inner = list(nodes[root].children), [root]
    while len(leaves) < TREELET_LEAVES:
        best, pick = -1.0, -1
        for j, node in enumerate(leaves):
            if nodes[node].children and area(*boxes[node]) > best:
                best, pick = area(*boxes[node]), j
        if pick < 0:
            break
        opened = leaves[pick]
        leaves[pick], second = nodes[opened].children
        leaves.append(second)
        inner.append(opened)
    return leaves, inner


def best_topology(leaf_boxes: list[Box]) -> tuple[list[float], list[Box], list[int]]:
    """The dynamic program over the subsets of the leaves (subset ``S`` is a bit mask):
    ``cost[S]``, ``box[S]``, and ``split[S]``, the part ``P`` of the best split (the part with
    ``S``'s lowest leaf; the first of the cheapest, trying the parts in increasing order)."""
    full = (1 << len(leaf_boxes)) - 1
    cost, split = [0.0] * (full + 1), [0] * (full + 1)
    box: list[Box] = [leaf_boxes[0]] * (full + 1)
    for s in range(1, full + 1):
        low = s & -s                                     # the lowest leaf in S
        if s == low:
            box[s] = leaf_boxes[low.bit_length() - 1]
            continue
        box[s] = union(box[s ^ low], box[low])
        best, part, rest = np.inf, 0, s ^ low
        q = 0
        while q != rest:                                 # P = low + Q, Q a submask of the rest but all of it,
            p = low | q                                  # in increasing order: each split once
            c = cost[p] + cost[s ^ p]
            if c < best:
                best, part = c, p
            q = (q - rest) & rest
        cost[s], split[s] = area(*box[s]) + best, part
    return cost, box, split


def restructure(nodes: list[BuildNode], boxes: list[Box], root: int) -> bool:
    """Rewire the treelet under ``root`` into its cheapest topology, if that saves area; whether it did."""
    leaves, inner = form_treelet(nodes, boxes, root)
    if len(leaves) < 3:                                  # two leaves: one way to join them
        return False
    cost, box, split = best_topology([boxes[leaf] for leaf in leaves])
    full = (1 << len(leaves)) - 1
    current = 0.0
    for node in inner:
        current += area(*boxes[node])
    if not cost[full] < current - MIN_GAIN * current:
        return False
    spare = iter(inner[1:])                              # the inner nodes, reused in order
    stack = [(full, root)]
    while stack:
        s, node = stack.pop()
        nodes[node].children = []
        for part in (split[s], s ^ split[s]):
            child = leaves[part.bit_length() - 1] if part & (part - 1) == 0 else next(spare)
            nodes[node].children.append(child)
            nodes[child].parent = node
            if part & (part - 1):
                boxes[child] = box[part]
                stack.append((part, child))
    return True


def renumber(nodes: list[BuildNode]) -> list[BuildNode]:
    """The same tree numbered breadth first from node 0, with depths."""
    order, new_id = [0], {0: 0}
    for node in order:                                   # grows as it goes: a breadth-first queue
        for child in nodes[node].children:
            new_id[child] = len(order)
            order.append(child)
    out = []
    for old in order:
        node = nodes[old]
        parent = None if node.parent is None else new_id[node.parent]
        depth = 0 if parent is None else out[parent].depth + 1
        out.append(BuildNode(list(node.primitives), [new_id[c] for c in node.children], parent, depth))
    return out


def optimize_tree(nodes: list[BuildNode], lo: NDArray[np.float64], hi: NDArray[np.float64],
                  passes: int = PASSES) -> list[BuildNode]:
    """``passes`` passes of treelet restructuring over a built binary tree (numbered breadth first):
    the same leaves with the same primitives, inner nodes regrouped, numbered breadth first again."""
    nodes = [BuildNode(list(n.primitives), list(n.children), n.parent, n.depth) for n in nodes]
    for _ in range(passes):
        boxes = node_boxes(nodes, lo, hi)
        changed = False
        for root in range(len(nodes) - 1, -1, -1):       # bottom up
            if nodes[root].children:
                changed |= restructure(nodes, boxes, root)
        if not changed:
            break
        nodes = renumber(nodes)
    return nodes
