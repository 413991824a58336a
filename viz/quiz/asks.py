"""The questions each kind of traversal step raises (see :mod:`viz.quiz.questions`).

One function per event kind takes what the student has seen (:class:`Seen`)
and returns the questions the step answers.  The choices come from the
structure and the state shown before the step (the frontier of the tree, the
grid's neighbouring cells, the shapes hit so far), never from the step itself,
and are listed in the structure's order, so their order tells nothing.
"""

from __future__ import annotations

import re
from typing import Callable

from raycaster.events import EventKind
from raycaster.narration import fmt
from raycaster.structures import Structure
from viz.quiz.build_asks import ask_build
from viz.quiz.choices import MAX_CHOICES, frontier, node_question, noun, shape, shape_ids
from viz.quiz.model import Question, Seen

YES_NO = ["yes", "no"]
SIDES = ["left", "right"]
OTHER = {"left": "right", "right": "left"}
#: Most pixels of a RayCast image asked about (evenly spread over the image).
MAX_PIXELS = 12
#: What an early exit compares the closest hit with, per structure.
ENTRY_T = {"bvh": "bv_t", "octree": "t_enter", "kdtree": "t_split"}
#: Structures whose traversal picks sides of a plane (asked as sides, not as "next").
SIDE_KINDS = ("bsp", "kdtree")


# Which node next ----------------------------------------------------------------

def ask_enter(seen: Seen, asked: list[Question]) -> list[Question]:
    st, event = seen.structure, seen.event
    if event.node is None or st.kind == "grid" or not st.node_list:
        return []
    pruned = _prune_choice(seen, event.node, "tested")
    if pruned is not None:   # a waiting node comes up with a hit known: is it still tested? ("next" would tell)
        return [pruned]
    if st.kind in SIDE_KINDS:   # which child next is asked as the side of the plane
        return []
    sorted_first = asked and asked[-1].kind == "next" and asked[-1].answer == noun(st, event.node) \
        and asked[-1].event == seen.index - 1
    if sorted_first:         # the sort just asked which comes first
        return []
    q = node_question(seen, "next", f"Which {_noun_word(st)} does the traversal enter next?",
                      frontier(seen), event.node)
    return [q] if q is not None else []


def _noun_word(st: Structure) -> str:
    return {"bvh": "volume", "octree": "cell", "grid": "cell"}.get(st.kind, "node")


def ask_sort(seen: Seen, asked: list[Question]) -> list[Question]:
    st, event = seen.structure, seen.event
    bv_t = event.data.get("bv_t") or []
    if len(bv_t) < 2:
        return []
    children = [int(c) for c, _ in bv_t]
    named = ", ".join(noun(st, c) for c in sorted(children))
    q = node_question(seen, "next", f"The ray hits {named}. Front to back, which is visited first?",
                      children, children[0])
    return [q] if q else []


def ask_cell(seen: Seen, asked: list[Question]) -> list[Question]:
    """Grid: the next cell the 3D-DDA walks into, among the neighbours of the last one."""
    st, shown, event = seen.structure, seen.shown, seen.event
    if event.cell is None or shown is None or not shown.cells or seen.trace.ray is None:
        return []
    cells = {_cell_of(v.name): v.id for v in st.node_list}
    last = shown.cells[-1]
    direction = seen.trace.ray.direction
    candidates = []
    for axis, d in enumerate(direction):
        if d != 0:
            step = list(last)
            step[axis] += 1 if d > 0 else -1
            if tuple(step) in cells:
                candidates.append(cells[tuple(step)])
    answer = cells.get(tuple(event.cell))
    if answer is None:
        return []
    q = node_question(seen, "next", "Which cell does the ray walk into next?", candidates, answer)
    return [q] if q else []


def _cell_of(name: str) -> tuple[int, ...]:
    return tuple(int(x) for x in re.findall(r"-?\d+", name))


# Tests: box, shape ---------------------------------------------------------------

def ask_box(seen: Seen, asked: list[Question]) -> list[Question]:
    st, event = seen.structure, seen.event
    if event.node is None:
        return []
    what = "the root region" if st.kind == "kdtree" and event.node == 0 else f"the box of {noun(st, event.node)}"
    return [seen.ask("box-hit", f"Does the ray hit {what}?", YES_NO, "yes" if event.data.get("hit") else "no")]


def ask_shape(seen: Seen, asked: list[Question]) -> list[Question]:
    st, event = seen.structure, seen.event
    if event.primitive is None:
        return []
    name = shape(st, event.primitive)
    hit = event.data.get("t") is not None
    prompt = f"Is the point inside shape {name}?" if seen.trace.point is not None else f"Does the ray hit shape {name}?"
    out = [seen.ask("shape-hit", prompt, YES_NO, "yes" if hit else "no",
                    shape_ids(st, [event.primitive]))]
    best = seen.trace.events[seen.index - 1].best
    if hit and best is not None and best[1] != event.primitive:
        t = float(event.data["t"])
        keep = (t, event.primitive) >= (best[0], best[1])   # no news: the old best stays closest
        if keep and not _followed_by_hit(seen):
            out.append(_closest(seen, [best[1], event.primitive], best[1]))
    return out


def _followed_by_hit(seen: Seen) -> bool:
    events = seen.trace.events
    return seen.index + 1 < len(events) and events[seen.index + 1].kind is EventKind.HIT


def _closest(seen: Seen, shapes: list[int], answer: int) -> Question:
    st = seen.structure
    shapes = sorted(set(shapes))
    choices = [shape(st, i) for i in shapes]
    return seen.ask("closest", "Which shape is the closest hit so far?", choices, shape(st, answer),
                    shape_ids(st, shapes))


def ask_hit(seen: Seen, asked: list[Question]) -> list[Question]:
    event = seen.event
    before = seen.trace.events[seen.index - 1].best if seen.index else None
    if event.primitive is None or before is None or before[1] == event.primitive:
        return []
    return [_closest(seen, [before[1], event.primitive], event.primitive)]


# Sides of a plane (BSP, k-d) ---------------------------------------------------

def ask_split(seen: Seen, asked: list[Question]) -> list[Question]:
    st, event = seen.structure, seen.event
    data = event.data
    if event.node is None or st.kind not in SIDE_KINDS or "children" in data:   # a build's split: none
        return []
    where = noun(st, event.node)
    if st.kind == "kdtree":
        visit = data.get("visit") or []
        if not visit:
            return []
        near = data.get("near")
        back = "yes" if near in visit else "no"
        first = visit[0]
    else:
        if data.get("part") != "back":
            return []
        back = "yes" if data.get("child") is not None else "no"
        first = data["side"] if back == "yes" else OTHER[data["side"]]
    return [seen.ask("back-part", f"At {where}: is there a back part (the ray before it crosses the plane)?",
                     YES_NO, back),
            seen.ask("side-first", f"At {where}: which side of the plane does the ray test first?",
                     SIDES, first)]


def ask_side(seen: Seen, asked: list[Question]) -> list[Question]:
    """BSP point query: which child the point goes to."""
    st, event = seen.structure, seen.event
    child = event.data.get("child")
    if event.node is None or child is None:
        return []
    q = node_question(seen, "next", f"The point is tested against {noun(st, event.node)}'s plane: "
                                    "which node does it go to next?", list(st.node_list[event.node].children),
                      int(child))
    return [q] if q else []


# Early exits ----------------------------------------------------------------------

def ask_prune(seen: Seen, asked: list[Question]) -> list[Question]:
    event = seen.event
    if event.node is None:
        return []
    q = _prune_choice(seen, event.node, "pruned")
    return [q] if q else []


def _prune_choice(seen: Seen, node: int, answer: str) -> Question | None:
    """Still tested, or pruned? Asked where a waiting node comes up with a closest hit known."""
    st, shown = seen.structure, seen.shown
    best = seen.trace.events[seen.index - 1].best if seen.index else None
    if shown is None or best is None or node not in shown.pending or st.kind not in ENTRY_T:
        return None
    entry = _entry_t(seen, node)
    if entry is None:
        return None
    name = ENTRY_T[st.kind]
    prompt = (f"The closest hit so far is {shape(st, best[1])} (min_t = {fmt(best[0])}). "
              f"Is {noun(st, node)} ({name} = {fmt(entry)}) still tested, or pruned?")
    return seen.ask("pruned", prompt, ["tested", "pruned"], answer)


def _entry_t(seen: Seen, node: int) -> float | None:
    """Where the ray enters ``node``: its bv_t in the last sort (BVH), else the step's own span."""
    events = seen.trace.events
    if seen.structure.kind == "bvh":
        for event in reversed(events[:seen.index]):
            if event.kind is EventKind.SORT:
                for child, t in event.data.get("bv_t") or []:
                    if int(child) == node:
                        return float(t)
        return None
    if seen.structure.kind == "octree":
        for event in reversed(events[:seen.index]):
            if event.kind is EventKind.BOX_TEST and event.node == node and event.t_range:
                return event.t_range[0]
        return None
    span = seen.event.t_range
    return span[0] if span else None


# The answer and the count --------------------------------------------------------------

def ask_done(seen: Seen, asked: list[Question]) -> list[Question]:
    st, event, trace = seen.structure, seen.event, seen.trace
    if event.data.get("stage") is not None:   # RayCast's "return the image": asked pixel by pixel
        return []
    answer = trace.hit.primitive if trace.hit is not None else None
    shown = seen.shown
    known = list(shown.hit_primitives) if shown else []
    if trace.point is not None:
        leaf = shown.node if shown is not None and shown.node is not None else None
        known += list(st.node_list[leaf].primitives) if leaf is not None else list(shown.tested if shown else ())
    tested = list(reversed(shown.tested)) if shown else []    # the shapes tested last are the likeliest
    ranked = list(dict.fromkeys(known + tested + list(range(len(st.scene)))))[:MAX_CHOICES - 1]
    if answer is not None and answer not in ranked:
        ranked = ranked[:-1] + [answer]
    candidates = sorted(ranked)
    choices = [shape(st, i) for i in candidates] + ["none"]
    right = shape(st, answer) if answer is not None else "none"
    prompt = "Which shape contains the point?" if trace.point is not None else "What does the query return: " \
        "which shape is the closest hit (none: no hit)?"
    out = [seen.ask("closest", prompt, choices, right, shape_ids(st, candidates))]
    if trace.ray is not None and st.kind != "naive":
        out.append(_count(seen))
    return out


def _count(seen: Seen) -> Question:
    st, trace = seen.structure, seen.trace
    n = len(st.scene)
    saved = n - trace.counters.primitive_tests
    low = min(max(saved - (n + seen.step) % MAX_CHOICES, 0), max(n + 1 - MAX_CHOICES, 0))
    choices = [str(x) for x in range(low, min(low + MAX_CHOICES, n + 1))]   # where the answer sits varies
    return seen.ask("count", f"How many shape tests did the {st.noun} save over the naive loop "
                             f"(which tests all {n} shapes)?", choices, str(saved))


# Pixels of RayCast -------------------------------------------------------------------

def ask_pixel(seen: Seen, asked: list[Question]) -> list[Question]:
    st, event = seen.structure, seen.event
    if event.data.get("stage") != "find" or "pixel" not in event.data:
        return []
    i, j = event.data["pixel"]
    width, height = event.data.get("size") or (1, 1)
    every = -(-int(width) * int(height) // MAX_PIXELS)       # a spread of pixels, chosen by place alone
    if (int(j) * int(width) + int(i)) % every:
        return []
    hit = event.data.get("hit")
    answer = int(hit["primitive"]) if hit else None
    shapes = _image_shapes(seen)
    choices = [shape(st, k) for k in shapes] + ["nothing"]
    return [seen.ask("closest", f"What does the ray of pixel ({i}, {j}) hit first?", choices,
                     shape(st, answer) if answer is not None else "nothing", shape_ids(st, shapes))]


def _image_shapes(seen: Seen) -> list[int]:
    """The shapes any pixel of the image hits (at least two, at most MAX_CHOICES - 1): the same
    choices for every pixel."""
    hits = sorted({int(e.data["hit"]["primitive"]) for e in seen.trace.events
                   if e.kind is EventKind.PIXEL and e.data.get("stage") == "find" and e.data.get("hit")})
    fill = [i for i in range(len(seen.structure.scene)) if i not in hits]
    return sorted((hits + fill)[:max(MAX_CHOICES - 1, len(hits))])


ASKS: dict[EventKind, Callable[[Seen, list[Question]], list[Question]]] = {
    EventKind.NODE_ENTER: ask_enter, EventKind.SORT: ask_sort, EventKind.CELL_VISIT: ask_cell,
    EventKind.BOX_TEST: ask_box, EventKind.PRIM_TEST: ask_shape, EventKind.HIT: ask_hit,
    EventKind.SPLIT: ask_split, EventKind.SIDE_TEST: ask_side, EventKind.PRUNE: ask_prune,
    EventKind.DONE: ask_done, EventKind.PIXEL: ask_pixel,
}


def asks_for(seen: Seen, asked: list[Question]) -> list[Question]:
    """The questions the event ``seen.index`` raises (``asked``: those already made, in order)."""
    trace = seen.trace
    if trace.ray is None and trace.point is None:   # a build, step by step: what the rule does with each node
        return ask_build(seen, asked)
    ask = ASKS.get(seen.event.kind)
    return ask(seen, asked) if ask is not None else []
