"""A k-d tree's splits given by hand (a lesson's ``splits``, or a tree a student built).

Numbered from 1 as a BSP lesson's planes are: split 1 cuts the root, each later
split cuts the ``side`` (``"left"``: ``p[axis] <= at``, ``"right"``: ``>= at``)
of an earlier split ``parent``.  Their form (keys, numbers) is checked by
:func:`raycaster.structures.params.check_splits`; how they hang together here.
"""

from __future__ import annotations

from typing import Any, NamedTuple

from raycaster.structures.bsp_build import check_link


class GivenSplit(NamedTuple):
    """A split given by hand: ``p[axis] = at``, on the ``side`` of split number ``parent``."""

    axis: int
    at: float
    parent: int | None
    side: str | None


def parse_splits(specs: list[dict[str, Any]], dim: int) -> list[GivenSplit]:
    """Read the numbered splits given by hand (their form checked by ``params.check_splits``):
    split 1 is the root's; each later one names an earlier ``parent`` and a free ``side``."""
    parsed: list[GivenSplit] = []
    used: set[tuple[int, str]] = set()
    for k, spec in enumerate(specs):
        where = f"kdtree: splits[{k}]"
        axis = "xyz".index(spec["axis"])
        if axis >= dim:
            raise ValueError(f"{where}.axis: a {spec['axis']} split in a {dim}D scene")
        parent, side = spec.get("parent"), spec.get("side")
        check_link(where, k, parent, side, used, "split", "split 1 is the root's", "split")
        parsed.append(GivenSplit(axis, float(spec["at"]), parent, side))
    return parsed
