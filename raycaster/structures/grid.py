"""Space partition: the uniform (voxel) grid.

Construct a uniform grid over the scene and store with each grid cell the list
of primitives that intersect it: a primitive may belong to multiple cells, a
cell may have multiple primitives.  Rays are traced through the cells in
closest-to-furthest order with the 2D/3D DDA of Amanatides & Woo (1987), and
only the primitives of the cells the ray goes through are tested.
"""

from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np
from numpy.typing import ArrayLike

from raycaster.events import NO_RECORDER, NullRecorder
from raycaster.geometry import AABB, Ray
from raycaster.hit import Hit, closer
from raycaster.narration import Script, Words
from raycaster.scene import Scene
from raycaster.structures.base import SHARED_WORDS, NodeView, Structure, register, thickness
from raycaster.structures.bvh_store import RowView
from raycaster.structures.cell_overlap import OverlapTest, candidate_cells, collector_paused, slices
from raycaster.structures.grid_store import CellLists, CellViews
from raycaster.structures.params import Param, ParamError

Index = tuple[int, ...]

#: Most cells per axis, and most cells in all, of a grid.
MAX_PER_AXIS = 256
MAX_CELLS = 1 << 21
#: The largest ``density`` (cells per primitive); the heuristic caps the cells anyway.
MAX_DENSITY = 1e6

LABELED_PSEUDOCODE = (
    "Intersection FindIntersection( Ray< 3 > ray , Grid grid )",
    "{",
    "    { min_t , first_shape } = { ∞ , NULL }",
    "    { t_in , t_out } = intersect( ray , grid.bBox )        // Clip the ray to the grid",
    ("missed", "    if( no intersection ) return { ∞ , NULL }"),
    "    cell = grid.cellOf( ray( t_in ) )",
    "    for each axis a                                        // Amanatides & Woo",
    "    {",
    "        step[a] = sign( ray.v[a] )                         // -1, 0 or +1",
    "        tDelta[a] = grid.cellSize[a] / |ray.v[a]|          // ∞ if ray.v[a] = 0",
    "        tMax[a] = t where the ray leaves cell along axis a  // ∞ if ray.v[a] = 0",
    "    }",
    ("while", "    while( cell is inside the grid )                       // Closest to furthest"),
    "    {",
    "        t_exit = min( tMax[0] , ... , tMax[d-1] , t_out )  // The ray leaves cell at t_exit",
    "        foreach shape in cell not tested yet               // Mailbox",
    "        {",
    ("intersect", "            t = Intersect( ray , shape )"),
    ("closer", "            if( t < min_t ) { min_t , first_shape } = { t , shape }"),
    "        }",
    ("break", "        if( min_t <= t_exit ) break                        // The hit lies inside this cell"),
    "        a = axis with the smallest tMax[a]                 // Step to the next cell",
    "        cell[a] += step[a]",
    "        tMax[a] += tDelta[a]",
    "    }",
    ("return", "    return { min_t , first_shape }"),
    "}",
)


def cell_name(index: Sequence[int]) -> str:
    """A cell as the slides print it: ``"(2, 1)"``."""
    return "(" + ", ".join(map(str, index)) + ")"


def visit_words(of: "Grid", cell: Index, shapes: list[int], tested: set[int], **_: Any) -> str:
    """``"Visit cell (2, 1): shapes C, D"``, noting shapes the mailbox skips."""
    grid, index = of, cell
    if not shapes:
        return f"Visit cell {cell_name(index)}: empty"
    labels = [grid.scene[s].name() for s in shapes]
    text = f"Visit cell {cell_name(index)}: shape{'s' if len(shapes) > 1 else ''} {', '.join(labels)}"
    done = [grid.scene[s].name() for s in shapes if s in tested]
    if done:
        text += f" ({', '.join(done)} already tested)"
    return text


#: The words of the grid's steps, by name.
WORDS: dict[str, Words] = {
    "empty_scene": "The scene is empty. No intersection!",
    "missed_grid": "The ray misses the grid. No intersection!",
    "visit": visit_words,
    "beyond": "{label} hit at t = {t}, beyond this cell: keep walking",
    "inside_cell": lambda label, cell, **_: f"Hit {label} lies inside cell {cell_name(cell)}. Done!",
    "left_grid": "The ray leaves the grid. No intersection!",
}

SCRIPT = Script.of(LABELED_PSEUDOCODE, SHARED_WORDS, WORDS, added="all")   # the slides do not give this code
PSEUDOCODE = SCRIPT.pseudocode


@register
class Grid(CellViews, Structure):
    """A uniform grid over the scene, traversed cell by cell with a 2D/3D DDA.

    Parameters
    ----------
    scene : Scene
    resolution : int, tuple of int, or None
        Cells per axis: one int for every axis, or one per axis ``(nx, ny[, nz])``
        (a 3-tuple also serves a 2D scene, which uses ``(nx, ny)``).  ``None``
        chooses it from ``density``.
    density : float
        With ``resolution=None``: about ``density * N`` cells for ``N``
        primitives, as close to cubes as possible.

    Attributes
    ----------
    resolution : tuple of int
        Cells per axis.
    box : AABB
        The grid's box: the scene bounds, thickened and padded a little.
    cell_size : (dim,) ndarray
        The size of a cell along each axis.
    cells : Mapping of tuple of int to list of int
        Every cell (empty ones too) and the primitives overlapping it
        (:class:`CellLists`: each list made when read).
    cell_start, cell_prims : ndarray of int64
        The same lists in arrays: cell ``c`` (its :meth:`node_id`) lists
        ``cell_prims[cell_start[c]:cell_start[c + 1]]``, in increasing order.
    """

    kind = "grid"
    pseudocode = PSEUDOCODE
    added_lines = SCRIPT.added
    parameters = (
        Param("resolution", "resolution", None, "Cells per axis: one int, or one per axis; None: from density.",
              minimum=1, maximum=MAX_PER_AXIS, auto=True),
        Param("density", "number", 2.0, "With resolution None: about density x N cells for N primitives.",
              above=0.0, maximum=MAX_DENSITY),
    )
    variants = ({}, {"resolution": 1}, {"resolution": 3}, {"resolution": (5, 2, 3)},
                {"density": 0.5})

    def __init__(self, scene: Scene, **params: Any) -> None:
        super().__init__(scene, **params)
        self.dim = scene.dim
        density = self.params["density"]
        # Pad by the slide's thickness, and by a few ulps of the coordinates far from 0.
        magnitude = float(np.max(np.abs([scene.bounds.lo, scene.bounds.hi]))) if len(scene) else 1.0
        self.pad = max(thickness(scene), 16 * float(np.spacing(magnitude)))
        if len(scene):
            self.box = scene.bounds.thickened(2 * self.pad).padded(self.pad)
        else:
            self.box = AABB(np.zeros(self.dim), np.ones(self.dim))
        self.resolution: Index = self._resolution(self.params["resolution"], float(density))
        self.cell_size = self.box.extent / np.array(self.resolution, dtype=np.float64)
        #: A ray crosses at most this many cells: each step moves one axis one cell.
        self.max_visits = sum(self.resolution)
        with collector_paused():
            self.cell_start, self.cell_prims = self._fill_cells()
        self.cells = CellLists(self.resolution, self.cell_start, self.cell_prims)

    # Build ------------------------------------------------------------

    def _resolution(self, given: Any, density: float) -> Index:
        """The cells per axis: as given (validated), or from the density heuristic."""
        if given is None:
            return self._heuristic_resolution(density)
        if isinstance(given, (tuple, list)):
            if len(given) not in (self.dim, 3):
                raise ParamError("grid", "resolution", f"needs one value per axis ({self.dim}), got {given!r}")
            values = [int(v) for v in given[:self.dim]]
        else:
            values = [int(given)] * self.dim
        if math.prod(values) > MAX_CELLS:
            raise ParamError("grid", "resolution", f"must make at most {MAX_CELLS} cells in all, got {given!r}")
        return tuple(values)

    def _heuristic_resolution(self, density: float) -> Index:
        """``res_a = round(extent_a * (density N / volume)^(1/dim))``, over the axes
        the scene is not flat along, capped at ``4 N + 64`` cells and 256 per axis."""
        n = len(self.scene)
        extent = self.scene.bounds.extent if n else np.zeros(self.dim)
        spread = [a for a in range(self.dim) if extent[a] > 0]
        res = [1] * self.dim
        if n and spread:
            # Cells per unit length, in logarithms so 1e30 scenes do not overflow.
            log_cells = (math.log(density * n) - sum(math.log(extent[a]) for a in spread)) / len(spread)
            for a in spread:
                res[a] = int(min(MAX_PER_AXIS, max(1, round(extent[a] * math.exp(log_cells)))))
        cap = 4 * n + 64
        for _ in range(sum(res)):  # Shrink the finest axis until the cap holds.
            if math.prod(res) <= cap:
                break
            res[res.index(max(res))] -= 1
        return tuple(res)

    def _fill_cells(self) -> tuple[np.ndarray, np.ndarray]:
        """List each primitive in every cell whose padded box it overlaps.

        A quick preselection takes the cells its padded bounding box covers;
        the exact ``overlaps_box`` test then decides, except in the cell
        holding its centroid (a point of the shape), where the answer is known
        to be yes.  The (primitive, cell) pairs are made and tested many at a
        time (:mod:`~raycaster.structures.cell_overlap`, compiled where numba
        is installed); each cell lists its primitives in increasing
        order, as a loop over the primitives would.

        Returns
        -------
        start, prims : ndarray of int64
            Cell ``c`` (row-major) lists ``prims[start[c]:start[c + 1]]``.
        """
        n, cell_count = len(self.scene), math.prod(self.resolution)
        if n == 0:
            return np.zeros(cell_count + 1, dtype=np.int64), np.zeros(0, dtype=np.int64)
        firsts = self._cells_of(self.scene.box_lo - 2 * self.pad)
        lasts = self._cells_of(self.scene.box_hi + 2 * self.pad)
        homes = self._cells_of(self.scene.centroids)
        found_cells, found_prims = [], []
        test = OverlapTest(self.scene)
        for run in slices(np.prod(lasts - firsts + 1, axis=1)):       # a bounded number of pairs at a time
            prims, index = candidate_cells(firsts[run], lasts[run])
            prims += run.start
            cell_lo = self.box.lo + index * self.cell_size        # cell_bounds(index), for every pair
            cell_hi = self.box.lo + (index + 1) * self.cell_size
            keep = np.all(index == homes[prims], axis=1)           # the home cell: surely in
            exact = np.flatnonzero(~keep)
            keep[exact] = test(prims[exact], cell_lo[exact] - self.pad, cell_hi[exact] + self.pad)
            found_cells.append(np.ravel_multi_index(tuple(index[keep].T), self.resolution))
            found_prims.append(prims[keep])
        linear, prims = np.concatenate(found_cells), np.concatenate(found_prims)
        order = np.lexsort((prims, linear))                    # by cell, then by primitive
        counts = np.bincount(linear, minlength=cell_count)     # row-major, as ``linear`` counts
        return np.concatenate([[0], np.cumsum(counts)]).astype(np.int64), prims[order].astype(np.int64)

    # Cells --------------------------------------------------------------

    def cell_bounds(self, index: Sequence[int]) -> AABB:
        """The box of cell ``index`` (a tuple of ``dim`` ints)."""
        i = np.asarray(index, dtype=np.float64)
        return AABB(self.box.lo + i * self.cell_size, self.box.lo + (i + 1) * self.cell_size)

    def cell_of(self, point: ArrayLike) -> Index:
        """The index of the cell containing ``point``; a point on a boundary
        belongs to the upper cell, a point outside the grid to the nearest cell."""
        return tuple(int(i) for i in self._cells_of(np.asarray(point, dtype=np.float64)))

    def _cells_of(self, points: np.ndarray) -> np.ndarray:
        """:meth:`cell_of` for an ``(n, dim)`` array of points at once."""
        index = np.floor((points - self.box.lo) / self.cell_size)
        return np.clip(index, 0, np.array(self.resolution) - 1).astype(int)

    def node_id(self, index: Sequence[int]) -> int:
        """The id of cell ``index`` in :meth:`nodes` (row-major: the last axis runs fastest)."""
        node = 0
        for i, n in zip(index, self.resolution):
            node = node * n + int(i)
        return node

    def nodes(self) -> RowView[NodeView]:  # type: ignore[override]
        """One node per cell, empty or not, in row-major order: a sequence that makes
        each :class:`NodeView` when read (a big grid has a million cells)."""
        return RowView(len(self.cells), self._node_view)

    def cell_index(self, node: int) -> Index:
        """The cell whose :meth:`node_id` is ``node``."""
        index = []
        for n in reversed(self.resolution):
            node, i = divmod(node, n)
            index.append(i)
        return tuple(reversed(index))

    def _node_view(self, node: int) -> NodeView:
        """Node ``node``: its cell's name, bounds (:meth:`cell_bounds`, all computed at once) and primitives."""
        lo, hi = self._corners
        prims = self.cell_prims[self.cell_start[node]:self.cell_start[node + 1]].tolist()
        return NodeView(node, cell_name(self.cell_index(node)), 0, AABB(lo[node], hi[node]), (), tuple(prims))

    def _plane(self, axis: int, k: int) -> float:
        """The coordinate of the ``k``-th grid plane along ``axis``."""
        return float(self.box.lo[axis] + k * self.cell_size[axis])

    # Traversal ----------------------------------------------------------

    def intersect(self, ray: Ray, recorder: NullRecorder = NO_RECORDER) -> Hit | None:
        self.check_ray(ray)
        rec = recorder.follow(SCRIPT, self)
        best: Hit | None = None                                   # { min_t , first_shape } = { ∞ , NULL }
        if len(self.scene) == 0:
            return self.finish(None, rec, line="missed", words="empty_scene")
        clipped = self.box.intersect(ray)                         # { t_in , t_out } = intersect( ray , grid.bBox )
        if clipped is None:                                       # if( no intersection ) return { ∞ , NULL }
            return self.finish(None, rec, line="missed", words="missed_grid")
        t_in, t_out = clipped
        o, v = ray.origin.tolist(), ray.direction.tolist()
        cell = list(self.cell_of(ray.at(t_in)))                   # cell = grid.cellOf( ray( t_in ) )
        step, t_delta, t_max = [0] * self.dim, [math.inf] * self.dim, [math.inf] * self.dim
        for a in range(self.dim):                                 # for each axis a
            if v[a] == 0.0:
                continue  # Parallel to this axis: never steps along it.
            step[a] = 1 if v[a] > 0 else -1
            t_delta[a] = float(self.cell_size[a]) / abs(v[a])
            t_max[a] = (self._plane(a, cell[a] + (step[a] > 0)) - o[a]) / v[a]
            # A ray starting on a cell boundary, heading out of the cell, starts in the neighbour.
            if t_max[a] <= t_in and 0 <= cell[a] + step[a] < self.resolution[a]:
                cell[a] += step[a]
                t_max[a] += t_delta[a]
        tested: set[int] = set()                                  # the mailbox
        t_enter = t_in
        for _ in range(self.max_visits):                          # while( cell is inside the grid )
            index = tuple(cell)
            node = self.node_id(index)
            t_exit = max(t_enter, min(min(t_max), t_out))
            shapes = self.cells[index]
            rec.cell_visit("visit", line="while", node=node, cell=index, t_range=(t_enter, t_exit), shapes=shapes,
                           tested=tested, t_max=t_max)
            for shape in shapes:                                  # foreach shape in cell not tested yet
                if shape in tested:
                    continue
                tested.add(shape)
                hit = self.test_primitive(ray, shape, rec, line="intersect", node=node, cell=index,
                                          t_range=(t_enter, t_exit))
                if hit is not None and closer(hit.t, shape, best):  # if( t < min_t )
                    best = hit
                    self.record_best(best, rec, line="closer", node=node, cell=index,
                                     words="beyond" if hit.t > t_exit else "closest")
            if best is not None and best.t <= t_exit:             # if( min_t <= t_exit ) break
                return self.finish(best, rec, line="break", words="inside_cell", say={"cell": index})
            a = t_max.index(min(t_max))                           # a = axis with the smallest tMax[a]
            if t_max[a] >= t_out:
                break  # The ray leaves the grid (or ends) in this cell.
            cell[a] += step[a]                                    # cell[a] += step[a]
            if not 0 <= cell[a] < self.resolution[a]:
                break
            t_max[a] += t_delta[a]                                # tMax[a] += tDelta[a]
            t_enter = t_exit
        return self.finish(best, rec, line="return", words=None if best else "left_grid")
