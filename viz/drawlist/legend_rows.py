"""The legend's rows and how they flow: the same in every output and every layout.

The legend lists the states a query uses (each with its look's swatch) and the
marks of the picture (ray, part under test, closest hit, split line, pending),
flowed left to right under the picture.
"""

from __future__ import annotations

from typing import Iterable, Sequence

from viz.drawlist import style
from viz.drawlist.glyphs import measure
from viz.drawlist.items import DrawList, State

#: How each state reads in a legend (the draw list's own labels win where it has them).
STATE_LABELS = {State.UNTESTED: "untested", State.TESTING: "being tested", State.CURRENT: "current node",
                State.PATH: "on the path to it", State.VISITED: "visited, nothing hit",
                State.PENDING: "pending (to visit)", State.PRUNED: "pruned (early exit)", State.SKIPPED: "skipped",
                State.MISSED: "tested, missed", State.HIT: "hit", State.CLOSEST: "closest hit"}

def legend_rows(dl: DrawList, states: Iterable[State] | None = None) -> list[tuple[str, object]]:
    """The legend's rows, the same in every output: ``(label, a State or the
    kind of swatch: "ray", "part", "hit", "plane" or "pending")``.

    ``states``: the states the lesson uses (the legend lists only those); by
    default the draw list's own legend.  On a 3D mesh, states painted alike
    share one row ("untested, skipped").
    """
    labels = {state: label for state, label in dl.legend}
    if states is None:
        rows: list[tuple[str, object]] = [(label, state) for state, label in dl.legend]
    else:
        chosen = set(states)
        rows = [(labels.get(s, STATE_LABELS[s]), s) for s in State if s in chosen]
    if dl.dim == 3:
        merged: dict[tuple, list] = {}
        for label, state in rows:
            merged.setdefault(style.mesh_color(state), [[], state])[0].append(label)  # type: ignore[arg-type]
        rows = [(", ".join(labels), state) for labels, state in merged.values()]
    if dl.ray is not None and not dl.ray.point_query:
        rows += [("ray", "ray"), ("part under test", "part")]
    if dl.ray is not None:
        rows.append(("query point" if dl.ray.point_query else "closest hit", "hit"))
    if dl.planes:
        rows.append(("split line", "plane"))
    if any(not v.leaf for v in dl.volumes) and not any(s is State.PENDING for _, s in rows):
        rows.append(("pending (to visit)", "pending"))   # a tree: nodes wait on a stack
    return rows


def legend_flow(rows: Sequence[tuple[str, object]], width: float, u: float) -> list[list[int]]:
    """The legend's rows laid out left to right in lines no wider than ``width``: row indices per line."""
    size = style.SMALL_SIZE * u
    lines: list[list[int]] = [[]]
    x = 0.0
    for k, (label, _) in enumerate(rows):
        w = legend_item_width(label, size)
        if lines[-1] and x + w > width:
            lines.append([])
            x = 0.0
        lines[-1].append(k)
        x += w
    return [line for line in lines if line]


def legend_item_width(label: str, size: float) -> float:
    """The width of one legend entry: swatch, gap, label and the space after it."""
    return 2.0 * size + 0.5 * size + measure(label, size) + 1.3 * size


def legend_height(rows: Sequence[tuple[str, object]], width: float, u: float) -> float:
    """The height of the legend flowed at ``width``."""
    return len(legend_flow(rows, width, u)) * 1.6 * style.SMALL_SIZE * u
