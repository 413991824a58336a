"""The kinds of mark, in world space: what is marked where, and its label.

Points are tuples of 2 or 3 floats, in the scene's coordinates; sizes in
pixels are decided when a mark is placed (:mod:`viz.drawlist.marks.place`).
Every mark has a ``name``: its SVG group is ``mark-<name>``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Union

from viz.drawlist.states import State

Point = tuple[float, ...]
RGB8 = tuple[int, int, int]


@dataclass(frozen=True)
class PointMark:
    """A labelled point (``p0``, ``v1``); ``dot`` False: the label alone, on the point unless ``toward``
    is given; ``toward``: a world direction to put the label in (default: up and right)."""

    name: str
    label: str
    at: Point
    dot: bool = True
    toward: Point = ()
    state: State | None = None


@dataclass(frozen=True)
class VectorMark:
    """A labelled arrow from ``start`` to ``end`` (``n`` at the plane, ``v`` at the ray's origin)."""

    name: str
    label: str
    start: Point
    end: Point
    role: str = "vector"        # "normal" (the plane's colour) or "vector" (the ray's)
    state: State | None = None


@dataclass(frozen=True)
class TickMark:
    """A tick across the ray at ``at`` (a point ``p(t)``), the ray going ``along``; labelled ``"t = 2"``."""

    name: str
    label: str
    at: Point
    along: Point
    role: str = "t"             # "t" (a hit's), "bv_t" (a child box's entry), "min_t" (the closest so far)
    state: State | None = None


@dataclass(frozen=True)
class AreaMark:
    """A shaded polygon (a signed-area sub-triangle) labelled at its centroid; ``role`` picks its colour."""

    name: str
    label: str
    corners: tuple[Point, ...]
    role: str = "alpha"         # "alpha", "beta" or "gamma"
    negative: bool = False      # a negative signed area: drawn hatched-dashed
    state: State | None = None


@dataclass(frozen=True)
class DimensionMark:
    """A dimension line from ``a`` to ``b`` with end bars, labelled in its middle (``d = 4``)."""

    name: str
    label: str
    a: Point
    b: Point
    state: State | None = None


@dataclass(frozen=True)
class BandMark:
    """A flat box, ``lo`` to ``hi``, zero or tiny across ``axis``: drawn ``exaggerate`` pixels thick (at 1080p),
    with a dimension bar across it and a label; ``{times}`` in the label becomes the exaggeration factor."""

    name: str
    label: str
    lo: Point
    hi: Point
    axis: int
    thickness: float            # the real thickness across ``axis`` (world units)
    exaggerate: float = 14.0
    labelled: bool = True
    state: State | None = None


@dataclass(frozen=True)
class GridMark:
    """The image plane in the world: ``corners`` top-left, top-right, bottom-right, bottom-left, split into
    ``columns`` x ``rows`` pixels; the pixels done so far (``colors``, in loop order) filled with their
    colour, the ``current`` one ``(i, j)`` highlighted."""

    name: str
    label: str
    corners: tuple[Point, Point, Point, Point]
    columns: int
    rows: int
    current: tuple[int, int] | None = None
    colors: tuple[RGB8, ...] = ()


@dataclass(frozen=True)
class ImageMark:
    """The image being cast, drawn beside the scene: ``colors`` of the pixels done so far in loop order
    (row by row), ``current`` ``(i, j)`` outlined."""

    name: str
    label: str
    columns: int
    rows: int
    colors: tuple[RGB8, ...] = ()
    current: tuple[int, int] | None = None


Mark = Union[PointMark, VectorMark, TickMark, AreaMark, DimensionMark, BandMark, GridMark, ImageMark]
