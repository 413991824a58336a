"""Compare mode's operations: choosing the structures, keeping the panes in step (see :mod:`viz.viewer.compare`).

No imgui and no GL here (the window is :mod:`viz.viewer.panels_compare`).
"""

from __future__ import annotations

from raycaster.structures import build, kinds, structure_class
from viz.viewer.actions.query import query_trace
from viz.viewer.compare import MAX_PANES, MIN_PANES, Pane, default_kinds
from viz.viewer.state import AppState
from viz.viewer.timeline import Player


def toggle(state: AppState) -> None:
    """Compare mode on (with the last kinds chosen, or :func:`default_kinds`) or off."""
    compare = state.window.compare
    compare.on = not compare.on
    compare.playing = False
    if compare.on:
        if not compare.kinds:
            compare.kinds = default_kinds(state.kind)
        compare._source = None   # trace afresh: the scene or query may have changed meanwhile
        sync(state)


def set_kinds(state: AppState, chosen: list[str]) -> bool:
    """Compare ``chosen`` (2 to 4 known kinds, in order); False with a status line otherwise."""
    known = kinds()
    unknown = [k for k in chosen if k not in known]
    if unknown:
        state.view.status = f"rayviz: unknown structure {unknown[0]!r} (expected: {', '.join(known)})"
        return False
    chosen = list(dict.fromkeys(chosen))
    if not MIN_PANES <= len(chosen) <= MAX_PANES:
        state.view.status = f"rayviz: compare shows {MIN_PANES} to {MAX_PANES} structures, not {len(chosen)}"
        return False
    state.window.compare.kinds = chosen
    state.window.compare._source = None
    sync(state)
    return True


def choose(state: AppState, kind: str, wanted: bool) -> bool:
    """Add ``kind`` to the comparison or take it out (keeping 2 to 4)."""
    current = state.window.compare.kinds
    if wanted:
        chosen = current if kind in current else current + [kind]
    else:
        chosen = [k for k in current if k != kind]
    return chosen == current or set_kinds(state, chosen)


def sync(state: AppState) -> None:
    """Bring the panes up to date with the main view; cheap when nothing changed (call once a frame).

    A new main trace re-traces every pane and restarts at step 1; a main
    player moved from the Timeline window takes the panes to its step number.
    """
    compare = state.window.compare
    if not compare.on:
        return
    main = state.query.player
    if compare._source is not state.query.trace:
        _retrace_panes(state)
        compare._source, compare._key_only = state.query.trace, main.key_only
        compare.number, compare._clock = main.position[0], 0.0
        _apply(state)
        return
    if compare._key_only != main.key_only:   # the "key steps only" box changed what a step is
        compare._key_only = main.key_only
        for pane in compare.panes:
            if pane.player is not None:
                pane.player.key_only = main.key_only
        compare.number = main.position[0]
        _apply(state)
    elif main.position[0] != min(compare.number, main.position[1]):   # moved from the Timeline window
        compare.number = main.position[0]
        _apply(state)
    if main.playing:   # Play in the Timeline window plays every pane
        main.playing = False
        compare.playing, compare._clock = True, 0.0


def _retrace_panes(state: AppState) -> None:
    compare = state.window.compare
    if any(s.scene is not state.query.scene for s in compare._built.values()):
        compare._built.clear()   # a new scene: every structure is built again
    panes = []
    for kind in compare.kinds:
        try:
            if kind == state.kind:   # the current structure, with its own parameters and trace
                structure, trace = state.query.structure, state.query.trace
            else:
                structure = compare._built.get(kind) or build(kind, state.query.scene, **structure_class(kind).defaults)
                compare._built[kind] = structure
                trace = query_trace(structure, state.query.ray, state.query.point, state.query.build_query)
        except (ValueError, TypeError, KeyError) as error:
            panes.append(Pane(kind, error=f"{kind}: {error}"))
            continue
        panes.append(Pane(kind, structure, trace, Player(trace, key_only=state.query.player.key_only)))
    compare.panes = panes


def length(state: AppState) -> int:
    """The largest step number: the longest timeline of the panes and the main view."""
    return max([pane.length for pane in state.window.compare.panes] + [state.query.player.position[1]])


def _apply(state: AppState) -> None:
    """Every pane (and the main view) to its own step ``min(k, length)``."""
    number = state.window.compare.number
    for pane in state.window.compare.panes:
        if pane.player is not None:
            pane.player.seek(number)
    main = state.query.player
    if main.position[0] != min(number, main.position[1]):   # leave a jump (a non-key step) alone
        main.seek(number)


class Lockstep:
    """The timeline controls of compare mode: the :class:`~viz.viewer.timeline.Player` methods the keys use,
    moving every pane by the shared step number (see the module's notes)."""

    def __init__(self, state: AppState) -> None:
        self.state = state
        self.compare = state.window.compare
        sync(state)

    def seek(self, number: int) -> None:
        """Every pane to its step ``number`` (clamped to 1 .. the longest); the play clock restarts."""
        self._go(number)
        self.compare._clock = 0.0

    def _go(self, number: int) -> None:
        self.compare.number = max(0, min(int(number), length(self.state)))   # 0: the setup frame
        _apply(self.state)

    def next(self) -> bool:
        """One step on for every pane not yet done; False (and play stops) when all are done."""
        if self.compare.number >= length(self.state):
            self.compare.playing = False
            return False
        self._go(self.compare.number + 1)
        return True

    def back(self) -> bool:
        """One step back; False at step 0 (the setup frame)."""
        if self.compare.number <= 0:
            return False
        self._go(self.compare.number - 1)
        return True

    def first(self) -> None:
        self.seek(0)   # the setup frame

    def last(self) -> None:
        self.seek(length(self.state))

    def toggle(self) -> None:
        """Play / pause (playing when all are done starts over)."""
        if not self.compare.playing and self.compare.number >= length(self.state):
            self.first()
        self.compare.playing = not self.compare.playing
        self.compare._clock = 0.0

    def tick(self, seconds: float) -> bool:
        """Advance the play clock at the main timeline's speed; True if the step changed."""
        if not self.compare.playing:
            return False
        self.compare._clock += seconds
        period = 1.0 / self.state.query.player.speed
        moved = False
        while self.compare._clock >= period and self.compare.playing:
            self.compare._clock -= period
            moved = self.next() or moved
        return moved


def timeline(state: AppState) -> Player | Lockstep:
    """What the timeline keys drive: the main player, or every pane while compare mode is on."""
    return Lockstep(state) if state.window.compare.on else state.query.player
