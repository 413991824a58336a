"""The tree diagram as data — its entries (:class:`TreeNode`) and the whole (:class:`TreeModel`) — and the
ways to collapse it around the current node.

A collapsed part of the tree becomes one *count* entry ("+ 117 nodes") whose
``count`` is how many structure nodes it stands for, so the entries' counts
always add up to what the model shows.  :func:`focus_keys` chooses what to
keep (the path to the current node, then the path nodes' children),
:func:`collapse` keeps it and counts the rest, :func:`elide` replaces the top
of a long path by one count.  :mod:`viz.drawlist.tree` makes a model of a
structure, :mod:`viz.drawlist.tree_layout` collapses it further when it does
not fit its box.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from viz.drawlist.states import State

__all__ = ["MAX_SHAPES", "TreeNode", "TreeModel", "parents_first", "focus_keys", "collapse", "count_entry", "elide"]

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


def parents_first(entries: list[TreeNode]) -> list[TreeNode]:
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
    children left out, and the counts it had, become one count (``"more-<node>"``) of all the nodes they
    stood for."""
    children = model.children()
    by_key = {n.key: n for n in model.nodes}
    wanted = set()
    for key in keep:
        while key is not None and key in by_key and key not in wanted:
            wanted.add(key)
            key = by_key[key].parent

    def weight(entry: TreeNode) -> int:
        return entry.count + sum(weight(c) for c in children.get(entry.key, []))

    def folded(entry: TreeNode) -> bool:   # left out, or a count without children (made again below)
        return entry.key not in wanted or (entry.is_count and entry.key not in children)

    out: list[TreeNode] = []
    for entry in model.nodes:
        if folded(entry):
            continue
        out.append(entry)
        hidden = sum(weight(c) for c in children.get(entry.key, []) if folded(c))
        if hidden:
            out.append(count_entry(f"more-{entry.key.removeprefix('node-')}", entry.key, hidden))
    return replace(model, nodes=tuple(parents_first(out)))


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
    hidden: dict[str, TreeNode] = {}
    stack = list(children.get(root.key, []))
    while stack:   # everything under the root but the rest of the path's subtree
        entry = stack.pop()
        if entry.key != resume.key:
            hidden[entry.key] = entry
            stack += children.get(entry.key, [])
    marker = count_entry("more-path", root.key, sum(n.count for n in hidden.values()))
    out = [replace(n, parent=marker.key, side="") if n.key == resume.key else n
           for n in model.nodes if n.key not in hidden]
    return replace(model, nodes=tuple(parents_first(out + [marker])))
