"""A BVH and its triangles as flat arrays, for the compiled traversal.

Everything is taken from the built structure as it stands (``bvh._nodes`` and
``bvh.boxes``, the triangles' own normals and areas), never recomputed
differently, so the arrays describe exactly what the reference traverses.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from raycaster.batch.kernels import AREA, MOLLER
from raycaster.primitives import Triangle


@dataclass(frozen=True, eq=False)
class PackedBVH:
    """The arrays the traversal kernel reads, laid out so that a node visit
    touches few cache lines and a leaf's triangles lie side by side.

    Attributes
    ----------
    info : (nodes, 6) int ndarray
        Per node, in the order of :func:`layout`: its children are
        ``children[info[k, 0]:info[k, 1]]``, its primitives rows
        ``info[k, 2]:info[k, 3]`` of ``triangles``; ``info[k, 4]`` is 1 if its box
        is empty, ``info[k, 5]`` its id in the structure.
    lo, hi : (nodes, dim) float ndarray
        Each node's (padded) box.
    children : int ndarray
        The children of every node, node after node.
    triangles : (references, 17) float ndarray
        One row per primitive reference, in node order (see :mod:`raycaster.batch.kernels`).
    shapes : (references,) int ndarray
        The scene index of each row's primitive.
    depth : int
        The deepest node's depth (sizes the explicit stack).
    max_children : int
        The most children of one node.
    """

    info: NDArray[np.int64]
    lo: NDArray[np.float64]
    hi: NDArray[np.float64]
    children: NDArray[np.int64]
    triangles: NDArray[np.float64]
    shapes: NDArray[np.int64]
    depth: int
    max_children: int

    def arrays(self) -> tuple[np.ndarray, ...]:
        """The tuple the kernels take: ``(info, lo, hi, children, triangles, shapes)``."""
        return (self.info, self.lo, self.hi, self.children, self.triangles, self.shapes)

    @property
    def nbytes(self) -> int:
        """Memory of the arrays."""
        return sum(a.nbytes for a in self.arrays())


_CACHE: "weakref.WeakKeyDictionary[Any, PackedBVH]" = weakref.WeakKeyDictionary()


def triangles_only(scene: Any) -> bool:
    """True if every primitive of ``scene`` is a (non-degenerate) :class:`Triangle`."""
    return all(type(p) is Triangle and not p.is_degenerate for p in scene.primitives)


def pack_triangles(scene: Any) -> NDArray[np.float64]:
    """One row of 17 per triangle of a triangle scene: vertices, scaled and unit
    normals, twice the area and the method code, taken from the triangles themselves."""
    count = len(scene)
    table = np.zeros((count, 17))
    if not count:
        return table
    prims = scene.primitives
    table[:, 0:9] = np.array([p.vertices for p in prims]).reshape(count, 9)
    table[:, 9:12] = [p._scaled_normal for p in prims]
    table[:, 12:15] = [p.normal for p in prims]
    table[:, 15] = [p._double_area for p in prims]
    table[:, 16] = [MOLLER if p.method == "moller" else AREA for p in prims]
    return table


def layout(nodes: list[Any]) -> list[int]:
    """The order nodes are stored in: depth first, but each node's children side
    by side (they are box-tested together), so a ray going down stays in a
    few cache lines.  The root comes first."""
    order, stack = [0], [0]
    while stack:
        kids = nodes[stack.pop()].children
        order += kids
        stack += reversed(kids)
    return order


def pack(bvh: Any) -> PackedBVH:
    """The arrays of ``bvh`` (cached per structure: a BVH does not change once built)."""
    packed = _CACHE.get(bvh)
    if packed is not None:
        return packed
    nodes, boxes, dim = bvh._nodes, bvh.boxes, bvh.scene.dim
    order = layout(nodes)                       # packed position -> node id
    position = np.empty(len(nodes), dtype=np.int64)
    position[order] = np.arange(len(nodes))
    laid = [nodes[k] for k in order]
    child_counts = np.array([len(n.children) for n in laid], dtype=np.int64)
    prim_counts = np.array([len(n.primitives) for n in laid], dtype=np.int64)
    child_start = np.concatenate([[0], np.cumsum(child_counts)]).astype(np.int64)
    prim_start = np.concatenate([[0], np.cumsum(prim_counts)]).astype(np.int64)
    info = np.empty((len(laid), 6), dtype=np.int64)
    info[:, 0], info[:, 1] = child_start[:-1], child_start[1:]
    info[:, 2], info[:, 3] = prim_start[:-1], prim_start[1:]
    info[:, 4] = [boxes[k].is_empty for k in order]
    info[:, 5] = order                          # the node's own id: ties in bv_t go to the smaller
    children = np.fromiter((position[c] for n in laid for c in n.children), dtype=np.int64,
                           count=int(child_counts.sum()))
    shapes = np.fromiter((p for n in laid for p in n.primitives), dtype=np.int64, count=int(prim_counts.sum()))
    table = pack_triangles(bvh.scene)
    packed = PackedBVH(info, np.array([boxes[k].lo for k in order], dtype=np.float64).reshape(len(laid), dim),
                       np.array([boxes[k].hi for k in order], dtype=np.float64).reshape(len(laid), dim), children,
                       np.ascontiguousarray(table[shapes]), shapes,
                       depth=max((n.depth for n in nodes), default=0),
                       max_children=max(int(child_counts.max(initial=0)), 1))
    _CACHE[bvh] = packed
    return packed
