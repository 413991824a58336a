"""Building a bounding volume hierarchy: how to split a group of primitives.

Three ways, all on the primitives' bounding-box centroids along the widest axis:

- ``median``: half the primitives on each side (object median);
- ``midpoint``: split the centroids' extent in the middle (spatial median);
- ``sah``: the binned surface area heuristic, choosing among ``bins - 1``
  planes per axis the one minimising ``SA(left) N(left) + SA(right) N(right)``
  (groups of a few primitives try every split between sorted centroids
  instead, a full sweep; so can big groups, above :data:`SWEEP_ABOVE`; groups
  bigger than any lesson's scene, above :data:`WIDE_ABOVE`, use at least
  :data:`WIDE_BINS` bins).

A group of at most ``leaf_size`` primitives becomes a leaf.  With
``stop="sah"`` it becomes a leaf only if the SAH says a leaf is cheaper than
its best split: ``N <= 1 + (SA(left) N(left) + SA(right) N(right)) / SA(node)``
(traversal and intersection cost 1, as :meth:`BVH.sah_cost` counts).

A lesson may also give the hierarchy by hand (``groups``), to mirror a slide.

This module is the reference, one node at a time; :mod:`raycaster.structures.bvh_kernels`
makes the same tree in flat arrays (what :class:`~raycaster.structures.bvh.BVH` uses).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np
from numpy.typing import NDArray

IndexArray = NDArray[np.int64]


@dataclass
class BuildNode:
    """A node while building: its primitives (leaves) or children, by index."""

    primitives: list[int] = field(default_factory=list)
    children: list[int] = field(default_factory=list)
    parent: int | None = None
    depth: int = 0


def _surface_area(lo: NDArray[np.float64], hi: NDArray[np.float64]) -> NDArray[np.float64]:
    """Surface area (perimeter in 2D) of boxes given by rows of ``lo``/``hi``."""
    e = np.maximum(hi - lo, 0.0)
    if e.shape[-1] == 2:
        return 2.0 * (e[..., 0] + e[..., 1])
    return 2.0 * (e[..., 0] * e[..., 1] + e[..., 1] * e[..., 2] + e[..., 2] * e[..., 0])


def split_median(items: IndexArray, centroids: NDArray[np.float64]) -> tuple[IndexArray, IndexArray]:
    """Object median along the widest axis of the centroids."""
    if len(items) <= _SMALL:
        return _split_median_small(items, centroids)
    c = centroids[items]
    axis = int(np.argmax(c.max(axis=0) - c.min(axis=0)))
    order = items[np.argsort(c[:, axis], kind="stable")]
    half = len(order) // 2
    return order[:half], order[half:]


#: Groups this small are split in plain Python (the same answer, without numpy's per-call cost).
_SMALL = 8


def _split_median_small(items: IndexArray, centroids: NDArray[np.float64]) -> tuple[IndexArray, IndexArray]:
    """:func:`split_median` for a handful of primitives."""
    rows = centroids[items].tolist()
    spreads = [max(col) - min(col) for col in zip(*rows)]
    axis = spreads.index(max(spreads))                   # np.argmax: the first widest axis
    order = sorted(range(len(rows)), key=lambda k: rows[k][axis])   # stable, as argsort(kind="stable")
    ordered = items[order]
    half = len(order) // 2
    return ordered[:half], ordered[half:]


def split_midpoint(items: IndexArray, centroids: NDArray[np.float64]) -> tuple[IndexArray, IndexArray]:
    """Spatial middle of the centroids' widest axis (median if one side is empty)."""
    c = centroids[items]
    axis = int(np.argmax(c.max(axis=0) - c.min(axis=0)))
    middle = (c[:, axis].max() + c[:, axis].min()) / 2
    left = c[:, axis] < middle
    if left.all() or not left.any():
        return split_median(items, centroids)
    return items[left], items[~left]


def split_sah(items: IndexArray, centroids: NDArray[np.float64], lo: NDArray[np.float64],
              hi: NDArray[np.float64], bins: int) -> tuple[IndexArray, IndexArray]:
    """Binned SAH: the cheapest of ``bins - 1`` candidate planes on each axis.

    Groups of :data:`_SMALL_SAH` or fewer, and of more than :data:`SWEEP_ABOVE`,
    try every split between sorted centroids (:func:`_split_sah_small`), which is
    exact (for a few, also cheaper than binning them; for many, a slightly
    tighter tree at a higher price).

    All axes are binned at once: bin ``b`` of axis ``a`` is row ``a * bins + b``
    of one table, and the cheapest plane is the first minimum in axis order,
    then plane order (ties go to the earlier axis, then the lower plane)."""
    if len(items) <= _SMALL_SAH or len(items) > SWEEP_ABOVE:
        return _split_sah_small(items, centroids, lo, hi)
    c, blo, bhi = centroids[items], lo[items], hi[items]
    n, dim = c.shape
    cmin, cmax = c.min(axis=0), c.max(axis=0)
    extent = cmax - cmin
    usable = extent > 0
    if not usable.any():
        return split_median(items, centroids)
    with np.errstate(divide="ignore", invalid="ignore"):
        scaled = (c - cmin) / np.where(usable, extent, 1.0) * bins
    which = np.minimum(scaled.astype(np.int64), bins - 1)                    # (n, dim): each one's bin per axis
    keys = (which + np.arange(dim) * bins).T.reshape(-1)                      # axis-major: (dim * n,)
    counts = np.bincount(keys, minlength=dim * bins)
    order = np.argsort(keys, kind="stable")                                   # group the primitives by bin
    member = order % n
    used = np.flatnonzero(counts)
    starts = np.concatenate([[0], np.cumsum(counts[used])[:-1]])
    bin_lo = np.full((dim * bins, dim), np.inf)
    bin_hi = np.full((dim * bins, dim), -np.inf)
    bin_lo[used] = np.minimum.reduceat(blo[member], starts, axis=0)
    bin_hi[used] = np.maximum.reduceat(bhi[member], starts, axis=0)
    bin_lo, bin_hi = bin_lo.reshape(dim, bins, dim), bin_hi.reshape(dim, bins, dim)
    counts = counts.reshape(dim, bins)
    # Sweep from the left and from the right: the boxes of bins [0, i] and (i, bins).
    left_lo, left_hi = np.minimum.accumulate(bin_lo, axis=1), np.maximum.accumulate(bin_hi, axis=1)
    right_lo = np.minimum.accumulate(bin_lo[:, ::-1], axis=1)[:, ::-1]
    right_hi = np.maximum.accumulate(bin_hi[:, ::-1], axis=1)[:, ::-1]
    left_n, right_n = np.cumsum(counts, axis=1), np.cumsum(counts[:, ::-1], axis=1)[:, ::-1]
    cost = (_surface_area(left_lo[:, :-1], left_hi[:, :-1]) * left_n[:, :-1]
            + _surface_area(right_lo[:, 1:], right_hi[:, 1:]) * right_n[:, 1:])
    cost = np.where((left_n[:, :-1] > 0) & (right_n[:, 1:] > 0) & usable[:, None], cost, np.inf)
    flat = int(np.argmin(cost))
    if not cost.flat[flat] < np.inf:
        return split_median(items, centroids)
    axis, plane = divmod(flat, bins - 1)
    best = which[:, axis] <= plane
    return items[best], items[~best]


#: Groups this small try every split (:func:`_split_sah_small`) instead of bins...
_SMALL_SAH = 6
#: ... and so do groups bigger than this: by default none.  (A full sweep above 400 primitives
#: lowers the 82k icosphere's SAH cost from 83.38 to 82.73, but makes the build 3 times slower.)
SWEEP_ABOVE = 2**62
#: Groups bigger than this, more than the 400 shapes of the biggest scene the reference builder
#: is given (``bvh.SMALL_SCENE``, so no lesson's tree depends on it), are binned with at least
#: :data:`WIDE_BINS` bins: the top of a big mesh's tree, where a split's place matters most.
#: On the 82k icosphere that lowers the SAH cost from 83.38 to 82.78, nearly what the full
#: sweep gives, for a few milliseconds.
WIDE_ABOVE = 400
WIDE_BINS = 256


def _sweep_areas(order: list[int], blo: list[list[float]], bhi: list[list[float]]) -> list[float]:
    """Surface areas (perimeters in 2D) of the boxes of ``order[:1]``, ``order[:2]``, ...
    (a sweep from the left), on plain floats."""
    lo, hi = list(blo[order[0]]), list(bhi[order[0]])
    dim, areas = len(lo), []
    for k in order:
        a, b = blo[k], bhi[k]
        for axis in range(dim):
            if a[axis] < lo[axis]:
                lo[axis] = a[axis]
            if b[axis] > hi[axis]:
                hi[axis] = b[axis]
        if dim == 2:
            areas.append(2.0 * ((hi[0] - lo[0]) + (hi[1] - lo[1])))
        else:
            ex, ey, ez = hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]
            areas.append(2.0 * (ex * ey + ey * ez + ez * ex))
    return areas


def _split_sah_small(items: IndexArray, centroids: NDArray[np.float64], lo: NDArray[np.float64],
                     hi: NDArray[np.float64]) -> tuple[IndexArray, IndexArray]:
    """Exact SAH for a few primitives: on each axis, sort by centroid and try
    all ``n - 1`` places to cut (ties: the earlier axis, then the earlier cut).
    Two primitives can only be cut one way: at the median of the widest axis."""
    left, right, _, _ = _small_split(items, centroids, lo, hi)
    return left, right


def _small_split(items: IndexArray, centroids: NDArray[np.float64], lo: NDArray[np.float64],
                 hi: NDArray[np.float64]) -> tuple[IndexArray, IndexArray, float, float]:
    """:func:`_split_sah_small`, with the split's :func:`split_cost` and the group's
    surface area, which its sweeps find on the way (the SAH stopping rule needs both)."""
    c, blo, bhi = centroids[items].tolist(), lo[items].tolist(), hi[items].tolist()
    n, best, chosen, area = len(c), np.inf, None, 0.0
    for axis in range(len(c[0])):
        order = sorted(range(n), key=lambda k: c[k][axis])
        left = _sweep_areas(order, blo, bhi)
        right = _sweep_areas(order[::-1], blo, bhi)[::-1]
        area = left[-1]
        for cut in range(1, n):
            cost = left[cut - 1] * cut + right[cut] * (n - cut)
            if cost < best:
                best, chosen = cost, (order, cut)
    if n <= 2 or chosen is None:
        first, second = split_median(items, centroids)
        return first, second, (best if chosen is not None else split_cost(first, second, lo, hi)), area
    order, cut = chosen
    ordered = items[order]
    return ordered[:cut], ordered[cut:], best, area


def split_cost(left: IndexArray, right: IndexArray, lo: NDArray[np.float64], hi: NDArray[np.float64]) -> float:
    """``SA(left) N(left) + SA(right) N(right)`` of a split, the boxes around each side's primitives."""
    return float(sum(_surface_area(lo[part].min(axis=0), hi[part].max(axis=0)) * len(part) for part in (left, right)))


def build_tree(lo: NDArray[np.float64], hi: NDArray[np.float64], split: str, leaf_size: int,
               bins: int, stop: str = "size") -> list[BuildNode]:
    """Top-down build, numbered breadth first (the root is node 0, shown as "1").

    ``stop="size"``: a group of at most ``leaf_size`` primitives is a leaf;
    ``stop="sah"``: such a group is a leaf only if the SAH prefers it to its best split."""
    centroids = (lo + hi) / 2
    nodes = [BuildNode(depth=0)]
    queue: list[tuple[int, IndexArray]] = [(0, np.arange(len(lo)))]
    head = 0
    while head < len(queue):
        node_id, items = queue[head]
        head += 1
        node = nodes[node_id]
        if len(items) <= leaf_size and (stop == "size" or len(items) == 1):
            node.primitives = sorted(items.tolist())
            continue
        cost = area = None
        if split == "sah" and len(items) <= min(leaf_size, _SMALL_SAH):
            left, right, cost, area = _small_split(items, centroids, lo, hi)
        elif split == "sah":
            wide = len(items) > WIDE_ABOVE
            left, right = split_sah(items, centroids, lo, hi, max(bins, WIDE_BINS) if wide else bins)
        elif split == "midpoint":
            left, right = split_midpoint(items, centroids)
        else:
            left, right = split_median(items, centroids)
        if len(items) <= leaf_size:   # stop="sah": is a leaf cheaper than this split?
            if area is None:
                area = float(_surface_area(lo[items].min(axis=0), hi[items].max(axis=0)))
                cost = split_cost(left, right, lo, hi)
            if area <= 0.0 or len(items) * area <= area + cost:
                node.primitives = sorted(items.tolist())
                continue
        for part in (left, right):
            nodes.append(BuildNode(parent=node_id, depth=node.depth + 1))
            node.children.append(len(nodes) - 1)
            queue.append((len(nodes) - 1, part))
    return nodes


def build_groups(groups: Sequence[Any], labels: list[str]) -> list[BuildNode]:
    """A hierarchy given by hand: nested lists of labels.

    ``[["A", "B"], [["C", "D"], ["E", "F"]]]`` is a root with two children;
    a string is a shape stored in the enclosing node, a list is a child node.
    Every label must appear exactly once.  Numbered breadth first.
    """
    index = {label: i for i, label in enumerate(labels)}
    seen: set[str] = set()
    nodes = [BuildNode(depth=0)]
    queue: list[tuple[int, Sequence[Any], str]] = [(0, groups, "groups")]
    head = 0
    while head < len(queue):
        node_id, entries, where = queue[head]
        head += 1
        if isinstance(entries, str) or not isinstance(entries, (list, tuple)):
            raise ValueError(f"bvh: {where} must be a list of labels and lists")
        for k, entry in enumerate(entries):
            if isinstance(entry, str):
                if entry not in index:
                    raise ValueError(f"bvh: {where}[{k}]: no shape labelled {entry!r}")
                if entry in seen:
                    raise ValueError(f"bvh: {where}[{k}]: shape {entry!r} is in two groups")
                seen.add(entry)
                nodes[node_id].primitives.append(index[entry])
            else:
                nodes.append(BuildNode(parent=node_id, depth=nodes[node_id].depth + 1))
                nodes[node_id].children.append(len(nodes) - 1)
                queue.append((len(nodes) - 1, entry, f"{where}[{k}]"))
    missing = [label for label in labels if label not in seen]
    if missing:
        shown = ", ".join(missing[:10]) + (f" ... and {len(missing) - 10} more" if len(missing) > 10 else "")
        raise ValueError(f"bvh: groups leave out shape(s) {shown}")
    return nodes
