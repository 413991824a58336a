"""The structure's tree at one step, as data: which nodes to draw, named as on the picture, in which state.

:func:`tree_model` reads a structure, the step's event and the draw list's node
states (``viz.drawlist.states.volume_codes``) and returns a :class:`TreeModel`,
independent of any size in pixels; :func:`tree_glyphs` (from
:mod:`viz.drawlist.tree_layout`, given here too) lays it out in a panel's pixel box.

- BVH, octree (quadtree), k-d tree and BSP: a *tree*, one entry per node, each
  with its parent, the side of its parent it hangs on, its state and, for a
  leaf, its shapes' labels.  A tree of more than :data:`MAX_NODES` nodes keeps
  only the path from the root to the current node, each path node's children
  and the current node's children; the rest is collapsed into *counts*
  (entries that say "+ 117 nodes"), so the entries' ``count`` always add up to
  the tree's size.
- Grid: a *row* of the cells walked so far, in walking order.
- Naive loop: no tree (``None``).  The loop has no structure to draw: it
  tests the shapes in scene order, and the picture already marks each one
  tested, missed or hit.
- A build trace: the nodes built so far (``built``).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Iterable

import numpy as np

from raycaster.events import Event
from raycaster.structures import Structure
from viz.drawlist.states import STATE_CODES
from viz.drawlist.tree_collapse import TreeModel, TreeNode, count_entry, parents_first
from viz.drawlist.tree_layout import tree_glyphs

__all__ = ["MAX_NODES", "MAX_CELLS", "TreeNode", "TreeModel", "tree_model", "tree_glyphs"]

#: The most structure nodes a model lists by name; a bigger tree is collapsed around the current node.
MAX_NODES = 25
#: The most cells a grid's row lists; earlier ones are counted ("+ 12 cells").
MAX_CELLS = 24


def tree_model(structure: Structure, event: Event, node_states: np.ndarray,
               built: Iterable[int] | None = None) -> TreeModel | None:
    """The diagram of ``structure``'s tree at ``event``.

    Parameters
    ----------
    structure : Structure
    event : Event
        The step shown.
    node_states : (n,) int array
        Every node's state code (an index into ``STATE_CODES``), as the draw list has it.
    built : iterable of int, optional
        For a build trace: the nodes built so far (only those are listed).

    Returns
    -------
    TreeModel or None
        ``None`` for a structure without nodes (the naive loop).
    """
    nodes = structure.node_list
    if not nodes:
        return None
    current = event.node if event.node is not None and 0 <= event.node < len(nodes) else None
    made = set(built) if built is not None else None
    if structure.kind == "grid":
        return _row(structure, event, node_states, made, current)
    focus = current if current is not None else (event.visited[-1] if event.visited else None)
    if made is not None and focus not in made:
        focus = None
    listed = len(nodes) if made is None else len(made)
    ids = (range(len(nodes)) if made is None else sorted(made)) if listed <= MAX_NODES \
        else _focus_ids(structure, focus, made)
    position = structure.preorder.position
    ids = sorted(ids, key=lambda i: int(position[i]))   # siblings in the structure's order (left before right)
    kept = set(ids)
    weights = _subtree_weights(structure, made)
    entries = []
    for node_id in ids:
        node = nodes[node_id]
        parent = node.parent if node.parent in kept else None
        entries.append(TreeNode(f"node-{node_id}", node_id, node.name, None if parent is None else f"node-{parent}",
                                _side(structure, node_id), STATE_CODES[int(node_states[node_id])],
                                _labels(structure, node.primitives) if node.is_leaf else None))
        hidden = sum(int(weights[c]) for c in node.children if c not in kept)
        if hidden:
            entries.append(count_entry(f"more-{node_id}", f"node-{node_id}", hidden))
    model = TreeModel("tree", structure.kind, tuple(parents_first(entries)), len(nodes), current, made is not None)
    return _mark_path(model, focus)


def _focus_ids(structure: Structure, focus: int | None, made: set[int] | None) -> list[int]:
    """The nodes a big tree lists: the path from the root to ``focus``, the children of ``focus``, then
    (deepest first) each path node's children, while at most :data:`MAX_NODES` are listed."""
    nodes = structure.node_list
    path: list[int] = []
    node = focus
    while node is not None:
        path.append(node)
        node = nodes[node].parent
    path.reverse()
    roots = [r for r in structure.root_ids if made is None or r in made]
    keep = dict.fromkeys(roots + path)
    for upper in [focus] + path[-2::-1] if focus is not None else []:
        below = [c for c in nodes[upper].children if made is None or c in made]
        if len(keep) + len(below) > MAX_NODES:
            break
        keep.update(dict.fromkeys(below))
    return list(keep)


def _subtree_weights(structure: Structure, made: set[int] | None) -> np.ndarray:
    """How many nodes (built nodes, for a build) each node's subtree holds, itself included, by node id."""
    order = structure.preorder
    if made is None:
        return order.size
    mark = np.zeros(len(order.size) + 1, dtype=np.int64)
    mark[order.position[np.fromiter(made, dtype=np.int64, count=len(made))] + 1] = 1
    sums = np.cumsum(mark)
    return sums[order.position + order.size] - sums[order.position]


def _labels(structure: Structure, primitives: Iterable[int]) -> tuple[str, ...]:
    return tuple(structure.scene[int(i)].name() for i in primitives)


def _side(structure: Structure, node_id: int) -> str:
    """The side of its parent ``node_id`` hangs on: ``"left"``/``"right"`` or the child's index."""
    nodes = structure.node_list
    parent = nodes[node_id].parent
    if parent is None:
        return ""
    index = nodes[parent].children.index(node_id)
    if structure.kind == "bsp":
        own = getattr(structure, "_nodes", None)   # a BSP node may lack a side: ask the node itself
        side = getattr(own[node_id], "side", None) if own is not None else None
        return side or ("left", "right")[index]
    if structure.kind == "kdtree":
        return ("left", "right")[index]
    return str(index)


def _mark_path(model: TreeModel, focus: int | None) -> TreeModel:
    """``model`` with ``path`` set on the entries from the root to ``focus`` (and on ``focus``)."""
    by_key = {n.key: n for n in model.nodes}
    on_path: set[str] = set()
    key = f"node-{focus}" if focus is not None else None
    while key is not None and key in by_key:
        on_path.add(key)
        key = by_key[key].parent
    nodes = tuple(replace(n, path=n.key in on_path) for n in model.nodes)
    return replace(model, nodes=nodes)


def _row(structure: Structure, event: Event, node_states: np.ndarray, made: set[int] | None,
         current: int | None) -> TreeModel:
    """A grid's row: the cells walked so far (a build: the cells listed so far), the latest last."""
    nodes = structure.node_list
    if made is not None:
        walked = sorted(made)
    else:
        walked = [int(structure.node_id(cell)) for cell in event.cells]   # type: ignore[attr-defined]
        if current is not None and (not walked or walked[-1] != current):
            walked.append(current)
    walked = list(dict.fromkeys(walked))
    left_out = max(0, len(walked) - MAX_CELLS)
    entries = [count_entry("more-cells", None, left_out, "cell")] if left_out else []
    for node in walked[left_out:]:
        entries.append(TreeNode(f"node-{node}", node, nodes[node].name, None, "", STATE_CODES[int(node_states[node])],
                                _labels(structure, nodes[node].primitives), path=node == current))
    return TreeModel("row", structure.kind, tuple(entries), len(nodes), current, made is not None)
