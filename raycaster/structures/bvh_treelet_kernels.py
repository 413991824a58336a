"""Treelet restructuring on flat arrays (compiled with numba where it is installed).

:func:`optimize_arrays` makes the same tree as
:func:`raycaster.structures.bvh_treelets.optimize_tree` (the readable reference,
on node objects), on the breadth-first node table of
:func:`raycaster.structures.bvh_kernels.build_arrays`: children as two arrays
``left``/``right`` (``-1``: a leaf), each leaf's primitives as its range of the
builder's permutation, and the node boxes.  Subsets of a treelet's leaves are bit
masks, as in the reference.  The reference's constants come in as arguments (numba would
freeze another module's globals into its cached code, and keep them after they change).
Each kernel has one signature (``_leaf_of``, a few lines, is inlined instead) and uses
loops where numba is slow to compile the numpy call (see :mod:`raycaster.structures.bvh_kernels`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from raycaster.batch.jit import njit
from raycaster.structures.bvh_kernels import F2, HELPER, I1, INLINE, KERNEL, box_area

Ints = NDArray[np.int64]
Floats = NDArray[np.float64]


@njit(f"int64({I1}, {I1}, {F2}, {F2}, int64, {I1}, {I1}, int64)", **HELPER)
def _form_treelet(left: Ints, right: Ints, lo: Floats, hi: Floats, root: int, leaves: Ints, inner: Ints,
                  most: int) -> int:
    """The treelet under ``root`` (see the reference's ``form_treelet``): fills ``leaves`` and
    ``inner`` (``root`` first, one fewer than the leaves) with at most ``most`` leaves; returns how many."""
    leaves[0], leaves[1], inner[0] = left[root], right[root], root
    n = 2
    while n < most:
        best, pick = -1.0, -1
        for j in range(n):
            node = leaves[j]
            if left[node] >= 0:
                a = box_area(lo[node], hi[node])
                if a > best:
                    best, pick = a, j
        if pick < 0:
            break
        opened = leaves[pick]
        leaves[pick], leaves[n], inner[n - 1] = left[opened], right[opened], opened
        n += 1
    return n


@njit(**INLINE)
def _leaf_of(leaves: Ints, part: int) -> int:
    """The treelet leaf that the one-leaf subset ``part`` holds."""
    j = 0
    while part > 1:
        part >>= 1
        j += 1
    return leaves[j]


@njit(f"void(int64, {I1}, {F2}, {F2}, float64[::1], {F2}, {F2}, {I1})", **HELPER)
def _best_topology(n: int, leaves: Ints, lo: Floats, hi: Floats, cost: Floats, box_lo: Floats, box_hi: Floats,
                   split: Ints) -> None:
    """The dynamic program over the subsets of the ``n`` leaves (the reference's ``best_topology``)."""
    dim = lo.shape[1]
    for s in range(1, 1 << n):
        low = s & -s
        if s == low:
            leaf = _leaf_of(leaves, low)
            for a in range(dim):
                box_lo[s, a], box_hi[s, a] = lo[leaf, a], hi[leaf, a]
            cost[s] = 0.0
            continue
        for a in range(dim):
            box_lo[s, a] = min(box_lo[s ^ low, a], box_lo[low, a])
            box_hi[s, a] = max(box_hi[s ^ low, a], box_hi[low, a])
        best, part, rest = np.inf, 0, s ^ low
        q = 0
        while q != rest:
            p = low | q
            c = cost[p] + cost[s ^ p]
            if c < best:
                best, part = c, p
            q = (q - rest) & rest
        cost[s], split[s] = box_area(box_lo[s], box_hi[s]) + best, part


@njit(f"boolean({I1}, {I1}, {I1}, {F2}, {F2}, int64, float64[::1], {F2}, {F2}, {I1}, {I1}, {I1}, {I1}, "
      "float64, int64[:, ::1], int64)", **HELPER)
def _restructure(left: Ints, right: Ints, parent: Ints, lo: Floats, hi: Floats, root: int, work: Floats,
                 box_lo: Floats, box_hi: Floats, split: Ints, leaves: Ints, inner: Ints, stack: Ints,
                 min_gain: float, stamps: NDArray[np.int64], step: int) -> bool:
    """Rewire the treelet under ``root`` into its cheapest topology, if that saves area (the reference's
    ``restructure``).  ``stamps[i]``: the ``step`` at which node ``i``'s children were last rewired, and
    at which it was last a root left as it was (``-1``: never).  A root left as it was, whose treelet's
    nodes have not changed since, makes the same treelet again, still the best: it is not redone (the
    same answer as the reference's, which redoes it)."""
    n = _form_treelet(left, right, lo, hi, root, leaves, inner, leaves.shape[0])
    if n < 3:
        return False
    seen = stamps[root, 1]
    if seen >= 0:
        changed = False
        for j in range(n):
            changed = changed or stamps[leaves[j], 0] > seen or (j < n - 1 and stamps[inner[j], 0] > seen)
        if not changed:
            return False
    _best_topology(n, leaves, lo, hi, work, box_lo, box_hi, split)
    full = (1 << n) - 1
    current = 0.0
    for j in range(n - 1):
        current += box_area(lo[inner[j]], hi[inner[j]])
    if not work[full] < current - min_gain * current:
        stamps[root, 1] = step
        return False
    for j in range(n - 1):
        stamps[inner[j], 0] = step
    stamps[root, 1] = -1
    spare, top = 1, 1
    stack[0], stack[1] = full, root                          # (subset, node) pairs
    while top > 0:
        top -= 1
        s, node = stack[2 * top], stack[2 * top + 1]
        for side in range(2):
            part = split[s] if side == 0 else s ^ split[s]
            if part & (part - 1) == 0:
                child = _leaf_of(leaves, part)
            else:
                child, spare = inner[spare], spare + 1
                for a in range(lo.shape[1]):
                    lo[child, a], hi[child, a] = box_lo[part, a], box_hi[part, a]
                stack[2 * top], stack[2 * top + 1] = part, child
                top += 1
            if side == 0:
                left[node] = child
            else:
                right[node] = child
            parent[child] = node
    return True


@njit(f"Tuple(({I1}, {I1}, {I1}, {F2}, {F2}, {I1}, {I1}, int64[:, ::1]))({I1}, {I1}, {F2}, {F2}, {I1}, {I1}, "
      "int64[:, ::1])", **HELPER)
def _renumber(left: Ints, right: Ints, lo: Floats, hi: Floats, leaf_start: Ints, leaf_count: Ints,
              stamps: NDArray[np.int64]) -> tuple[Ints, Ints, Ints, Floats, Floats, Ints, Ints, NDArray[np.int64]]:
    """The same tree numbered breadth first: ``(left, right, parent, lo, hi, leaf_start, leaf_count, stamps)``."""
    m = left.shape[0]
    order, new_id = np.empty(m, dtype=np.int64), np.empty(m, dtype=np.int64)
    order[0], new_id[0], made = 0, 0, 1
    for i in range(m):
        node = order[i]
        if left[node] >= 0:
            for child in (left[node], right[node]):
                order[made], new_id[child] = child, made
                made += 1
    new_left, new_right = np.empty(m, dtype=np.int64), np.empty(m, dtype=np.int64)
    new_parent = np.empty(m, dtype=np.int64)
    new_lo, new_hi = np.empty((m, lo.shape[1])), np.empty((m, lo.shape[1]))
    new_start, new_count = np.empty(m, dtype=np.int64), np.empty(m, dtype=np.int64)
    new_stamps = np.empty((m, 2), dtype=np.int64)
    new_parent[0] = -1
    for i in range(m):
        node = order[i]
        new_left[i], new_right[i] = -1, -1
        if left[node] >= 0:
            new_left[i], new_right[i] = new_id[left[node]], new_id[right[node]]
            new_parent[new_left[i]], new_parent[new_right[i]] = i, i
        for a in range(lo.shape[1]):
            new_lo[i, a], new_hi[i, a] = lo[node, a], hi[node, a]
        new_start[i], new_count[i] = leaf_start[node], leaf_count[node]
        new_stamps[i, 0], new_stamps[i, 1] = stamps[node, 0], stamps[node, 1]
    return new_left, new_right, new_parent, new_lo, new_hi, new_start, new_count, new_stamps


@njit(f"UniTuple({I1}, 6)({I1}, {I1}, {I1}, {I1}, {F2}, {F2}, int64, int64, float64)", **KERNEL)
def optimize_arrays(perm: Ints, start: Ints, count: Ints, first_child: Ints, lo: Floats, hi: Floats,
                    passes: int, most: int, min_gain: float) -> tuple[Ints, Ints, Ints, Ints, Ints, Ints]:
    """``passes`` passes of treelet restructuring over the tree of ``build_arrays``, given with its node
    boxes ``lo``/``hi``, treelets of at most ``most`` leaves, rewired where that saves more than
    ``min_gain`` of their area: returns the new tree as ``build_arrays`` does, ``(perm, start, count,
    first_child, parent, depth)`` (each node's primitives a range of ``perm``)."""
    m, dim = first_child.shape[0], lo.shape[1]
    left, right, parent = first_child.copy(), np.empty(m, dtype=np.int64), np.empty(m, dtype=np.int64)
    parent[0] = -1
    for i in range(m):
        right[i] = left[i] + 1 if left[i] >= 0 else -1
        if left[i] >= 0:
            parent[left[i]], parent[right[i]] = i, i
    leaf_start, leaf_count = start.copy(), count.copy()
    lo, hi = lo.copy(), hi.copy()
    size = 1 << most
    work, split = np.empty(size), np.empty(size, dtype=np.int64)
    box_lo, box_hi = np.empty((size, dim)), np.empty((size, dim))
    leaves, inner = np.empty(most, dtype=np.int64), np.empty(most, dtype=np.int64)
    stack, stamps, step = np.empty(2 * most, dtype=np.int64), np.empty((m, 2), dtype=np.int64), 0
    for j in range(size):        # (np.zeros and np.full would each cost a compile of their own)
        split[j] = 0
    for i in range(m):
        stamps[i, 0], stamps[i, 1] = -1, -1
    for _ in range(passes):
        changed = False
        for root in range(m - 1, -1, -1):
            if left[root] >= 0:
                step += 1
                if _restructure(left, right, parent, lo, hi, root, work, box_lo, box_hi, split, leaves, inner,
                                stack, min_gain, stamps, step):
                    changed = True
        if not changed:
            break
        left, right, parent, lo, hi, leaf_start, leaf_count, stamps = _renumber(left, right, lo, hi, leaf_start,
                                                                                leaf_count, stamps)
    # Each node's primitives: a range of a new permutation, the left child's before the right's.
    new_count = leaf_count.copy()
    for node in range(m - 1, -1, -1):
        if left[node] >= 0:
            new_count[node] = new_count[left[node]] + new_count[right[node]]
    new_start, depth = np.empty(m, dtype=np.int64), np.empty(m, dtype=np.int64)
    new_perm = np.empty(perm.shape[0], dtype=np.int64)
    new_start[0], depth[0] = 0, 0
    for node in range(m):
        if left[node] >= 0:
            a, b = left[node], right[node]
            new_start[a], new_start[b] = new_start[node], new_start[node] + new_count[a]
            depth[a], depth[b] = depth[node] + 1, depth[node] + 1
        else:
            for j in range(leaf_count[node]):
                new_perm[new_start[node] + j] = perm[leaf_start[node] + j]
    return new_perm, new_start, new_count, left, parent, depth
