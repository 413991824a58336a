"""The build of a structure as a trace: node by node, in the order it was made,
so a lesson can show "the adaptive build, cell by cell"."""

from __future__ import annotations

from typing import Any

import numpy as np

from raycaster.events import Recorder
from raycaster.narration import AXES, Script, Words, fmt
from raycaster.structures.base import NodeView, Structure
from raycaster.trace import Trace


def _labels(structure: Structure, ids: tuple[int, ...]) -> str:
    names = [structure.scene[i].name() for i in ids]
    return ", ".join(names) if names else "nothing"


def _below(nodes: list[NodeView], node: NodeView) -> set[int]:
    found, stack = set(node.primitives), list(node.children)
    while stack:
        child = nodes[stack.pop()]
        found.update(child.primitives)
        stack += child.children
    return found


def _split_text(structure: Structure, nodes: list[NodeView], node: NodeView, **_: Any) -> str:
    children = ", ".join(nodes[c].name for c in node.children)
    inside = _labels(structure, tuple(sorted(_below(nodes, node))))
    if structure.kind == "bsp":
        if node.parent is None:
            where = "space"
        else:
            parent = nodes[node.parent]
            where = f"the {'left' if parent.children[0] == node.id else 'right'} of {parent.name}"
        return f"Plane {node.name} splits {where}; the arrow marks its right side"
    if node.plane is not None and np.count_nonzero(node.plane.normal) == 1:
        axis = int(np.flatnonzero(node.plane.normal)[0])
        return f"Split region {node.name} along {AXES[axis]} at {AXES[axis]} = {fmt(node.plane.d)} ({inside})"
    if structure.kind == "octree":
        return f"Refine cell {node.name} ({inside}) into {len(node.children)} equal cells"
    return f"Volume {node.name} bounds {inside}: children {children}"


def _leaf_text(structure: Structure, node: NodeView, leaves_of: dict[int, list[str]], **_: Any) -> str:
    text = f"{'Cell' if structure.kind != 'bvh' else 'Leaf volume'} {node.name} stores " \
           f"{_labels(structure, node.primitives)}"
    shared = [f"{structure.scene[i].name()} is also in {', '.join(n for n in leaves_of[i] if n != node.name)}"
              for i in node.primitives if len(leaves_of[i]) > 1]
    return text + (f" ({'; '.join(shared)})" if shared else "")


#: The words of a build's steps, by name.
WORDS: dict[str, Words] = {
    "split": _split_text,
    "leaf": _leaf_text,
    "built": "Built: {nodes} nodes, {leaves} leaves, depth {depth}",
}

SCRIPT = Script(words=WORDS)


def build_trace(structure: Structure) -> Trace:
    """A trace with one event per node, parents before children (step 0 the
    setup frame: the scene, nothing built)."""
    rec = Recorder().follow(SCRIPT)
    rec.setup(structure.setup_narration(build=True))
    nodes = structure.nodes()
    leaves_of: dict[int, list[str]] = {}
    for node in nodes:
        if node.is_leaf:
            for i in node.primitives:
                leaves_of.setdefault(i, []).append(node.name)
    for node in sorted(nodes, key=lambda n: (n.depth, n.id)):
        if node.children:
            rec.split("split", {"structure": structure, "nodes": nodes, "node": node}, node=node.id,
                      children=list(node.children))
        else:
            rec.node_enter("leaf", {"structure": structure, "node": node, "leaves_of": leaves_of}, node=node.id)
    rec.done("built", structure.stats(), hit=None)
    return Trace(structure.kind, dict(structure.params), rec.events, None, rec.counters)
