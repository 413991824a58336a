"""The structure's tree at one step, as data: which nodes to draw, named as on the picture, in which state.

:func:`tree_model` reads a structure, the step's event and the draw list's node
states (``viz.drawlist.states.volume_codes``) and returns a :class:`TreeModel`,
independent of any size in pixels: :func:`viz.drawlist.tree_layout.tree_glyphs`
lays it out in a panel.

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
from viz.drawlist.states import STATE_CODES, State
from viz.drawlist.tree_collapse import TreeModel, TreeNode, collapse, count_entry, focus_keys, parents_first

__all__ = ["MAX_NODES", "MAX_CELLS", "TreeNode", "TreeModel", "tree_model"]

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
    states = [STATE_CODES[int(c)] for c in node_states]
    if structure.kind == "grid":
        return _row(structure, event, states, built, current)
    made = set(built) if built is not None else None
    entries = []
    for node in nodes:   # node ids are numbered parents first in every tree structure; sorted below anyway
        if made is not None and node.id not in made:
            continue
        parent = node.parent if node.parent is not None and (made is None or node.parent in made) else None
        entries.append(TreeNode(f"node-{node.id}", node.id, node.name, None if parent is None else f"node-{parent}",
                                _side(structure, node.id), states[node.id],
                                _labels(structure, node.primitives) if node.is_leaf else None))
    entries = parents_first(entries)
    focus = current if current is not None else (event.visited[-1] if event.visited else None)
    model = TreeModel("tree", structure.kind, tuple(entries), len(nodes), current, made is not None)
    model = _mark_path(model, focus)
    if len(entries) > MAX_NODES:
        model = collapse(model, focus_keys(model, MAX_NODES))
    return model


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


def _row(structure: Structure, event: Event, states: list[State], built: Iterable[int] | None,
         current: int | None) -> TreeModel:
    """A grid's row: the cells walked so far (a build: the cells listed so far), the latest last."""
    nodes = structure.node_list
    if built is not None:
        walked = sorted(set(built))
    else:
        walked = [int(structure.node_id(cell)) for cell in event.cells]   # type: ignore[attr-defined]
        if current is not None and (not walked or walked[-1] != current):
            walked.append(current)
    entries = []
    for node in dict.fromkeys(walked):
        entries.append(TreeNode(f"node-{node}", node, nodes[node].name, None, "", states[node],
                                _labels(structure, nodes[node].primitives), path=node == current))
    if len(entries) > MAX_CELLS:
        left_out = len(entries) - MAX_CELLS
        entries = [count_entry("more-cells", None, left_out, "cell")] + entries[left_out:]
    return TreeModel("row", structure.kind, tuple(entries), len(nodes), current, built is not None)
