"""A cursor over a trace: step forward and back, play, seek, jump to the next
event of a kind.  Pure logic (no GUI), so the viewer and its tests share it."""

from __future__ import annotations

from dataclasses import dataclass

from raycaster.events import EventKind
from raycaster.trace import Trace


@dataclass
class Player:
    """Where we are in a trace, and whether it plays by itself.

    Attributes
    ----------
    trace : Trace
    key_only : bool
        Step over the slide's key steps only (the bookkeeping steps between
        them are skipped), as ``rayviz trace`` numbers them.
    step : int
        Index of the current event in ``trace.events``.
    playing : bool
    speed : float
        Steps per second while playing.
    """

    trace: Trace
    key_only: bool = True
    step: int = 0
    playing: bool = False
    speed: float = 1.5
    _clock: float = 0.0

    def __post_init__(self) -> None:
        self.step = self._stops()[0] if self._stops() else 0

    def _stops(self) -> list[int]:
        events = self.trace.events
        stops = [k for k, e in enumerate(events) if e.key or not self.key_only]
        return stops or list(range(len(events)))

    @property
    def event(self):  # type: ignore[no-untyped-def]
        """The current event."""
        return self.trace.events[self.step]

    def _setup(self) -> int:
        """1 if the trace opens with its setup frame (numbered 0, as ``rayviz trace`` does), else 0."""
        events = self.trace.events
        return int(bool(events) and events[0].kind is EventKind.SETUP)

    @property
    def position(self) -> tuple[int, int]:
        """``(k, n)``: the current stop out of ``n``, numbered as ``rayviz trace``
        numbers the steps (0 the setup frame, then 1 .. n)."""
        stops = self._stops()
        k = max(i for i, s in enumerate(stops) if s <= self.step) if stops and self.step >= stops[0] else 0
        return k + 1 - self._setup(), len(stops) - self._setup()

    def seek(self, number: int) -> None:
        """Go to stop ``number`` (numbered as :attr:`position`, clamped)."""
        stops = self._stops()
        self.step = stops[max(0, min(number + self._setup(), len(stops)) - 1)]
        self._clock = 0.0

    def next(self) -> bool:
        """One stop forward; False (and no move) at the end."""
        later = [s for s in self._stops() if s > self.step]
        if not later:
            self.playing = False
            return False
        self.step = later[0]
        return True

    def back(self) -> bool:
        """One stop back; False at the start."""
        earlier = [s for s in self._stops() if s < self.step]
        if not earlier:
            return False
        self.step = earlier[-1]
        return True

    def first(self) -> None:
        self.seek(1 - self._setup())

    def last(self) -> None:
        self.seek(len(self._stops()) - self._setup())

    def next_of(self, kind: EventKind) -> bool:
        """Jump to the next event of ``kind`` (any event, key or not); False if none."""
        for k in range(self.step + 1, len(self.trace.events)):
            if self.trace.events[k].kind is kind:
                self.step = k
                return True
        return False

    def toggle(self) -> None:
        """Play / pause (playing from the end starts over)."""
        if not self.playing and self.position[0] == self.position[1]:
            self.first()
        self.playing = not self.playing
        self._clock = 0.0

    def tick(self, seconds: float) -> bool:
        """Advance the play clock; True if the step changed."""
        if not self.playing:
            return False
        self._clock += seconds
        moved = False
        while self._clock >= 1.0 / self.speed:
            self._clock -= 1.0 / self.speed
            moved = self.next() or moved
            if not self.playing:
                break
        return moved
