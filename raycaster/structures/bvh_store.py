"""How a built BVH is stored: flat arrays, one row a node, and cheap views of them.

A node's own primitives are ``primitives[prim_start:prim_start + prim_count]``
(a built tree keeps them in its leaves, sorted; a hierarchy given by hand may
keep some in inner nodes), its children ``first_child .. first_child +
child_count - 1`` (numbered breadth first, side by side), its tight box
``lo``/``hi`` (``inf``/``-inf``: empty).  The traversal reads ``bvh._nodes[i]``
and ``bvh.boxes[i]`` as before: :class:`NodeTable` and :class:`BoxTable` make
each row on demand instead of keeping an object per node.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable, Generic, Iterator, NamedTuple, Sequence, TypeVar, overload

import numpy as np
from numpy.typing import NDArray

from raycaster.geometry import AABB

if TYPE_CHECKING:
    from raycaster.structures.bvh_build import BuildNode

T = TypeVar("T")


@dataclass(frozen=True, eq=False)
class BVHArrays:
    """The whole hierarchy, node ``i`` in row ``i`` (the root is 0)."""

    prim_start: NDArray[np.int64]
    prim_count: NDArray[np.int64]
    first_child: NDArray[np.int64]
    child_count: NDArray[np.int64]
    parent: NDArray[np.int64]          # -1 for the root
    depth: NDArray[np.int64]
    primitives: NDArray[np.int64]
    lo: NDArray[np.float64]            # (nodes, dim) tight boxes
    hi: NDArray[np.float64]

    def __len__(self) -> int:
        return int(self.prim_start.shape[0])

    @property
    def nbytes(self) -> int:
        """Memory of the arrays."""
        return int(sum(getattr(self, name).nbytes for name in self.__dataclass_fields__))

    def primitives_of(self, node: int) -> tuple[int, ...]:
        """Node ``node``'s own primitives."""
        s = int(self.prim_start[node])
        return tuple(self.primitives[s:s + int(self.prim_count[node])].tolist())

    def children_of(self, node: int) -> tuple[int, ...]:
        """Node ``node``'s children, in order."""
        first = int(self.first_child[node])
        return tuple(range(first, first + int(self.child_count[node])))

    def parent_of(self, node: int) -> int | None:
        """Node ``node``'s parent (``None`` for the root)."""
        p = int(self.parent[node])
        return None if p < 0 else p


class NodeRecord(NamedTuple):
    """One node as the traversal reads it."""

    primitives: tuple[int, ...]
    children: tuple[int, ...]
    parent: int | None
    depth: int


class RowView(Sequence[T], Generic[T]):
    """A read-only sequence whose item ``i`` is ``make(i)``, made each time it is read
    (nothing kept: reading all of a big tree's nodes once costs no memory after)."""

    def __init__(self, count: int, make: Callable[[int], T]) -> None:
        self._count, self._make = count, make

    def __len__(self) -> int:
        return self._count

    @overload
    def __getitem__(self, i: int) -> T: ...

    @overload
    def __getitem__(self, i: slice) -> list[T]: ...

    def __getitem__(self, i: int | slice) -> T | list[T]:
        if isinstance(i, slice):
            return [self[k] for k in range(*i.indices(self._count))]
        k = int(i)
        if k < 0:
            k += self._count
        if not 0 <= k < self._count:
            raise IndexError(f"node {i} out of range (0 to {self._count - 1})")
        return self._make(k)

    def __iter__(self) -> Iterator[T]:
        return map(self._make, range(self._count))


class KeptRows(RowView[T]):
    """A :class:`RowView` whose item ``i`` is made the first time it is read and kept
    (what is never read is never made; what is read twice is the same object)."""

    def __init__(self, count: int, make: Callable[[int], T]) -> None:
        made: list[T | None] = [None] * count

        def kept(k: int) -> T:
            row = made[k]
            if row is None:
                row = made[k] = make(k)
            return row

        super().__init__(count, kept)
        self._made = made


def node_table(store: BVHArrays) -> RowView[NodeRecord]:
    """``table[i]``: node ``i``'s primitives, children, parent and depth."""
    return RowView(len(store), lambda i: NodeRecord(store.primitives_of(i), store.children_of(i),
                                                    store.parent_of(i), int(store.depth[i])))


def box_table(lo: NDArray[np.float64], hi: NDArray[np.float64], margin: float = 0.0) -> RowView[AABB]:
    """``table[i]``: the box ``[lo[i] - margin, hi[i] + margin]`` (an empty box stays as it is)."""
    if margin:
        empty = (lo > hi).any(axis=1, keepdims=True)
        lo, hi = np.where(empty, lo, lo - margin), np.where(empty, hi, hi + margin)
    return RowView(int(lo.shape[0]), lambda i: AABB(lo[i], hi[i]))


def flat_axes_table(lo: NDArray[np.float64], hi: NDArray[np.float64]) -> RowView[tuple[int, ...]]:
    """``table[i]``: the axes along which node ``i``'s tight box has zero extent."""
    flat = (hi - lo == 0) & ~(lo > hi).any(axis=1, keepdims=True)
    return RowView(int(lo.shape[0]), lambda i: tuple(int(a) for a in np.flatnonzero(flat[i])))


def _index(a: NDArray[np.int64]) -> NDArray[np.int32]:
    """Node and primitive indices are stored as 32-bit integers (half the memory)."""
    return np.ascontiguousarray(a, dtype=np.int32)


def store_of_tree(lo: NDArray[np.float64], hi: NDArray[np.float64], split: str, leaf_size: int, bins: int,
                  stop: str, sweep_above: int, passes: int = 0) -> BVHArrays:
    """Build with :func:`raycaster.structures.bvh_kernels.build_arrays` and store the tree
    (``passes``: then that many passes of :func:`~raycaster.structures.bvh_treelet_kernels.optimize_arrays`)."""
    from raycaster.structures import bvh_build
    from raycaster.structures import bvh_kernels as k

    lo, hi = np.ascontiguousarray(lo, dtype=np.float64), np.ascontiguousarray(hi, dtype=np.float64)
    perm, start, count, first_child, parent, depth = k.build_arrays(
        lo, hi, k.SPLITS[split], int(leaf_size), int(bins), stop == "sah", int(sweep_above),
        int(bvh_build.WIDE_ABOVE), int(bvh_build.WIDE_BINS))
    inner = first_child >= 0
    child_count = np.where(inner, 2, 0)
    prim_count = np.where(inner, 0, count)
    box_lo, box_hi = k.node_boxes(perm, start, prim_count, first_child, child_count, lo, hi)
    if passes > 0 and len(first_child) > 1:
        from raycaster.structures.bvh_treelet_kernels import optimize_arrays
        from raycaster.structures.bvh_treelets import MIN_GAIN, TREELET_LEAVES

        perm, start, count, first_child, parent, depth = optimize_arrays(
            perm, start, count, first_child, box_lo, box_hi, int(passes), TREELET_LEAVES, float(MIN_GAIN))
        inner = first_child >= 0
        child_count = np.where(inner, 2, 0)
        prim_count = np.where(inner, 0, count)
        box_lo, box_hi = k.node_boxes(perm, start, prim_count, first_child, child_count, lo, hi)
    return BVHArrays(_index(start), _index(prim_count), _index(first_child), _index(child_count), _index(parent),
                     _index(depth), _index(perm), box_lo, box_hi)


def store_of_nodes(nodes: Sequence["BuildNode"], lo: NDArray[np.float64], hi: NDArray[np.float64],
                   dim: int) -> BVHArrays:
    """Store a hierarchy made node by node (:func:`~raycaster.structures.bvh_build.build_groups`,
    or the reference :func:`~raycaster.structures.bvh_build.build_tree`): children side by side.
    Plain numpy (no compiled code: a lesson's few shapes need none)."""
    for node in nodes:
        if node.children and node.children != list(range(node.children[0], node.children[0] + len(node.children))):
            raise ValueError("bvh: a node's children must be numbered side by side")
    count = len(nodes)
    prim_count = np.array([len(n.primitives) for n in nodes], dtype=np.int64)
    perm = np.array([i for n in nodes for i in n.primitives], dtype=np.int64)
    depth = np.array([n.depth for n in nodes], dtype=np.int64)
    parent = np.array([-1 if n.parent is None else n.parent for n in nodes], dtype=np.int64)
    lo = np.asarray(lo, dtype=np.float64).reshape(-1, dim)
    hi = np.asarray(hi, dtype=np.float64).reshape(-1, dim)
    box_lo, box_hi = np.full((count, dim), np.inf), np.full((count, dim), -np.inf)
    owner = np.repeat(np.arange(count), prim_count)
    np.minimum.at(box_lo, owner, lo[perm])                 # each node around its own shapes...
    np.maximum.at(box_hi, owner, hi[perm])
    for level in range(int(depth.max()), 0, -1):          # ... then around its children, bottom up
        ids = np.flatnonzero(depth == level)
        np.minimum.at(box_lo, parent[ids], box_lo[ids])
        np.maximum.at(box_hi, parent[ids], box_hi[ids])
    return BVHArrays(_index(np.concatenate([[0], np.cumsum(prim_count)[:-1]])), _index(prim_count),
                     _index([n.children[0] if n.children else -1 for n in nodes]),
                     _index([len(n.children) for n in nodes]), _index(parent), _index(depth), _index(perm),
                     box_lo, box_hi)
