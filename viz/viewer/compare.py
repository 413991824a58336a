"""Compare mode: two to four structures on the same scene and query, stepping in lockstep.

Plain data here; the operations are :mod:`viz.viewer.actions.compare`, the window :mod:`viz.viewer.panels_compare`.

How the panes keep in step
--------------------------
The traces have different lengths (a grid may find the hit in 7 steps, an
octree in 25), so the panes share one step *number* ``k`` instead of one
event: every pane shows its own step ``k``, counted as its timeline counts
(key steps only, or every step, as the "key steps only" box says).  So Next
and Back move every pane by one of its own steps; a pane whose trace is
shorter than ``k`` stays on its last step (its final hit) and is marked
"done" until Back brings ``k`` under its length again.  ``k`` runs from 1 to
the longest trace's length; Home and End go to either end.  Play advances
``k`` once per tick until every pane is done.

The main view (the canvas, narration and counters windows) is one more pane:
it shows its own step ``k`` too, and when it is moved from the Timeline window
(a button, the slider, a jump) the panes follow it to its step number.

Any change of the main trace (a new ray, query, lesson or build) re-traces
every pane on the same query and restarts them, with the main view, at step 1.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from raycaster.events import Counters
from raycaster.structures import Structure
from raycaster.trace import Trace
from viz.viewer.timeline import Player

#: How many structures compare mode shows at least and at most.
MIN_PANES, MAX_PANES = 2, 4
#: The structures picked first when compare mode opens (after the current one).
DEFAULT_KINDS = ("bvh", "grid", "kdtree", "octree")


@dataclass
class Pane:
    """One structure of the comparison: its build, its trace of the shared query, and a cursor.

    ``structure``, ``trace`` and ``player`` are ``None`` when the build or the
    query was refused; ``error`` then says why, in one line.
    """

    kind: str
    structure: Structure | None = None
    trace: Trace | None = None
    player: Player | None = None
    error: str = ""

    @property
    def length(self) -> int:
        """How many steps the pane's timeline has (0 without a trace)."""
        return self.player.position[1] if self.player is not None else 0

    @property
    def done(self) -> bool:
        """True on the trace's last step (the final hit): stepping on leaves the pane there."""
        return self.player is not None and self.player.position[0] >= self.player.position[1]

    def so_far(self) -> Counters:
        """The counters of the events up to and including the current step."""
        if self.trace is None or self.player is None:
            return Counters()
        return Counters.of_events(self.trace.events[: self.player.step + 1])


@dataclass
class Compare:
    """The comparison: which kinds, their panes, and the shared step number.

    Attributes
    ----------
    on : bool
        Whether compare mode is shown.
    kinds : list of str
        The structures compared, in pane order (2 to 4).
    panes : list of Pane
    number : int
        The shared step number ``k`` (1-based): every pane shows its own step ``min(k, length)``.
    playing : bool
    views : dict
        What the window keeps between frames (GL textures, a renderer); owned by :mod:`viz.viewer.panels_compare`.
    """

    on: bool = False
    kinds: list[str] = field(default_factory=list)
    panes: list[Pane] = field(default_factory=list)
    number: int = 0     # the shared step: 0 the setup frame, as `rayviz trace` numbers them
    playing: bool = False
    views: dict[str, Any] = field(default_factory=dict)
    _source: Trace | None = None
    _built: dict[str, Structure] = field(default_factory=dict)
    _key_only: bool = True
    _clock: float = 0.0


def default_kinds(current: str) -> list[str]:
    """The current structure and the next two of :data:`DEFAULT_KINDS`."""
    return ([current] + [k for k in DEFAULT_KINDS if k != current])[:3]
