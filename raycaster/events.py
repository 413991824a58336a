"""Traversal events: what a structure did, step by step, in the slides' words.

A traversal takes a recorder and calls one of its methods at each step of the
slide's pseudocode, one method per kind of step (:meth:`NullRecorder.box_test`,
:meth:`~NullRecorder.prim_test`...), naming the step's words and its
pseudocode line by label and passing the values they need (see
:mod:`raycaster.narration`).  Three recorders answer:

- :class:`NullRecorder` (the default, :data:`NO_RECORDER`) does nothing: a
  traversal without a recorder formats no narration and keeps no state.
- :class:`Recorder` makes each step an :class:`Event` that carries everything
  needed to draw that step without looking at its neighbours: the node or
  cell, the part of the ray under test, the best hit so far, and what has been
  visited, tested, rejected, pruned or is still pending.  That makes
  scrubbing backwards free and lets a trace file on disk replay identically.
- :class:`CountingRecorder` only counts (and keeps the best hit).
"""

from __future__ import annotations

from typing import Any, Mapping

from raycaster.event import COUNTED_KINDS, Counters, Event, EventKind
from raycaster.narration import Script

__all__ = ["COUNTED_KINDS", "NO_RECORDER", "Counters", "CountingRecorder", "Event", "EventKind",
           "NullRecorder", "Recorder"]

#: The values a step's words are formatted with.
Say = Mapping[str, Any] | None
Span = tuple[float, float] | None


class NullRecorder:
    """The recorder interface, and the recorder that records nothing.

    Every method takes the name of the step's words (``words``, a key of the
    structure's ``WORDS``) and the label of the pseudocode line the step
    stands on (``line``); a recording recorder formats the words with the
    step's own fields (``node``, ``t_range``, ``t``, its data...), the shape it
    is about (``shape``, ``name``, ``label``), the structure (``of``) and any
    further values given as ``say``.  This one ignores them all, and since a
    traversal passes values it has at hand, nothing is computed for it.
    """

    #: The closest hit known, ``(t, primitive)``; a null recorder knows none.
    best: tuple[float, int] | None = None

    def follow(self, script: Script, of: Any = None) -> "NullRecorder":
        """Narrate the coming steps of structure ``of`` with ``script``; returns the recorder."""
        return self

    def defer(self, *nodes: int) -> None:
        """Mark ``nodes`` as pending (waiting to be visited)."""

    def setup(self, narration: str) -> None:
        """Step 0: the scene and the structure, before any test (``narration`` as shown)."""

    def node_enter(self, words: str, say: Say = None, /, *, line: str | None = None,
                   node: int | None = None, t_range: Span = None, key: bool = True,
                   **data: Any) -> None:
        """A tree node (or BSP region) is entered."""

    def box_test(self, words: str, say: Say = None, /, *, line: str | None = None,
                 node: int | None = None, span: Span = None) -> None:
        """``node``'s box was tested: the ray is inside it for ``t`` in ``span`` (``None``: missed)."""

    def cell_visit(self, words: str, say: Say = None, /, *, line: str | None = None,
                   node: int | None = None, cell: tuple[int, ...] | None = None, t_range: Span = None,
                   shapes: list[int] = (), tested: set[int] = frozenset(),  # type: ignore[assignment]
                   t_max: list[float] = ()) -> None:  # type: ignore[assignment]
        """A grid cell holding ``shapes`` is visited (``tested``: the mailbox, ``t_max``: the DDA's)."""

    def prim_test(self, words: str, say: Say = None, /, *, line: str | None = None,
                  node: int | None = None, cell: tuple[int, ...] | None = None,
                  primitive: int | None = None, t_range: Span = None, key: bool = True,
                  t: float | None = None, inside: bool | None = None) -> None:
        """``primitive`` was tested: hit at ``t`` (``None``: missed); ``inside``: the hit lies in the cell."""

    def split(self, words: str, say: Say = None, /, *, line: str | None = None,
              node: int | None = None, t_range: Span = None, **data: Any) -> None:
        """The ray is split at ``node``'s plane (or a leaf says why it ends)."""

    def side_test(self, words: str, say: Say = None, /, *, line: str | None = None,
                  node: int | None = None, **data: Any) -> None:
        """A point query asked which side of ``node``'s plane it is on."""

    def sort(self, words: str, say: Say = None, /, *, line: str | None = None,
             node: int | None = None, bv_t: list[tuple[int, float]] = (),  # type: ignore[assignment]
             key: bool = True) -> None:
        """``node``'s hit children, sorted front to back: ``bv_t`` is ``[(child id, entry t), ...]``."""

    def slab(self, words: str, say: Say = None, /, *, line: str | None = None,
             node: int | None = None, t_range: Span = None, **data: Any) -> None:
        """One axis of ``node``'s slab test (``t_range``: the ray's t inside that slab)."""

    def prune(self, words: str, say: Say = None, /, *, line: str | None = None,
              node: int | None = None, t_range: Span = None, reason: str = "",
              **data: Any) -> None:
        """``node`` is skipped by early exit; ``reason`` names the words of why."""

    def hit(self, words: str, say: Say = None, /, *, line: str | None = None,
            node: int | None = None, cell: tuple[int, ...] | None = None,
            primitive: int = -1, key: bool = True, t: float = 0.0) -> None:
        """``primitive``, hit at ``t``, is the closest so far (no news if a closer one is known)."""

    def done(self, words: str, say: Say = None, /, *, line: str | None = None,
             hit: Any = None) -> None:
        """The query is finished with ``hit`` (a :class:`~raycaster.hit.Hit` or ``None``)."""


#: The recorder a traversal uses when given none.
NO_RECORDER = NullRecorder()


class Recorder(NullRecorder):
    """Collects the events of one query and keeps the running state they snapshot.

    Each step method becomes one :meth:`emit`; the recorder itself tracks
    what has been visited, tested, rejected, pruned and is pending, and the
    best hit (updated by ``HIT`` events), so each event is a full snapshot.
    """

    def __init__(self) -> None:
        self.events: list[Event] = []
        self.counters = Counters()
        self.script = Script()
        self._of: Any = None
        self._visited: list[int] = []
        self._cells: list[tuple[int, ...]] = []
        self._tested: list[int] = []
        self._hit_prims: list[int] = []
        self._rejected: list[int] = []
        self._box_hits: list[int] = []
        self._pruned: list[int] = []
        self._pending: list[int] = []
        self._best: tuple[float, int] | None = None

    @property  # type: ignore[override]
    def best(self) -> tuple[float, int] | None:
        """The closest hit recorded so far, ``(t, primitive)``."""
        return self._best

    def follow(self, script: Script, of: Any = None) -> "Recorder":
        self.script, self._of = script, of
        return self

    def defer(self, *nodes: int) -> None:
        for node in nodes:
            if node not in self._pending:
                self._pending.append(node)

    def _settle(self, node: int) -> None:
        if node in self._pending:
            self._pending.remove(node)

    # One method per kind of step, each one event --------------------------

    def _step(self, kind: EventKind, words: str, say: Say, line: str | None, **fields: Any) -> None:
        """Emit one step, its words and line looked up in the script."""
        values = {**fields, "of": self._of}
        if fields.get("primitive") is not None and self._of is not None:
            shape = self._of.scene[fields["primitive"]]
            values.update(shape=shape, name=shape.name(), label=shape.label)
        values.update(say or {})
        self.emit(kind, self.script.say(words, values), line=self.script.line(line), **fields)

    def setup(self, narration: str) -> None:
        self.emit(EventKind.SETUP, narration)

    def node_enter(self, words: str, say: Say = None, /, *, line: str | None = None,
                   node: int | None = None, t_range: Span = None, key: bool = True,
                   **data: Any) -> None:
        self._step(EventKind.NODE_ENTER, words, say, line, node=node, t_range=t_range, key=key, **data)

    def box_test(self, words: str, say: Say = None, /, *, line: str | None = None,
                 node: int | None = None, span: Span = None) -> None:
        self._step(EventKind.BOX_TEST, words, say, line, node=node, t_range=span, hit=span is not None,
                   interval=list(span) if span else None)

    def cell_visit(self, words: str, say: Say = None, /, *, line: str | None = None,
                   node: int | None = None, cell: tuple[int, ...] | None = None, t_range: Span = None,
                   shapes: list[int] = (), tested: set[int] = frozenset(),  # type: ignore[assignment]
                   t_max: list[float] = ()) -> None:  # type: ignore[assignment]
        self._step(EventKind.CELL_VISIT, words, {"shapes": shapes, "tested": tested, **(say or {})}, line,
                   node=node, cell=cell, t_range=t_range, primitives=list(shapes),
                   mailbox=[s for s in shapes if s in tested], t_max=list(t_max))

    def prim_test(self, words: str, say: Say = None, /, *, line: str | None = None,
                  node: int | None = None, cell: tuple[int, ...] | None = None,
                  primitive: int | None = None, t_range: Span = None, key: bool = True,
                  t: float | None = None, inside: bool | None = None) -> None:
        data = {} if inside is None else {"inside": inside}
        self._step(EventKind.PRIM_TEST, words, say, line, node=node, cell=cell, primitive=primitive,
                   t_range=t_range, key=key, hit=t is not None, t=t, **data)

    def split(self, words: str, say: Say = None, /, *, line: str | None = None,
              node: int | None = None, t_range: Span = None, **data: Any) -> None:
        self._step(EventKind.SPLIT, words, say, line, node=node, t_range=t_range, **data)

    def side_test(self, words: str, say: Say = None, /, *, line: str | None = None,
                  node: int | None = None, **data: Any) -> None:
        self._step(EventKind.SIDE_TEST, words, say, line, node=node, **data)

    def sort(self, words: str, say: Say = None, /, *, line: str | None = None,
             node: int | None = None, bv_t: list[tuple[int, float]] = (),  # type: ignore[assignment]
             key: bool = True) -> None:
        self._step(EventKind.SORT, words, {"bv_t": list(bv_t), **(say or {})}, line, node=node, key=key,
                   bv_t=[[int(child), float(t)] for child, t in bv_t])

    def slab(self, words: str, say: Say = None, /, *, line: str | None = None,
             node: int | None = None, t_range: Span = None, **data: Any) -> None:
        span = None if t_range is None or not all(abs(x) < float("inf") for x in t_range) else t_range
        self._step(EventKind.SLAB, words, {"t_range": t_range, **(say or {})}, line, node=node,
                   t_range=span, **data)

    def prune(self, words: str, say: Say = None, /, *, line: str | None = None,
              node: int | None = None, t_range: Span = None, reason: str = "",
              **data: Any) -> None:
        why = self.script.say(reason, {"node": node, "t_range": t_range, "of": self._of, **(say or {})})
        self._step(EventKind.PRUNE, words, {**(say or {}), "reason": why}, line, node=node,
                   t_range=t_range, reason=why, **data)

    def hit(self, words: str, say: Say = None, /, *, line: str | None = None,
            node: int | None = None, cell: tuple[int, ...] | None = None,
            primitive: int = -1, key: bool = True, t: float = 0.0) -> None:
        if self._best is not None and (t, primitive) >= self._best:
            return  # a local best of a sub-tree is no news
        self._step(EventKind.HIT, words, say, line, node=node, cell=cell, primitive=primitive, key=key, t=t)

    def done(self, words: str, say: Say = None, /, *, line: str | None = None,
             hit: Any = None) -> None:
        self._step(EventKind.DONE, words, say, line, primitive=hit.primitive if hit else None,
                   hit=hit.to_dict() if hit else None)

    # The one writer -----------------------------------------------------------

    def emit(self, kind: EventKind, narration: str, *, line: int | None = None,
             node: int | None = None, cell: tuple[int, ...] | None = None,
             primitive: int | None = None, t_range: tuple[float, float] | None = None,
             key: bool = True, **data: Any) -> Event:
        """Record one step and return its event.

        ``key=False`` marks bookkeeping between two steps of the slide's
        walkthrough.  Extra keyword arguments become the event's ``data``.  ``HIT`` events
        need ``t`` (and ``primitive``); ``PRIM_TEST`` and ``BOX_TEST`` events
        need ``hit`` (bool).
        """
        name = COUNTED_KINDS.get(kind)
        if name:
            setattr(self.counters, name, getattr(self.counters, name) + 1)
        if kind is EventKind.NODE_ENTER and node is not None:
            self._settle(node)
            self._visited.append(node)
        elif kind is EventKind.BOX_TEST and node is not None:
            if data.get("hit", False):
                self._box_hits.append(node)
            else:
                self._settle(node)
                self._rejected.append(node)
        elif kind is EventKind.CELL_VISIT and cell is not None:
            self._cells.append(tuple(cell))
        elif kind is EventKind.PRIM_TEST and primitive is not None:
            self._tested.append(primitive)
            if data.get("hit", False):
                self._hit_prims.append(primitive)
        elif kind is EventKind.PRUNE and node is not None:
            self._settle(node)
            self._pruned.append(node)
        elif kind is EventKind.HIT:
            self._best = (float(data["t"]), int(primitive if primitive is not None else data["primitive"]))
        event = Event(
            kind=kind, step=len(self.events), narration=narration, line=line, node=node,
            cell=tuple(cell) if cell is not None else None, primitive=primitive,
            t_range=(float(t_range[0]), float(t_range[1])) if t_range is not None else None,
            best=self._best, visited=tuple(self._visited), cells=tuple(self._cells),
            tested=tuple(self._tested), hit_primitives=tuple(self._hit_prims),
            rejected=tuple(self._rejected), box_hits=tuple(self._box_hits), pruned=tuple(self._pruned),
            pending=tuple(self._pending), key=key, data=dict(data),
        )
        self.events.append(event)
        return event


class CountingRecorder(Recorder):
    """A recorder that only counts (and tracks the best hit): no events kept, no words formatted.

    For measuring many rays (benchmarks, the acceleration tests) without the
    cost of a snapshot per step.
    """

    def _step(self, kind: EventKind, words: str, say: Say, line: str | None, **fields: Any) -> None:
        self.emit(kind, "", **fields)

    def cell_visit(self, words: str, say: Say = None, /, *, line: str | None = None,
                   node: int | None = None, cell: tuple[int, ...] | None = None, t_range: Span = None,
                   shapes: list[int] = (), tested: set[int] = frozenset(),  # type: ignore[assignment]
                   t_max: list[float] = ()) -> None:  # type: ignore[assignment]
        self.counters.cell_visits += 1

    def prune(self, words: str, say: Say = None, /, *, line: str | None = None,
              node: int | None = None, t_range: Span = None, reason: str = "",
              **data: Any) -> None:
        self.counters.early_exits += 1

    def emit(self, kind: EventKind, narration: str, *, line: int | None = None,
             node: int | None = None, cell: tuple[int, ...] | None = None,
             primitive: int | None = None, t_range: tuple[float, float] | None = None,
             key: bool = True, **data: Any) -> None:  # type: ignore[override]
        name = COUNTED_KINDS.get(kind)
        if name:
            setattr(self.counters, name, getattr(self.counters, name) + 1)
        if kind is EventKind.HIT:
            self._best = (float(data["t"]), int(primitive if primitive is not None else data["primitive"]))

    def defer(self, *nodes: int) -> None:
        """Pending nodes are not tracked."""
