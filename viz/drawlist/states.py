"""Which state each node and each shape is in at one step of a trace, as arrays.

A step's event says which boxes the ray missed (``rejected``), which children
early exit skipped (``pruned``), which boxes it entered and which shapes it
tested.  From that, every node and every shape gets a :class:`State`: a node
inside a missed or pruned box is *skipped*, and so (in a BVH) is every shape
stored under it.  The tree is numbered once in depth-first preorder
(:class:`TreeOrder`), so "everything under this node" is one slice of an
array; a step costs a few numpy operations, not a walk of the tree, and a
100k-triangle BVH (200k nodes) steps in milliseconds.

:func:`volume_items` then turns the node states into the draw list's
:class:`~viz.drawlist.items.VolumeItem` rows, reusing the same (frozen) item for a
node in the same state from one step to the next.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from typing import Any, Callable

import numpy as np

from raycaster.events import Event, EventKind
from raycaster.structures import Structure


class State(str, Enum):
    """How an element stands at this step."""

    UNTESTED = "untested"
    TESTING = "testing"        # being tested at this very step
    MISSED = "missed"          # tested, and the ray missed it
    HIT = "hit"                # tested, and the ray hit it (or the box was entered)
    PRUNED = "pruned"          # skipped by early exit
    SKIPPED = "skipped"        # never needed: inside a box the ray missed


#: The states in code order: a state array holds ``STATE_CODES.index(state)``.
STATE_CODES = list(State)
CODE = {state: k for k, state in enumerate(STATE_CODES)}


def node_views(structure: Structure) -> list:
    """``structure.nodes()``, computed once per structure (structures do not change once built)."""
    cached = getattr(structure, "_drawlist_nodes", None)
    if cached is None:
        cached = structure.nodes()
        structure._drawlist_nodes = cached  # type: ignore[attr-defined]
    return cached


@dataclass(frozen=True)
class TreeOrder:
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

    def subtree_prims(self, node: int) -> np.ndarray:
        """The primitives stored in ``node`` and every node under it."""
        p = int(self.position[node])
        return self.prims[self.prim_start[p]:self.prim_start[p + int(self.size[node])]]


def tree_order(structure: Structure) -> TreeOrder:
    """The preorder numbering of ``structure``'s nodes (computed once per structure)."""
    cached = getattr(structure, "_drawlist_order", None)
    if cached is not None:
        return cached
    nodes = node_views(structure)
    n = len(nodes)
    order: list[int] = []
    stack = [node.id for node in reversed(nodes) if node.parent is None]   # a forest: its roots in order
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
    cached = TreeOrder(position, size, prim_start, prims)
    structure._drawlist_order = cached  # type: ignore[attr-defined]
    return cached


def as_ids(values: Any) -> np.ndarray:
    """Node or shape ids (any iterable of ints) as an int64 array, for indexing."""
    return np.asarray(list(values), dtype=np.int64)


def _below_mark(order: TreeOrder, nodes: np.ndarray, count: int, itself: bool) -> np.ndarray:
    """A mask over node ids: the nodes under each of ``nodes`` (and each one itself if ``itself``)."""
    mark = np.zeros(count + 1, dtype=np.int64)
    if len(nodes):
        start = order.position[nodes] + (0 if itself else 1)
        np.add.at(mark, start, 1)
        np.add.at(mark, order.position[nodes] + order.size[nodes], -1)
    in_preorder = np.cumsum(mark[:count]) > 0
    return in_preorder[order.position]


def volume_codes(structure: Structure, event: Event) -> np.ndarray:
    """The state code of every node at ``event`` (``(n,)`` int8, see :data:`STATE_CODES`).

    The inside of a missed or pruned box is skipped; then the boxes entered
    are hit, the missed ones missed, the pruned ones pruned, and the node
    under test (if any) is being tested — in that order, later ones winning.
    """
    nodes = node_views(structure)
    count = len(nodes)
    codes = np.full(count, CODE[State.UNTESTED], dtype=np.int8)
    if not count:
        return codes
    rejected, pruned = as_ids(event.rejected), as_ids(event.pruned)
    codes[_below_mark(tree_order(structure), np.concatenate([rejected, pruned]), count, itself=False)] = \
        CODE[State.SKIPPED]
    codes[as_ids([*event.box_hits, *event.visited])] = CODE[State.HIT]
    codes[rejected] = CODE[State.MISSED]
    codes[pruned] = CODE[State.PRUNED]
    if event.node is not None and event.kind not in (EventKind.DONE, EventKind.PRUNE) and 0 <= event.node < count:
        codes[event.node] = CODE[State.TESTING]
    return codes


def shape_codes(structure: Structure, event: Event) -> np.ndarray:
    """The state code of every shape of the scene at ``event`` (``(m,)`` int8).

    In a BVH the shapes under a missed box are skipped and those under a
    pruned one pruned; then the tested shapes are hit or missed, and the
    shape under test (if any) is being tested.
    """
    codes = np.full(len(structure.scene), CODE[State.UNTESTED], dtype=np.int8)
    if structure.kind == "bvh":
        order = tree_order(structure)
        for node_id in event.rejected:
            codes[order.subtree_prims(node_id)] = CODE[State.SKIPPED]
        for node_id in event.pruned:
            codes[order.subtree_prims(node_id)] = CODE[State.PRUNED]
    tested = as_ids(event.tested)
    if len(tested):
        hit = np.isin(tested, as_ids(event.hit_primitives))
        codes[tested] = np.where(hit, CODE[State.HIT], CODE[State.MISSED])
    if event.kind is EventKind.PRIM_TEST and event.primitive is not None:
        codes[event.primitive] = CODE[State.TESTING]
    return codes


def volume_items(structure: Structure, codes: np.ndarray, keep: np.ndarray, pending: set[int],
                 make: Callable[[int, State, bool], Any]) -> list:
    """The items of the nodes ``keep`` selects (a mask over node ids), in node order, in their states ``codes``.

    ``make(node, state, pending)`` makes an item; one made for a node not
    pending is kept per structure and state and given again at the next step
    that shows the node in that state (items are frozen: sharing is safe).
    """
    bank: dict[int, tuple[np.ndarray, np.ndarray]] = getattr(structure, "_drawlist_items", None) or {}
    structure._drawlist_items = bank  # type: ignore[attr-defined]
    chosen = np.flatnonzero(keep)
    wanted = codes[chosen]
    items = np.empty(len(chosen), dtype=object)
    for code in np.unique(wanted):
        rows = np.flatnonzero(wanted == code)
        ids = chosen[rows]
        made, have = bank.setdefault(int(code), (np.empty(len(codes), dtype=object), np.zeros(len(codes), bool)))
        state = STATE_CODES[int(code)]
        for node_id in ids[~have[ids]]:
            made[node_id] = make(int(node_id), state, False)
        have[ids] = True
        items[rows] = made[ids]
    if pending:
        for row in np.flatnonzero(np.isin(chosen, as_ids(pending))):
            node_id = int(chosen[row])
            items[row] = make(node_id, STATE_CODES[int(codes[node_id])], True)
    return items.tolist()
