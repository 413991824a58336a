"""Which volumes of a 2D frame get their fill: at most one translucent fill over any point.

Nested boxes and regions (a BVH box and its children, a BSP region and the
regions inside it) would stack their translucent fills into colours no
legend shows.  So a frame fills a volume only where no volume it overlaps is
filled already, choosing in order of importance: the volume under test
first, then the deepest (a trail of visited leaves covers its visited
parent, a skipped side shows inside the current node).  The others keep their outline, whose colour,
weight and dash say their state.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Sequence

import numpy as np

from viz.drawlist import style
from viz.drawlist.states import State

if TYPE_CHECKING:
    from viz.drawlist.items import VolumeItem

#: Two shapes closer than this (in world units, relative to their size) do not overlap: cells side by side.
TOUCH = 1e-9


def corners(v: "VolumeItem") -> np.ndarray:
    """A 2D volume's outline as polygon corners ``(k, 2)``: its BSP region, or its box."""
    if v.polygon:
        return np.asarray(v.polygon, dtype=float)
    (x0, y0), (x1, y1) = v.lo[:2], v.hi[:2]
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=float)


def _axes(points: np.ndarray) -> np.ndarray:
    """The edge normals of a convex polygon, ``(k, 2)``."""
    edges = np.roll(points, -1, axis=0) - points
    return np.stack([-edges[:, 1], edges[:, 0]], axis=1)


def overlap(a: np.ndarray, b: np.ndarray) -> bool:
    """True when convex polygons ``a`` and ``b`` share some area (touching edges do not count).

    The separating axis test: two convex shapes are apart exactly when, along
    some edge normal of one of them, their projections do not overlap.
    """
    scale = max(float(np.ptp(np.vstack([a, b]))), 1e-300)
    for axis in np.vstack([_axes(a), _axes(b)]):
        length = float(np.hypot(*axis))
        if length == 0:
            continue
        pa, pb = a @ (axis / length), b @ (axis / length)
        if pa.max() <= pb.min() + TOUCH * scale or pb.max() <= pa.min() + TOUCH * scale:
            return False
    return True


def _rank(v: "VolumeItem") -> tuple[int, int, int]:
    return (0 if v.state is State.TESTING else 1), -v.depth, v.node


def filled_nodes(volumes: Sequence["VolumeItem"]) -> frozenset[int]:
    """The nodes among 2D ``volumes`` whose fill is painted: no two of them overlap in area.

    Parameters
    ----------
    volumes : sequence of VolumeItem
        A 2D frame's volumes.

    Returns
    -------
    frozenset of int
        Node ids of the volumes with a fill (``style.look(state).fill_alpha > 0``) that keep it.
    """
    candidates = sorted((v for v in volumes if style.look(v.state).fill_alpha > 0), key=_rank)
    kept: list[np.ndarray] = []
    nodes: set[int] = set()
    for v in candidates:
        shape = corners(v)
        if len(shape) < 3:
            continue
        lo, hi = shape.min(axis=0), shape.max(axis=0)
        if any(overlap(shape, other) for other in kept
               if np.all(other.min(axis=0) < hi) and np.all(lo < other.max(axis=0))):
            continue
        kept.append(shape)
        nodes.add(v.node)
    return frozenset(nodes)
