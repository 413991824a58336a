"""Which state each node and each shape is in at one step of a trace, as arrays.

A step's event says which boxes the ray missed (``rejected``), which children
early exit skipped (``pruned``), which nodes and cells it walked, which wait on
the stack, which shapes it tested and the closest hit so far.  From that alone
(each event is a full snapshot), every node and every shape gets a
:class:`State` of the one vocabulary: the node the step is at is *current*,
its ancestors *path*, what was walked and left *visited* (the trail), a node
inside a missed or pruned box *skipped*, and so (in a BVH) is every shape
stored under it.  The tree is numbered once in depth-first preorder
(:class:`TreeOrder`), so "everything under this node" is one slice of an
array; a step costs a few numpy operations, not a walk of the tree, and a
100k-triangle BVH (200k nodes) steps in milliseconds.

:func:`viz.drawlist.volume_rows.volume_items` then turns the node states into the draw
list's :class:`~viz.drawlist.items.VolumeItem` rows, reusing the same (frozen) item for a
node in the same state from one step to the next.
"""

from __future__ import annotations

from enum import Enum
from typing import Any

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


#: Structures whose traversal picks a side of a split (BSP, k-d): a child of an entered node that
#: the ray did not reach, and that does not wait on the stack, is a side not taken (skipped).
SIDE_KINDS = ("bsp", "kdtree")


def _is_setup(event: Event) -> bool:
    """True for a query's setup frame (step 0: the scene and structure, nothing tested)."""
    return event.kind == "setup"


def _child_on(nodes: list, node: int, side: Any) -> int | None:
    """The ``"left"`` or ``"right"`` child of a split node (children are ``(left, right)``)."""
    children = nodes[node].children
    if side not in ("left", "right") or len(children) != 2:
        return None
    return int(children[0 if side == "left" else 1])


def focus(structure: Structure, event: Event) -> tuple[int | None, int | None]:
    """``(current, testing)``: the node the step is at, and the node (box, cell, region) tested now.

    A box test is at the box's parent and tests the box; a prune is at the pruned
    node's parent; a split or side test is at the split node and tests the child
    it names (the back/near side first); every other step is at its own node.
    Nothing is current at the setup and DONE steps.
    """
    nodes = node_views(structure)
    node = event.node
    if _is_setup(event) or event.kind is EventKind.DONE or node is None or not 0 <= node < len(nodes):
        return None, None
    if event.kind in (EventKind.BOX_TEST, EventKind.SLAB):   # (a slab test is a box test, axis by axis)
        return nodes[node].parent, node
    if event.kind is EventKind.PRUNE:
        return nodes[node].parent, None
    if event.kind in (EventKind.SPLIT, EventKind.SIDE_TEST):
        child = event.data.get("child")
        if child is None and event.data.get("visit"):
            child = _child_on(nodes, node, event.data["visit"][0])
        return node, (int(child) if child is not None else None)
    return node, None


def ancestors(structure: Structure, node: int | None) -> list[int]:
    """The nodes from ``node``'s parent up to the root (empty for ``None`` or a root)."""
    nodes, found = node_views(structure), []
    while node is not None and nodes[node].parent is not None:
        node = nodes[node].parent
        found.append(int(node))  # type: ignore[arg-type]
    return found


def entered(structure: Structure, event: Event) -> set[int]:
    """The nodes the ray walked into so far: entered tree nodes and visited grid cells."""
    walked = set(event.visited)
    node_id = getattr(structure, "node_id", None)
    if event.cells and callable(node_id):
        walked.update(int(node_id(cell)) for cell in event.cells)
    return walked


def not_needed(structure: Structure, event: Event, walked: set[int], current: int | None,
               testing: int | None, path: list[int]) -> list[int]:
    """Children the traversal decided it does not need: sides not taken (BSP, k-d: said by the
    split or side test, and kept while the traversal is below that node) and, once a node is
    finished (or the query is done), its children never reached; pending ones at DONE."""
    nodes, done = node_views(structure), event.kind is EventKind.DONE
    reached = walked | set(event.box_hits) | set(event.rejected) | set(event.pruned) | set(event.pending)
    if testing is not None:
        reached.add(testing)
    open_nodes = set(path) | ({current} if current is not None else set())
    waiting = set(event.data.get("visit", ()))           # k-d: the sides this split will visit
    if event.kind is EventKind.SPLIT and event.data.get("part") == "back" and event.data.get("child") is None:
        waiting = {"left", "right"} - {event.data.get("side")}   # BSP "No back": the front comes next
    deciding = event.kind in (EventKind.SPLIT, EventKind.SIDE_TEST) and structure.kind in SIDE_KINDS
    skipped = []
    for node in walked:
        if node == current and not deciding:
            continue   # the step is at this node: which of its sides it needs is not said yet
        if node in open_nodes and structure.kind not in SIDE_KINDS:
            continue
        for child in nodes[node].children:
            if child in reached:
                continue
            if node == current and event.kind is EventKind.SPLIT and \
                    any(_child_on(nodes, node, side) == child for side in waiting):
                continue
            skipped.append(int(child))
    if done:
        skipped += [n for n in event.pending if n not in walked]
    return skipped


def volume_codes(structure: Structure, event: Event) -> np.ndarray:
    """The state code of every node at ``event`` (``(n,)`` int8, see :data:`STATE_CODES`).

    In order, later ones winning: the inside of a missed, pruned or not-needed
    box is *skipped*; the nodes and cells walked are *visited* (they stay so to
    the end: the trail); boxes missed are *missed*, pruned ones *pruned*,
    deferred ones *pending* (none at DONE: what still waited was not needed,
    *skipped*); the node the step is at is *current*, its ancestors *path*, and
    the box, cell or side under test *testing*.  A node is never *hit*.  At the
    setup step everything is *untested*.
    """
    nodes = node_views(structure)
    count = len(nodes)
    codes = np.full(count, CODE[State.UNTESTED], dtype=np.int8)
    if not count or _is_setup(event):
        return codes
    done = event.kind is EventKind.DONE
    current, testing = focus(structure, event)
    path = ancestors(structure, current if current is not None else testing)
    walked = entered(structure, event)
    rejected, pruned = as_ids(event.rejected), as_ids(event.pruned)
    not_taken = as_ids(not_needed(structure, event, walked, current, testing, path))
    order = tree_order(structure)
    codes[_below_mark(order, np.concatenate([rejected, pruned, not_taken]), count, itself=False)] = \
        CODE[State.SKIPPED]
    codes[not_taken] = CODE[State.SKIPPED]
    codes[as_ids(walked)] = CODE[State.VISITED]
    waiting = as_ids(n for n in [*event.box_hits, *event.pending] if n not in walked)
    codes[waiting] = CODE[State.SKIPPED if done else State.PENDING]
    codes[rejected] = CODE[State.MISSED]
    codes[pruned] = CODE[State.PRUNED]
    codes[as_ids(p for p in path if 0 <= p < count)] = CODE[State.PATH]
    if current is not None:
        codes[current] = CODE[State.CURRENT]
    if testing is not None and 0 <= testing < count:
        codes[testing] = CODE[State.TESTING]   # its verdict shows from the next step on
    return codes


def shape_codes(structure: Structure, event: Event) -> np.ndarray:
    """The state code of every shape of the scene at ``event`` (``(m,)`` int8).

    In a BVH the shapes under a missed box are *skipped* and those under a
    pruned one *pruned*; then the tested shapes are *hit* or *missed*, the
    closest hit so far (``event.best``) is *closest*, and the shape under test
    is *testing* (its verdict shows from the next step on).  At DONE the shapes never tested are *skipped*; at the setup
    step all are *untested*.
    """
    codes = np.full(len(structure.scene), CODE[State.UNTESTED], dtype=np.int8)
    if _is_setup(event):
        return codes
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
    if event.best is not None and 0 <= event.best[1] < len(codes):
        codes[event.best[1]] = CODE[State.CLOSEST]
    if event.kind is EventKind.PRIM_TEST and event.primitive is not None:
        codes[event.primitive] = CODE[State.TESTING]
    if event.kind is EventKind.DONE:
        codes[codes == CODE[State.UNTESTED]] = CODE[State.SKIPPED]
    return codes


def states_used(drawlists: Any) -> list[State]:
    """The states that occur in any of ``drawlists``' shapes, volumes, planes and 3D triangles,
    in :class:`State` order (what a lesson's legend lists)."""
    used: set[State] = set()
    for dl in drawlists:
        used.update(item.state for item in [*dl.shapes, *dl.volumes, *dl.planes])
        if dl.triangle_states is not None and len(dl.triangle_states):
            used.update(STATE_CODES[int(c)] for c in np.unique(dl.triangle_states))
    return [state for state in State if state in used]

