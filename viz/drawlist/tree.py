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

from dataclasses import dataclass, replace
from typing import Iterable

import numpy as np

from raycaster.events import Event
from raycaster.structures import Structure
from viz.drawlist.states import STATE_CODES, State

__all__ = ["MAX_NODES", "TreeNode", "TreeModel", "tree_model", "collapse", "focus_keys", "elide"]

#: The most structure nodes a model lists by name; a bigger tree is collapsed around the current node.
MAX_NODES = 25
#: The most cells a grid's row lists; earlier ones are counted ("+ 12 cells").
MAX_CELLS = 24
#: The most shape labels a leaf lists; more read "A, B, C +2".
MAX_SHAPES = 3


@dataclass(frozen=True)
class TreeNode:
    """One entry of the diagram: a structure node, or a count of collapsed nodes.

    Attributes
    ----------
    key : str
        The SVG group id: ``"node-3"`` (structure node 3), or ``"more-3"`` for a
        count hanging under node 3 (``"more-path"``: the path's elided part).
    node : int or None
        The structure's node id; ``None`` for a count.
    name : str
        As on the picture: ``"3"`` (volume or cell 3, plane 3), ``"left of 2"``,
        ``"(1, 0)"``; a count's ``"+ 117 nodes"``.
    parent : str or None
        The parent entry's key (``None`` for the root, and in a row).
    side : str
        The edge from the parent: ``"left"``/``"right"`` (k-d tree, BSP) or the
        child's index (``"0"``, ``"1"``... BVH, octree); ``""`` for a root or a count.
    state : State or None
        The node's state at this step (``None`` for a count).
    shapes : tuple of str, or None
        A leaf's shapes' labels (``()``: an empty leaf); ``None`` for an inner node.
    path : bool
        On the way from the root to the current node, or the current node itself.
    count : int
        How many structure nodes the entry stands for: 1, or a count's number.
    """

    key: str
    node: int | None
    name: str
    parent: str | None
    side: str
    state: State | None
    shapes: tuple[str, ...] | None
    path: bool = False
    count: int = 1

    @property
    def is_count(self) -> bool:
        """True for an entry that counts collapsed nodes."""
        return self.node is None

    @property
    def shapes_text(self) -> str:
        """A leaf's shapes as the diagram writes them under it: ``"C, D"``, ``"∅"`` (empty), ``"A, B, C +2"``."""
        if self.shapes is None:
            return ""
        if not self.shapes:
            return "∅"
        text = ", ".join(self.shapes[:MAX_SHAPES])
        return text + (f" +{len(self.shapes) - MAX_SHAPES}" if len(self.shapes) > MAX_SHAPES else "")


@dataclass(frozen=True)
class TreeModel:
    """The diagram of a structure at one step.

    Attributes
    ----------
    kind : {"tree", "row"}
        A node-link tree, or a grid's row of cells walked.
    structure : str
        The structure's kind (``"bvh"``, ``"grid"``...).
    nodes : tuple of TreeNode
        A tree's entries, parents before children, children in the
        structure's order; a row's cells in walking order (a count first if
        earlier cells were left out).
    size : int
        The structure's nodes (a grid: cells) in all.
    current : int or None
        The node the step is at (the event's node), if any.
    build : bool
        A build trace: ``nodes`` are the nodes built so far.
    """

    kind: str
    structure: str
    nodes: tuple[TreeNode, ...]
    size: int
    current: int | None = None
    build: bool = False

    @property
    def shown(self) -> int:
        """How many structure nodes the entries stand for (their counts added up)."""
        return sum(n.count for n in self.nodes)

    def children(self) -> dict[str | None, list[TreeNode]]:
        """Each entry's key (``None``: the roots) to its children, in order."""
        found: dict[str | None, list[TreeNode]] = {}
        for n in self.nodes:
            found.setdefault(n.parent, []).append(n)
        return found

    def entry(self, node: int) -> TreeNode | None:
        """The entry of structure node ``node`` (``None`` if collapsed)."""
        return next((n for n in self.nodes if n.node == node), None)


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
    entries = _parents_first(entries)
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


def _parents_first(entries: list[TreeNode]) -> list[TreeNode]:
    """``entries`` in depth-first preorder from the roots (children in their given order)."""
    children: dict[str | None, list[TreeNode]] = {}
    for e in entries:
        children.setdefault(e.parent, []).append(e)
    order: list[TreeNode] = []
    stack = list(reversed(children.get(None, [])))
    while stack:
        e = stack.pop()
        order.append(e)
        stack += reversed(children.get(e.key, []))
    return order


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


def focus_keys(model: TreeModel, budget: int, siblings_levels: int | None = None,
               current_children: bool = True) -> set[str]:
    """The keys to keep of ``model``'s entries: the path, then (deepest first) each path node's children,
    while at most ``budget`` entries are kept.

    ``siblings_levels`` limits the path nodes whose children are kept to the
    deepest that many; ``current_children`` also keeps the children of the
    path's last node.
    """
    children = model.children()
    path = [n for n in model.nodes if n.path]
    keep = {n.key for n in path} | {n.key for n in children.get(None, [])}
    if not path:
        return keep
    last = path[-1]
    if current_children:
        below = [c.key for c in children.get(last.key, [])]
        if len(keep) + len(below) <= budget:
            keep.update(below)
    uppers = list(reversed(path[:-1]))
    if siblings_levels is not None:
        uppers = uppers[:siblings_levels]
    for node in uppers:
        below = [c.key for c in children.get(node.key, [])]
        if len(keep | set(below)) > budget:
            break
        keep.update(below)
    return keep


def collapse(model: TreeModel, keep: set[str]) -> TreeModel:
    """``model`` with only the entries in ``keep`` (and their ancestors); under each kept entry the
    children left out become one count (``"more-<node>"``) of all the nodes they stood for."""
    children = model.children()
    by_key = {n.key: n for n in model.nodes}
    wanted = set()
    for key in keep:
        while key is not None and key in by_key and key not in wanted:
            wanted.add(key)
            key = by_key[key].parent

    def weight(entry: TreeNode) -> int:
        return entry.count + sum(weight(c) for c in children.get(entry.key, []))

    out: list[TreeNode] = []
    for entry in model.nodes:
        if entry.key not in wanted:
            continue
        out.append(entry)
        hidden = sum(weight(c) for c in children.get(entry.key, []) if c.key not in wanted)
        if hidden:
            out.append(count_entry(f"more-{entry.key.removeprefix('node-')}", entry.key, hidden))
    return replace(model, nodes=tuple(_parents_first(out)))


def count_entry(key: str, parent: str | None, hidden: int, noun: str = "node") -> TreeNode:
    """An entry that stands for ``hidden`` collapsed nodes: ``"+ 117 nodes"``."""
    return TreeNode(key, None, f"+ {hidden} {noun}{'s' if hidden != 1 else ''}", parent, "", None, None,
                    count=hidden)


def elide(model: TreeModel, levels: int) -> TreeModel:
    """``model`` with the ``levels`` path entries below the root (and all that hangs off them) replaced by
    one count (``"more-path"``) between the root and the rest of the path."""
    path = [n for n in model.nodes if n.path]
    if levels <= 0 or len(path) < levels + 2:
        return model
    children = model.children()
    root, resume = path[0], path[levels + 1]
    kept: set[str] = set()
    stack = [resume.key]
    while stack:
        key = stack.pop()
        kept.add(key)
        stack += [c.key for c in children.get(key, [])]
    hidden = [n for n in model.nodes if n.key not in kept and n.key != root.key and _under(model, n, root.key)]
    marker = count_entry("more-path", root.key, sum(n.count for n in hidden))
    out = [n for n in model.nodes if n not in hidden]
    out = [replace(n, parent=marker.key, side="") if n.key == resume.key else n for n in out]
    out.insert(1, marker)
    return replace(model, nodes=tuple(_parents_first(out)))


def _under(model: TreeModel, entry: TreeNode, root: str) -> bool:
    by_key = {n.key: n for n in model.nodes}
    key = entry.parent
    while key is not None:
        if key == root:
            return True
        key = by_key[key].parent if key in by_key else None
    return False


def _row(structure: Structure, event: Event, states: list[State], built: Iterable[int] | None,
         current: int | None) -> TreeModel:
    """A grid's row: the cells walked so far (a build: the cells listed so far), the latest last."""
    nodes = structure.node_list
    if built is not None:
        walked = sorted(set(built))
    else:
        node_id = getattr(structure, "node_id")
        walked = [int(node_id(cell)) for cell in event.cells]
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
