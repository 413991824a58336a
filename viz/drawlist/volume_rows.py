"""A frame's boxes as rows of arrays, each :class:`~viz.drawlist.items.VolumeItem` made when read.

The Stanford bunny's BVH has 139k boxes; a 3D frame of it lists them all
(``DrawList.volumes``: the legend, the box names and the tree read them) but
draws only the root and the boxes the ray touched
(:attr:`~viz.drawlist.items.DrawList.shown_volumes`), one box at the setup
step.  Making an item for each of the others cost the first frame of a big
tree a second.  :class:`VolumeRows` holds the rows as arrays (node id, state
code, depth, pending) and makes an item the first time its row is read; what
is never read is never made.  Made items are shared as before: one per node
and state, kept on the structure (``Structure.drawn_items``) and given again
by the next step that shows the node so (items are frozen).

Reading every row (``list(rows)``) makes every item, as the list did;
iterating makes them a chunk at a time (``any(...)`` stops early), and
:meth:`VolumeRows.picked` makes only the rows asked for.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Callable, Iterator, overload

import numpy as np

from raycaster.structures.cell_overlap import collector_paused
from viz.drawlist.states import STATE_CODES

#: The most rows made at a time while the rows are iterated.
CHUNK = 4096
#: ``make(node, state, pending)``: one item (a :class:`~viz.drawlist.items.VolumeItem`).
Make = Callable[[int, Any, bool], Any]


class VolumeRows(Sequence):
    """The items of the nodes ``ids`` (in node order) in the states ``codes``, made when read.

    Parameters
    ----------
    ids : (n,) int array
        The node of each row.
    codes : (n,) int array
        Each row's state code (an index into ``STATE_CODES``).
    depths : (n,) int array
        Each row's node depth.
    pending : (n,) bool array
        The rows whose node waits on the stack (drawn dashed): made for this frame only, never shared.
    bank : dict
        ``Structure.drawn_items``: per state code, the items made so far by node id and which were made.
    nodes : int
        How many nodes the structure has (the bank's rows).
    make : callable
        ``make(node, state, pending)`` makes an item.
    """

    def __init__(self, ids: np.ndarray, codes: np.ndarray, depths: np.ndarray, pending: np.ndarray,
                 bank: dict, nodes: int, make: Make) -> None:
        self.ids, self.codes, self.depths, self.pending = ids, codes, depths, pending
        self._bank, self._nodes, self._make = bank, nodes, make
        self._items = np.empty(len(ids), dtype=object)
        self._have = np.zeros(len(ids), dtype=bool)

    def __len__(self) -> int:
        return len(self.ids)

    @overload
    def __getitem__(self, i: int) -> Any: ...

    @overload
    def __getitem__(self, i: slice) -> list: ...

    def __getitem__(self, i: int | slice) -> Any:
        if isinstance(i, slice):
            return self.picked(np.arange(len(self))[i])
        k = int(i)
        if k < 0:
            k += len(self)
        if not 0 <= k < len(self):
            raise IndexError(f"row {i} out of range ({len(self)} rows)")
        self._fill(np.array([k]))
        return self._items[k]

    def __iter__(self) -> Iterator[Any]:
        start, size = 0, 1
        while start < len(self):   # chunks of 1, 2, 4 ... rows: a search that stops early makes about what it read
            yield from self.picked(np.arange(start, min(start + size, len(self))))
            start, size = start + size, min(2 * size, CHUNK)

    def __eq__(self, other: object) -> bool:
        if isinstance(other, (VolumeRows, list)):
            return list(self) == list(other)
        return NotImplemented

    __hash__ = None  # type: ignore[assignment]   (a sequence compared by its items)

    def __add__(self, other: Sequence) -> list:
        return list(self) + list(other)

    def __radd__(self, other: Sequence) -> list:
        return list(other) + list(self)

    def picked(self, rows: np.ndarray) -> list:
        """The items of ``rows`` (row numbers, or a mask over the rows), in row order: only those are made."""
        rows = np.flatnonzero(rows) if rows.dtype == bool else np.asarray(rows, dtype=np.int64)
        self._fill(rows)
        return self._items[rows].tolist()

    def _fill(self, rows: np.ndarray) -> None:
        """Make (or take from the bank) the items of ``rows`` not made yet."""
        rows = rows[~self._have[rows]]
        if not len(rows):
            return
        with collector_paused():   # a big tree's first full read makes an item per node, none in a cycle
            shared = rows[~self.pending[rows]]
            wanted = self.codes[shared]
            for code in np.unique(wanted):
                here = shared[wanted == code]
                ids = self.ids[here]
                made, have = self._bank.setdefault(int(code), (np.empty(self._nodes, dtype=object),
                                                               np.zeros(self._nodes, dtype=bool)))
                state = STATE_CODES[int(code)]
                for node_id in ids[~have[ids]]:
                    made[node_id] = self._make(int(node_id), state, False)
                have[ids] = True
                self._items[here] = made[ids]
            for row in rows[self.pending[rows]]:
                self._items[row] = self._make(int(self.ids[row]), STATE_CODES[int(self.codes[row])], True)
        self._have[rows] = True


def volume_items(structure: Any, codes: np.ndarray, keep: np.ndarray, pending: set[int], make: Make,
                 lazy: bool = False) -> list | VolumeRows:
    """The items of the nodes ``keep`` selects (a mask over node ids), in node order, in their states ``codes``.

    ``make(node, state, pending)`` makes an item; one made for a node not
    pending is kept per structure and state and given again at the next step
    that shows the node in that state (items are frozen: sharing is safe).
    With ``lazy`` the rows come back as :class:`VolumeRows`, each item made when
    read; else as a list, every item made.
    """
    chosen = np.flatnonzero(keep)
    waiting = np.isin(chosen, np.fromiter(pending, dtype=np.int64, count=len(pending)))
    rows = VolumeRows(chosen, codes[chosen], structure.node_depths[chosen], waiting, structure.drawn_items,
                      len(codes), make)
    return rows if lazy else list(rows)
