"""The questions a build raises, step by step (see :mod:`viz.quiz.questions`).

A build query shows a structure being made, one node at a time, before any ray
is cast.  The student predicts what the builder's rule does with each node:

- octree: is this cell refined further, or kept as a leaf?  The prompt names the
  shapes the cell holds, its depth and the rule's parameters, so the answer
  follows from the rule (a uniform refinement splits even empty cells; an
  adaptive one stops at the depth limit), not from the picture of the step to come.
  Each case of the rule (below or at the depth limit, more shapes than a leaf
  holds or not) is asked once, the first time it comes up;
- k-d tree: along which axis is the region split?  (Whether it is split is
  plain from its shape count with one shape per leaf: not asked.)
- uniform grid and BSP tree (whose cells or planes are given): how many shapes
  does this cell store?

The choices never depend on the answering step beyond its answer, and are listed
in a fixed order.
"""

from __future__ import annotations

from raycaster.events import EventKind
from raycaster.structures import Structure
from viz.quiz.choices import MAX_CHOICES, noun
from viz.quiz.model import Question, Seen

#: The words of the two outcomes of a node's build step, per structure.
OUTCOMES: dict[str, tuple[str, str]] = {"octree": ("refined", "leaf")}
#: The axes' names, by dimension.
AXES: dict[int, list[str]] = {2: ["x", "y"], 3: ["x", "y", "z"]}
#: Structures whose leaves are asked how many shapes they store (their cells are not chosen by a rule
#: the student predicts: the grid's are all alike, the BSP's planes are given).
COUNTED = ("grid", "bsp")


def region_shapes(structure: Structure, node: int) -> list[int]:
    """The shapes a node holds: those its subtree's leaves store (each shape is passed to every
    child it overlaps, so the union of the leaves is the node's own list)."""
    nodes = structure.node_list
    found: set[int] = set()
    stack = [node]
    while stack:
        view = nodes[stack.pop()]
        found.update(view.primitives)
        stack.extend(view.children)
    return sorted(found)


def _names(structure: Structure, shapes: list[int]) -> str:
    if not shapes:
        return "no shape"
    names = [structure.scene[i].name() for i in shapes]
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]


def _region(structure: Structure, node: int) -> str:
    """"region 5" (k-d tree) or "cell 5" (octree), as the build's narration calls it."""
    word = "region" if structure.kind == "kdtree" else "cell"
    return f"{word} {structure.node_list[node].name}"


def _rule(structure: Structure) -> str:
    """The build rule in words, from the structure's parameters."""
    params = structure.params
    most = params.get("max_prims", 1)
    depth = params.get("max_depth")
    down_to = f", down to depth {depth}" if depth is not None else ""
    shapes = f"more than {most} shape{'s' if most != 1 else ''}"
    if structure.kind == "octree" and not params.get("adaptive", True):
        return f"every cell is refined{down_to}"
    verb, word = ("split", "region") if structure.kind == "kdtree" else ("refined", "cell")
    return f"a {word} holding {shapes} is {verb}{down_to}"


def rule_case(structure: Structure, node: int) -> tuple[bool, bool]:
    """Which case of the build rule a node is in: (at the depth limit, holds more shapes than a leaf may)."""
    params = structure.params
    depth = params.get("max_depth")
    at_limit = depth is not None and structure.node_list[node].depth >= depth
    return at_limit, len(region_shapes(structure, node)) > params.get("max_prims", 1)


def ask_build(seen: Seen, asked: list[Question]) -> list[Question]:
    """The questions one build step raises (a split, or a leaf being stored)."""
    st, event = seen.structure, seen.event
    if event.node is None or event.kind not in (EventKind.SPLIT, EventKind.NODE_ENTER):
        return []
    view = st.node_list[event.node]
    split = event.kind is EventKind.SPLIT
    if not split and view.children:   # entering an inner node: no decision is shown
        return []
    out: list[Question] = []
    case = rule_case(st, event.node)
    seen_cases = {rule_case(st, seen.trace.events[q.event].node) for q in asked if q.kind == "split-or-leaf"}
    if st.kind in OUTCOMES and case not in seen_cases:   # each case of the rule once, the first time it comes
        yes, no = OUTCOMES[st.kind]
        where = _region(st, event.node)
        holds = _names(st, region_shapes(st, event.node))
        prompt = (f"{where[0].upper()}{where[1:]}, at depth {view.depth}, holds {holds}. "
                  f"Is it {yes} further, or kept as a leaf? (The rule: {_rule(st)}.)")
        out.append(seen.ask("split-or-leaf", prompt, [yes, no], yes if split else no))
    if split and st.kind == "kdtree" and view.plane is not None:
        axes = AXES.get(st.scene.dim, AXES[3])
        axis = int(abs(view.plane.normal).argmax())
        out.append(seen.ask("axis", f"Along which axis is {_region(st, event.node)} split?", axes, axes[axis]))
    if not split and st.kind in COUNTED:
        stored = len(view.primitives)
        top = max(MAX_CHOICES - 1, stored + 1)
        choices = [str(k) for k in range(max(0, top + 1 - MAX_CHOICES), top + 1)]
        out.append(seen.ask("stores", f"How many shapes does {noun(st, event.node)} store?", choices, str(stored)))
    return out
