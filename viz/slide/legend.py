"""The legend lists only the states a lesson uses: computed over all frames of a query."""

from __future__ import annotations

from typing import Iterable, Sequence

from viz.drawlist.items import DrawList
from viz.drawlist.legend_rows import STATE_LABELS
from viz.drawlist.states import states_used


def with_legend(groups: Sequence[Sequence[DrawList]], wholes: Sequence[Iterable[DrawList]] | None = None) -> None:
    """Give every draw list of each group (a query's frames) the legend of the states its group uses,
    or, with ``wholes``, the states its whole query uses (every key step, not only the frames chosen)."""
    for k, group in enumerate(groups):
        used = states_used(wholes[k] if wholes is not None else group)
        for dl in group:
            labels = dict(dl.legend)
            dl.legend = [(s, labels.get(s, STATE_LABELS[s])) for s in used]
