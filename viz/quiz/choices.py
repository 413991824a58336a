"""The choices of a question and what they point at: how a node or shape is named ("volume 3",
"cell (1, 0)"), its SVG element ids, and which nodes could come next (the tree's frontier).

The choices come from the structure and the state shown before the step, never from the
step itself, and are listed in the structure's order, so their order tells nothing.
"""

from __future__ import annotations

import re

from raycaster.structures import Structure
from viz.drawlist.labels import element_id
from viz.quiz.model import Question, Seen

#: Most choices a "which one" question offers (the answer and its nearest alternatives).
MAX_CHOICES = 4


def svg_id(kind: str, name: str) -> str:
    """An SVG id as :func:`viz.vector.canvas.gid` makes it (``region-left-of-2``)."""
    return f"{kind}-" + (re.sub(r"[^A-Za-z0-9_.-]+", "-", name).strip("-") or "unnamed")


def noun(structure: Structure, node: int) -> str:
    """How a choice names a node: "volume 3", "cell 6", "node 2", "cell (1, 0)", "cell right of 2"."""
    name = structure.node_list[node].name
    if structure.kind == "bvh":
        return f"volume {name}"
    if structure.kind in ("octree", "grid"):
        return f"cell {name}"
    if structure.kind == "bsp" and not name.isdigit():
        return f"cell {name}"
    return f"node {name}"


def picture_id(structure: Structure, node: int) -> str:
    """The SVG id of a node's box, cell or region in the picture."""
    name = structure.node_list[node].name
    if structure.kind == "bsp":
        return svg_id("region", name)
    return element_id("volume", name)


def shape(structure: Structure, index: int) -> str:
    return structure.scene[index].name()


def shape_ids(structure: Structure, indices: list[int]) -> dict[str, str]:
    """Shape name -> ``shape-A`` for the 2D shapes the picture labels."""
    scene = structure.scene
    if scene.dim != 2:
        return {}
    return {scene[i].name(): svg_id("shape", scene[i].label) for i in indices if scene[i].label}


def node_question(seen: Seen, kind: str, prompt: str, nodes: list[int], answer: int) -> Question | None:
    """A question whose choices are nodes (at most :data:`MAX_CHOICES`, the answer among them)."""
    st = seen.structure
    nodes = _nearest(seen, sorted(set(nodes) | {answer}), answer)
    if len(nodes) < 2:
        return None
    order = st.preorder.position
    nodes = sorted(nodes, key=lambda n: int(order[n]))
    choices = [noun(st, n) for n in nodes]
    pictured = st.scene.dim == 2   # the SVG frames (and their ids) are 2D
    return seen.ask(kind, prompt, choices, noun(st, answer),
                    {noun(st, n): picture_id(st, n) for n in nodes} if pictured else {},
                    {noun(st, n): f"node-{n}" for n in nodes} if st.kind != "grid" else {})   # a grid's row: walked cells


def _nearest(seen: Seen, nodes: list[int], answer: int) -> list[int]:
    """At most MAX_CHOICES of ``nodes``, the answer among them, chosen by what was seen (the
    children of the node entered last, then the waiting nodes, the latest first), not by the answer."""
    if len(nodes) <= MAX_CHOICES:
        return nodes
    shown = seen.shown
    views = seen.structure.node_list
    last = shown.visited[-1] if shown is not None and shown.visited else None
    waiting = list(reversed(shown.pending)) if shown is not None else []

    def rank(n: int) -> tuple[int, int]:
        if last is not None and views[n].parent == last:
            return (0, n)
        return (1, waiting.index(n)) if n in waiting else (2, n)
    chosen = sorted(nodes, key=rank)[:MAX_CHOICES]
    return chosen if answer in chosen else chosen[:-1] + [answer]


# Which node next ----------------------------------------------------------------

def frontier(seen: Seen) -> list[int]:
    """The nodes that could be entered next: children of the entered nodes (the root before
    any), not entered, not rejected by their box, not pruned; and those waiting."""
    st, shown = seen.structure, seen.shown
    views = st.node_list
    if shown is None or not shown.visited:
        return [0] if views else []
    done = set(shown.visited) | set(shown.rejected) | set(shown.pruned)
    out = {c for n in shown.visited for c in views[n].children if c not in done}
    return sorted(out | (set(shown.pending) - done))
