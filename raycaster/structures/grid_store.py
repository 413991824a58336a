"""How a built grid is stored: every cell's primitives in one array, and cheap views of it.

Cell ``c`` (row-major: the last axis runs fastest, ``c`` is
:meth:`~raycaster.structures.grid.Grid.node_id`) lists the primitives
``prims[start[c]:start[c + 1]]``, in increasing order.  The traversal reads
``grid.cells[index]`` as a dict's list, and the viewer ``grid.node_boxes[c]``:
:class:`CellLists` and :class:`CellBoxes` make each value when it is read,
so a grid of a million cells keeps no object per cell; :class:`~raycaster.structures.bvh_store.KeptRows`
(the viewer's ``node_list``) keeps the views it made, and makes no others.
"""

from __future__ import annotations

import itertools
import operator
from functools import cached_property
from typing import Any, Callable, Iterator, Mapping, Sequence

import numpy as np

from raycaster.geometry import AABB
from raycaster.scene import Scene
from raycaster.structures.base import NodeView
from raycaster.structures.bvh_store import KeptRows
from raycaster.structures.preorder import Preorder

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




class CellViews:
    """What the viewer reads of a grid's cells (:class:`~raycaster.structures.base.Structure`
    computes each node by node, from ``nodes()``), made from the arrays: at once, or when read.

    Mixed into :class:`~raycaster.structures.grid.Grid`, before ``Structure``.
    """

    cells: CellLists
    cell_start: np.ndarray
    cell_prims: np.ndarray
    resolution: Index
    dim: int
    box: AABB
    cell_size: np.ndarray
    scene: Scene
    _node_view: Callable[[int], NodeView]

    @cached_property
    def node_list(self) -> KeptRows[NodeView]:  # type: ignore[override]
        """:meth:`nodes`, each view made when first read and kept (the viewer reads them again and again)."""
        return KeptRows(len(self.cells), self._node_view)

    @cached_property
    def node_names(self) -> list[str]:  # type: ignore[override]
        """Every cell's name, ``"(2, 1)"``, by node id (as :func:`~raycaster.structures.grid.cell_name` says it)."""
        index = np.indices(self.resolution).reshape(self.dim, -1).T.tolist()
        return ["(" + ", ".join(map(str, cell)) + ")" for cell in index]

    @cached_property
    def node_leaves(self) -> np.ndarray:  # type: ignore[override]
        """Every cell is a leaf."""
        return np.ones(len(self.cells), dtype=bool)

    @cached_property
    def _corners(self) -> tuple[np.ndarray, np.ndarray]:
        """Every cell's :meth:`cell_bounds` corners, ``(cells, dim)`` each, by node id."""
        index = np.indices(self.resolution).reshape(self.dim, -1).T.astype(np.float64)
        return self.box.lo + index * self.cell_size, self.box.lo + (index + 1) * self.cell_size

    @cached_property
    def node_boxes(self) -> CellBoxes:  # type: ignore[override]
        """:attr:`Structure.node_boxes`: each cell's ``(lo, hi, None)``, made when read."""
        return CellBoxes(*self._corners)

    @cached_property
    def node_has_box(self) -> np.ndarray:  # type: ignore[override]
        """A mask over node ids: the cells in :attr:`node_boxes` (every one: a cell is never empty)."""
        return self.node_boxes.mask.copy()

    @cached_property
    def node_depths(self) -> np.ndarray:  # type: ignore[override]
        """Every cell is a root: depth 0."""
        return np.zeros(len(self.cells), dtype=np.int64)

    @cached_property
    def root_ids(self) -> list[int]:  # type: ignore[override]
        """Every cell, in order: no cell has a parent."""
        return list(range(len(self.cells)))

    @cached_property
    def preorder(self) -> Preorder:  # type: ignore[override]
        """Cells have no children: the preorder is the node order, each subtree one cell."""
        n = len(self.cells)
        return Preorder(np.arange(n, dtype=np.int64), np.ones(n, dtype=np.int64), self.cell_start.copy(),
                        self.cell_prims.copy())

    def stats(self) -> dict[str, Any]:
        """:meth:`Structure.stats`, from the arrays: every cell is a leaf."""
        n, counts = len(self.scene), np.diff(self.cell_start)
        return {"nodes": len(self.cells), "leaves": len(self.cells), "depth": 0,
                "empty_leaves": int((counts == 0).sum()),
                "references_per_primitive": len(self.cell_prims) / n if n else 0.0}

    def sah_cost(self) -> float | None:
        """``None``: a grid is no tree (unless it is one cell, its own root)."""
        return super().sah_cost() if len(self.cells) == 1 else None  # type: ignore[misc]
