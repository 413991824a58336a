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

from enum import Enum
from typing import Any, Callable

import numpy as np

from raycaster.events import Event, EventKind
from raycaster.structures import Structure
from raycaster.structures.preorder import Preorder


class State(str, Enum):
    """How an element stands at this step: one vocabulary for shapes, boxes, cells,
    regions, planes and tree nodes, spelled as the SVG's ``data-state`` values."""

    UNTESTED = "untested"      # not reached yet
    TESTING = "testing"        # being tested at this very step
    CURRENT = "current"        # the node the step is at
    PATH = "path"              # on the way from the root to the current node
    VISITED = "visited"        # walked through, done, nothing hit there (a trail)
    PENDING = "pending"        # deferred: waiting on the stack, to be visited
    PRUNED = "pruned"          # skipped by early exit
    SKIPPED = "skipped"        # never needed: inside a box the ray missed, or on a side not taken
    MISSED = "missed"          # tested, and the ray missed it
    HIT = "hit"                # tested, and the ray hit it
    CLOSEST = "closest"        # the closest hit so far


#: The states in code order: a state array holds ``STATE_CODES.index(state)``.
STATE_CODES = list(State)
CODE = {state: k for k, state in enumerate(STATE_CODES)}


def node_views(structure: Structure) -> list:
    """``structure.nodes()``, computed once per structure (:attr:`Structure.node_list`)."""
    return structure.node_list


def tree_order(structure: Structure) -> Preorder:
    """The preorder numbering of ``structure``'s nodes (:attr:`Structure.preorder`, computed once)."""
    return structure.preorder


def as_ids(values: Any) -> np.ndarray:
    """Node or shape ids (any iterable of ints) as an int64 array, for indexing."""
    return np.asarray(list(values), dtype=np.int64)


def _below_mark(order: Preorder, nodes: np.ndarray, count: int, itself: bool) -> np.ndarray:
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
    bank = structure.drawn_items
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
