"""The legend lists only the states a lesson uses: computed over all frames of a query."""

from __future__ import annotations

from typing import Iterable, Sequence

from viz.drawlist.items import DrawList, State
from viz.drawlist.legend_rows import STATE_LABELS


def states_used(drawlists: Iterable[DrawList]) -> list[State]:
    """The states that occur in ``drawlists`` (shapes, volumes, planes, triangles), in the vocabulary's order.

    :func:`viz.drawlist.states.states_used` where the states helper has built it.
    """
    drawlists = list(drawlists)
    try:
        from viz.drawlist.states import states_used as shared   # type: ignore[attr-defined]
    except ImportError:
        shared = None
    if shared is not None:
        return list(shared(drawlists))
    from viz.drawlist.states import STATE_CODES

    seen: set[State] = set()
    for dl in drawlists:
        seen.update(s.state for s in dl.shapes)
        seen.update(v.state for v in dl.volumes)
        seen.update(p.state for p in dl.planes)
        if dl.triangle_states is not None:
            seen.update(STATE_CODES[int(c)] for c in set(dl.triangle_states.tolist()))
    return [s for s in State if s in seen]


def with_legend(groups: Sequence[Sequence[DrawList]]) -> None:
    """Give every draw list of each group (a query's frames) the legend of the states its group uses."""
    for group in groups:
        used = states_used(group)
        for dl in group:
            labels = dict(dl.legend)
            dl.legend = [(s, labels.get(s, STATE_LABELS[s])) for s in used]
