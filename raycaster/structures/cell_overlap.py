"""Primitive-box overlap tests for many (primitive, box) pairs at once.

A grid or an octree is built by asking, for every candidate pair of a
primitive and a cell, ``primitive.overlaps_box(cell)``.  Asked one pair at a
time in Python that is most of a build's time on a mesh; here the same tests
run over arrays of pairs with numpy.

Exactness: the triangle and segment tests below are the scalar tests of
:meth:`Triangle.overlaps_box <raycaster.primitives.Triangle.overlaps_box>` and
:func:`~raycaster.primitives.shapes2d.segment_overlaps_box` written over
arrays, with the same float64 operations in the same order (numpy's
elementwise ``+ - * / abs`` round exactly like Python's floats, and nothing
is fused), so every pair gets the very answer the scalar test gives.
``tests/test_cell_overlap.py`` checks that pair by pair.  Other shapes
(circles, spheres, polygons) are asked one by one with their own test.
"""

from __future__ import annotations

import gc
import itertools
from contextlib import contextmanager
from typing import Iterator

import numpy as np

from raycaster.batch.jit import HAVE_NUMBA
from raycaster.geometry import AABB
from raycaster.scene import Scene
from raycaster.structures.cell_kernels import ASK, OTHER, SEGMENT, TRIANGLE, YES, member_verdicts, pair_verdicts

#: Pairs tested per numpy pass: bounds the temporary arrays (a few MB each).
CHUNK = 1 << 17
#: Most (primitive, box) pairs a build makes at once: bounds its memory when
#: big shapes span many cells (the pairs are made again, a slice at a time).
MAX_PAIRS = 1 << 21


@contextmanager
def collector_paused() -> Iterator[None]:
    """Pause Python's cycle collector inside the ``with``.

    A build makes a hundred thousand small lists and tuples (a grid's cells),
    none of them in a cycle; the collector would otherwise scan every live
    object again and again while they are made (most of a grid's build time)."""
    was_on = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_on:
            gc.enable()


def _min3(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Python's ``min(a, b, c)`` elementwise (a NaN compares as Python's does)."""
    low = np.where(b < a, b, a)
    return np.where(c < low, c, low)


def _max3(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Python's ``max(a, b, c)`` elementwise."""
    high = np.where(b > a, b, a)
    return np.where(c > high, c, high)


def triangles_overlap_boxes(corners: np.ndarray, normals: np.ndarray, has_normal: np.ndarray,
                            lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The separating-axis test of ``Triangle.overlaps_box`` for ``m`` pairs.

    Parameters
    ----------
    corners : (m, 3, 3) ndarray
        Each pair's triangle vertices (``a, b, c`` by rows).
    normals : (m, 3) ndarray
        Each triangle's ``scaled_normal``.
    has_normal : (m,) bool ndarray
        False for a degenerate triangle, whose normal is not an axis.
    lo, hi : (m, 3) ndarray
        Each pair's closed box.

    Returns
    -------
    (m,) bool ndarray
        True where the triangle touches the box.
    """
    ax, ay, az = corners[:, 0, 0], corners[:, 0, 1], corners[:, 0, 2]
    bx, by, bz = corners[:, 1, 0], corners[:, 1, 1], corners[:, 1, 2]
    cx, cy, cz = corners[:, 2, 0], corners[:, 2, 1], corners[:, 2, 2]
    # The three box axes: the bounding boxes must overlap.
    overlap = ~((_max3(ax, bx, cx) < lo[:, 0]) | (_min3(ax, bx, cx) > hi[:, 0])
                | (_max3(ay, by, cy) < lo[:, 1]) | (_min3(ay, by, cy) > hi[:, 1])
                | (_max3(az, bz, cz) < lo[:, 2]) | (_min3(az, bz, cz) > hi[:, 2]))
    mid = (lo + hi) / 2
    half = (hi - lo) / 2
    hx, hy, hz = half[:, 0], half[:, 1], half[:, 2]
    p = corners - mid[:, None, :]                     # the vertices relative to the box centre
    axes = [(normals[:, 0], normals[:, 1], normals[:, 2], has_normal)]
    zero = np.zeros(len(lo))
    for u, w in ((0, 1), (1, 2), (2, 0)):
        ex, ey, ez = p[:, w, 0] - p[:, u, 0], p[:, w, 1] - p[:, u, 1], p[:, w, 2] - p[:, u, 2]
        axes += [(zero, ez, -ey, None), (-ez, zero, ex, None), (ey, -ex, zero, None)]  # edge x (x, y, z axis)
    for nx, ny, nz, used in axes:
        d0 = nx * p[:, 0, 0] + ny * p[:, 0, 1] + nz * p[:, 0, 2]
        d1 = nx * p[:, 1, 0] + ny * p[:, 1, 1] + nz * p[:, 1, 2]
        d2 = nx * p[:, 2, 0] + ny * p[:, 2, 1] + nz * p[:, 2, 2]
        radius = np.abs(nx) * hx + np.abs(ny) * hy + np.abs(nz) * hz
        separates = (_min3(d0, d1, d2) > radius) | (_max3(d0, d1, d2) < -radius)
        skipped = (nx == 0.0) & (ny == 0.0) & (nz == 0.0)   # a zero axis separates nothing
        if used is not None:
            skipped |= ~used
        overlap &= skipped | ~separates
    return overlap


def segments_overlap_boxes(a: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Liang-Barsky, as ``segment_overlaps_box``, for ``m`` pairs of a segment
    ``[a, b]`` (rows of ``(m, dim)`` arrays) and a closed box ``[lo, hi]``."""
    u0, u1 = np.zeros(len(a)), np.ones(len(a))
    delta = b - a
    overlap = np.ones(len(a), dtype=bool)
    with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
        for axis in range(a.shape[1]):
            flat = delta[:, axis] == 0.0
            outside = (a[:, axis] < lo[:, axis]) | (a[:, axis] > hi[:, axis])
            step = np.where(flat, 1.0, delta[:, axis])       # no division by zero where flat
            s0 = (lo[:, axis] - a[:, axis]) / step
            s1 = (hi[:, axis] - a[:, axis]) / step
            s0, s1 = np.where(s0 > s1, s1, s0), np.where(s0 > s1, s0, s1)
            new_u0 = np.where(s0 > u0, s0, u0)                # max(u0, s0)
            new_u1 = np.where(s1 < u1, s1, u1)                # min(u1, s1)
            u0, u1 = np.where(flat, u0, new_u0), np.where(flat, u1, new_u1)
            overlap &= np.where(flat, ~outside, ~(u0 > u1))
    return overlap




class OverlapTest:
    """``overlaps_box`` for many (primitive, box) pairs of one scene.

    Made once per build: it packs the triangles' and segments' data into
    arrays; calling it tests pairs.

    Parameters
    ----------
    scene : Scene
    """

    def __init__(self, scene: Scene) -> None:
        self.scene = scene
        is_triangle = np.asarray(scene.is_triangle, dtype=bool)   # a mesh scene knows without making its triangles
        triangles = np.flatnonzero(is_triangle)
        segments = np.array([i for i in np.flatnonzero(~is_triangle).tolist() if scene[i].kind == "segment"],
                            dtype=np.intp)
        self.kind = np.full(len(scene), OTHER, dtype=np.int8)
        self.slot = np.zeros(len(scene), dtype=np.intp)          # the row in ``corners`` or ``ends``
        self.kind[triangles], self.slot[triangles] = TRIANGLE, np.arange(len(triangles))
        self.kind[segments], self.slot[segments] = SEGMENT, np.arange(len(segments))
        self.corners = scene.triangles                            # (triangles, 3, 3), in primitive order
        # Each triangle's scaled_normal (v2 - v1) x (v3 - v1), with the same float operations as cross3.
        e1, e2 = self.corners[:, 1] - self.corners[:, 0], self.corners[:, 2] - self.corners[:, 0]
        self.normals = np.stack([e1[:, 1] * e2[:, 2] - e1[:, 2] * e2[:, 1], e1[:, 2] * e2[:, 0] - e1[:, 0] * e2[:, 2],
                                 e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]], axis=1)
        self.has_normal = np.ones(len(triangles), dtype=bool)       # a scene drops degenerate triangles
        self.ends = np.array([(scene[i].a, scene[i].b) for i in segments.tolist()],
                             dtype=np.float64).reshape(-1, 2, 2)

    def __call__(self, prims: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """``scene[prims[k]].overlaps_box(AABB(lo[k], hi[k]))`` for every ``k``.

        Parameters
        ----------
        prims : (m,) int ndarray
            Primitive ids, repeated as often as they have boxes to test.
        lo, hi : (m, dim) ndarray
            The closed boxes.

        Returns
        -------
        (m,) bool ndarray
        """
        if HAVE_NUMBA:
            return self.settle(pair_verdicts(prims, lo, hi, *self.packed()), prims, lo, hi)
        result = np.zeros(len(prims), dtype=bool)
        for start in range(0, len(prims), CHUNK):
            part = slice(start, start + CHUNK)
            result[part] = self._test(prims[part], lo[part], hi[part])
        return result

    def packed(self) -> tuple[np.ndarray, ...]:
        """What the compiled loops of :mod:`~raycaster.structures.cell_kernels` read."""
        return self.kind, self.slot, self.corners, self.normals, self.has_normal, self.ends

    def settle(self, verdicts: np.ndarray, prims: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """The compiled loops' verdicts as booleans, asking the shapes they leave open."""
        for k in np.flatnonzero(verdicts == ASK).tolist():
            verdicts[k] = self.scene[int(prims[k])].overlaps_box(AABB(lo[k], hi[k]))
        return verdicts == YES

    def _test(self, ids: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        kind = self.kind[ids]
        out = np.zeros(len(ids), dtype=bool)
        tri = np.flatnonzero(kind == TRIANGLE)
        if len(tri):
            slot = self.slot[ids[tri]]
            out[tri] = triangles_overlap_boxes(self.corners[slot], self.normals[slot], self.has_normal[slot],
                                               lo[tri], hi[tri])
        seg = np.flatnonzero(kind == SEGMENT)
        if len(seg):
            slot = self.slot[ids[seg]]
            out[seg] = segments_overlap_boxes(self.ends[slot, 0], self.ends[slot, 1], lo[seg], hi[seg])
        for k in np.flatnonzero(kind == OTHER).tolist():      # circles, spheres, polygons: one by one
            out[k] = self.scene[int(ids[k])].overlaps_box(AABB(lo[k], hi[k]))
        return out


def slices(counts: np.ndarray, limit: int | None = None) -> list[slice]:
    """Consecutive runs of items with at most ``limit`` (default :data:`MAX_PAIRS`)
    pairs in all, where item ``i`` makes ``counts[i]`` pairs (an item with more
    makes a run alone)."""
    limit = MAX_PAIRS if limit is None else limit
    runs, start, total = [], 0, 0
    for i, count in enumerate(counts.tolist()):
        if total + count > limit and i > start:
            runs.append(slice(start, i))
            start, total = i, 0
        total += count
    if start < len(counts):
        runs.append(slice(start, len(counts)))
    return runs


def candidate_cells(firsts: np.ndarray, lasts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Every cell of each primitive's block of cells, as (primitive, cell) pairs.

    Parameters
    ----------
    firsts, lasts : (n, dim) int ndarray
        Primitive ``i`` spans the cells ``firsts[i] <= index <= lasts[i]``.

    Returns
    -------
    prims : (m,) int ndarray
        The primitive of each pair, in increasing order.
    index : (m, dim) int ndarray
        The cell of each pair; a primitive's cells in row-major order.
    """
    spans = lasts - firsts + 1
    counts = np.prod(spans, axis=1)
    prims = np.repeat(np.arange(len(firsts)), counts)
    rank = np.arange(len(prims)) - np.repeat(np.cumsum(counts) - counts, counts)   # the pair's place in its block
    index = np.empty((len(prims), firsts.shape[1]), dtype=firsts.dtype)
    for axis in reversed(range(firsts.shape[1])):          # the last axis runs fastest
        span = spans[prims, axis]
        index[:, axis] = firsts[prims, axis] + rank % span
        rank = rank // span
    return prims, index


def box_members(test: OverlapTest, lo: np.ndarray, hi: np.ndarray, centroids: np.ndarray, box_lo: np.ndarray,
                box_hi: np.ndarray, candidates: list[tuple[int, ...]]) -> list[tuple[int, ...]]:
    """For each box, the candidates that overlap it, as ``overlaps_box`` says.

    The boxes come in groups of ``k``, group ``j`` sharing the candidates
    ``candidates[j]`` (an octree's children share their parent's shapes).  Two
    sure answers skip the exact test: a shape whose bounding box misses the box
    is out; one whose bounding box or centroid (an interior point) lies in the
    box is in.

    Parameters
    ----------
    test : OverlapTest
        The scene's exact test.
    lo, hi : (n, dim) ndarray
        The primitives' bounding boxes, widened by the slack the caller trusts.
    centroids : (n, dim) ndarray
        A point of each primitive.
    box_lo, box_hi : (groups, k, dim) ndarray
        The closed boxes.
    candidates : list of tuple of int
        One tuple of primitive ids per group.

    Returns
    -------
    list of tuple of int
        ``groups * k`` tuples, box by box (group-major); each keeps the
        candidates' order.
    """
    groups, k, dim = box_lo.shape
    runs = slices(np.array([len(c) * k for c in candidates], dtype=np.int64))
    if len(runs) > 1:
        return [members for run in runs for members in
                box_members(test, lo, hi, centroids, box_lo[run], box_hi[run], candidates[run])]
    sizes = np.repeat(np.array([len(c) for c in candidates], dtype=np.intp), k)   # pairs per box
    flat = np.fromiter(itertools.chain.from_iterable(candidates), dtype=np.intp, count=int(sizes[::k].sum()))
    starts = np.cumsum(sizes) - sizes
    box = np.repeat(np.arange(groups * k), sizes)
    group_start = np.repeat(np.cumsum(sizes[::k]) - sizes[::k], k)          # where box's group's ids begin
    prims = flat[np.repeat(group_start, sizes) + np.arange(len(box)) - np.repeat(starts, sizes)]
    box_lo, box_hi = box_lo.reshape(-1, dim), box_hi.reshape(-1, dim)
    if HAVE_NUMBA:
        verdicts = member_verdicts(prims, box, box_lo, box_hi, lo, hi, centroids, *test.packed())
        asked = np.flatnonzero(verdicts == ASK)
        verdicts[asked] = test.settle(verdicts[asked], prims[asked], box_lo[box[asked]], box_hi[box[asked]])
        keep = verdicts == YES
    else:
        keep = _members_with_numpy(test, prims, box, box_lo, box_hi, lo, hi, centroids)
    ids, counts = prims[keep].tolist(), np.bincount(box[keep], minlength=groups * k).tolist()
    out, at = [], 0
    for count in counts:
        out.append(tuple(ids[at:at + count]))
        at += count
    return out


def _members_with_numpy(test: OverlapTest, prims: np.ndarray, box: np.ndarray, box_lo: np.ndarray,
                        box_hi: np.ndarray, lo: np.ndarray, hi: np.ndarray, centroids: np.ndarray) -> np.ndarray:
    """:func:`box_members`' verdicts without numba: pair ``i`` is the shape
    ``prims[i]`` and the box number ``box[i]``."""
    b_lo, b_hi = box_lo[box], box_hi[box]
    p_lo, p_hi, points = lo[prims], hi[prims], centroids[prims]
    near = np.all((p_lo <= b_hi) & (p_hi >= b_lo), axis=1)
    sure = np.all((p_lo >= b_lo) & (p_hi <= b_hi), axis=1) | np.all((points >= b_lo) & (points <= b_hi), axis=1)
    keep = near & sure
    exact = np.flatnonzero(near & ~sure)
    keep[exact] = test(prims[exact], b_lo[exact], b_hi[exact])
    return keep
