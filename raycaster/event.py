"""One traversal step as data: :class:`Event`, its :class:`EventKind`, and the
:class:`Counters` of a query.  An event carries everything needed to draw its
step without looking at its neighbours, and goes to and from JSON."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from enum import Enum
from typing import Any

from raycaster import trace_fields as F


class EventKind(str, Enum):
    """The kinds of traversal step."""

    SETUP = "setup"             #: step 0: the scene and the structure, before any test
    NODE_ENTER = "node_enter"   #: a tree node (or BSP region) is entered
    BOX_TEST = "box_test"       #: a bounding box is tested against the ray
    CELL_VISIT = "cell_visit"   #: a grid cell is visited
    PRIM_TEST = "prim_test"     #: a primitive is tested against the ray
    SPLIT = "split"             #: the ray is split into back and front parts
    SIDE_TEST = "side_test"     #: a point query asks which side of a plane
    PRUNE = "prune"             #: a child is skipped by early exit
    SORT = "sort"               #: children are sorted by their entry distance (``data["bv_t"]``)
    SLAB = "slab"               #: one axis of a box's slab test (``data["axis"]``, ``data["t"]``)
    HIT = "hit"                 #: a new closest hit is found
    PIXEL = "pixel"             #: RayCast: a pixel's ray is made, cast, or its colour set (``data["stage"]``)
    DONE = "done"               #: the query is finished


#: Which counter each event kind increments.
COUNTED_KINDS: dict[EventKind, str] = {
    EventKind.NODE_ENTER: "node_visits",
    EventKind.BOX_TEST: "box_tests",
    EventKind.CELL_VISIT: "cell_visits",
    EventKind.PRIM_TEST: "primitive_tests",
    EventKind.PRUNE: "early_exits",
}


@dataclass
class Counters:
    """How much work one query did."""

    node_visits: int = 0
    box_tests: int = 0
    cell_visits: int = 0
    primitive_tests: int = 0
    early_exits: int = 0

    def to_dict(self) -> dict[str, int]:
        """As a plain dict."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @classmethod
    def of_events(cls, events: list["Event"]) -> "Counters":
        """Count ``events`` by kind."""
        counters = cls()
        for event in events:
            name = COUNTED_KINDS.get(event.kind)
            if name:
                setattr(counters, name, getattr(counters, name) + 1)
        return counters


def _json_float(x: float | None) -> float | str | None:
    if x is None:
        return None
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return float(x)


def _from_json_float(x: Any) -> float | None:
    if x is None:
        return None
    if x in ("inf", "-inf"):
        return math.inf if x == "inf" else -math.inf
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise ValueError(f"expected a number, got {x!r}")
    return float(x)


@dataclass(frozen=True)
class Event:
    """One step of a traversal, self-contained for drawing.

    Attributes
    ----------
    kind : EventKind
    step : int
        Index of the event in its trace: 0 is the setup frame (:attr:`EventKind.SETUP`),
        so the steps of the query itself are numbered from 1.
    narration : str
        The step in the slides' words ("Test back (left)").
    line : int or None
        1-based line of the structure's pseudocode this step stands on.
    node, cell, primitive : int, tuple of int, int, or None
        What the step is about.
    t_range : (float, float) or None
        The part of the ray under test.
    best : (float, int) or None
        The closest hit so far: ``(t, primitive index)``.
    visited, tested, hit_primitives, rejected, box_hits, pruned, pending : tuple
        Node ids entered, primitive ids tested, primitive ids that were hit,
        node ids whose box missed, node ids whose box was hit, node ids pruned by early exit, node ids
        still waiting, all as of this step.  ``cells`` lists the grid cells visited.
    key : bool
        True for a step of the slide's walkthrough ("Test back (left)"),
        False for bookkeeping between two such steps (entering a node,
        testing a shape whose verdict the next key step states).
    data : dict
        Kind-specific details (``hit``, ``t``, ``interval``, ``side``, ``reason``...).
    """

    kind: EventKind
    step: int
    narration: str
    line: int | None = None
    node: int | None = None
    cell: tuple[int, ...] | None = None
    primitive: int | None = None
    t_range: tuple[float, float] | None = None
    best: tuple[float, int] | None = None
    visited: tuple[int, ...] = ()
    cells: tuple[tuple[int, ...], ...] = ()
    tested: tuple[int, ...] = ()
    hit_primitives: tuple[int, ...] = ()
    rejected: tuple[int, ...] = ()
    box_hits: tuple[int, ...] = ()
    pruned: tuple[int, ...] = ()
    pending: tuple[int, ...] = ()
    key: bool = True
    data: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (infinities as ``"inf"``)."""
        return {
            "kind": self.kind.value, "step": self.step, "narration": self.narration,
            "line": self.line, "node": self.node,
            "cell": list(self.cell) if self.cell is not None else None,
            "primitive": self.primitive,
            "t_range": [_json_float(x) for x in self.t_range] if self.t_range else None,
            "best": [_json_float(self.best[0]), self.best[1]] if self.best else None,
            "visited": list(self.visited), "cells": [list(c) for c in self.cells],
            "tested": list(self.tested), "hit_primitives": list(self.hit_primitives),
            "rejected": list(self.rejected), "box_hits": list(self.box_hits), "pruned": list(self.pruned),
            "pending": list(self.pending), "key": self.key, "data": _data_to_json(self.data),
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "Event":
        """Inverse of :meth:`to_dict`; raises one ``ValueError`` naming a bad field
        (every field is checked against its type in :mod:`raycaster.trace_fields`)."""
        d = F.table(d, "event")
        try:
            kind = EventKind(d["kind"])
        except (KeyError, ValueError, TypeError):
            raise ValueError(f"event.kind: unknown event kind {F._shown(d.get('kind'))}") from None
        t_range = d.get("t_range")
        best = d.get("best")
        if t_range is not None:
            t_range = F.array(t_range, "t_range", 2)
            t_range = (F.number(t_range[0], "t_range[0]", infinite=True),
                       F.number(t_range[1], "t_range[1]", infinite=True))
        if best is not None:
            best = F.array(best, "best", 2)
            best = (F.number(best[0], "best[0]", infinite=True), F.integer(best[1], "best[1]"))
        cell = d.get("cell")
        return cls(
            kind=kind, step=F.integer(d.get("step", 0), "step", low=0),
            narration=F.text(d.get("narration", ""), "narration"),
            line=F.integer(d.get("line"), "line", optional=True),
            node=F.integer(d.get("node"), "node", optional=True),
            cell=F.integers(cell, "cell") if cell is not None else None,
            primitive=F.integer(d.get("primitive"), "primitive", optional=True),
            t_range=t_range or None, best=best or None,
            visited=F.integers(d.get("visited", ()), "visited"),
            cells=tuple(F.integers(c, f"cells[{k}]") for k, c in enumerate(F.array(d.get("cells", ()), "cells"))),
            tested=F.integers(d.get("tested", ()), "tested"),
            hit_primitives=F.integers(d.get("hit_primitives", ()), "hit_primitives"),
            rejected=F.integers(d.get("rejected", ()), "rejected"),
            box_hits=F.integers(d.get("box_hits", ()), "box_hits"),
            pruned=F.integers(d.get("pruned", ()), "pruned"),
            pending=F.integers(d.get("pending", ()), "pending"), key=F.flag(d.get("key", True), "key"),
            data=_data_from_json(F.table(F.plain(d.get("data", {}), "data"), "data")),
        )


def _data_to_json(value: Any) -> Any:
    if isinstance(value, float):
        return _json_float(value)
    if isinstance(value, dict):
        return {str(k): _data_to_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_data_to_json(v) for v in value]
    if hasattr(value, "tolist"):
        return _data_to_json(value.tolist())
    return value


def _data_from_json(value: Any) -> Any:
    if value in ("inf", "-inf"):
        return _from_json_float(value)
    if isinstance(value, dict):
        return {k: _data_from_json(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_data_from_json(v) for v in value]
    return value
