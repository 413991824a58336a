"""What the viewer may say about a query's outcome at a step: no spoilers.

A student stepping through a lesson alone must not read the answer before the
question: the hit line and the counters' totals say only what is known at the
current step, unless the "show answer" switch is on.  Pure logic (no imgui),
shared by the Counters panel and the compare panes, and tested without a window.

- :func:`hit_line`: "hit: none yet" before any hit; "closest so far: C at t = 6"
  while the traversal goes on; "hit: D at t = 9" from the last step (or at once
  with the answer shown); "hit: none" when the query ends without one.
- :func:`revealed`: whether the totals (the whole trace's counters) may be shown.
"""

from __future__ import annotations

from raycaster.scene import Scene
from raycaster.trace import Trace


def at_end(trace: Trace, step: int) -> bool:
    """Whether event ``step`` (0-based index into ``trace.events``) is the trace's last."""
    return step >= len(trace.events) - 1


def revealed(trace: Trace, step: int, show_answer: bool) -> bool:
    """Whether the final outcome (the hit and the totals) may be shown at ``step``."""
    return show_answer or at_end(trace, step)


def hit_line(trace: Trace, step: int, scene: Scene, show_answer: bool = False) -> str:
    """The hit, as known at event ``step`` of ``trace`` (see the module's notes).

    Parameters
    ----------
    trace : Trace
        The query's trace; ``trace.hit`` is its final answer.
    step : int
        Index of the current event in ``trace.events`` (0-based).
    scene : Scene
        The scene traced (names the closest shape so far).
    show_answer : bool
        Reveal the final answer whatever the step.
    """
    if revealed(trace, step, show_answer):
        hit = trace.hit
        return f"hit: {hit.label or hit.primitive} at t = {hit.t:.4g}" if hit is not None else "hit: none"
    events = trace.events
    best = events[max(0, min(step, len(events) - 1))].best if events else None
    if best is None:
        return "hit: none yet"
    t, primitive = best
    return f"closest so far: {scene[primitive].label or primitive} at t = {t:.4g}"
