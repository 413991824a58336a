"""Sorting many shapes to the sides of a BSP plane at once.

:func:`~raycaster.structures.bsp_build.split_shape` takes one (clipped) shape:
``Phi(p) = <p, n> - d`` at its corners, and if they all lie beyond the slab
``|Phi| <= pad |n|`` the shape is wholly on one side; only a shape on or
across the plane is clipped.  :class:`Packed` holds a node's shapes' corners
in one array, so one matrix product gives ``Phi`` at every corner and
``np.minimum.reduceat`` / ``np.maximum.reduceat`` each shape's extremes;
only the shapes the plane straddles are clipped, by :func:`clip_side` (the
Sutherland-Hodgman step of ``_clip_points``, compiled, fed the values already
found), and circles and spheres (one centre each) go to ``split_shape``.

The values are bit for bit those of the one-shape code: the product is the
same BLAS matrix-vector product, row for row, and a minimum is exact.  The
lists come out in the items' order, each part the same array, so the tree is
the one :meth:`BSP._split_items` builds shape by shape.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from raycaster.batch.jit import njit
from raycaster.geometry import Plane
from raycaster.primitives import Circle, Sphere
from raycaster.structures.bsp_build import split_shape

#: An item: a shape's index and the part of it (corners) in the node's region.
Item = tuple[int, np.ndarray]


def slabs(plane: Plane, pad: float, known: dict[bytes, tuple[float, float]] | None = None) -> tuple[float, float]:
    """``split_shape``'s half-width ``pad sqrt(<n, n>)`` and ``_clip_points``'s
    ``pad |n|`` of the plane's slab (equal but for rounding), remembered in ``known``."""
    key = plane.normal.tobytes()
    if known is not None and key in known:
        return known[key]
    found = pad * float(np.sqrt(plane.normal @ plane.normal)), pad * float(np.linalg.norm(plane.normal))
    if known is not None:
        known[key] = found
    return found


@njit(nogil=True)
def clip_side(points: np.ndarray, values: np.ndarray, closed: bool) -> np.ndarray:
    """``_clip_points(points, [(plane, sign)], pad)`` given its ``values``
    (``sign Phi + pad |n|`` at the corners): Sutherland-Hodgman, operation for operation.

    Scalar loops only (numba compiles numpy's array assignments and reductions slowly)."""
    n, dim = points.shape
    kept = np.empty((2 * n + 1, dim))
    inside = True                                 # np.all(values >= 0): the whole shape is kept
    for i in range(n):
        if not values[i] >= 0:
            inside = False
    if inside:
        for i in range(n):
            for d in range(dim):
                kept[i, d] = points[i, d]
        return kept[:n]
    m = 0
    for i in range(n if closed else n - 1):
        j = (i + 1) % n
        vp, vq = values[i], values[j]
        if vp >= 0:
            for d in range(dim):
                kept[m, d] = points[i, d]
            m += 1
        if (vp >= 0) != (vq >= 0):
            t = vp / (vp - vq)
            for d in range(dim):
                kept[m, d] = points[i, d] + (points[j, d] - points[i, d]) * t
            m += 1
    if not closed and values[n - 1] >= 0:
        for d in range(dim):
            kept[m, d] = points[n - 1, d]
        m += 1
    return kept[:m]


class Packed:
    """A node's items, their corners stacked: ``points[starts[k]:starts[k] + sizes[k]]``
    are item ``k``'s corners (circles and spheres, one centre each, are kept apart)."""

    def __init__(self, scene: Any, items: list[Item], is_ball: np.ndarray | None = None,
                 known: dict[bytes, tuple[float, float]] | None = None) -> None:
        self.scene, self.items, self.known = scene, items, known
        if is_ball is None:
            is_ball = np.array([isinstance(shape, (Circle, Sphere)) for shape in scene], dtype=bool)
        if is_ball.any():
            ball = is_ball[np.array([index for index, _ in items], dtype=np.int64)] if items else np.zeros(0, bool)
        else:                                     # no circles or spheres in the scene
            ball = np.zeros(len(items), dtype=bool)
        self.balls: list[int] = np.flatnonzero(ball).tolist()
        self.cornered = np.flatnonzero(~ball)     # the items with corners, in order
        parts = [items[k][1] for k in self.cornered.tolist()] if self.balls else [points for _, points in items]
        sizes = np.array([len(p) for p in parts], dtype=np.int64)
        self.starts = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
        self.points = np.concatenate(parts) if parts else np.zeros((0, scene.dim))

    def _classify(self, plane: Plane, pad: float) -> tuple[np.ndarray, np.ndarray, list[int], bool, np.ndarray]:
        """Per item: may it touch the left side, the right side (``False``: it
        lies wholly on the other); the items the plane straddles; and whether a
        straddled shape surely touches both sides (the clip's slab, ``pad |n|``,
        is the same float as ``split_shape``'s, so each side keeps a corner)."""
        n = len(self.items)
        on_left, on_right = np.ones(n, dtype=bool), np.ones(n, dtype=bool)
        straddled: list[int] = []
        reach, clip_reach = slabs(plane, pad, self.known)
        values = np.zeros(0)
        if len(self.cornered):
            values = self.points @ plane.normal - plane.d
            right_only = np.minimum.reduceat(values, self.starts) > reach
            left_only = ~right_only & (np.maximum.reduceat(values, self.starts) < -reach)
            cornered = self.cornered
            on_left[cornered[right_only]] = False
            on_right[cornered[left_only]] = False
            straddled = cornered[~right_only & ~left_only].tolist()
        return on_left, on_right, straddled, reach == clip_reach, values

    def split(self, plane: Plane, pad: float) -> tuple[list[Item], list[Item]]:
        """``BSP._split_items``: the items of the left and the right side, in order."""
        on_left, on_right, straddled, _, values = self._classify(plane, pad)
        parts: dict[int, tuple[np.ndarray | None, np.ndarray | None]] = {}
        clip_reach = slabs(plane, pad, self.known)[1]
        where = {k: j for j, k in enumerate(self.cornered.tolist())} if self.balls and straddled else None
        for k in straddled:                       # on or across the plane: clip it
            index, points = self.items[k]
            start = int(self.starts[k if where is None else where[k]])
            phi = values[start:start + len(points)]
            closed = len(points) > 2
            left, right = clip_side(points, -phi + clip_reach, closed), clip_side(points, phi + clip_reach, closed)
            parts[k] = (left if len(left) else None), (right if len(right) else None)
        for k in self.balls:
            index, points = self.items[k]
            parts[k] = split_shape(self.scene[index], points, plane, pad)
        lefts, rights = self.items, self.items
        if parts:
            lefts, rights = list(self.items), list(self.items)
            for k, (part_left, part_right) in parts.items():
                on_left[k], on_right[k] = part_left is not None, part_right is not None
                index = self.items[k][0]
                lefts[k], rights[k] = (index, part_left), (index, part_right)  # type: ignore[assignment]
        return ([lefts[k] for k in np.flatnonzero(on_left).tolist()],
                [rights[k] for k in np.flatnonzero(on_right).tolist()])

    def counts_many(self, planes: list[Plane], pad: float) -> list[tuple[int, int]]:
        """:meth:`counts` for each of ``planes``, the planes' values side by side in one array."""
        if not planes:
            return []
        if self.balls or not len(self.cornered):
            return [self.counts(plane, pad) for plane in planes]
        values = np.empty((len(planes), len(self.points)))    # one row per plane
        for c, plane in enumerate(planes):
            np.matmul(self.points, plane.normal, out=values[c])  # the same product as one plane's
        values -= np.array([plane.d for plane in planes])[:, None]
        found_slabs = [slabs(plane, pad, self.known) for plane in planes]
        reach = np.array([slab for slab, _ in found_slabs])[:, None]
        right_only = np.minimum.reduceat(values, self.starts, axis=1) > reach
        left_only = ~right_only & (np.maximum.reduceat(values, self.starts, axis=1) < -reach)
        n = len(self.items)
        n_left, n_right = (n - right_only.sum(axis=1)).tolist(), (n - left_only.sum(axis=1)).tolist()
        found = []
        for c, plane in enumerate(planes):
            if found_slabs[c][0] == found_slabs[c][1]:
                found.append((n_left[c], n_right[c]))
            else:                                               # the slabs differ: clip to be sure
                found.append(self.counts(plane, pad))
        return found

    def counts(self, plane: Plane, pad: float) -> tuple[int, int]:
        """How many items touch the left side and the right side (``len`` of
        :meth:`split`'s lists, clipping nothing where the slabs agree)."""
        on_left, on_right, straddled, both, _ = self._classify(plane, pad)
        for k in (self.balls if both else straddled + self.balls):
            index, points = self.items[k]
            part_left, part_right = split_shape(self.scene[index], points, plane, pad)
            on_left[k], on_right[k] = part_left is not None, part_right is not None
        return int(on_left.sum()), int(on_right.sum())
