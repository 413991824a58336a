"""Checking a lesson's ``expect`` tables against the recorded traces."""

from __future__ import annotations

from lessons.runner import LessonRun
from lessons.schema import ExpectSpec
from raycaster.events import EventKind
from raycaster.structures import Structure
from raycaster.trace import Trace


def observed(structure: Structure, trace: Trace) -> dict[str, object]:
    """What a trace did, in the terms of an ``expect`` table."""
    names = [node.name for node in structure.nodes()]
    labels = structure.scene.labels
    leaves = {node.id for node in structure.nodes() if node.is_leaf}
    events = trace.events
    return {
        "narration": trace.key_narration,
        "hit": trace.hit.label if trace.hit is not None else "none",
        "tested_shapes": sorted({labels[e.primitive] for e in events
                                 if e.kind is EventKind.PRIM_TEST and e.primitive is not None}),
        "tested_volumes": sorted({names[e.node] for e in events
                                  if e.kind is EventKind.BOX_TEST and e.node is not None}, key=_natural),
        "hit_volumes": sorted({names[e.node] for e in events if e.kind is EventKind.BOX_TEST
                               and e.node is not None and e.data.get("hit")}, key=_natural),
        "pruned_volumes": sorted({names[e.node] for e in events
                                  if e.kind is EventKind.PRUNE and e.node is not None}, key=_natural),
        "visited_cells": [names[e.node] for e in events if e.node is not None and (
            e.kind is EventKind.CELL_VISIT or (e.kind is EventKind.NODE_ENTER and e.node in leaves))],
        "image": _image_rows(trace),
    }


def _image_rows(trace: Trace) -> list[str]:
    """An image query's pixels, row by row: the label each one's ray hit, "." for a miss."""
    done = [e.data for e in trace.events if e.kind is EventKind.PIXEL and e.data.get("stage") == "color"]
    width = int(done[0]["size"][0]) if done else 1
    letters = "".join(d["label"] or "." for d in done)
    return [letters[k:k + width] for k in range(0, len(letters), width)]


def _natural(name: str) -> tuple:
    return (0, int(name), "") if name.isdigit() else (1, 0, name)


def check_expect(structure: Structure, trace: Trace, expect: ExpectSpec, where: str) -> list[str]:
    """Each way ``trace`` differs from ``expect``, as a sentence."""
    seen = observed(structure, trace)
    problems = []
    if expect.narration is not None and seen["narration"] != expect.narration:
        problems.append(f"{where}: narration {seen['narration']} != expected {expect.narration}")
    if expect.hit is not None and seen["hit"] != expect.hit:
        problems.append(f"{where}: hit {seen['hit']} != expected {expect.hit}")
    if expect.tested_shapes is not None and seen["tested_shapes"] != sorted(expect.tested_shapes):
        problems.append(f"{where}: tested shapes {seen['tested_shapes']} != expected {sorted(expect.tested_shapes)}")
    if expect.skipped_shapes is not None:
        wrongly = sorted(set(expect.skipped_shapes) & set(seen["tested_shapes"]))  # type: ignore[arg-type]
        if wrongly:
            problems.append(f"{where}: shapes {wrongly} were tested but should be skipped")
    for name in ("tested_volumes", "hit_volumes", "pruned_volumes"):
        wanted = getattr(expect, name)
        if wanted is not None and seen[name] != sorted(wanted, key=_natural):
            problems.append(f"{where}: {name.replace('_', ' ')} {seen[name]} != expected {sorted(wanted, key=_natural)}")
    if expect.image is not None and seen["image"] != expect.image:
        problems.append(f"{where}: image {seen['image']} != expected {expect.image}")
    if expect.visited_cells is not None and seen["visited_cells"] != expect.visited_cells:
        problems.append(f"{where}: visited cells {seen['visited_cells']} != expected {expect.visited_cells}")
    return problems


def check_lesson(run: LessonRun) -> list[str]:
    """Every expectation of the lesson, on its structure (and after its moves)."""
    problems: list[str] = []
    lesson_id = run.lesson.id
    for query in run.queries:
        if query.spec.expect is not None:
            problems += check_expect(run.structure, query.trace, query.spec.expect,
                                     f"{lesson_id} query {query.number}")
    for other in [run] + ([run.after_moves] if run.after_moves is not None else []):
        mains = [q.trace for q in other.queries if not q.spec.build]
        for kind, traces in other.comparisons.items():
            for number, (main, trace) in enumerate(zip(mains, traces), start=1):
                got = trace.hit.label if trace.hit else "none"
                want = main.hit.label if main.hit else "none"
                if got != want:
                    problems.append(f"{lesson_id} query {number}: {kind} hits {got} but "
                                    f"{other.structure.kind} hits {want}")
    if run.after_moves is not None:
        for query in run.after_moves.queries:
            if query.spec.expect_after_moves is not None:
                problems += check_expect(run.after_moves.structure, query.trace, query.spec.expect_after_moves,
                                         f"{lesson_id} query {query.number} after the moves")
    return problems
