"""How a built grid is stored: every cell's primitives in one array, and cheap views of it.

Cell ``c`` (row-major: the last axis runs fastest, ``c`` is
:meth:`~raycaster.structures.grid.Grid.node_id`) lists the primitives
``prims[start[c]:start[c + 1]]``, in increasing order.  The traversal reads
``grid.cells[index]`` as a dict's list, and the viewer ``grid.node_boxes[c]``:
:class:`CellLists` and :class:`CellBoxes` make each value when it is read,
so a grid of a million cells keeps no object per cell; :class:`KeptRows`
(the viewer's ``node_list``) keeps the views it made, and makes no others.
"""

from __future__ import annotations

import itertools
import operator
from typing import Callable, Generic, Iterator, Mapping, Sequence, TypeVar, cast, overload

import numpy as np

Index = tuple[int, ...]


class CellLists(Mapping[Index, list[int]]):
    """``grid.cells``: every cell (empty ones too), row-major, and the primitives overlapping it.

    The lists are stored one after another in one array (cell ``c``'s are
    ``prims[start[c]:start[c + 1]]``, ``c`` its :meth:`Grid.node_id`); reading
    a cell makes its list then (a new one each time), so a grid of a million
    cells keeps no object per cell.
    """

    def __init__(self, resolution: Index, start: np.ndarray, prims: np.ndarray) -> None:
        self._resolution, self._start, self._prims = resolution, start, prims

    def __getitem__(self, index: Sequence[int]) -> list[int]:
        node = 0
        try:
            if len(index) != len(self._resolution):
                raise KeyError(index)
            for i, n in zip(index, self._resolution):
                k = operator.index(i)
                if not 0 <= k < n:
                    raise KeyError(index)
                node = node * n + k
        except TypeError:
            raise KeyError(index) from None
        return self._prims[self._start[node]:self._start[node + 1]].tolist()

    def __iter__(self) -> Iterator[Index]:
        return itertools.product(*map(range, self._resolution))     # row-major: the last axis runs fastest

    def __len__(self) -> int:
        return len(self._start) - 1


class CellBoxes(Mapping[int, tuple[tuple[float, ...], tuple[float, ...], None]]):
    """``grid.node_boxes``: cell ``c``'s box as ``(lo, hi, None)`` in plain floats,
    for every cell whose box is not empty (all of them, in practice), by node id."""

    def __init__(self, lo: np.ndarray, hi: np.ndarray) -> None:
        self._lo, self._hi = lo, hi
        self.mask = ~np.any(lo > hi, axis=1)        # AABB.is_empty, for every cell

    def __getitem__(self, node: int) -> tuple[tuple[float, ...], tuple[float, ...], None]:
        try:
            k = operator.index(node)
        except TypeError:
            raise KeyError(node) from None
        if not 0 <= k < len(self.mask) or not self.mask[k]:
            raise KeyError(node)
        return tuple(self._lo[k].tolist()), tuple(self._hi[k].tolist()), None

    def __iter__(self) -> Iterator[int]:
        return iter(np.flatnonzero(self.mask).tolist())

    def __len__(self) -> int:
        return int(self.mask.sum())


T = TypeVar("T")


class KeptRows(Sequence[T], Generic[T]):
    """A read-only sequence whose item ``i`` is ``make(i)``, made the first time it is
    read and kept (what is never read is never made)."""

    def __init__(self, count: int, make: Callable[[int], T]) -> None:
        self._make, self._made = make, cast("list[T | None]", [None] * count)

    def __len__(self) -> int:
        return len(self._made)

    @overload
    def __getitem__(self, i: int) -> T: ...

    @overload
    def __getitem__(self, i: slice) -> list[T]: ...

    def __getitem__(self, i: int | slice) -> T | list[T]:
        if isinstance(i, slice):
            return [self[k] for k in range(*i.indices(len(self._made)))]
        k = int(i)
        if k < 0:
            k += len(self._made)
        if not 0 <= k < len(self._made):
            raise IndexError(f"node {i} out of range (0 to {len(self._made) - 1})")
        made = self._made[k]
        if made is None:
            made = self._made[k] = self._make(k)
        return made

    def __iter__(self) -> Iterator[T]:
        return map(self.__getitem__, range(len(self._made)))
